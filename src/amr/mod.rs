//! Interface-driven adaptive refinement, the pure-Rust core (no PETSc, no MPI).
//!
//! A forest of quadtrees over the base grid ([`quadtree`]), the mesh it defines with its hanging
//! vertices and the DAG arrays for `DMPlexCreateFromDAG` / `DMPlexSetTree` ([`topology`]), Q1
//! solution transfer between two forests over the same base ([`transfer`]) and the marking of
//! target levels from a nodal phase field ([`mark`]). Everything is done on integer lattices, so
//! locations, deduplication and point location are exact. See `../shared/docs/amr-petsc318.md`
//! for what the PETSc side has been shown to need.
pub mod mark;
pub mod quadtree;
pub mod topology;
pub mod transfer;

pub use mark::{adapt_to_function, mark, MarkParams, Region, Target};
pub use quadtree::{Balance, Forest, ForestError, Leaf};
pub use topology::{Dag, EdgeSplit, Hanging, Topology};
pub use transfer::{eval_lattice, transfer};
