//! The phase field's Allen–Cahn relaxation (formulation §3, §5 `R_φ`).
use crate::fem::assemble::pairs;
use crate::fem::assemble::{DomainError, Point, PointJacobian, Pointwise};
use crate::model::layout::eulerian::PHI;
use crate::physics::phasefield;

/// Allen–Cahn relaxation `L ε² ∫ ∇w·∇φ + L ∫ w W'(φ)` (formulation §5, `R_φ`; paper Eq. 21 with
/// its signs and the misplaced ε² fixed).
pub struct PhaseRelaxation {
    pub mobility: f64,
    pub epsilon: f64,
}

impl Pointwise for PhaseRelaxation {
    fn couplings(&self, nc: usize) -> u64 {
        pairs(nc, &[PHI], &[PHI])
    }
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
