//! Binds Debian's PETSc 3.18 with bindgen. Declarations only: no wrappers, no logic.
use std::{env, path::PathBuf};

fn main() {
    let petsc = pkg_config::Config::new().atleast_version("3.18").probe("PETSc").unwrap_or_else(|e| {
        panic!("PETSc not found by pkg-config ({e}); install it with `apt-get install petsc-dev`")
    });
    // PETSc's headers include mpi.h and (with HDF5) hdf5.h: find them, but do not link them here
    // (mpi-sys links MPI; PETSc itself links HDF5).
    let mut includes = petsc.include_paths.clone();
    for extra in ["ompi", "hdf5-openmpi"] {
        if let Ok(lib) = pkg_config::Config::new().cargo_metadata(false).probe(extra) {
            includes.extend(lib.include_paths);
        }
    }
    check_configuration(&petsc.include_paths);

    let builder = bindings_of("wrapper.h", &includes)
        .allowlist_function("(Petsc|Vec|Mat|IS|DM|DMPlex|SNES|KSP|PC|TS)[A-Za-z0-9_]*")
        .allowlist_var("(PETSC|petsc)_[A-Za-z0-9_]*")
        .allowlist_type("(Petsc|Vec|Mat|IS|DM|SNES|KSP|PC|TS|Insert|Scatter)[A-Za-z0-9_]*");
    write(builder, "bindings.rs", "PETSc's headers");
    // The private TS object's layout, in a module of its own (its types shadow nothing above).
    write(
        bindings_of("private.h", &includes).allowlist_type("_p_TS"),
        "private.rs",
        "PETSc's private TS header",
    );
}

/// A bindgen run on `header` with the settings every binding here shares.
fn bindings_of(header: &str, includes: &[PathBuf]) -> bindgen::Builder {
    let mut b = bindgen::Builder::default()
        .header(header)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
        // MPI types come from mpi-sys so that communicators are rsmpi's.
        .blocklist_type("MPI_.*")
        .blocklist_type("ompi_.*")
        .blocklist_type("_?opaque_pthread.*")
        .default_enum_style(bindgen::EnumVariation::Consts)
        .prepend_enum_name(false)
        .layout_tests(false)
        .generate_comments(false)
        .raw_line("use mpi_sys::*;");
    for dir in includes {
        b = b.clang_arg(format!("-I{}", dir.display()));
    }
    println!("cargo:rerun-if-changed={header}");
    b
}

/// Generates `b` into `OUT_DIR/file`.
fn write(b: bindgen::Builder, file: &str, what: &str) {
    let out = PathBuf::from(env::var("OUT_DIR").unwrap()).join(file);
    b.generate()
        .unwrap_or_else(|e| panic!("bindgen failed on {what}: {e}"))
        .write_to_file(out)
        .unwrap_or_else(|e| panic!("could not write {file}: {e}"));
}

/// rmt-petsc assumes real double scalars and 32-bit PetscInt (Debian's default build): fail early,
/// with a readable message, on any other PETSc configuration.
fn check_configuration(include_paths: &[PathBuf]) {
    let conf = include_paths
        .iter()
        .map(|d| d.join("petscconf.h"))
        .find(|p| p.exists())
        .expect("petscconf.h not found in PETSc's include paths");
    let text = std::fs::read_to_string(&conf).expect("could not read petscconf.h");
    let defined = |m: &str| text.lines().any(|l| l.trim_start().starts_with(&format!("#define {m} ")));
    assert!(
        !defined("PETSC_USE_64BIT_INDICES"),
        "PETSc at {} uses 64-bit indices; rmt-petsc needs 32-bit PetscInt",
        conf.display()
    );
    assert!(
        !defined("PETSC_USE_COMPLEX"),
        "PETSc at {} uses complex scalars; rmt-petsc needs real",
        conf.display()
    );
    assert!(defined("PETSC_USE_REAL_DOUBLE"), "PETSc at {} is not double precision", conf.display());
    println!("cargo:rerun-if-changed={}", conf.display());
}
