//! Solid/background mixture (formulation §4.1, §4.4).
//!
//! The void of the paper is filled with a weak background medium (density `ρ_b`, Newtonian
//! viscosity `μ_b`), weighted by `1 − H(φ)`. Inputs are pointwise values: `h = H(φ)` and
//! `dh = H'(φ)` from [`super::phasefield::Heaviside`], `∇ξ`, `∇v` with `(∇v)_{ij} = ∂v_i/∂x_j`.
//!
//! The densities use `1/J = det ∇ξ`, a polynomial in `∇ξ`: they are defined for every `∇ξ` and
//! return no domain error. A folded map (`det ∇ξ ≤ 0`) gives a non-positive solid mass, which
//! matters only where `H` is not small; guarding that is the solver's job (§4.3).

use nalgebra::Matrix2;

use super::kinematics::{cofactor, unit};
use super::neohookean::Tangent;

/// A scalar field value with its derivatives `∂/∂φ` and `∂/∂(∇ξ)_{kl}` (entry `(k, l)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WithDerivs {
    pub value: f64,
    pub d_phi: f64,
    pub d_grad_xi: Matrix2<f64>,
}

/// Solid mass density `H ρ_s / J = H ρ_s det ∇ξ` (§4.4: the body force is this times `b`),
/// with `∂/∂φ = H' ρ_s det ∇ξ` and `∂/∂∇ξ = H ρ_s cof ∇ξ`.
pub fn solid_mass_density(h: f64, dh: f64, rho_s: f64, grad_xi: &Matrix2<f64>) -> WithDerivs {
    let det = grad_xi.determinant();
    WithDerivs { value: h * rho_s * det, d_phi: dh * rho_s * det, d_grad_xi: cofactor(grad_xi) * (h * rho_s) }
}

/// Mixture density `ρ = H ρ_s / J + (1 − H) ρ_b` (§4.1), with
/// `∂ρ/∂φ = H' (ρ_s / J − ρ_b)` and `∂ρ/∂∇ξ = H ρ_s cof ∇ξ` (through `1/J` only).
pub fn mixture_density(h: f64, dh: f64, rho_s: f64, rho_b: f64, grad_xi: &Matrix2<f64>) -> WithDerivs {
    let solid = solid_mass_density(h, dh, rho_s, grad_xi);
    WithDerivs {
        value: solid.value + (1.0 - h) * rho_b,
        d_phi: solid.d_phi - dh * rho_b,
        d_grad_xi: solid.d_grad_xi,
    }
}

/// Scale of the step adaptor's absolute tolerance on the velocity at a node of density `ρ`
/// (formulation §5, "The step adaptor's error norm"): `ρ_s / ρ`, so that the error norm weighs the momentum error `ρ δv` in
/// units of the solid's (`time.atol` in m/s of solid). A near-void background node, whose velocity
/// carries no momentum and is only loosely determined, then no longer sets the step. Capped at
/// 1e12 (a background without density).
pub fn velocity_tolerance_scale(rho: f64, rho_s: f64) -> f64 {
    (rho_s / rho.max(0.0)).min(1e12)
}

/// Background viscous stress `μ_b (∇v + ∇vᵀ)` (§4.1; the solver weights it by `1 − H`).
pub fn viscous_stress(mu_b: f64, grad_v: &Matrix2<f64>) -> Matrix2<f64> {
    (grad_v + grad_v.transpose()) * mu_b
}

/// `∂[μ_b (∇v + ∇vᵀ)] / ∂(∇v)_{kl} = μ_b (E_{kl} + E_{lk})` (constant: the stress is linear).
pub fn viscous_stress_tangent(mu_b: f64) -> Tangent {
    let mut t: Tangent = [[Matrix2::zeros(); 2]; 2];
    for (k, row) in t.iter_mut().enumerate() {
        for (l, entry) in row.iter_mut().enumerate() {
            *entry = (unit(k, l) + unit(l, k)) * mu_b;
        }
    }
    t
}

/// Mixture stress `σ = H σ_s + (1 − H) μ_b (∇v + ∇vᵀ)` (§4.1).
///
/// Where the solver skips the solid (`H ≤ H_tol`, §4.3) it passes `σ_s = 0`. The assembled
/// solver weights `σ_s` by the gated `H c(H)` instead ([`crate::model::solid::Solid::stress_weight`]);
/// this form is kept for the kernels' tests.
pub fn mixture_stress(h: f64, sigma_s: &Matrix2<f64>, mu_b: f64, grad_v: &Matrix2<f64>) -> Matrix2<f64> {
    sigma_s * h + viscous_stress(mu_b, grad_v) * (1.0 - h)
}

/// Mixture stress with its derivatives with respect to φ, ∇ξ and ∇v.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MixtureStress {
    /// `σ = H σ_s + (1 − H) μ_b (∇v + ∇vᵀ)`.
    pub sigma: Matrix2<f64>,
    /// `∂σ/∂φ = H' (σ_s − μ_b (∇v + ∇vᵀ))`.
    pub d_phi: Matrix2<f64>,
    /// `∂σ/∂(∇ξ)_{kl} = H ∂σ_s/∂(∇ξ)_{kl}`.
    pub d_grad_xi: Tangent,
    /// `∂σ/∂(∇v)_{kl} = (1 − H) μ_b (E_{kl} + E_{lk})`.
    pub d_grad_v: Tangent,
}

/// [`mixture_stress`] and its exact derivatives, from `σ_s` and its tangent `t_s`
/// (e.g. [`super::neohookean::NeoHookean::cauchy_tangent`]; zeros where the solid is skipped).
pub fn mixture_stress_tangent(
    h: f64,
    dh: f64,
    sigma_s: &Matrix2<f64>,
    t_s: &Tangent,
    mu_b: f64,
    grad_v: &Matrix2<f64>,
) -> MixtureStress {
    let tau = viscous_stress(mu_b, grad_v);
    let t_v = viscous_stress_tangent(mu_b);
    let mut d_grad_xi: Tangent = [[Matrix2::zeros(); 2]; 2];
    let mut d_grad_v: Tangent = [[Matrix2::zeros(); 2]; 2];
    for k in 0..2 {
        for l in 0..2 {
            d_grad_xi[k][l] = t_s[k][l] * h;
            d_grad_v[k][l] = t_v[k][l] * (1.0 - h);
        }
    }
    MixtureStress { sigma: sigma_s * h + tau * (1.0 - h), d_phi: (sigma_s - tau) * dh, d_grad_xi, d_grad_v }
}

#[cfg(test)]
mod tests {
    use super::super::kinematics::test_util::*;
    use super::super::neohookean::NeoHookean;
    use super::super::phasefield::{Heaviside, HeavisideKind};
    use super::*;

    const FD: f64 = 1e-6;

    #[test]
    fn velocity_tolerance_follows_the_density() {
        assert_eq!(velocity_tolerance_scale(1000.0, 1000.0), 1.0);
        assert!((velocity_tolerance_scale(1.0, 1000.0) - 1000.0).abs() < 1e-9);
        assert_eq!(velocity_tolerance_scale(0.0, 1000.0), 1e12);
        // halfway through the interface, half the density: twice the tolerance
        assert!((velocity_tolerance_scale(500.5, 1000.0) - 1000.0 / 500.5).abs() < 1e-12);
    }

    #[test]
    fn density_limits() {
        let g = Matrix2::new(0.5, 0.0, 0.0, 1.0); // J = 2
                                                  // Pure solid: ρ_s / J.
        assert!((mixture_density(1.0, 0.0, 1000.0, 1.0, &g).value - 500.0).abs() < 1e-12);
        // Pure background: ρ_b, whatever ∇ξ.
        assert_eq!(mixture_density(0.0, 0.0, 1000.0, 1.0, &g).value, 1.0);
        assert_eq!(solid_mass_density(0.0, 0.0, 1000.0, &g).value, 0.0);
        // Solid mass at rest, half weight.
        let m = solid_mass_density(0.5, 0.0, 1000.0, &Matrix2::identity());
        assert_eq!(m.value, 500.0);
        // Body force counts H once (§4.4): not H·ρ with the mixture ρ.
        let rho = mixture_density(0.5, 0.0, 1000.0, 1.0, &Matrix2::identity()).value;
        assert!((0.5 * rho - m.value).abs() > 1.0);
    }

    #[test]
    fn density_derivatives_match_fd() {
        let (rho_s, rho_b) = (1100.0, 1.1);
        let mut rng = Lcg(11);
        for kind in [HeavisideKind::Rescaled, HeavisideKind::Raw] {
            let hv = Heaviside::default().with_kind(kind);
            for _ in 0..6 {
                let g = rng.near_identity(0.4);
                let phi = 0.5 + 0.6 * rng.next();
                let eval = |phi: f64, g: &Matrix2<f64>| {
                    let (h, dh) = hv.value_deriv(phi);
                    mixture_density(h, dh, rho_s, rho_b, g)
                };
                let eval_s = |phi: f64, g: &Matrix2<f64>| {
                    let (h, dh) = hv.value_deriv(phi);
                    solid_mass_density(h, dh, rho_s, g)
                };
                for f in [&eval as &dyn Fn(f64, &Matrix2<f64>) -> WithDerivs, &eval_s] {
                    let r = f(phi, &g);
                    let fd_phi = (f(phi + FD, &g).value - f(phi - FD, &g).value) / (2.0 * FD);
                    assert!((fd_phi - r.d_phi).abs() < 1e-6 * r.d_phi.abs().max(1.0));
                    for k in 0..2 {
                        for l in 0..2 {
                            let e = unit(k, l) * FD;
                            let fd = (f(phi, &(g + e)).value - f(phi, &(g - e)).value) / (2.0 * FD);
                            let scale = r.d_grad_xi.abs().max().max(1.0);
                            assert!((fd - r.d_grad_xi[(k, l)]).abs() < 1e-6 * scale);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn viscous_stress_values() {
        let gv = Matrix2::new(1.0, 2.0, -4.0, 3.0);
        let tau = viscous_stress(0.5, &gv);
        assert_eq!(tau, Matrix2::new(1.0, -1.0, -1.0, 3.0));
        // Rigid rotation ∇v skew: no viscous stress.
        assert_eq!(viscous_stress(2.0, &Matrix2::new(0.0, 1.0, -1.0, 0.0)), Matrix2::zeros());
        let t = viscous_stress_tangent(0.5);
        let mut lin = Matrix2::zeros();
        for k in 0..2 {
            for l in 0..2 {
                lin += t[k][l] * gv[(k, l)];
            }
        }
        assert_eq!(lin, tau);
    }

    #[test]
    fn mixture_stress_and_tangents_match_fd() {
        let mat = NeoHookean::new(1.0, 100.0);
        let hv = Heaviside::default();
        let mu_b = 0.3;
        let mut rng = Lcg(77);
        for _ in 0..6 {
            let g = rng.near_identity(0.4);
            let gv = Matrix2::new(rng.next(), rng.next(), rng.next(), rng.next());
            let phi = 0.5 + 0.4 * rng.next();
            let sigma = |phi: f64, g: &Matrix2<f64>, gv: &Matrix2<f64>| {
                let s = mat.cauchy(g).expect("admissible");
                mixture_stress(hv.value(phi), &s, mu_b, gv)
            };
            let (s, ts) = mat.cauchy_tangent(&g).unwrap();
            let m = {
                let (h, dh) = hv.value_deriv(phi);
                mixture_stress_tangent(h, dh, &s, &ts, mu_b, &gv)
            };
            assert!(max_abs_diff(&m.sigma, &sigma(phi, &g, &gv)) < 1e-13);
            let fd_phi = (sigma(phi + FD, &g, &gv) - sigma(phi - FD, &g, &gv)) / (2.0 * FD);
            assert!(max_abs_diff(&fd_phi, &m.d_phi) < 1e-6 * m.d_phi.abs().max().max(1.0));
            for k in 0..2 {
                for l in 0..2 {
                    let e = unit(k, l) * FD;
                    let fd_xi = (sigma(phi, &(g + e), &gv) - sigma(phi, &(g - e), &gv)) / (2.0 * FD);
                    let fd_v = (sigma(phi, &g, &(gv + e)) - sigma(phi, &g, &(gv - e))) / (2.0 * FD);
                    let sx = m.d_grad_xi[k][l].abs().max().max(1.0);
                    assert!(max_abs_diff(&fd_xi, &m.d_grad_xi[k][l]) < 1e-6 * sx);
                    assert!(max_abs_diff(&fd_v, &m.d_grad_v[k][l]) < 1e-8);
                }
            }
        }
    }

    #[test]
    fn mixture_stress_pure_phases() {
        let s = Matrix2::new(1.0, 2.0, 2.0, 3.0);
        let gv = Matrix2::new(0.0, 1.0, 0.0, 0.0);
        assert_eq!(mixture_stress(1.0, &s, 5.0, &gv), s);
        assert_eq!(mixture_stress(0.0, &s, 5.0, &gv), viscous_stress(5.0, &gv));
    }
}
