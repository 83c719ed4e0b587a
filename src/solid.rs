//! The Eulerian finite-strain solid: each effect of formulation §5 is its own [`Pointwise`] term,
//! and a scene assembles only the terms it asks for (§7).
//!
//! Notation: `G = ∇ξ` with `G_kd = ∂ξ_k/∂x_d`; `(∇v)_id = ∂v_i/∂x_d`; `H = H(φ)`.
use crate::fem::assemble::{DomainError, Point, PointJacobian, Pointwise};
use crate::fields::comp::{PHI, RHO, V, XI};
use crate::physics::contact::WallRepulsion;
use crate::physics::{kinematics, mixture, neohookean::NeoHookean, phasefield};
use nalgebra::Matrix2;

/// `∇ξ` at a point.
#[inline]
pub fn grad_xi(p: &Point) -> Matrix2<f64> {
    Matrix2::new(p.grad[XI][0], p.grad[XI][1], p.grad[XI + 1][0], p.grad[XI + 1][1])
}

fn domain(e: kinematics::DomainError, p: &Point) -> DomainError {
    DomainError { message: e.to_string(), x: p.x }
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
    fn h(&self, phi: f64) -> (f64, f64) {
        (self.heaviside.value(phi), self.heaviside.deriv(phi))
    }

    /// The weight of the solid stress, `H c(H)`, and its φ-derivative. `c` rises smoothly (C¹)
    /// from 0 at `H = h_tol` to 1 at `H = 2 h_tol`: where `H ≤ h_tol` the stress is not evaluated
    /// at all (the background's ξ may be folded there), and no jump in the residual stalls Newton
    /// or the step control when φ crosses the threshold.
    #[inline]
    pub fn stress_weight(&self, phi: f64) -> (f64, f64) {
        let (h, dh) = self.h(phi);
        let s = (h - self.h_tol) / self.h_tol;
        if s <= 0.0 {
            (0.0, 0.0)
        } else if s >= 1.0 {
            (h, dh)
        } else {
            let c = s * s * (3.0 - 2.0 * s);
            let dc = 6.0 * s * (1.0 - s) / self.h_tol;
            (h * c, dh * (c + h * dc))
        }
    }
}

/// Which part of the solid stress a term integrates (selective reduced integration, §4.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StressPart {
    /// `σ_s` whole, at the full rule.
    Full,
    /// `G J^{-5/3} dev B` only (its volumetric partner is [`SolidPressure`] at one point).
    Deviatoric,
}

/// `∫ H σ_s : ∇w` (formulation §5, `R_v`; paper Eqs. 15, 23 with the sign fixed).
pub struct SolidStress {
    pub solid: Solid,
    pub part: StressPart,
}

impl Pointwise for SolidStress {
    fn residual(&self, p: &Point, _f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let (h, _) = self.solid.stress_weight(p.u[PHI]);
        if h == 0.0 {
            return Ok(());
        }
        let g = grad_xi(p);
        let m = &self.solid.material;
        let s = match self.part {
            StressPart::Full => m.cauchy(&g),
            StressPart::Deviatoric => m.cauchy_deviatoric(&g),
        }
        .map_err(|e| domain(e, p))?;
        for i in 0..2 {
            for d in 0..2 {
                f1[V + i][d] += h * s[(i, d)];
            }
        }
        Ok(())
    }

    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let (h, dh) = self.solid.stress_weight(p.u[PHI]);
        if h == 0.0 {
            return Ok(());
        }
        let g = grad_xi(p);
        let m = &self.solid.material;
        let (s, t) = match self.part {
            StressPart::Full => m.cauchy_tangent(&g),
            StressPart::Deviatoric => m.cauchy_deviatoric_tangent(&g),
        }
        .map_err(|e| domain(e, p))?;
        for i in 0..2 {
            for d in 0..2 {
                j.add_g2(V + i, d, PHI, dh * s[(i, d)]);
                for k in 0..2 {
                    for l in 0..2 {
                        j.add_g3(V + i, d, XI + k, l, h * t[k][l][(i, d)]);
                    }
                }
            }
        }
        Ok(())
    }
}

/// `∫ H κ(J − 1) ∇·w`, integrated at one point per cell (§4.5).
pub struct SolidPressure(pub Solid);

impl Pointwise for SolidPressure {
    fn residual(&self, p: &Point, _f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let (h, _) = self.0.stress_weight(p.u[PHI]);
        if h == 0.0 {
            return Ok(());
        }
        let pr = self.0.material.cauchy_volumetric(&grad_xi(p)).map_err(|e| domain(e, p))?;
        for i in 0..2 {
            f1[V + i][i] += h * pr;
        }
        Ok(())
    }

    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let (h, dh) = self.0.stress_weight(p.u[PHI]);
        if h == 0.0 {
            return Ok(());
        }
        let (pr, dp) = self.0.material.cauchy_volumetric_gradient(&grad_xi(p)).map_err(|e| domain(e, p))?;
        for i in 0..2 {
            j.add_g2(V + i, i, PHI, dh * pr);
            for k in 0..2 {
                for l in 0..2 {
                    j.add_g3(V + i, i, XI + k, l, h * dp[(k, l)]);
                }
            }
        }
        Ok(())
    }
}

/// The mixture density at a point: pointwise `H ρ_s/J + (1 − H) ρ_b` (§4.1), or the field ρ.
#[derive(Debug, Clone, Copy)]
pub enum Density {
    Pointwise { solid: Solid, background: f64 },
    Field,
}

impl Density {
    /// `ρ`, `∂ρ/∂φ`, `∂ρ/∂∇ξ`, `∂ρ/∂ρ_field`.
    fn eval(&self, p: &Point) -> (f64, f64, Matrix2<f64>, f64) {
        match *self {
            Density::Pointwise { solid, background } => {
                let (h, dh) = solid.h(p.u[PHI]);
                let r = mixture::mixture_density(h, dh, solid.density, background, &grad_xi(p));
                (r.value, r.d_phi, r.d_grad_xi, 0.0)
            }
            Density::Field => (p.u[RHO], 0.0, Matrix2::zeros(), 1.0),
        }
    }
}

/// Adds `∂(ρ c_i)/∂(φ, ∇ξ, ρ)` for a vector `c` that multiplies the density in `f0_v`.
fn add_density_derivs(
    j: &mut PointJacobian,
    rho: &(f64, f64, Matrix2<f64>, f64),
    c: [f64; 2],
    density: &Density,
) {
    for i in 0..2 {
        j.add_g0(V + i, PHI, rho.1 * c[i]);
        for k in 0..2 {
            for l in 0..2 {
                j.add_g1(V + i, XI + k, l, rho.2[(k, l)] * c[i]);
            }
        }
        if matches!(density, Density::Field) {
            j.add_g0(V + i, RHO, rho.3 * c[i]);
        }
    }
}

/// `∫ w·ρ v_t` (formulation §5, `R_v`).
pub struct Inertia(pub Density);

impl Pointwise for Inertia {
    fn residual(&self, p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let rho = self.0.eval(p).0;
        for i in 0..2 {
            f0[V + i] += rho * p.u_t[V + i];
        }
        Ok(())
    }
    fn jacobian(&self, p: &Point, shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let rho = self.0.eval(p);
        for i in 0..2 {
            j.add_g0(V + i, V + i, rho.0 * shift);
        }
        add_density_derivs(j, &rho, [p.u_t[V], p.u_t[V + 1]], &self.0);
        Ok(())
    }
}

/// `∫ w·ρ H (∇v) v`, the convective term of the solid (formulation §5, paper Eq. 12).
pub struct Convection {
    pub density: Density,
    pub heaviside: phasefield::Heaviside,
}

impl Pointwise for Convection {
    fn residual(&self, p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let rho = self.density.eval(p).0;
        let h = self.heaviside.value(p.u[PHI]);
        for i in 0..2 {
            let c = p.grad[V + i][0] * p.u[V] + p.grad[V + i][1] * p.u[V + 1];
            f0[V + i] += rho * h * c;
        }
        Ok(())
    }
    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let rho = self.density.eval(p);
        let (h, dh) = (self.heaviside.value(p.u[PHI]), self.heaviside.deriv(p.u[PHI]));
        let c: [f64; 2] = [0, 1].map(|i| p.grad[V + i][0] * p.u[V] + p.grad[V + i][1] * p.u[V + 1]);
        // ∂(ρ H c)/∂(φ, ∇ξ, ρ): the density's derivatives times H c, plus ρ H' c
        add_density_derivs(j, &rho, [h * c[0], h * c[1]], &self.density);
        for i in 0..2 {
            j.add_g0(V + i, PHI, rho.0 * dh * c[i]);
            for d in 0..2 {
                j.add_g0(V + i, V + d, rho.0 * h * p.grad[V + i][d]);
                j.add_g1(V + i, V + i, d, rho.0 * h * p.u[V + d]);
            }
        }
        Ok(())
    }
}

/// `∫ (1 − H) μ_b (∇v + ∇vᵀ) : ∇w`, the background medium's viscous stress (§4.1).
pub struct BackgroundViscosity {
    pub viscosity: f64,
    pub heaviside: phasefield::Heaviside,
}

impl Pointwise for BackgroundViscosity {
    fn residual(&self, p: &Point, _f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let m = (1.0 - self.heaviside.value(p.u[PHI])) * self.viscosity;
        for i in 0..2 {
            for d in 0..2 {
                f1[V + i][d] += m * (p.grad[V + i][d] + p.grad[V + d][i]);
            }
        }
        Ok(())
    }
    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let m = (1.0 - self.heaviside.value(p.u[PHI])) * self.viscosity;
        let dm = -self.heaviside.deriv(p.u[PHI]) * self.viscosity;
        for i in 0..2 {
            for d in 0..2 {
                j.add_g2(V + i, d, PHI, dm * (p.grad[V + i][d] + p.grad[V + d][i]));
                j.add_g3(V + i, d, V + i, d, m);
                j.add_g3(V + i, d, V + d, i, m);
            }
        }
        Ok(())
    }
}

/// `∫ (1 − H) λ_b (∇·v) (∇·w)`: the background's bulk viscosity (one-point rule), which makes it
/// resist compression so that it flows out of a closing gap instead of being squeezed.
pub struct BackgroundBulkViscosity {
    pub bulk_viscosity: f64,
    pub heaviside: phasefield::Heaviside,
}

impl Pointwise for BackgroundBulkViscosity {
    fn residual(&self, p: &Point, _f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let m = (1.0 - self.heaviside.value(p.u[PHI])) * self.bulk_viscosity;
        let div = p.grad[V][0] + p.grad[V + 1][1];
        for i in 0..2 {
            f1[V + i][i] += m * div;
        }
        Ok(())
    }
    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let m = (1.0 - self.heaviside.value(p.u[PHI])) * self.bulk_viscosity;
        let dm = -self.heaviside.deriv(p.u[PHI]) * self.bulk_viscosity;
        let div = p.grad[V][0] + p.grad[V + 1][1];
        for i in 0..2 {
            j.add_g2(V + i, i, PHI, dm * div);
            for k in 0..2 {
                j.add_g3(V + i, i, V + k, k, m);
            }
        }
        Ok(())
    }
}

/// Whose mass a body force acts on.
#[derive(Clone, Copy)]
enum Mass {
    /// `H ρ_s / J` (§4.4).
    Solid,
    /// `H c(H) ρ_s / J`, the solid where its stress is evaluated ([`Solid::stress_weight`]):
    /// non-negative, and zero where the background's map may be folded.
    Gated,
}

impl Mass {
    fn weight(self, solid: &Solid, phi: f64) -> (f64, f64) {
        match self {
            Mass::Solid => solid.h(phi),
            Mass::Gated => solid.stress_weight(phi),
        }
    }
}

/// `−∫ w·(m(φ) ρ_s / J) b(x)`, the residual of a body force on the solid's mass only (§4.4);
/// `m` is `H` or the gated `H c(H)`, as `mass` says.
fn solid_body_force_residual(solid: &Solid, mass: Mass, p: &Point, b: [f64; 2], f0: &mut [f64]) {
    let (h, dh) = mass.weight(solid, p.u[PHI]);
    let m = mixture::solid_mass_density(h, dh, solid.density, &grad_xi(p)).value;
    for i in 0..2 {
        f0[V + i] -= m * b[i];
    }
}

/// The Jacobian of [`solid_body_force_residual`]: `b` depends on `x` only, so through `m(φ)`
/// and `1/J = det ∇ξ`.
fn solid_body_force_jacobian(solid: &Solid, mass: Mass, p: &Point, b: [f64; 2], j: &mut PointJacobian) {
    let (h, dh) = mass.weight(solid, p.u[PHI]);
    let m = mixture::solid_mass_density(h, dh, solid.density, &grad_xi(p));
    for i in 0..2 {
        j.add_g0(V + i, PHI, -m.d_phi * b[i]);
        for k in 0..2 {
            for l in 0..2 {
                j.add_g1(V + i, XI + k, l, -m.d_grad_xi[(k, l)] * b[i]);
            }
        }
    }
}

/// `−∫ w·(H ρ_s / J) b`: gravity on the solid's mass only (§4.4).
pub struct Gravity {
    pub solid: Solid,
    pub g: [f64; 2],
}

impl Pointwise for Gravity {
    fn residual(&self, p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        solid_body_force_residual(&self.solid, Mass::Solid, p, self.g, f0);
        Ok(())
    }
    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        solid_body_force_jacobian(&self.solid, Mass::Solid, p, self.g, j);
        Ok(())
    }
}

/// `−∫ w·(H c(H) ρ_s / J) a(x)`, `a = Σ_w k (d_c − d_w)₊ n_w`: the walls repel the solid's mass
/// (the `contact` effect, `physics::contact`). Gated like the stress: with the plain `H`, the
/// slightly negative rescaled `H` of φ < 0 and a folded background map (`1/J < 0`) near the
/// wall were pulled into it (measured: a negative contact energy, −14 J against 160 J put in).
pub struct WallContact {
    pub solid: Solid,
    pub walls: WallRepulsion,
}

impl Pointwise for WallContact {
    fn residual(&self, p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let a = self.walls.acceleration(p.x);
        if a != [0.0, 0.0] {
            solid_body_force_residual(&self.solid, Mass::Gated, p, a, f0);
        }
        Ok(())
    }
    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let a = self.walls.acceleration(p.x);
        if a != [0.0, 0.0] {
            solid_body_force_jacobian(&self.solid, Mass::Gated, p, a, j);
        }
        Ok(())
    }
}

/// A material drive (§4.6): `f = −β H χ_R(ξ) (v − v_d(t))`, `β = ρ_s / τ`, with `χ_R` a smoothed
/// indicator of a rectangle in reference coordinates, so the driven region moves with the material.
#[derive(Debug, Clone, Copy)]
pub struct Drive {
    pub heaviside: phasefield::Heaviside,
    pub lower: [f64; 2],
    pub upper: [f64; 2],
    pub velocity: [f64; 2],
    pub beta: f64,
    /// Smoothing width of `χ_R` (m).
    pub width: f64,
    /// The drive is switched off over `[release, release + ramp]`, smoothly.
    pub release: Option<f64>,
    pub ramp: f64,
}

impl Drive {
    /// `χ_R(ξ)` and its gradient: a product of smoothed steps.
    pub fn indicator(&self, xi: [f64; 2]) -> (f64, [f64; 2]) {
        let step = |d: f64| {
            let th = (d / self.width).tanh();
            (0.5 * (1.0 + th), 0.5 * (1.0 - th * th) / self.width)
        };
        let mut s = [[0.0; 2]; 2]; // s[k] = (value, derivative) of the k-direction factor
        let mut value = [0.0; 2];
        for k in 0..2 {
            let (a, da) = step(xi[k] - self.lower[k]);
            let (b, db) = step(self.upper[k] - xi[k]);
            value[k] = a * b;
            s[k] = [a * b, da * b - a * db];
        }
        (value[0] * value[1], [s[0][1] * value[1], value[0] * s[1][1]])
    }

    /// Switch-off factor in time: 1 before the release, 0 after the ramp (C¹ smoothstep).
    pub fn on(&self, t: f64) -> f64 {
        match self.release {
            None => 1.0,
            Some(r) => {
                let s = ((t - r) / self.ramp).clamp(0.0, 1.0);
                1.0 - s * s * (3.0 - 2.0 * s)
            }
        }
    }

    /// Force density `f` and the coefficient `β H χ on` at a point (for the work diagnostic).
    pub fn force(&self, p: &Point) -> [f64; 2] {
        let h = self.heaviside.value(p.u[PHI]);
        let (chi, _) = self.indicator([p.u[XI], p.u[XI + 1]]);
        let c = self.beta * h * chi * self.on(p.t);
        [0, 1].map(|i| -c * (p.u[V + i] - self.velocity[i]))
    }
}

impl Pointwise for Drive {
    fn residual(&self, p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let f = self.force(p);
        for i in 0..2 {
            f0[V + i] -= f[i];
        }
        Ok(())
    }
    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let on = self.on(p.t);
        if on == 0.0 {
            return Ok(());
        }
        let (h, dh) = (self.heaviside.value(p.u[PHI]), self.heaviside.deriv(p.u[PHI]));
        let (chi, dchi) = self.indicator([p.u[XI], p.u[XI + 1]]);
        let b = self.beta * on;
        for i in 0..2 {
            let dv = p.u[V + i] - self.velocity[i];
            j.add_g0(V + i, V + i, b * h * chi);
            j.add_g0(V + i, PHI, b * dh * chi * dv);
            for k in 0..2 {
                j.add_g0(V + i, XI + k, b * h * dchi[k] * dv);
            }
        }
        Ok(())
    }
}

/// Allen–Cahn relaxation `L ε² ∫ ∇w·∇φ + L ∫ w W'(φ)` (formulation §5, `R_φ`; paper Eq. 21 with
/// its signs and the misplaced ε² fixed).
pub struct PhaseRelaxation {
    pub mobility: f64,
    pub epsilon: f64,
}

impl Pointwise for PhaseRelaxation {
    fn residual(&self, p: &Point, f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let e2 = self.mobility * self.epsilon * self.epsilon;
        f0[PHI] += self.mobility * phasefield::double_well_deriv(p.u[PHI]);
        f1[PHI][0] += e2 * p.grad[PHI][0];
        f1[PHI][1] += e2 * p.grad[PHI][1];
        Ok(())
    }
    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let e2 = self.mobility * self.epsilon * self.epsilon;
        j.add_g0(PHI, PHI, self.mobility * phasefield::double_well_second_deriv(p.u[PHI]));
        j.add_g3(PHI, 0, PHI, 0, e2);
        j.add_g3(PHI, 1, PHI, 1, e2);
        Ok(())
    }
}

/// Keeps the background reference map a smooth extension of the solid's (formulation §4.3):
/// `ξ_t + (∇ξ) v = D Δξ` with `D = c h (1 − H) s(|v|)`, a cell Péclet number of order one where
/// nothing resists motion. Weak form `∫ D ∇w : ∇ξ + ∫ w · (∇D · ∇)ξ`: the second integral cancels
/// the part of the first that would act on an affine ξ through the variation of `D` across the
/// interface, so a uniformly deformed map is left alone and only folds are smoothed. `s` is `|v|`
/// made C¹ below `speed_floor` (Huber): `|v|` itself has a kink at rest that stalls Newton.
pub struct BackgroundMapDiffusion {
    pub coefficient: f64,
    pub heaviside: phasefield::Heaviside,
    /// Below this speed (m/s) the diffusion no longer matters: a cell per run (h / t_end).
    pub speed_floor: f64,
}

impl BackgroundMapDiffusion {
    /// `s(|v|)`, `ds/dv_m` and `d²s/dv_m dv_n`.
    fn speed(&self, v: [f64; 2]) -> (f64, [f64; 2], [[f64; 2]; 2]) {
        let n = (v[0] * v[0] + v[1] * v[1]).sqrt();
        let v0 = self.speed_floor;
        if n >= v0 {
            let u = [v[0] / n, v[1] / n];
            let h =
                [[(1.0 - u[0] * u[0]) / n, -u[0] * u[1] / n], [-u[0] * u[1] / n, (1.0 - u[1] * u[1]) / n]];
            (n, u, h)
        } else {
            ((n * n + v0 * v0) / (2.0 * v0), [v[0] / v0, v[1] / v0], [[1.0 / v0, 0.0], [0.0, 1.0 / v0]])
        }
    }
}

impl Pointwise for BackgroundMapDiffusion {
    fn residual(&self, p: &Point, f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let phi = p.u[PHI];
        let (s, ds, _) = self.speed([p.u[V], p.u[V + 1]]);
        let (w, dw) = (1.0 - self.heaviside.value(phi), -self.heaviside.deriv(phi));
        let c = self.coefficient * p.h;
        let d = c * w * s;
        // ∂_e D = c [w' s ∂_e φ + w Σ_m ds_m ∂_e v_m]
        let grad_d: [f64; 2] = [0, 1]
            .map(|e| c * (dw * s * p.grad[PHI][e] + w * (ds[0] * p.grad[V][e] + ds[1] * p.grad[V + 1][e])));
        for k in 0..2 {
            for e in 0..2 {
                f1[XI + k][e] += d * p.grad[XI + k][e];
                f0[XI + k] += grad_d[e] * p.grad[XI + k][e];
            }
        }
        Ok(())
    }
    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let phi = p.u[PHI];
        let (s, ds, dds) = self.speed([p.u[V], p.u[V + 1]]);
        let (w, dw, ddw) =
            (1.0 - self.heaviside.value(phi), -self.heaviside.deriv(phi), -self.heaviside.second_deriv(phi));
        let c = self.coefficient * p.h;
        let d = c * w * s;
        let gv = |m: usize, e: usize| p.grad[V + m][e];
        let dv_e = |e: usize| ds[0] * gv(0, e) + ds[1] * gv(1, e); // Σ_m ds_m ∂_e v_m
        let grad_d: [f64; 2] = [0, 1].map(|e| c * (dw * s * p.grad[PHI][e] + w * dv_e(e)));
        for k in 0..2 {
            for e in 0..2 {
                let g = p.grad[XI + k][e];
                // the diffusive flux D ∇ξ
                j.add_g3(XI + k, e, XI + k, e, d);
                j.add_g2(XI + k, e, PHI, c * dw * s * g);
                for m in 0..2 {
                    j.add_g2(XI + k, e, V + m, c * w * ds[m] * g);
                }
                // the correction (∇D · ∇)ξ
                j.add_g1(XI + k, XI + k, e, grad_d[e]);
                let d_phi = c * (ddw * s * p.grad[PHI][e] + dw * dv_e(e));
                j.add_g0(XI + k, PHI, d_phi * g);
                j.add_g1(XI + k, PHI, e, c * dw * s * g);
                for m in 0..2 {
                    let d_vm =
                        c * (dw * ds[m] * p.grad[PHI][e] + w * (dds[0][m] * gv(0, e) + dds[1][m] * gv(1, e)));
                    j.add_g0(XI + k, V + m, d_vm * g);
                    j.add_g1(XI + k, V + m, e, c * w * ds[m] * g);
                }
            }
        }
        Ok(())
    }
}

/// The density as a field, `∫ w_ρ (ρ − H ρ_s/J − (1 − H) ρ_b)` (formulation §5, `R_ρ`; paper Eq. 22 closed).
pub struct DensityProjection {
    pub solid: Solid,
    pub background: f64,
}

impl Pointwise for DensityProjection {
    fn residual(&self, p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let (h, dh) = self.solid.h(p.u[PHI]);
        let r = mixture::mixture_density(h, dh, self.solid.density, self.background, &grad_xi(p));
        f0[RHO] += p.u[RHO] - r.value;
        Ok(())
    }
    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let (h, dh) = self.solid.h(p.u[PHI]);
        let r = mixture::mixture_density(h, dh, self.solid.density, self.background, &grad_xi(p));
        j.add_g0(RHO, RHO, 1.0);
        j.add_g0(RHO, PHI, -r.d_phi);
        for k in 0..2 {
            for l in 0..2 {
                j.add_g1(RHO, XI + k, l, -r.d_grad_xi[(k, l)]);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::assemble::testing::max_jacobian_error;
    use crate::fem::ElementKind;
    use crate::fields::comp;
    use crate::transport::{PhaseTransport, ReferenceMapTransport};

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
        let r =
            crate::fem::element_residual_jacobian(&geo, &[&term], &mut ws, 0.0, &u, &u, 0.0, &mut re, None);
        assert!(r.is_err() && r.unwrap_err().message.contains("det"));
        // the same map where there is no solid is no error: the stress is not evaluated there
        for a in 0..4 {
            u[a * comp::COUNT + PHI] = 0.0;
        }
        assert!(crate::fem::element_residual_jacobian(
            &geo,
            &[&term],
            &mut ws,
            0.0,
            &u,
            &u,
            0.0,
            &mut re,
            None
        )
        .is_ok());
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
        assert_eq!(d.on(0.5), 1.0);
        assert_eq!(d.on(1.2), 0.0);
        assert!((d.on(1.05) - 0.5).abs() < 1e-12);
    }
}
