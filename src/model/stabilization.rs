//! SUPG on the transport equations of φ and ξ (formulation §6).
//!
//! The test function `w` of `R_φ` and `R_ξ` becomes `w + τ v·∇w`, applied to the strong residual:
//!
//! ```text
//! R_φ += ∫ τ (v·∇w) r_φ,   r_φ = φ_t + v·∇φ + L W'(φ)   (− L ε² Δφ, see below)
//! R_ξ += ∫ τ (v·∇w)·r_ξ,   r_ξ = ξ_t + (∇ξ) v
//! τ = ((2/T)² + (2|v|/h)² + (4 L ε²/h²)²)^{-1/2}
//! ```
//!
//! In the element loop's notation the added term is a flux, `f1_d = τ v_d r`. Each equation is
//! its own [`Pointwise`] term, assembled only when the case asks for SUPG.
//!
//! Choices (and why):
//!
//! - **Time scale.** The textbook `(2/Δt)²` is replaced by `(2/T)²` with `T = time.t_end`, the
//!   run's time scale. The residual then does not depend on the integrator's step: adaptive BDF2
//!   integrates one ODE system `F(t, U, U_t) = 0` (a rejected step does not change the
//!   equations), the Jacobian `∂F/∂U + shift ∂F/∂U_t` stays exact without passing Δt to the
//!   element loop, and SUPG does not fade away at small steps (with `τ ≤ Δt/2` it does; Hsu,
//!   Bazilevs, Calo, Tezduyar, Hughes 2010, "Improving stability of stabilized and multiscale
//!   formulations in flow simulations at small time steps").
//! - **Smooth |v|.** `(2/T)² + (2|v|/h)² = (2/h)² (|v|² + v₀²)` with `v₀ = h/T` (a cell per
//!   run): the same term is the smooth floor of `|v|`, so `τ` is C^∞ in `v` and bounded by
//!   `T/2`, and `τ v` by `h/2`. At rest SUPG vanishes.
//! - **Element size.** `h` is the cell size of [`Point::h`] (√area on quads, the leg of the right
//!   triangle on triangles), not the streamline length `2|v| / Σ_a |v·∇N_a|`: the latter has
//!   kinks in `v` (absolute values) that an exact Jacobian cannot follow, and the velocity is an
//!   unknown of the solid problem. On the square cells used here the two agree along the axes;
//!   along a diagonal the streamline length is √2 h (τ is then up to √2 smaller than optimal).
//! - **Diffusion.** With Allen–Cahn relaxation `D = L ε²` enters `τ` (`τ → h²/(4D)` where
//!   diffusion dominates), so SUPG switches itself off at low cell Péclet numbers. The diffusion
//!   term `−L ε² Δφ` of the strong residual is dropped: second derivatives of Q1 functions
//!   vanish on rectangular cells (the bilinear term's Laplacian is 2 a·b for the cell's axes
//!   a ⊥ b) and of P1 functions on every triangle. The reaction `L W''(φ)` is left out of `τ`
//!   (|W''| ≤ 2, negligible against `2|v|/h` wherever stabilization matters).
//! - The background ξ diffusion (`solver.background_map: diffuse`) has the strong form `−D Δξ`,
//!   zero for Q1 on rectangles, so `r_ξ` is complete without it.
//!
//! The Jacobian is exact: it includes `∂τ/∂v` and `∂(v·∇w)/∂v`, since `v` is an unknown of the
//! solid problem (and a projected field in the transport problem).
use crate::fem::assemble::{DomainError, Point, PointJacobian, Pointwise};
use crate::model::layout::eulerian::transported;
use crate::model::layout::eulerian::{PHI, V, XI};
use crate::physics::phasefield;

/// `τ` and `∂τ/∂v_m` at a point: `τ = ((2/T)² + 4|v|²/h² + (4D/h²)²)^{-1/2}`.
#[inline]
pub fn tau(v: [f64; 2], h: f64, time_scale: f64, diffusion: f64) -> (f64, [f64; 2]) {
    let (t2, h2) = (2.0 / time_scale, h * h);
    let k = 4.0 * diffusion / h2;
    let a = t2 * t2 + 4.0 * (v[0] * v[0] + v[1] * v[1]) / h2 + k * k;
    let tau = 1.0 / a.sqrt();
    // ∂τ/∂v_m = −½ a^{-3/2} · 8 v_m / h²
    let c = -4.0 * tau * tau * tau / h2;
    (tau, [c * v[0], c * v[1]])
}

/// Adds the Jacobian of `f1_{i,d} = τ v_d r` with respect to `v`:
/// `(τ δ_dm + v_d ∂τ/∂v_m) r + τ v_d ∂r/∂v_m`, with `∂r/∂v_m = ∂_m u_i` (the advected field's
/// gradient), for component `i`.
#[inline]
fn add_velocity_derivs(
    j: &mut PointJacobian,
    i: usize,
    v: [f64; 2],
    tau: f64,
    dtau: [f64; 2],
    r: f64,
    grad: [f64; 2],
) {
    for d in 0..2 {
        for m in 0..2 {
            let dtv = if d == m { tau } else { 0.0 } + v[d] * dtau[m];
            j.add_g2(i, d, V + m, dtv * r + tau * v[d] * grad[m]);
        }
    }
}

/// SUPG on `R_φ` (formulation §6): `∫ τ (v·∇w) (φ_t + v·∇φ + L W'(φ))`. `mobility = 0`: no
/// relaxation (`r_φ = φ_t + v·∇φ`, no diffusion in `τ`).
#[derive(Debug, Clone, Copy)]
pub struct PhaseSupg {
    /// `T` in `τ` (s): the run's time scale, `time.t_end`.
    pub time_scale: f64,
    /// Allen–Cahn mobility L (1/s), 0 without relaxation.
    pub mobility: f64,
    /// Allen–Cahn ε (m).
    pub epsilon: f64,
}

impl PhaseSupg {
    /// `v`, `τ`, `∂τ/∂v` and the strong residual `r_φ` at a point.
    fn eval(&self, p: &Point) -> ([f64; 2], f64, [f64; 2], f64) {
        let v = [p.u[V], p.u[V + 1]];
        let (tau, dtau) = tau(v, p.h, self.time_scale, self.mobility * self.epsilon * self.epsilon);
        let g = p.grad[PHI];
        let r =
            p.u_t[PHI] + v[0] * g[0] + v[1] * g[1] + self.mobility * phasefield::double_well_deriv(p.u[PHI]);
        (v, tau, dtau, r)
    }
}

impl Pointwise for PhaseSupg {
    fn couplings(&self, nc: usize) -> u64 {
        transported(nc, PHI)
    }
    fn residual(&self, p: &Point, _f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let (v, tau, _, r) = self.eval(p);
        f1[PHI][0] += tau * v[0] * r;
        f1[PHI][1] += tau * v[1] * r;
        Ok(())
    }
    fn jacobian(&self, p: &Point, shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let (v, tau, dtau, r) = self.eval(p);
        // ∂r/∂φ = shift + L W''(φ), ∂r/∂∇φ = v
        let dr = shift + self.mobility * phasefield::double_well_second_deriv(p.u[PHI]);
        for d in 0..2 {
            j.add_g2(PHI, d, PHI, tau * v[d] * dr);
            for e in 0..2 {
                j.add_g3(PHI, d, PHI, e, tau * v[d] * v[e]);
            }
        }
        add_velocity_derivs(j, PHI, v, tau, dtau, r, p.grad[PHI]);
        Ok(())
    }
}

/// SUPG on `R_ξ` (formulation §6): `∫ τ (v·∇w)·(ξ_t + (∇ξ) v)`.
#[derive(Debug, Clone, Copy)]
pub struct ReferenceMapSupg {
    /// `T` in `τ` (s): the run's time scale, `time.t_end`.
    pub time_scale: f64,
}

impl Pointwise for ReferenceMapSupg {
    fn couplings(&self, nc: usize) -> u64 {
        transported(nc, XI) | transported(nc, XI + 1)
    }
    fn residual(&self, p: &Point, _f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let v = [p.u[V], p.u[V + 1]];
        let (tau, _) = tau(v, p.h, self.time_scale, 0.0);
        for k in 0..2 {
            let g = p.grad[XI + k];
            let r = p.u_t[XI + k] + g[0] * v[0] + g[1] * v[1];
            f1[XI + k][0] += tau * v[0] * r;
            f1[XI + k][1] += tau * v[1] * r;
        }
        Ok(())
    }
    fn jacobian(&self, p: &Point, shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let v = [p.u[V], p.u[V + 1]];
        let (tau, dtau) = tau(v, p.h, self.time_scale, 0.0);
        for k in 0..2 {
            let g = p.grad[XI + k];
            let r = p.u_t[XI + k] + g[0] * v[0] + g[1] * v[1];
            for d in 0..2 {
                j.add_g2(XI + k, d, XI + k, tau * v[d] * shift);
                for e in 0..2 {
                    j.add_g3(XI + k, d, XI + k, e, tau * v[d] * v[e]);
                }
            }
            add_velocity_derivs(j, XI + k, v, tau, dtau, r, g);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::assemble::testing::max_jacobian_error;
    use crate::fem::assemble::{element_accumulate, Workspace};
    use crate::fem::{ElementKind, Geometry};
    use crate::model::layout::eulerian as comp;
    use crate::model::solid::{
        Convection, Density, Inertia, PhaseRelaxation, Solid, SolidStress, StressPart,
    };
    use crate::model::transport::{PhaseTransport, PrescribedVelocity, ReferenceMapTransport, VelocityField};
    use crate::physics::neohookean::NeoHookean;

    fn rnd(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        }
    }

    /// φ across the interface, v of either sign and size (speed `vs`), ξ a perturbed identity.
    fn state(xe: &[[f64; 2]], seed: u64, vs: f64) -> Vec<f64> {
        let nc = comp::COUNT;
        let mut r = rnd(seed);
        let mut u = vec![0.0; xe.len() * nc];
        for (a, x) in xe.iter().enumerate() {
            let o = a * nc;
            u[o + PHI] = 0.5 + 0.6 * r();
            u[o + V] = vs * r();
            u[o + V + 1] = vs * r();
            u[o + XI] = x[0] * (1.0 + 0.1 * r()) + 0.05 * r();
            u[o + XI + 1] = x[1] * (1.0 + 0.1 * r()) + 0.05 * r();
        }
        u
    }

    fn elements() -> [(ElementKind, Vec<[f64; 2]>); 2] {
        [
            (ElementKind::Quad4, vec![[0.1, 0.0], [1.2, 0.2], [1.0, 1.1], [0.0, 0.9]]),
            (ElementKind::Tri3, vec![[0.1, 0.0], [1.2, 0.2], [0.3, 1.1]]),
        ]
    }

    /// The element Jacobian equals central differences for speeds from far below the floor
    /// `h/T` to far above it.
    fn check(terms: &[&dyn Pointwise], label: &str) {
        for (kind, xe) in elements() {
            for (seed, vs) in [(3, 1e-3), (17, 0.3), (29, 2.0), (41, 30.0)] {
                let u = state(&xe, seed, vs);
                let u_old = state(&xe, seed + 100, vs);
                let err = max_jacobian_error(kind, &xe, terms, comp::COUNT, &u, &u_old, 150.0, 0.1);
                assert!(err < 1e-7, "{label} {kind:?} seed {seed} |v| ~ {vs}: Jacobian error {err}");
            }
        }
    }

    #[test]
    fn tau_derivative_matches_finite_differences() {
        for (v, d) in [([0.3, -0.7], 0.0), ([1e-4, 2e-4], 0.0), ([2.0, 1.0], 0.05)] {
            let (_, dt) = tau(v, 0.1, 0.5, d);
            for m in 0..2 {
                let e = 1e-7;
                let (mut vp, mut vm) = (v, v);
                vp[m] += e;
                vm[m] -= e;
                let fd = (tau(vp, 0.1, 0.5, d).0 - tau(vm, 0.1, 0.5, d).0) / (2.0 * e);
                assert!((fd - dt[m]).abs() <= 1e-6 * dt[m].abs().max(1e-3), "{v:?}: {fd} vs {}", dt[m]);
            }
        }
        // the limits: advection h/(2|v|), rest T/2, diffusion h²/(4D)
        assert!((tau([100.0, 0.0], 0.1, 1e6, 0.0).0 - 0.1 / 200.0).abs() < 1e-12);
        assert!((tau([0.0, 0.0], 0.1, 0.5, 0.0).0 - 0.25).abs() < 1e-15);
        assert!((tau([0.0, 0.0], 0.1, 1e9, 1.0).0 - 0.01 / 4.0).abs() < 1e-12);
    }

    #[test]
    fn supg_jacobian_with_a_prescribed_velocity() {
        let field = VelocityField::Rotation { center: [0.3, 0.2], omega: 1.3 };
        let (pt, rt, pv) = (PhaseTransport, ReferenceMapTransport, PrescribedVelocity(field));
        let (ps, rs) = (
            PhaseSupg { time_scale: 0.7, mobility: 0.0, epsilon: 0.0 },
            ReferenceMapSupg { time_scale: 0.7 },
        );
        check(&[&ps], "phi supg");
        check(&[&rs], "xi supg");
        check(&[&pt, &rt, &pv, &ps, &rs], "transport + supg");
        // with relaxation in the strong residual and in τ
        let pr = PhaseRelaxation { mobility: 1.5, epsilon: 0.2 };
        let psr = PhaseSupg { time_scale: 0.7, mobility: 1.5, epsilon: 0.2 };
        check(&[&psr], "phi supg, relaxation");
        check(&[&pt, &rt, &pv, &pr, &psr, &rs], "transport + relaxation + supg");
    }

    #[test]
    fn supg_jacobian_in_the_solid_problem() {
        // v is an unknown here: the momentum terms couple it back to φ and ξ
        let s = Solid {
            material: NeoHookean::new(1.3, 40.0),
            density: 2.0,
            heaviside: phasefield::Heaviside::default(),
            h_tol: 1e-3,
        };
        let dens = Density::Pointwise { solid: s, background: 0.01 };
        let (st, inr, conv) = (
            SolidStress { solid: s, part: StressPart::Full },
            Inertia(dens),
            Convection { density: dens, heaviside: s.heaviside },
        );
        let (pt, rt, pr) =
            (PhaseTransport, ReferenceMapTransport, PhaseRelaxation { mobility: 1.0, epsilon: 0.1 });
        let (ps, rs) = (
            PhaseSupg { time_scale: 0.2, mobility: 1.0, epsilon: 0.1 },
            ReferenceMapSupg { time_scale: 0.2 },
        );
        check(&[&pt, &rt, &pr, &st, &inr, &conv, &ps, &rs], "solid + supg");
    }

    /// Element residual of `terms` with `ue`, `ue_t` given directly.
    fn residual(
        kind: ElementKind,
        xe: &[[f64; 2]],
        terms: &[&dyn Pointwise],
        ue: &[f64],
        ue_t: &[f64],
        t: f64,
    ) -> Vec<f64> {
        let geo = Geometry::new(kind, &kind.quadrature(), xe).unwrap();
        let mut ws = Workspace::new(comp::COUNT);
        let mut re = vec![0.0; ue.len()];
        element_accumulate(&geo, terms, &mut ws, t, ue, ue_t, 0.0, Some(&mut re), false).unwrap();
        re
    }

    /// Consistency: the SUPG residual vanishes for an exact solution. Uniform `v = c`,
    /// `ξ = x − c t` and `φ = f(x − c t)` with `f` affine (so that its Q1/P1 interpolant is exact):
    /// the strong residuals are zero at every point, and so is the SUPG term, to rounding.
    #[test]
    fn supg_residual_vanishes_for_exact_translation() {
        let c = [0.3, -0.2];
        let t = 0.4;
        let (ps, rs) = (
            PhaseSupg { time_scale: 1.0, mobility: 0.0, epsilon: 0.0 },
            ReferenceMapSupg { time_scale: 1.0 },
        );
        let nc = comp::COUNT;
        for (kind, xe) in [
            (ElementKind::Quad4, vec![[0.1, 0.0], [0.2, 0.0], [0.2, 0.1], [0.1, 0.1]]),
            (ElementKind::Quad4, vec![[0.1, 0.0], [1.2, 0.2], [1.0, 1.1], [0.0, 0.9]]),
            (ElementKind::Tri3, vec![[0.1, 0.0], [1.2, 0.2], [0.3, 1.1]]),
        ] {
            let (mut u, mut u_t) = (vec![0.0; xe.len() * nc], vec![0.0; xe.len() * nc]);
            for (a, x) in xe.iter().enumerate() {
                let s = [x[0] - c[0] * t, x[1] - c[1] * t];
                let o = a * nc;
                u[o + PHI] = 0.5 + 0.7 * s[0] - 0.4 * s[1];
                u_t[o + PHI] = -0.7 * c[0] + 0.4 * c[1];
                u[o + V] = c[0];
                u[o + V + 1] = c[1];
                for k in 0..2 {
                    u[o + XI + k] = s[k];
                    u_t[o + XI + k] = -c[k];
                }
            }
            let re = residual(kind, &xe, &[&ps, &rs], &u, &u_t, t);
            let worst = re.iter().fold(0.0f64, |m, r| m.max(r.abs()));
            assert!(worst < 1e-15, "{kind:?}: SUPG residual {worst:e} for the exact translation");
            // ... while a wrong rate leaves a nonzero SUPG residual (the term is really there)
            let mut bad = u_t.clone();
            bad[XI] += 0.1;
            bad[PHI] += 0.1;
            let re = residual(kind, &xe, &[&ps, &rs], &u, &bad, t);
            assert!(re.iter().any(|r| r.abs() > 1e-6), "{kind:?}: no SUPG residual for a wrong rate");
        }
    }
}
