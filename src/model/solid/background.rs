//! The background medium around the solid (formulation §4.1, §4.3): its viscosity, bulk
//! viscosity, the extension of its reference map, and the density field.
use super::{grad_xi, smoothstep, Solid};
use crate::fem::assemble::pairs;
use crate::fem::assemble::{DomainError, Point, PointJacobian, Pointwise};
use crate::model::layout::eulerian::momentum_rows;
use crate::model::layout::eulerian::{PHI, RHO, V, XI};
use crate::physics::{mixture, phasefield};

/// Adds the viscous stress `m (∇v + ∇vᵀ)` to the velocity rows of `f1`.
fn add_viscous_stress(p: &Point, m: f64, f1: &mut [[f64; 2]]) {
    for i in 0..2 {
        for d in 0..2 {
            f1[V + i][d] += m * (p.grad[V + i][d] + p.grad[V + d][i]);
        }
    }
}

/// The Jacobian of `m(φ) (∇v + ∇vᵀ)`, with `dm = m'(φ)`.
fn add_viscous_jacobian(p: &Point, m: f64, dm: f64, j: &mut PointJacobian) {
    for i in 0..2 {
        for d in 0..2 {
            j.add_g2(V + i, d, PHI, dm * (p.grad[V + i][d] + p.grad[V + d][i]));
            j.add_g3(V + i, d, V + i, d, m);
            j.add_g3(V + i, d, V + d, i, m);
        }
    }
}

/// `∫ (1 − H) μ_b (∇v + ∇vᵀ) : ∇w`, the background medium's viscous stress (§4.1).
pub struct BackgroundViscosity {
    pub viscosity: f64,
    pub heaviside: phasefield::Heaviside,
}

impl Pointwise for BackgroundViscosity {
    fn couplings(&self, nc: usize) -> u64 {
        momentum_rows(nc)
    }
    fn residual(&self, p: &Point, _f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        add_viscous_stress(p, (1.0 - self.heaviside.value(p.u[PHI])) * self.viscosity, f1);
        Ok(())
    }
    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let (h, dh) = self.heaviside.value_deriv(p.u[PHI]);
        add_viscous_jacobian(p, (1.0 - h) * self.viscosity, -dh * self.viscosity, j);
        Ok(())
    }
}

/// `∫ μ_i ω(φ) (∇v + ∇vᵀ) : ∇w`, a viscosity in the light half of the diffuse interface
/// (formulation §4.3): `ω = (1 − H) r(φ)`, `r` the C¹ smoothstep from 0 at `φ = φ_lo` to 1 at
/// `φ = φ_hi`. The nodes whose ξ a straddling cell's gated stress reads then move with the
/// solid, so the background's compression stays outside them (in `φ < φ_hi`, where no stress
/// reads ξ).
pub struct InterfaceViscosity {
    pub viscosity: f64,
    pub heaviside: phasefield::Heaviside,
    pub phi_lo: f64,
    pub phi_hi: f64,
}

impl InterfaceViscosity {
    /// Where the weight rises: from 0 at φ = 1e-4 to 1 at φ = 1e-3, about 6 and 4 interface
    /// widths w outside the stress gate's φ ≈ 0.16 (the profile of formulation §3).
    pub const PHI_LO: f64 = 1e-4;
    pub const PHI_HI: f64 = 1e-3;

    pub fn new(viscosity: f64, heaviside: phasefield::Heaviside) -> Self {
        InterfaceViscosity { viscosity, heaviside, phi_lo: Self::PHI_LO, phi_hi: Self::PHI_HI }
    }

    /// `ω(φ)` and `ω'(φ)`.
    #[inline]
    pub fn weight(&self, phi: f64) -> (f64, f64) {
        let width = self.phi_hi - self.phi_lo;
        let (r, dr) = smoothstep((phi - self.phi_lo) / width);
        let (h, dh) = self.heaviside.value_deriv(phi);
        ((1.0 - h) * r, (1.0 - h) * (dr / width) - dh * r)
    }
}

impl Pointwise for InterfaceViscosity {
    fn couplings(&self, nc: usize) -> u64 {
        momentum_rows(nc)
    }
    fn residual(&self, p: &Point, _f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let m = self.weight(p.u[PHI]).0 * self.viscosity;
        if m != 0.0 {
            add_viscous_stress(p, m, f1);
        }
        Ok(())
    }
    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let (w, dw) = self.weight(p.u[PHI]);
        if w != 0.0 || dw != 0.0 {
            add_viscous_jacobian(p, w * self.viscosity, dw * self.viscosity, j);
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
    fn couplings(&self, nc: usize) -> u64 {
        momentum_rows(nc)
    }
    fn residual(&self, p: &Point, _f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let m = (1.0 - self.heaviside.value(p.u[PHI])) * self.bulk_viscosity;
        let div = p.grad[V][0] + p.grad[V + 1][1];
        for i in 0..2 {
            f1[V + i][i] += m * div;
        }
        Ok(())
    }
    fn jacobian(&self, p: &Point, _shift: f64, j: &mut PointJacobian) -> Result<(), DomainError> {
        let (h, dh) = self.heaviside.value_deriv(p.u[PHI]);
        let (m, dm) = ((1.0 - h) * self.bulk_viscosity, -dh * self.bulk_viscosity);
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
    fn couplings(&self, nc: usize) -> u64 {
        (0..2).fold(0, |m, k| m | pairs(nc, &[XI + k], &[XI + k, PHI, V, V + 1]))
    }
    fn residual(&self, p: &Point, f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let phi = p.u[PHI];
        let (s, ds, _) = self.speed([p.u[V], p.u[V + 1]]);
        let (h, dh) = self.heaviside.value_deriv(phi);
        let (w, dw) = (1.0 - h, -dh);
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
        let (h, dh, ddh) = self.heaviside.value_derivs(phi);
        let (w, dw, ddw) = (1.0 - h, -dh, -ddh);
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
    fn couplings(&self, nc: usize) -> u64 {
        pairs(nc, &[RHO], &[RHO, PHI, XI, XI + 1])
    }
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
