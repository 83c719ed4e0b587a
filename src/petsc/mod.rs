//! The one thin safe layer over PETSc, and the only module tree allowed `unsafe` code.
//!
//! Every call goes through [`check`]; every wrapper owns exactly one reference and destroys it in
//! `Drop`; Get/Restore pairs are RAII views; objects PETSc lends (callback arguments, a DM's
//! sections) are borrowed views with a lifetime ([`VecRef`], [`MatRef`], [`SectionRef`],
//! [`ts::TsRef`]). No raw handle appears in a safe public signature. MPI (rsmpi) starts first and
//! PETSc second, and they end in reverse order ([`Runtime`]).
pub use petsc_sys as ffi;

pub mod bdf;
mod comm;
mod error;
pub mod newton;
mod objects;
mod runtime;
pub mod signals;
pub mod threads;
pub mod ts;

pub use comm::{comm_self, comm_world, Comm, MpiComm};
pub use error::{check, panic_message, raise, PetscError, Result};
pub use objects::*;
pub use runtime::{
    initial_args, options_present, options_set_default, options_unused, options_value, Runtime,
};

/// Builds a NUL-terminated string for PETSc (names, options, file paths).
pub fn cstr(s: &str) -> std::ffi::CString {
    std::ffi::CString::new(s.replace('\0', " ")).expect("NUL removed")
}

mod dm;
mod tree;
pub use dm::{Closure, LocalVector};
pub use tree::Anchors;

/// The communicator of any PETSc object.
///
/// # Safety
/// `obj` must be a live PETSc object.
pub(in crate::petsc) unsafe fn comm_of(obj: ffi::PetscObject) -> Result<Comm> {
    let mut c = std::mem::MaybeUninit::<ffi::MPI_Comm>::uninit();
    // SAFETY: obj is live (the caller's contract); PETSc writes the communicator, which is read
    // only after the call succeeded.
    unsafe {
        check(ffi::PetscObjectGetComm(obj, c.as_mut_ptr()))?;
        Ok(Comm::from_raw(c.assume_init()))
    }
}
