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

/// A lookup served by rank 0: every rank sends its `keys` (`key_width` entries per key), rank 0
/// computes the answers to all of them at once with `answer` (given the keys of every rank, one
/// after the other, it returns `answer_width` values per key, in order) and each rank gets back
/// the answers to its own keys. `answer` runs on rank 0 only. Used to move data between a
/// serial structure on rank 0 (the adaptive forest) and a distributed mesh.
pub fn ask_root<C: Communicator>(
    comm: &C,
    keys: &[u32],
    key_width: usize,
    answer_width: usize,
    answer: impl FnOnce(&[u32]) -> Vec<f64>,
) -> Vec<f64> {
    use mpi::datatype::Partition;
    use mpi::traits::Root;
    let root = comm.process_at_rank(0);
    let mut out = vec![0.0; keys.len() / key_width * answer_width];
    let (all, counts) = gather_counted(comm, keys);
    if comm.rank() == 0 {
        let values = answer(&all);
        assert_eq!(values.len(), all.len() / key_width * answer_width, "ask_root: answer length");
        let vc: Vec<i32> = counts.iter().map(|&k| k / key_width as i32 * answer_width as i32).collect();
        let vd = displacements(&vc);
        let part = Partition::new(&values[..], &vc[..], &vd[..]);
        root.scatter_varcount_into_root(&part, &mut out[..]);
    } else {
        root.scatter_varcount_into(&mut out[..]);
    }
    out
}

/// Every rank's `local` concatenated in rank order, on rank 0 (empty elsewhere).
pub fn gather_to_root<C: Communicator, T: Equivalence + Default + Clone>(comm: &C, local: &[T]) -> Vec<T> {
    gather_counted(comm, local).0
}

/// [`gather_to_root`] with each rank's length (on rank 0; empty elsewhere).
fn gather_counted<C: Communicator, T: Equivalence + Default + Clone>(
    comm: &C,
    local: &[T],
) -> (Vec<T>, Vec<i32>) {
    use mpi::datatype::PartitionMut;
    use mpi::traits::Root;
    let root = comm.process_at_rank(0);
    let n = local.len() as i32;
    if comm.rank() == 0 {
        let mut counts = vec![0i32; comm.size() as usize];
        root.gather_into_root(&n, &mut counts[..]);
        let mut all = vec![T::default(); counts.iter().sum::<i32>() as usize];
        {
            let displs = displacements(&counts);
            let mut part = PartitionMut::new(&mut all[..], &counts[..], &displs[..]);
            root.gather_varcount_into_root(local, &mut part);
        }
        (all, counts)
    } else {
        root.gather_into(&n);
        root.gather_varcount_into(local);
        (Vec::new(), Vec::new())
    }
}

/// The offsets of consecutive blocks of `counts` entries.
fn displacements(counts: &[i32]) -> Vec<i32> {
    counts.iter().scan(0, |s, &k| Some(std::mem::replace(s, *s + k))).collect()
}

/// The `(numbers, text)` of the lowest rank that has some, on every rank; `None` on every rank
/// when no rank has any. Used so that an error met on one rank is reported, word for word, by
/// all of them (rank 0 writes the run's reason).
pub fn from_lowest<C: Communicator>(comm: &C, mine: Option<(&[f64], &str)>) -> Option<(Vec<f64>, String)> {
    use mpi::traits::Root;
    let me = if mine.is_some() { comm.rank() } else { i32::MAX };
    let first = min(comm, me);
    if first == i32::MAX {
        return None;
    }
    let (mut numbers, mut bytes) = match mine.filter(|_| comm.rank() == first) {
        Some((x, s)) => (x.to_vec(), s.as_bytes().to_vec()),
        None => (Vec::new(), Vec::new()),
    };
    let root = comm.process_at_rank(first);
    let mut lens = [numbers.len() as u64, bytes.len() as u64];
    root.broadcast_into(&mut lens[..]);
    numbers.resize(lens[0] as usize, 0.0);
    bytes.resize(lens[1] as usize, 0);
    if !numbers.is_empty() {
        root.broadcast_into(&mut numbers[..]);
    }
    if !bytes.is_empty() {
        root.broadcast_into(&mut bytes[..]);
    }
    Some((numbers, String::from_utf8_lossy(&bytes).into_owned()))
}

/// Rank 0's outcome `r` (`None` on the other ranks) on every rank: its error if it failed, so
/// that all ranks fail together; its value (on rank 0) otherwise.
pub fn root_result<C: Communicator, T>(comm: &C, r: Option<Result<T, String>>) -> Result<Option<T>, String> {
    let (ok, err) = match r {
        Some(Ok(v)) => (Some(v), None),
        Some(Err(e)) => (None, Some(e)),
        None => (None, None),
    };
    if any(comm, err.is_some()) {
        return Err(err.unwrap_or_else(|| "failed on rank 0".into()));
    }
    Ok(ok)
}
