//! Finite elements written here (not PetscFE): reference bases, quadrature, isoparametric
//! geometry, interpolation at a point, and the pointwise-to-element assembly of residuals and
//! exact Jacobians.
pub mod assemble;
pub mod basis;
pub mod interp;
pub mod ogrid;

pub use assemble::{element_accumulate, Point, PointJacobian, Pointwise};
pub use basis::{ElementKind, Geometry, Quadrature};
pub use interp::Interpolated;
