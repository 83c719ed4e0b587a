//! Communicators as PETSc objects see them, and their rsmpi view for collectives.
use super::ffi;
use mpi::topology::SimpleCommunicator;
use mpi::traits::FromRaw;
use std::marker::PhantomData;
use std::mem::ManuallyDrop;
use std::ops::Deref;

/// A communicator PETSc objects live on (`PETSC_COMM_WORLD`, `PETSC_COMM_SELF` or an object's).
/// Borrowed: never freed here.
#[derive(Clone, Copy)]
pub struct Comm {
    raw: ffi::MPI_Comm,
}

impl Comm {
    /// # Safety
    /// `raw` must be a live communicator that outlives every use of the returned value (PETSc's
    /// world and self communicators, or one a live PETSc object holds).
    pub(in crate::petsc) unsafe fn from_raw(raw: ffi::MPI_Comm) -> Comm {
        Comm { raw }
    }

    pub(in crate::petsc) fn raw(self) -> ffi::MPI_Comm {
        self.raw
    }

    /// This communicator as an rsmpi communicator (rank, size, collectives; see `crate::comm`).
    pub fn mpi(&self) -> MpiComm<'_> {
        // SAFETY: plain reads of rsmpi's constant handles (set before main).
        let (world, me) = unsafe { (mpi::ffi::RSMPI_COMM_WORLD, mpi::ffi::RSMPI_COMM_SELF) };
        // rsmpi's own handles for world and self (from_raw must not be given them)
        let inner = ManuallyDrop::new(if self.raw == world {
            SimpleCommunicator::world()
        } else if self.raw == me {
            SimpleCommunicator::self_comm()
        } else {
            // SAFETY: the handle is a live intra-communicator other than world and self (PETSc
            // objects live on intra-communicators); ManuallyDrop keeps rsmpi from ever freeing
            // it, so ownership stays with whoever created it.
            unsafe { SimpleCommunicator::from_raw(self.raw) }
        });
        MpiComm { inner, _borrow: PhantomData }
    }
}

/// An rsmpi view of a [`Comm`] (never freed).
pub struct MpiComm<'a> {
    inner: ManuallyDrop<SimpleCommunicator>,
    _borrow: PhantomData<&'a Comm>,
}

impl Deref for MpiComm<'_> {
    type Target = SimpleCommunicator;
    fn deref(&self) -> &SimpleCommunicator {
        &self.inner
    }
}

/// `PETSC_COMM_WORLD` (rsmpi's world unless reassigned before `PetscInitialize`).
pub fn comm_world() -> Comm {
    // SAFETY: a plain read of PETSc's global, set by PetscInitialize and valid until
    // PetscFinalize (the Runtime outlives every PETSc object).
    unsafe { Comm::from_raw(ffi::PETSC_COMM_WORLD) }
}

/// `PETSC_COMM_SELF` (a macro in C, so not bound): MPI's self communicator.
pub fn comm_self() -> Comm {
    // SAFETY: rsmpi's constant handle for MPI_COMM_SELF, valid until MPI_Finalize.
    unsafe { Comm::from_raw(mpi::ffi::RSMPI_COMM_SELF) }
}
