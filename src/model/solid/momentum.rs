//! The solid's momentum balance: stress (split for SRI), inertia, convection (formulation §5).
use super::{domain, grad_xi, Solid};
use crate::fem::assemble::{DomainError, Point, PointJacobian, Pointwise};
use crate::model::layout::eulerian::momentum_rows;
use crate::model::layout::eulerian::{PHI, RHO, V, XI};
use crate::physics::{mixture, phasefield};
use nalgebra::Matrix2;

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
    fn couplings(&self, nc: usize) -> u64 {
        momentum_rows(nc)
    }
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
    fn couplings(&self, nc: usize) -> u64 {
        momentum_rows(nc)
    }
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
    // the solid's ∂ρ/∂∇ξ is exactly zero where H is (the background): those exact zeros mark
    // no pair (PointJacobian), so the element does not integrate four empty blocks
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
    fn couplings(&self, nc: usize) -> u64 {
        momentum_rows(nc)
    }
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
    fn couplings(&self, nc: usize) -> u64 {
        momentum_rows(nc)
    }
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
        let (h, dh) = self.heaviside.value_deriv(p.u[PHI]);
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
