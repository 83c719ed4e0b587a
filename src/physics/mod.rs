//! Pointwise constitutive and physics kernels (plane strain, d = 2).
//!
//! Every function here is pure: it maps values at one quadrature point (∇ξ, φ, ∇v, …) to
//! stresses, densities and their exact derivatives. Nothing here knows about meshes or PETSc.
//! Equations follow `docs/formulation.md` (cited as "§n") and the paper ("Eq. n").
//!
//! - [`kinematics`]: `F = (∇ξ)⁻¹`, `J`, plane-strain `B`, and their derivatives (§2).
//! - [`neohookean`]: compressible neo-Hookean stress, split, tangents and energy (§2, §8).
//! - [`phasefield`]: double well, smooth Heaviside, initial profile and signed distances (§3).
//! - [`mixture`]: solid/background mixture density and stress (§4.1, §4.4).
//! - [`contact`]: short-range repulsion of the solid by the walls (the `contact` effect).

pub mod contact;
pub mod kinematics;
pub mod mixture;
pub mod neohookean;
pub mod phasefield;
