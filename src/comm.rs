//! Small MPI helpers over any rsmpi communicator (the world, or a PETSc object's through
//! [`crate::petsc::Comm::mpi`]): rank, size, and the all-reduce patterns the solver uses.
//!
//! Every function is collective: all ranks of `comm` must call it, in the same order.
use mpi::collective::{CommunicatorCollectives, SystemOperation};
use mpi::datatype::Equivalence;
use mpi::topology::Communicator;

/// This process's rank in `comm`.
pub fn rank<C: Communicator>(comm: &C) -> i32 {
    comm.rank()
}

/// The number of processes in `comm`.
pub fn size<C: Communicator>(comm: &C) -> i32 {
    comm.size()
}

/// True on every rank iff `ok` on every rank (so that all ranks fail together, never hang).
pub fn all<C: Communicator>(comm: &C, ok: bool) -> bool {
    let mut g = 0i32;
    comm.all_reduce_into(&(ok as i32), &mut g, SystemOperation::min());
    g == 1
}

/// True on every rank iff `flag` on some rank.
pub fn any<C: Communicator>(comm: &C, flag: bool) -> bool {
    let mut g = 0i32;
    comm.all_reduce_into(&(flag as i32), &mut g, SystemOperation::max());
    g != 0
}

fn reduce<C: Communicator, T: Equivalence + Copy>(comm: &C, x: T, op: SystemOperation) -> T {
    let mut g = x;
    comm.all_reduce_into(&x, &mut g, op);
    g
}

/// `x` summed over the ranks (f64, u64, ...).
pub fn sum<C: Communicator, T: Equivalence + Copy>(comm: &C, x: T) -> T {
    reduce(comm, x, SystemOperation::sum())
}

/// The smallest `x` over the ranks.
pub fn min<C: Communicator, T: Equivalence + Copy>(comm: &C, x: T) -> T {
    reduce(comm, x, SystemOperation::min())
}

/// The largest `x` over the ranks.
pub fn max<C: Communicator, T: Equivalence + Copy>(comm: &C, x: T) -> T {
    reduce(comm, x, SystemOperation::max())
}

fn reduce_all<C: Communicator, T: Equivalence + Copy>(comm: &C, xs: &[T], op: SystemOperation) -> Vec<T> {
    let mut g = xs.to_vec();
    if !xs.is_empty() {
        comm.all_reduce_into(xs, &mut g[..], op);
    }
    g
}

/// Element-wise sum over the ranks (an empty slice makes no MPI call: every rank must pass the
/// same length).
pub fn sum_all<C: Communicator, T: Equivalence + Copy>(comm: &C, xs: &[T]) -> Vec<T> {
    reduce_all(comm, xs, SystemOperation::sum())
}

/// Element-wise minimum over the ranks (see [`sum_all`]).
pub fn min_all<C: Communicator, T: Equivalence + Copy>(comm: &C, xs: &[T]) -> Vec<T> {
    reduce_all(comm, xs, SystemOperation::min())
}

/// Element-wise maximum over the ranks (see [`sum_all`]).
pub fn max_all<C: Communicator, T: Equivalence + Copy>(comm: &C, xs: &[T]) -> Vec<T> {
    reduce_all(comm, xs, SystemOperation::max())
}
