//! Interface-driven adaptive refinement, the pure-Rust core (no PETSc, no MPI).
//!
//! A forest of quadtrees over the base grid ([`quadtree`]), the mesh it defines with its hanging
//! vertices and the DAG arrays for `DMPlexCreateFromDAG` / `DMPlexSetTree` ([`topology`]), Q1
//! solution transfer between two forests over the same base ([`transfer()`]) and the marking of
//! target levels from a nodal phase field ([`mark()`]). Everything is done on integer lattices, so
//! locations, deduplication and point location are exact. See `../shared/docs/amr-petsc318.md`
//! for what the PETSc side has been shown to need.
pub mod mark;
pub mod quadtree;
pub mod topology;
pub mod transfer;

pub use mark::{adapt_to_function, holds_interface, mark, MarkParams, Region, Target};
pub use quadtree::{lattice_point, Balance, Forest, ForestError, Leaf};
pub use topology::{Dag, EdgeSplit, Hanging, Topology};
pub use transfer::{eval_lattice, transfer};

/// A fast, deterministic hasher for the integer keys used here (lattice points, leaves, vertex
/// pairs): the default SipHash made hashing most of the build time. Not DoS-resistant, which
/// does not matter for keys computed from the mesh.
#[derive(Default, Clone, Copy)]
pub(crate) struct LatticeHasher(u64);

impl LatticeHasher {
    fn add(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

impl std::hash::Hasher for LatticeHasher {
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            self.add(u64::from_le_bytes(c.try_into().expect("8 bytes")));
        }
        for &b in chunks.remainder() {
            self.add(b as u64);
        }
    }
    fn write_u8(&mut self, i: u8) {
        self.add(i as u64);
    }
    fn write_u32(&mut self, i: u32) {
        self.add(i as u64);
    }
    fn write_u64(&mut self, i: u64) {
        self.add(i);
    }
    fn write_usize(&mut self, i: usize) {
        self.add(i as u64);
    }
    fn finish(&self) -> u64 {
        // Fold the well-mixed high bits into the low ones, which pick the bucket.
        self.0 ^ (self.0 >> 29)
    }
}

pub(crate) type FastMap<K, V> = std::collections::HashMap<K, V, std::hash::BuildHasherDefault<LatticeHasher>>;
pub(crate) type FastSet<K> = std::collections::HashSet<K, std::hash::BuildHasherDefault<LatticeHasher>>;
