//! The integrands of the per-step diagnostics (formulation §8), as pure functions of pointwise
//! values. Both methods integrate them: the Eulerian one over the box with `H`-weighted solid
//! quantities, the Lagrangian one over the reference body.
use crate::physics::kinematics::DomainError;
use crate::physics::neohookean::NeoHookean;
use nalgebra::Matrix2;

/// `½ ρ |v|²`, kinetic energy per unit volume.
#[inline]
pub fn kinetic_energy(rho: f64, v: [f64; 2]) -> f64 {
    0.5 * rho * (v[0] * v[0] + v[1] * v[1])
}

/// `f·v`, the power of a force density `f` on the velocity `v`.
#[inline]
pub fn power(f: [f64; 2], v: [f64; 2]) -> f64 {
    f[0] * v[0] + f[1] * v[1]
}

/// `H ρ_s / J` with `1/J = det ∇ξ`: the solid's mass per unit current volume (§4.1).
#[inline]
pub fn solid_mass(h: f64, density: f64, det_grad_xi: f64) -> f64 {
    h * density * det_grad_xi
}

/// Which part of the strain energy a quadrature rule measures (under selective reduced
/// integration the volumetric part is measured at the one-point rule it is integrated with).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EnergyPart {
    Full,
    Deviatoric,
    Volumetric,
}

/// The neo-Hookean strain energy `W_s` per unit reference volume (or its part), of `∇ξ = F⁻¹`.
pub fn strain_energy(m: &NeoHookean, grad_xi: &Matrix2<f64>, part: EnergyPart) -> Result<f64, DomainError> {
    match part {
        EnergyPart::Full => m.strain_energy(grad_xi),
        EnergyPart::Deviatoric => m.strain_energy_deviatoric(grad_xi),
        EnergyPart::Volumetric => m.strain_energy_volumetric(grad_xi),
    }
}

/// Range of `J` and `max |J − 1|` over the solid, and whether the map folds there.
#[derive(Debug, Clone, Copy)]
pub struct JStats {
    pub min: f64,
    pub max: f64,
    pub dev: f64,
    pub folded: bool,
}

impl Default for JStats {
    fn default() -> Self {
        JStats { min: f64::INFINITY, max: f64::NEG_INFINITY, dev: 0.0, folded: false }
    }
}

impl JStats {
    /// A point of the solid with volume ratio `j`.
    #[inline]
    pub fn add(&mut self, j: f64) {
        self.min = self.min.min(j);
        self.max = self.max.max(j);
        self.dev = self.dev.max((j - 1.0).abs());
    }

    /// An Eulerian point: counted where `H > ½` (the solid), with `J = 1/det ∇ξ`; a folded
    /// map (`det ∇ξ ≤ 0`) there is flagged.
    #[inline]
    pub fn add_eulerian(&mut self, h: f64, det_grad_xi: f64) {
        if h <= 0.5 {
            return;
        }
        if det_grad_xi > 0.0 {
            self.add(1.0 / det_grad_xi);
        } else {
            self.folded = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn energies_and_j_statistics() {
        assert_eq!(kinetic_energy(2.0, [3.0, 4.0]), 25.0);
        assert_eq!(power([1.0, -2.0], [3.0, 4.0]), -5.0);
        assert_eq!(solid_mass(0.5, 1000.0, 0.8), 400.0);
        // W_s vanishes in the reference state and its parts add up
        let m = NeoHookean::new(1.0, 100.0);
        assert_eq!(strain_energy(&m, &Matrix2::identity(), EnergyPart::Full).unwrap().abs(), 0.0);
        let g = Matrix2::new(0.9, 0.1, -0.05, 1.2);
        let parts = strain_energy(&m, &g, EnergyPart::Deviatoric).unwrap()
            + strain_energy(&m, &g, EnergyPart::Volumetric).unwrap();
        assert!((parts - strain_energy(&m, &g, EnergyPart::Full).unwrap()).abs() < 1e-12);
        let mut s = JStats::default();
        s.add_eulerian(0.4, 0.5); // background: not counted
        s.add_eulerian(0.9, 0.5); // J = 2
        s.add_eulerian(0.9, 1.25); // J = 0.8
        assert_eq!((s.min, s.max, s.dev, s.folded), (0.8, 2.0, 1.0, false));
        s.add_eulerian(0.9, -0.1);
        assert!(s.folded);
    }
}
