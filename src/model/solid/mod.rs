//! The Eulerian finite-strain solid: each effect of formulation §5 is its own
//! [`Pointwise`](crate::fem::Pointwise) term, and a scene assembles only the terms it asks for
//! (§7). By concern: the momentum balance ([`momentum`]: stress, inertia, convection), the
//! background medium ([`background`]), forces on the solid's mass ([`body`]: gravity, wall
//! contact, drives) and the phase field's relaxation ([`phase`]).
//!
//! Notation: `G = ∇ξ` with `G_kd = ∂ξ_k/∂x_d`; `(∇v)_id = ∂v_i/∂x_d`; `H = H(φ)`.
use crate::fem::assemble::{DomainError, Point};
use crate::model::layout::eulerian::{PHI, XI};
use crate::physics::{kinematics, neohookean::NeoHookean, phasefield};
use nalgebra::Matrix2;

mod background;
mod body;
mod momentum;
mod phase;

pub use background::{
    BackgroundBulkViscosity, BackgroundMapDiffusion, BackgroundViscosity, DensityProjection,
    InterfaceViscosity,
};
pub use body::{Drive, Gravity, WallContact};
pub use momentum::{Convection, Density, Inertia, SolidPressure, SolidStress, StressPart};
pub use phase::PhaseRelaxation;

/// `∇ξ` at a point.
#[inline]
pub fn grad_xi(p: &Point) -> Matrix2<f64> {
    Matrix2::new(p.grad[XI][0], p.grad[XI][1], p.grad[XI + 1][0], p.grad[XI + 1][1])
}

pub(crate) fn domain(e: kinematics::DomainError, p: &Point) -> DomainError {
    DomainError { message: e.to_string(), x: p.x, phi: Some(p.u[PHI]) }
}

/// The C¹ smoothstep `r(s) = s²(3 − 2s)` on [0, 1] (0 below, 1 above) and `dr/ds`: the ramps of
/// the stress gate, the interface viscosity's weight and a drive's release.
#[inline]
pub(crate) fn smoothstep(s: f64) -> (f64, f64) {
    if s <= 0.0 {
        (0.0, 0.0)
    } else if s >= 1.0 {
        (1.0, 0.0)
    } else {
        (s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s))
    }
}

/// What every solid term needs to know about the material and the phase field.
#[derive(Debug, Clone, Copy)]
pub struct Solid {
    pub material: NeoHookean,
    pub density: f64,
    pub heaviside: phasefield::Heaviside,
    /// The solid stress is evaluated only where `H > h_tol` (formulation §2, §4.3).
    pub h_tol: f64,
}

impl Solid {
    #[inline]
    pub(crate) fn h(&self, phi: f64) -> (f64, f64) {
        self.heaviside.value_deriv(phi)
    }

    /// The weight of the solid stress, `H c(H)`, and its φ-derivative. `c` rises smoothly (C¹)
    /// from 0 at `H = h_tol` to 1 at `H = 2 h_tol`: where `H ≤ h_tol` the stress is not evaluated
    /// at all (the background's ξ may be folded there), and no jump in the residual stalls Newton
    /// or the step control when φ crosses the threshold.
    #[inline]
    pub fn stress_weight(&self, phi: f64) -> (f64, f64) {
        let (h, dh) = self.h(phi);
        let (c, dc) = smoothstep((h - self.h_tol) / self.h_tol);
        (h * c, dh * (c + h * (dc / self.h_tol)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::assemble::testing::max_jacobian_error;
    use crate::fem::assemble::Pointwise;
    use crate::fem::ElementKind;
    use crate::model::layout::eulerian as comp;
    use crate::model::layout::eulerian::{PHI, RHO, V};
    use crate::model::transport::{PhaseTransport, ReferenceMapTransport};
    use crate::physics::contact::WallRepulsion;

    /// A smooth, moderately deformed state: φ across the interface, ξ a perturbed identity.
    fn state(xe: &[[f64; 2]], nc: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut u = vec![0.0; xe.len() * nc];
        for (a, x) in xe.iter().enumerate() {
            let o = a * nc;
            u[o + PHI] = 0.5 + 0.3 * rnd();
            u[o + V] = 0.3 * rnd();
            u[o + V + 1] = 0.3 * rnd();
            u[o + XI] = x[0] * (1.0 + 0.1 * rnd()) + 0.05 * rnd();
            u[o + XI + 1] = x[1] * (1.0 + 0.1 * rnd()) + 0.05 * rnd();
            if nc > comp::COUNT {
                u[o + RHO] = 1.0 + 0.2 * rnd();
            }
        }
        u
    }

    fn solid() -> Solid {
        Solid {
            material: NeoHookean::new(1.3, 40.0),
            density: 2.0,
            heaviside: phasefield::Heaviside::default(),
            h_tol: 1e-3,
        }
    }

    fn check(terms: &[&dyn Pointwise], nc: usize) {
        for (kind, xe) in [
            (ElementKind::Quad4, vec![[0.1, 0.0], [1.2, 0.2], [1.0, 1.1], [0.0, 0.9]]),
            (ElementKind::Tri3, vec![[0.1, 0.0], [1.2, 0.2], [0.3, 1.1]]),
        ] {
            for seed in [3, 17, 29] {
                let u = state(&xe, nc, seed);
                let u_old = state(&xe, nc, seed + 100);
                let err = max_jacobian_error(kind, &xe, terms, nc, &u, &u_old, 150.0, 0.1);
                // measured ≤ 1.2e-9 (central differences)
                assert!(err < 1e-7, "{kind:?} seed {seed}: Jacobian error {err}");
            }
        }
    }

    #[test]
    fn every_solid_term_has_an_exact_jacobian() {
        let s = solid();
        let hv = s.heaviside;
        let dens = Density::Pointwise { solid: s, background: 0.01 };
        let drive = Drive {
            heaviside: hv,
            lower: [0.2, 0.1],
            upper: [0.9, 0.8],
            velocity: [0.3, -0.1],
            beta: 20.0,
            width: 0.2,
            release: Some(0.05),
            ramp: 0.1,
        };
        let terms: Vec<(&str, Box<dyn Pointwise>)> = vec![
            ("stress", Box::new(SolidStress { solid: s, part: StressPart::Full })),
            ("deviatoric", Box::new(SolidStress { solid: s, part: StressPart::Deviatoric })),
            ("pressure", Box::new(SolidPressure(s))),
            ("inertia", Box::new(Inertia(dens))),
            ("convection", Box::new(Convection { density: dens, heaviside: hv })),
            ("viscosity", Box::new(BackgroundViscosity { viscosity: 0.7, heaviside: hv })),
            ("bulk viscosity", Box::new(BackgroundBulkViscosity { bulk_viscosity: 3.0, heaviside: hv })),
            ("interface viscosity", Box::new(InterfaceViscosity::new(0.9, hv))),
            (
                // the ramp inside the sampled φ ∈ [0.35, 0.65], so that it is differentiated too
                "interface viscosity, ramp",
                Box::new(InterfaceViscosity { viscosity: 0.9, heaviside: hv, phi_lo: 0.4, phi_hi: 0.6 }),
            ),
            ("gravity", Box::new(Gravity { solid: s, g: [0.3, -9.81] })),
            ("contact", Box::new(WallContact { solid: s, walls: contact_walls() })),
            ("drive", Box::new(drive)),
            ("relaxation", Box::new(PhaseRelaxation { mobility: 1.5, epsilon: 0.2 })),
            (
                "background map",
                Box::new(BackgroundMapDiffusion { coefficient: 0.8, heaviside: hv, speed_floor: 0.1 }),
            ),
            (
                "background map, fast",
                Box::new(BackgroundMapDiffusion { coefficient: 0.8, heaviside: hv, speed_floor: 1e-3 }),
            ),
            ("transport", Box::new(PhaseTransport)),
            ("map transport", Box::new(ReferenceMapTransport)),
        ];
        for (name, t) in &terms {
            eprintln!("checking {name}");
            check(&[t.as_ref()], comp::COUNT);
        }
        let all: Vec<&dyn Pointwise> = terms.iter().map(|(_, t)| t.as_ref()).collect();
        check(&all, comp::COUNT);
        // every effect on, the matrix still leaves out φ's and each ξ's couplings to the
        // other transported fields (checked above to hold every pair a term adds to)
        let nc = comp::COUNT;
        let pattern = all.iter().fold(0, |m, t| m | t.couplings(nc));
        let absent = [(PHI, XI), (PHI, XI + 1), (XI, XI + 1), (XI + 1, XI)];
        assert_eq!(pattern.count_ones(), 21);
        assert!(absent.iter().all(|&(i, j)| pattern >> (i * nc + j) & 1 == 0));
    }

    /// Walls of the unit box whose ranges cover the checked element, two of them overlapping.
    fn contact_walls() -> WallRepulsion {
        use crate::physics::contact::Wall;
        WallRepulsion {
            lower: [-0.2, -0.1],
            upper: [1.3, 1.2],
            distance: 0.6,
            stiffness: 50.0,
            walls: Wall::ALL.to_vec(),
        }
    }

    #[test]
    fn interface_viscosity_lives_in_the_light_half_of_the_interface_and_spares_rigid_motion() {
        let hv = phasefield::Heaviside::default();
        let t = InterfaceViscosity::new(2.0, hv);
        // off in the background beyond φ_lo, 1 − H from φ_hi on: small in the solid's half
        assert_eq!(t.weight(0.0), (0.0, 0.0));
        assert_eq!(t.weight(InterfaceViscosity::PHI_LO), (0.0, 0.0));
        for phi in [2e-3, 0.1, 0.157, 0.5, 0.9, 1.0] {
            assert!((t.weight(phi).0 - (1.0 - hv.value(phi))).abs() < 1e-15, "φ = {phi}");
        }
        assert!(t.weight(1.0).0.abs() < 1e-12 && t.weight(0.157).0 > 0.99);
        // C¹ across the ramp and its ends: the derivative is the difference quotient
        for phi in [1e-4, 3e-4, 5.5e-4, 9e-4, 1e-3, 0.3] {
            // (at the ramp's ends the second derivative jumps: the quotient is O(e) off)
            let e = 1e-10;
            let fd = (t.weight(phi + e).0 - t.weight(phi - e).0) / (2.0 * e);
            assert!(
                (fd - t.weight(phi).1).abs() < 1e-3 * (1.0 + fd.abs()),
                "φ = {phi}: {fd} against {}",
                t.weight(phi).1
            );
        }
        // a rigid motion v = c + ω × x has no symmetric gradient: no stress
        let grad = {
            let mut g = [[0.0; 2]; comp::COUNT];
            g[V] = [0.0, -0.7];
            g[V + 1] = [0.7, 0.0];
            g
        };
        let mut u = [0.0; comp::COUNT];
        u[PHI] = 0.05;
        let p = Point { t: 0.0, x: [0.3, 0.4], h: 0.1, u: &u, u_t: &[0.0; comp::COUNT], grad: &grad };
        let (mut f0, mut f1) = ([0.0; comp::COUNT], [[0.0; 2]; comp::COUNT]);
        t.residual(&p, &mut f0, &mut f1).unwrap();
        assert!(f1.iter().flatten().all(|v| v.abs() < 1e-15), "{f1:?}");
    }

    #[test]
    fn smooth_stress_gate_has_an_exact_jacobian() {
        // a threshold inside the sampled range of H, so the C¹ ramp itself is differentiated
        let s = Solid { h_tol: 0.3, ..solid() };
        let terms: [&dyn Pointwise; 2] =
            [&SolidStress { solid: s, part: StressPart::Deviatoric }, &SolidPressure(s)];
        check(&terms, comp::COUNT);
        let (w0, _) = s.stress_weight(0.3);
        assert_eq!(w0, 0.0);
        assert!((s.stress_weight(1.0).0 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn density_field_terms_have_exact_jacobians() {
        let s = solid();
        let terms: [&dyn Pointwise; 3] = [
            &Inertia(Density::Field),
            &Convection { density: Density::Field, heaviside: s.heaviside },
            &DensityProjection { solid: s, background: 0.01 },
        ];
        check(&terms, comp::COUNT + 1);
    }

    #[test]
    fn folded_map_in_the_solid_is_a_domain_error() {
        let s = solid();
        let xe = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let geo =
            crate::fem::Geometry::new(ElementKind::Quad4, &ElementKind::Quad4.quadrature(), &xe).unwrap();
        // ξ mirrored in x: det ∇ξ = −1 inside a solid cell
        let mut u = vec![0.0; 4 * comp::COUNT];
        for (a, x) in xe.iter().enumerate() {
            u[a * comp::COUNT + PHI] = 1.0;
            u[a * comp::COUNT + XI] = -x[0];
            u[a * comp::COUNT + XI + 1] = x[1];
        }
        let mut ws = crate::fem::assemble::Workspace::new(comp::COUNT);
        let mut re = vec![0.0; 4 * comp::COUNT];
        let term = SolidStress { solid: s, part: StressPart::Full };
        let mut residual = |u: &[f64]| {
            crate::fem::element_accumulate(&geo, &[&term], &mut ws, 0.0, u, u, 0.0, Some(&mut re), false)
        };
        let r = residual(&u);
        assert!(r.is_err() && r.unwrap_err().message.contains("det"));
        // the same map where there is no solid is no error: the stress is not evaluated there
        for a in 0..4 {
            u[a * comp::COUNT + PHI] = 0.0;
        }
        assert!(residual(&u).is_ok());
    }

    #[test]
    fn drive_indicator_and_release() {
        let d = Drive {
            heaviside: phasefield::Heaviside::default(),
            lower: [0.0, 0.0],
            upper: [1.0, 1.0],
            velocity: [1.0, 0.0],
            beta: 1.0,
            width: 0.01,
            release: Some(1.0),
            ramp: 0.1,
        };
        assert!((d.indicator([0.5, 0.5]).0 - 1.0).abs() < 1e-12);
        assert!(d.indicator([1.5, 0.5]).0 < 1e-12);
        assert!((d.indicator([1.0, 0.5]).0 - 0.5).abs() < 1e-12);
        // at the smoothing width outside and beyond: exactly zero, with a zero gradient (compact
        // support); just inside it, positive
        for x in [1.5, 1.0 + 0.02, 1.0 + 0.02 + 1e-9, 1.2, -0.3, -0.02] {
            assert_eq!(d.indicator([x, 0.5]), (0.0, [0.0, 0.0]), "{x}");
            assert_eq!(d.indicator([0.5, x]), (0.0, [0.0, 0.0]), "{x}");
        }
        assert!(d.indicator([1.0 + 0.02 - 1e-6, 0.5]).0 > 0.0);
        assert_eq!(d.indicator([1.0 - 0.02, 0.5]).0, 1.0);
        // from 0.1 to 0.9 over about the tanh step's 2.2 widths
        let at = |x: f64| d.indicator([x, 0.5]).0;
        let (mut lo, mut hi) = (1.0, 1.0 + 0.02);
        for _ in 0..60 {
            let m = 0.5 * (lo + hi);
            if at(m) > 0.1 {
                lo = m
            } else {
                hi = m
            }
        }
        let rise = 2.0 * (lo - 1.0) / 0.01;
        assert!((rise - 2.03).abs() < 0.01, "10–90 % over {rise} widths");
        // its gradient is the derivative of its value, near an edge
        let e = 1e-7;
        let (chi, grad) = d.indicator([1.003, 0.998]);
        assert!(chi > 0.1 && chi < 0.9, "{chi}");
        for k in 0..2 {
            let mut xp = [1.003, 0.998];
            let mut xm = xp;
            xp[k] += e;
            xm[k] -= e;
            let fd = (d.indicator(xp).0 - d.indicator(xm).0) / (2.0 * e);
            assert!((fd - grad[k]).abs() < 1e-5 * grad[k].abs().max(1.0), "{k}: {fd} {}", grad[k]);
        }
        assert_eq!(d.on(0.5), 1.0);
        assert_eq!(d.on(1.2), 0.0);
        assert!((d.on(1.05) - 0.5).abs() < 1e-12);
    }
}
