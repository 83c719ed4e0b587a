//! Forces on the solid's mass (formulation §4.4, §4.6): gravity, the walls' repulsion, drives.
use super::{grad_xi, Solid};
use crate::fem::assemble::{DomainError, Point, PointJacobian, Pointwise};
use crate::model::layout::eulerian::momentum_rows;
use crate::model::layout::eulerian::{PHI, V, XI};
use crate::physics::contact::WallRepulsion;
use crate::physics::{mixture, phasefield};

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
    fn couplings(&self, nc: usize) -> u64 {
        momentum_rows(nc)
    }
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
    fn couplings(&self, nc: usize) -> u64 {
        momentum_rows(nc)
    }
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
    /// `χ_R(ξ)` and its gradient: a product of smoothed steps `S(d) = σ((d/2ℓ + 1)/2)`, σ the C²
    /// quintic smoothstep, so exactly 0 at `2ℓ` outside the region and 1 at `2ℓ` inside
    /// (formulation §4.6), rising from 0.1 to 0.9 over 2.03 ℓ as `½(1 + tanh(d/ℓ))` does over
    /// 2.20 ℓ. Compact on purpose: a tanh step's tail `e^{−2d/ℓ}` times a stiff β gripped material
    /// far from the region: at 32² cells a disc's centre, 2.2 ℓ from two drives, was held at rest
    /// and dilated by 20 % (the support ends at 2 ℓ).
    pub fn indicator(&self, xi: [f64; 2]) -> (f64, [f64; 2]) {
        let step = |d: f64| {
            let s = 0.5 * (d / (2.0 * self.width) + 1.0);
            if s <= 0.0 {
                (0.0, 0.0)
            } else if s >= 1.0 {
                (1.0, 0.0)
            } else {
                let q = s * (1.0 - s);
                (s * s * s * (10.0 - 15.0 * s + 6.0 * s * s), 7.5 * q * q / self.width)
            }
        };
        // outside in one direction: that factor, the product and its gradient are exactly 0
        if (0..2).any(|k| (xi[k] - self.lower[k]).min(self.upper[k] - xi[k]) <= -2.0 * self.width) {
            return (0.0, [0.0; 2]);
        }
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
            Some(r) => 1.0 - super::smoothstep((t - r) / self.ramp).0,
        }
    }

    /// `H χ_R(ξ)` at a point: the share of the drive's region in the solid's material there.
    pub fn weight(&self, p: &Point) -> f64 {
        let h = self.heaviside.value(p.u[PHI]);
        let (chi, _) = self.indicator([p.u[XI], p.u[XI + 1]]);
        h * chi
    }

    /// Force density `f = −β H χ on (v − v_d)` at a point.
    pub fn force(&self, p: &Point) -> [f64; 2] {
        self.force_with(self.weight(p), p)
    }

    /// [`Drive::force`] for a weight `H χ` already evaluated at the point (the diagnostics need
    /// both).
    pub fn force_with(&self, weight: f64, p: &Point) -> [f64; 2] {
        let c = self.beta * weight * self.on(p.t);
        [0, 1].map(|i| -c * (p.u[V + i] - self.velocity[i]))
    }
}

impl Pointwise for Drive {
    fn couplings(&self, nc: usize) -> u64 {
        momentum_rows(nc)
    }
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
        let (h, dh) = self.heaviside.value_deriv(p.u[PHI]);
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
