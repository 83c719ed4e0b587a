//! The first physics: transport of φ and ξ by a prescribed velocity (formulation §5 with `v`
//! given). Each equation is its own [`Pointwise`] term.
use crate::fem::assemble::pairs;
use crate::fem::assemble::{DomainError, Point, PointJacobian, Pointwise};
use crate::model::layout::eulerian::transported;

use crate::model::layout::eulerian::{PHI, V, XI};

/// A prescribed velocity field.
#[derive(Debug, Clone, Copy)]
pub enum VelocityField {
    /// `v = c`
    Uniform([f64; 2]),
    /// Rigid rotation `v = ω e_z × (x − x_c)`.
    Rotation { center: [f64; 2], omega: f64 },
}

impl VelocityField {
    pub fn at(&self, x: [f64; 2]) -> [f64; 2] {
        match *self {
            VelocityField::Uniform(c) => c,
            VelocityField::Rotation { center, omega } => {
                [-omega * (x[1] - center[1]), omega * (x[0] - center[0])]
            }
        }
    }

    /// The exact reference map `ξ(x, t)` with `ξ(x, 0) = x`: the point that was carried to `x`.
    pub fn exact_xi(&self, x: [f64; 2], t: f64) -> [f64; 2] {
        match *self {
            VelocityField::Uniform(c) => [x[0] - c[0] * t, x[1] - c[1] * t],
            VelocityField::Rotation { center, omega } => {
                let (s, co) = (-omega * t).sin_cos();
                let (dx, dy) = (x[0] - center[0], x[1] - center[1]);
                [center[0] + co * dx - s * dy, center[1] + s * dx + co * dy]
            }
        }
    }
}

/// Transport `∫ w (φ_t + v·∇φ)` (formulation §5, `R_φ` without relaxation).
pub struct PhaseTransport;

impl Pointwise for PhaseTransport {
    fn couplings(&self, nc: usize) -> u64 {
        transported(nc, PHI)
    }
    fn residual(&self, p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let g = p.grad[PHI];
        f0[PHI] += p.u_t[PHI] + p.u[V] * g[0] + p.u[V + 1] * g[1];
        Ok(())
    }
    fn jacobian(&self, p: &Point, shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        j.add_g0(PHI, PHI, shift);
        for d in 0..2 {
            j.add_g1(PHI, PHI, d, p.u[V + d]);
            j.add_g0(PHI, V + d, p.grad[PHI][d]);
        }
        Ok(())
    }
}

/// Reference-map transport `∫ w·(ξ_t + (∇ξ) v)` (formulation §5, `R_ξ`; paper Eq. 1, 24).
pub struct ReferenceMapTransport;

impl Pointwise for ReferenceMapTransport {
    fn couplings(&self, nc: usize) -> u64 {
        transported(nc, XI) | transported(nc, XI + 1)
    }
    fn residual(&self, p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        for k in 0..2 {
            let g = p.grad[XI + k];
            f0[XI + k] += p.u_t[XI + k] + g[0] * p.u[V] + g[1] * p.u[V + 1];
        }
        Ok(())
    }
    fn jacobian(&self, p: &Point, shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        for k in 0..2 {
            j.add_g0(XI + k, XI + k, shift);
            for d in 0..2 {
                j.add_g1(XI + k, XI + k, d, p.u[V + d]);
                j.add_g0(XI + k, V + d, p.grad[XI + k][d]);
            }
        }
        Ok(())
    }
}

/// The velocity is given: `∫ w·(v − v_p(x))`, an L2 projection (it keeps `v` a field so that the
/// momentum equation can later take its place without changing the layout).
pub struct PrescribedVelocity(pub VelocityField);

impl Pointwise for PrescribedVelocity {
    fn couplings(&self, nc: usize) -> u64 {
        pairs(nc, &[V], &[V]) | pairs(nc, &[V + 1], &[V + 1])
    }
    fn residual(&self, p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let vp = self.0.at(p.x);
        for d in 0..2 {
            f0[V + d] += p.u[V + d] - vp[d];
        }
        Ok(())
    }
    fn jacobian(&self, _p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        for d in 0..2 {
            j.add_g0(V + d, V + d, 1.0);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::assemble::testing::max_jacobian_error;
    use crate::fem::ElementKind;
    use crate::model::layout::eulerian as comp;

    fn state(nn: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..nn * comp::COUNT)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
            })
            .collect()
    }

    #[test]
    fn transport_jacobian_matches_finite_differences() {
        let field = VelocityField::Rotation { center: [0.3, 0.2], omega: 1.3 };
        let (pt, rt, pv) = (PhaseTransport, ReferenceMapTransport, PrescribedVelocity(field));
        let terms: [&dyn Pointwise; 3] = [&pt, &rt, &pv];
        for (kind, xe) in [
            (ElementKind::Quad4, vec![[0.1, 0.0], [1.2, 0.2], [1.0, 1.1], [0.0, 0.9]]),
            (ElementKind::Tri3, vec![[0.1, 0.0], [1.2, 0.2], [0.3, 1.1]]),
        ] {
            let u = state(kind.nodes(), 7);
            let u_old = state(kind.nodes(), 11);
            let err = max_jacobian_error(kind, &xe, &terms, comp::COUNT, &u, &u_old, 1.5 / 0.01, 0.3);
            assert!(err < 1e-6, "{kind:?}: Jacobian error {err}");
        }
    }

    #[test]
    fn jacobian_check_detects_a_wrong_jacobian() {
        // a term whose Jacobian omits the v·∇φ coupling must fail the same check
        struct Wrong;
        impl Pointwise for Wrong {
            fn residual(&self, p: &Point, f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
                PhaseTransport.residual(p, f0, f1)
            }
            fn jacobian(&self, _p: &Point, shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
                j.add_g0(PHI, PHI, shift);
                Ok(())
            }
        }
        let xe = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let u = state(4, 3);
        let err = max_jacobian_error(ElementKind::Quad4, &xe, &[&Wrong], comp::COUNT, &u, &u, 10.0, 0.0);
        assert!(err > 1e-3);
    }

    #[test]
    fn exact_reference_maps_solve_the_transport_equation() {
        // ξ_t + (∇ξ) v = 0 for the closed forms, by finite differences
        for f in
            [VelocityField::Uniform([0.3, -0.2]), VelocityField::Rotation { center: [0.5, 0.4], omega: 2.0 }]
        {
            let (x, t, h) = ([0.7, 0.1], 0.37, 1e-6);
            let xi_t: Vec<f64> =
                (0..2).map(|k| (f.exact_xi(x, t + h)[k] - f.exact_xi(x, t - h)[k]) / (2.0 * h)).collect();
            let v = f.at(x);
            for k in 0..2 {
                let gx =
                    (f.exact_xi([x[0] + h, x[1]], t)[k] - f.exact_xi([x[0] - h, x[1]], t)[k]) / (2.0 * h);
                let gy =
                    (f.exact_xi([x[0], x[1] + h], t)[k] - f.exact_xi([x[0], x[1] - h], t)[k]) / (2.0 * h);
                assert!((xi_t[k] + gx * v[0] + gy * v[1]).abs() < 1e-8);
            }
            let x0 = f.exact_xi(x, 0.0);
            assert!((x0[0] - x[0]).abs() < 1e-15 && (x0[1] - x[1]).abs() < 1e-15);
        }
    }
}
