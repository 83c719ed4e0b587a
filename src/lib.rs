//! rmt-petsc: soft solids under large deformation on a fixed (Eulerian) grid.
//!
//! The solid is marked by a phase field φ and its deformation recovered from the reference map
//! ξ (`F = (∇ξ)⁻¹`); see `docs/formulation.md`. Rust computes element residuals and exact
//! Jacobians; PETSc's SNES, TS (BDF2, adaptive) and DMPlex do the rest.
#![deny(unsafe_code)]
// reason: index loops over 2×2 tensors mirror the index notation of docs/formulation.md
#![allow(clippy::needless_range_loop)]
pub mod amr;
pub mod blas;
pub mod case;
pub mod checkpoint;
pub mod cli;
pub mod comm;
pub mod diagnostics;
pub mod error;
pub mod fem;
pub mod mesh;
pub mod output;
// The one module tree allowed `unsafe` code (the FFI layer); every block there says why it is sound.
#[allow(unsafe_code)]
pub mod petsc;
pub mod physics;
pub mod problem;
pub mod run;
pub mod study;

pub use error::Error;
pub use run::{run, RunOptions, RunReport};
pub mod eulerian;
#[doc(hidden)]
pub mod fuzz;
pub mod lagrangian;
pub mod method;
pub mod mms;
pub mod model;
pub mod points;
pub mod scene;
