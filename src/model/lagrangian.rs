//! Pointwise terms of the total-Lagrangian solid (first-order system in time), on the reference
//! mesh: `X` is the quadrature point, unknowns the displacement `u` and the velocity `v`.
//!
//! ```text
//! R_u = ∫ w·(u_t − v)
//! R_v = ∫ w·ρ₀ v_t + ∫ P(F) : ∇_X w − ∫ w·ρ₀ b − ∫ w·f_drive,      F = I + ∇_X u
//! ```
//!
//! `P = J σ_s F⁻ᵀ` is the first Piola–Kirchhoff stress of the same neo-Hookean solid as the
//! Eulerian solver (formulation §2; [`NeoHookean::piola_tangent`]), its volumetric part
//! `κ (J − 1) cof F` optionally at one point per cell (SRI, §4.5). Gravity is `ρ₀ b` (§4.4 with
//! `H = 1`, `ρ₀ = ρ_s`), and the drive is the Eulerian one (§4.6) with `H = 1` and `ξ = X`.
use crate::fem::assemble::{DomainError, Point, PointJacobian, Pointwise};
use crate::model::solid::Drive;
use crate::physics::neohookean::{NeoHookean, Tangent};
use nalgebra::Matrix2;

pub use crate::model::layout::lagrangian::{COUNT, U, V};

/// `F = I + ∇_X u` at a point (`F_kl = δ_kl + ∂u_k/∂X_l`).
#[inline]
pub fn deformation_gradient(p: &Point) -> Matrix2<f64> {
    Matrix2::new(1.0 + p.grad[U][0], p.grad[U][1], p.grad[U + 1][0], 1.0 + p.grad[U + 1][1])
}

fn domain(e: crate::physics::kinematics::DomainError, p: &Point) -> DomainError {
    // the kernels speak of ∇ξ = F⁻¹; here the deformation itself is inverted
    DomainError {
        message: format!("deformation inverted (J = det F ≤ 0 or non-finite; {e})"),
        x: p.x,
        phi: None,
    }
}

/// `∫ w·(u_t − v)`: the displacement's rate is the velocity (nodes move with the material).
pub struct Kinematic;

impl Pointwise for Kinematic {
    fn residual(&self, p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        for i in 0..2 {
            f0[U + i] += p.u_t[U + i] - p.u[V + i];
        }
        Ok(())
    }
    fn jacobian(&self, _p: &Point, shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        for i in 0..2 {
            j.add_g0(U + i, U + i, shift);
            j.add_g0(U + i, V + i, -1.0);
        }
        Ok(())
    }
}

/// `∫ w·ρ₀ v_t` (reference density: mass is conserved exactly, no convective term).
pub struct Inertia(pub f64);

impl Pointwise for Inertia {
    fn residual(&self, p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        for i in 0..2 {
            f0[V + i] += self.0 * p.u_t[V + i];
        }
        Ok(())
    }
    fn jacobian(&self, _p: &Point, shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        for i in 0..2 {
            j.add_g0(V + i, V + i, self.0 * shift);
        }
        Ok(())
    }
}

/// Which part of `P` a [`PiolaStress`] term integrates (§4.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Part {
    /// `P` whole (full rule).
    Full,
    /// `G J^{-2/3} (F − ⅓ tr B₃ F⁻ᵀ)` (full rule; its partner `Volumetric` at one point).
    Deviatoric,
    /// `κ (J − 1) cof F` (the one-point rule under SRI).
    Volumetric,
}

/// `∫ P(F) : ∇_X w`, `F = I + ∇_X u`, with the exact tangent `∂P/∂F` (§2 pulled back).
pub struct PiolaStress {
    pub material: NeoHookean,
    pub part: Part,
}

impl PiolaStress {
    fn eval(&self, p: &Point) -> Result<(Matrix2<f64>, Tangent), DomainError> {
        let f = deformation_gradient(p);
        let m = &self.material;
        match self.part {
            Part::Full => m.piola_tangent(&f),
            Part::Deviatoric => m.piola_deviatoric_tangent(&f),
            Part::Volumetric => m.piola_volumetric_tangent(&f),
        }
        .map_err(|e| domain(e, p))
    }
}

impl Pointwise for PiolaStress {
    fn residual(&self, p: &Point, _f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let (s, _) = self.eval(p)?;
        for i in 0..2 {
            for d in 0..2 {
                f1[V + i][d] += s[(i, d)];
            }
        }
        Ok(())
    }
    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let (_, t) = self.eval(p)?;
        for i in 0..2 {
            for d in 0..2 {
                for k in 0..2 {
                    for l in 0..2 {
                        // ∂F_kl/∂(∂_l u_k) = 1
                        j.add_g3(V + i, d, U + k, l, t[k][l][(i, d)]);
                    }
                }
            }
        }
        Ok(())
    }
}

/// `−∫ w·ρ₀ b`: gravity on the reference mass (§4.4 with `H = 1`).
pub struct Gravity {
    pub density: f64,
    pub g: [f64; 2],
}

impl Pointwise for Gravity {
    fn residual(&self, _p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        for i in 0..2 {
            f0[V + i] -= self.density * self.g[i];
        }
        Ok(())
    }
    fn jacobian(&self, _p: &Point, _shift: f64, _j: &mut PointJacobian) -> Result<(), DomainError> {
        Ok(())
    }
}

/// The material drive of §4.6 in the Lagrangian frame: `f = −β χ_R(X) on(t) (v − v_d)`, the
/// Eulerian [`Drive`]'s indicator, release ramp and `β = ρ_s/τ` with `H = 1` and `ξ = X`.
#[derive(Debug, Clone, Copy)]
pub struct LagrangianDrive(pub Drive);

impl LagrangianDrive {
    /// `β χ_R(X) on(t)`: the penalty coefficient at a point.
    pub fn coefficient(&self, x: [f64; 2], t: f64) -> f64 {
        self.0.beta * self.0.indicator(x).0 * self.0.on(t)
    }
    /// The force density `f` at `X` for velocity `v` (also the drive's power `f·v`).
    pub fn force(&self, x: [f64; 2], t: f64, v: [f64; 2]) -> [f64; 2] {
        self.force_with(self.0.indicator(x).0, t, v)
    }
    /// [`LagrangianDrive::force`] for `χ_R(X)` already evaluated at the point.
    pub fn force_with(&self, chi: f64, t: f64, v: [f64; 2]) -> [f64; 2] {
        let c = self.0.beta * chi * self.0.on(t);
        [0, 1].map(|i| -c * (v[i] - self.0.velocity[i]))
    }
}

impl Pointwise for LagrangianDrive {
    fn residual(&self, p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let f = self.force(p.x, p.t, [p.u[V], p.u[V + 1]]);
        for i in 0..2 {
            f0[V + i] -= f[i];
        }
        Ok(())
    }
    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let c = self.coefficient(p.x, p.t);
        for i in 0..2 {
            j.add_g0(V + i, V + i, c);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::assemble::testing::max_jacobian_error;
    use crate::fem::ElementKind;
    use crate::physics::phasefield::Heaviside;

    /// A moderately deformed state: u a perturbed stretch-and-shear, v random.
    fn state(xe: &[[f64; 2]], seed: u64) -> Vec<f64> {
        let mut s = seed;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut u = vec![0.0; xe.len() * COUNT];
        for (a, x) in xe.iter().enumerate() {
            let o = a * COUNT;
            u[o + U] = 0.15 * x[0] + 0.05 * x[1] + 0.04 * rnd();
            u[o + U + 1] = -0.1 * x[1] + 0.04 * rnd();
            u[o + V] = 0.3 * rnd();
            u[o + V + 1] = 0.3 * rnd();
        }
        u
    }

    fn drive() -> Drive {
        Drive {
            heaviside: Heaviside::default(),
            lower: [0.2, 0.1],
            upper: [0.9, 0.8],
            velocity: [0.3, -0.1],
            beta: 20.0,
            width: 0.2,
            release: Some(0.05),
            ramp: 0.1,
        }
    }

    /// Element Jacobians of every term against central differences of the element residual.
    #[test]
    fn every_lagrangian_term_has_an_exact_jacobian() {
        let m = NeoHookean::new(1.3, 40.0);
        let terms: Vec<(&str, Box<dyn Pointwise>)> = vec![
            ("kinematic", Box::new(Kinematic)),
            ("inertia", Box::new(Inertia(2.0))),
            ("stress", Box::new(PiolaStress { material: m, part: Part::Full })),
            ("deviatoric", Box::new(PiolaStress { material: m, part: Part::Deviatoric })),
            ("volumetric", Box::new(PiolaStress { material: m, part: Part::Volumetric })),
            ("gravity", Box::new(Gravity { density: 2.0, g: [0.3, -9.81] })),
            ("drive", Box::new(LagrangianDrive(drive()))),
        ];
        for (kind, xe) in [
            (ElementKind::Quad4, vec![[0.1, 0.0], [1.2, 0.2], [1.0, 1.1], [0.0, 0.9]]),
            (ElementKind::Tri3, vec![[0.1, 0.0], [1.2, 0.2], [0.3, 1.1]]),
        ] {
            let all: Vec<&dyn Pointwise> = terms.iter().map(|(_, t)| t.as_ref()).collect();
            for (name, t) in terms.iter().map(|(n, t)| (*n, vec![t.as_ref()])).chain([("all", all)]) {
                for seed in [3, 17, 29] {
                    let err = max_jacobian_error(
                        kind,
                        &xe,
                        &t,
                        COUNT,
                        &state(&xe, seed),
                        &state(&xe, seed + 100),
                        150.0,
                        0.1,
                    );
                    // the threshold of the Eulerian terms' check (src/model/solid/)
                    assert!(err < 1e-7, "{name} on {kind:?}, seed {seed}: Jacobian error {err}");
                }
            }
        }
    }

    #[test]
    fn reference_state_is_stress_free_and_drive_matches_the_eulerian_one() {
        let m = NeoHookean::new(1.0, 100.0);
        let t = PiolaStress { material: m, part: Part::Full };
        let xe = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let geo =
            crate::fem::Geometry::new(ElementKind::Quad4, &ElementKind::Quad4.quadrature(), &xe).unwrap();
        let mut ws = crate::fem::assemble::Workspace::new(COUNT);
        let u = vec![0.0; 4 * COUNT];
        let mut re = vec![0.0; 4 * COUNT];
        crate::fem::element_accumulate(&geo, &[&t], &mut ws, 0.0, &u, &u, 0.0, Some(&mut re), false).unwrap();
        assert!(re.iter().all(|r| r.abs() < 1e-14));
        // a reflected deformation (u_x = −2X: F = diag(−1, 1), J = −1) is a domain error
        let mut bad = vec![0.0; 4 * COUNT];
        for (a, x) in xe.iter().enumerate() {
            bad[a * COUNT + U] = -2.0 * x[0];
        }
        let r =
            crate::fem::element_accumulate(&geo, &[&t], &mut ws, 0.0, &bad, &u, 0.0, Some(&mut re), false);
        assert!(r.unwrap_err().message.contains("inverted"));
        // with H = 1 and ξ = X the drive force is the Eulerian drive's
        let d = drive();
        let ld = LagrangianDrive(d);
        let (x, v) = ([0.5, 0.4], [0.1, 0.2]);
        let comp = crate::model::layout::eulerian::COUNT;
        let mut ue = vec![0.0; comp];
        ue[crate::model::layout::eulerian::PHI] = 1.0;
        ue[crate::model::layout::eulerian::V] = v[0];
        ue[crate::model::layout::eulerian::V + 1] = v[1];
        ue[crate::model::layout::eulerian::XI] = x[0];
        ue[crate::model::layout::eulerian::XI + 1] = x[1];
        let grad = vec![[0.0; 2]; comp];
        let pt = Point { t: 0.07, x, h: 0.1, u: &ue, u_t: &ue, grad: &grad };
        let (fe, fl) = (d.force(&pt), ld.force(x, 0.07, v));
        assert!((fe[0] - fl[0]).abs() < 1e-14 && (fe[1] - fl[1]).abs() < 1e-14);
    }
}
