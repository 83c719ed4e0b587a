//! The model: every pointwise residual term with its exact Jacobian (the `Pointwise` contract of
//! [`crate::fem`]), the field layout, and the diagnostics' integrands. Pure functions of
//! pointwise values: no PETSc here. A scene ([`crate::scene`]) assembles only the terms it
//! asks for (formulation §7).
//!
//! - [`transport`]: φ and ξ carried by v, and a prescribed v (formulation §5).
//! - [`solid`]: the Eulerian solid, by concern (momentum, background, body forces, phase field).
//! - [`stabilization`]: SUPG on the transport equations (formulation §6).
//! - [`mms`]: the manufactured solution's source term (formulation §9).
//! - [`lagrangian`]: the total-Lagrangian reference solver's terms.
//! - [`diagnostics`]: the integrands of the per-step diagnostics (formulation §8).
//! - [`layout`]: where each unknown sits.
pub mod diagnostics;
pub mod lagrangian;
pub mod layout;
pub mod mms;
pub mod solid;
pub mod stabilization;
pub mod transport;

pub use layout::Layout;
