//! The one thin safe layer over PETSc.
//!
//! Every call goes through [`check`]; every wrapper owns exactly one reference and destroys it in
//! `Drop`; Get/Restore pairs are RAII views. MPI (rsmpi) starts first and PETSc second, and they
//! end in reverse order ([`Runtime`]).
pub use petsc_sys as ffi;

mod error;
mod objects;
mod runtime;
pub mod ts;

pub use error::{check, raise, PetscError, Result};
pub use objects::*;
pub use runtime::{options_set_default, options_unused, options_value, Runtime};

/// `PETSC_COMM_WORLD` (rsmpi's world unless reassigned before `PetscInitialize`).
pub fn comm_world() -> ffi::MPI_Comm {
    // SAFETY: a plain read of PETSc's global, set by PetscInitialize.
    unsafe { ffi::PETSC_COMM_WORLD }
}

/// `PETSC_COMM_SELF` (a macro in C, so not bound): MPI's self communicator.
pub fn comm_self() -> ffi::MPI_Comm {
    // SAFETY: rsmpi's constant handle for MPI_COMM_SELF.
    unsafe { mpi::ffi::RSMPI_COMM_SELF }
}

/// Builds a NUL-terminated string for PETSc (names, options, file paths).
pub fn cstr(s: &str) -> std::ffi::CString {
    std::ffi::CString::new(s.replace('\0', " ")).expect("NUL removed")
}

mod dm;
pub use dm::{Closure, LocalVector};

/// The communicator of any PETSc object.
pub fn comm_of(obj: ffi::PetscObject) -> Result<ffi::MPI_Comm> {
    let mut c = std::mem::MaybeUninit::<ffi::MPI_Comm>::uninit();
    // SAFETY: obj is a live PETSc object; PETSc writes the communicator.
    unsafe {
        check(ffi::PetscObjectGetComm(obj, c.as_mut_ptr()))?;
        Ok(c.assume_init())
    }
}
