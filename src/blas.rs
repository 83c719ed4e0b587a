//! Which BLAS this process computes with, for the run's banner and `summary.json`.
//!
//! Debian's PETSc and MUMPS link `libblas.so.3` and `liblapack.so.3`, and Debian's alternatives
//! decide which libraries those are (`update-alternatives --display
//! libblas.so.3-x86_64-linux-gnu`): the reference BLAS (`/usr/lib/x86_64-linux-gnu/blas/`),
//! OpenBLAS (`openblas-pthread/`, `openblas-openmp/`, `openblas-serial/`), BLIS, ATLAS, MKL or
//! FlexiBLAS. The binary cannot know which when it is built; the files mapped into the running
//! process (`/proc/self/maps`) tell.
use std::path::{Path, PathBuf};

/// The BLAS in use, as `name[, N thread(s)] (library)`: for example `openblas-pthread, 1 thread
/// (/usr/lib/x86_64-linux-gnu/openblas-pthread/libblas.so.3)` or `reference
/// (/usr/lib/x86_64-linux-gnu/blas/libblas.so.3.11.0)`. `unknown` where no BLAS library is
/// mapped (a static BLAS, or no `/proc`).
pub fn in_use() -> String {
    let maps = std::fs::read_to_string("/proc/self/maps").unwrap_or_default();
    let Some(lib) = library(&maps) else { return "unknown".into() };
    // The kernel already names the file a link points to; canonicalize for the rest.
    let lib = std::fs::canonicalize(lib).unwrap_or_else(|_| PathBuf::from(lib));
    describe(&lib, crate::petsc::threads::openblas_threads())
}

/// File-name prefixes of optimized BLAS libraries that an alternative may link as
/// `libblas.so.3` without a file of that name (MKL's `libmkl_rt.so`), or that are mapped beside
/// it.
const KNOWN: [&str; 6] = ["libopenblas", "libblis", "libmkl_rt", "libflexiblas", "libtatlas", "libsatlas"];

/// The BLAS library among the mapped files of a `/proc/PID/maps` text: the file named
/// `libblas.so*` (the one the alternatives provide), else the first of [`KNOWN`].
pub fn library(maps: &str) -> Option<&str> {
    // Each line: address, permissions, offset, device, inode, then the path (if a file).
    let paths =
        || maps.lines().filter_map(|l| l.find('/').map(|i| l[i..].trim_end().trim_end_matches(" (deleted)")));
    let file = |p: &str| p.rsplit('/').next().unwrap_or(p).to_string();
    paths()
        .find(|p| file(p).starts_with("libblas.so"))
        .or_else(|| paths().find(|p| KNOWN.iter().any(|k| file(p).starts_with(k))))
}

/// The BLAS that a library path belongs to: `reference`, `openblas-pthread` (`-openmp`,
/// `-serial`: Debian's directory names), `openblas`, `blis-…`, `mkl`, `atlas`, `flexiblas`, or
/// `unknown`.
pub fn name(lib: &Path) -> String {
    let text = lib.to_string_lossy().to_lowercase();
    let dir = lib.parent().and_then(Path::file_name).map(|d| d.to_string_lossy().to_lowercase());
    let dir = dir.unwrap_or_default();
    if text.contains("flexiblas") {
        return "flexiblas".into();
    }
    for family in ["openblas", "blis"] {
        if dir.starts_with(family) {
            return dir;
        }
        if text.contains(family) {
            return family.into();
        }
    }
    for family in ["mkl", "atlas"] {
        if text.contains(family) {
            return family.into();
        }
    }
    if dir == "blas" {
        return "reference".into();
    }
    "unknown".into()
}

/// `name[, N thread(s)] (library)`; the thread count is OpenBLAS's own, given for OpenBLAS only.
pub fn describe(lib: &Path, openblas_threads: Option<i32>) -> String {
    let name = name(lib);
    let threads = match openblas_threads {
        Some(n) if name.starts_with("openblas") => format!(", {n} thread{}", if n == 1 { "" } else { "s" }),
        _ => String::new(),
    };
    format!("{name}{threads} ({})", lib.display())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lines of a real `/proc/self/maps` of rmt-petsc (shortened), before the BLAS lines.
    const HEAD: &str = "\
55d0c8a00000-55d0c8c00000 r--p 00000000 00:2f 1234                       /work/main/target/release/rmt-petsc
55d0ca000000-55d0ca021000 rw-p 00000000 00:00 0                          [heap]
7f2fd0400000-7f2fd0600000 r--p 00000000 08:01 5678                       /usr/lib/x86_64-linux-gnu/libpetsc_real.so.3.18.5
7f2fcf800000-7f2fcf900000 r-xp 00000000 08:01 5679                       /usr/lib/x86_64-linux-gnu/libdmumps-5.5.so
7f2fce000000-7f2fce100000 r--p 00000000 08:01 5680                       /usr/lib/x86_64-linux-gnu/libcombblas.so.1.16.0
";

    #[test]
    fn reference_blas() {
        let maps = format!(
            "{HEAD}7f2fcfb1d000-7f2fcfb20000 r--p 00000000 08:01 91 /usr/lib/x86_64-linux-gnu/blas/libblas.so.3.11.0\n\
             7f2fcfb20000-7f2fcfb30000 r-xp 00003000 08:01 91 /usr/lib/x86_64-linux-gnu/blas/libblas.so.3.11.0\n\
             7f2fce000000-7f2fce100000 r--p 00000000 08:01 92 /usr/lib/x86_64-linux-gnu/lapack/liblapack.so.3.11.0\n\
             7ffd1c000000-7ffd1c021000 rw-p 00000000 00:00 0                  [stack]\n"
        );
        let lib = library(&maps).unwrap();
        assert_eq!(lib, "/usr/lib/x86_64-linux-gnu/blas/libblas.so.3.11.0");
        assert_eq!(
            describe(Path::new(lib), None),
            "reference (/usr/lib/x86_64-linux-gnu/blas/libblas.so.3.11.0)"
        );
    }

    #[test]
    fn openblas_pthread_with_threads() {
        // OpenBLAS's libblas.so.3 is mapped after libopenblasp: the libblas one is the BLAS.
        let maps = format!(
            "{HEAD}7f5efd718000-7f5efd900000 r--p 00000000 08:01 93 /usr/lib/x86_64-linux-gnu/openblas-pthread/libopenblasp-r0.3.21.so\n\
             7f5f02e47000-7f5f02e50000 r--p 00000000 08:01 94 /usr/lib/x86_64-linux-gnu/openblas-pthread/libblas.so.3\n"
        );
        let lib = library(&maps).unwrap();
        assert_eq!(lib, "/usr/lib/x86_64-linux-gnu/openblas-pthread/libblas.so.3");
        assert_eq!(
            describe(Path::new(lib), Some(1)),
            "openblas-pthread, 1 thread (/usr/lib/x86_64-linux-gnu/openblas-pthread/libblas.so.3)"
        );
        assert!(describe(Path::new(lib), Some(2)).starts_with("openblas-pthread, 2 threads ("));
    }

    #[test]
    fn without_libblas_a_known_library() {
        let maps = format!("{HEAD}7f00 r-xp 00000000 08:01 95 /opt/intel/lib/libmkl_rt.so.2 (deleted)\n");
        assert_eq!(library(&maps), Some("/opt/intel/lib/libmkl_rt.so.2"));
        assert_eq!(name(Path::new("/opt/intel/lib/libmkl_rt.so.2")), "mkl");
        assert_eq!(library(HEAD), None, "libcombblas is not a BLAS");
        assert_eq!(library(""), None);
    }

    #[test]
    fn names() {
        for (path, want) in [
            ("/usr/lib/x86_64-linux-gnu/openblas-serial/libblas.so.3", "openblas-serial"),
            ("/usr/lib/x86_64-linux-gnu/openblas-openmp/libblas.so.3", "openblas-openmp"),
            ("/usr/lib/libopenblas.so.0", "openblas"),
            ("/usr/lib/x86_64-linux-gnu/blis-pthread/libblas.so.3", "blis-pthread"),
            ("/usr/lib/x86_64-linux-gnu/atlas/libblas.so.3.10.3", "atlas"),
            ("/usr/lib/x86_64-linux-gnu/libflexiblas.so.3", "flexiblas"),
            ("/usr/lib64/libblas.so.3", "unknown"),
        ] {
            assert_eq!(name(Path::new(path)), want, "{path}");
        }
        // The thread count is OpenBLAS's: not shown for another BLAS.
        assert_eq!(
            describe(Path::new("/usr/lib/x86_64-linux-gnu/blis-serial/libblas.so.3"), Some(1)),
            "blis-serial (/usr/lib/x86_64-linux-gnu/blis-serial/libblas.so.3)"
        );
    }
}
