//! The manufactured solution's source term (formulation §9, `crate::mms`).
use crate::fem::assemble::{DomainError, Point, PointJacobian, Pointwise};
use crate::mms::Manufactured;

/// The manufactured source, `−∫ w·S(x, t)` (f0 only; it does not depend on the state, so its
/// Jacobian is zero).
pub struct MmsSource(pub Manufactured);

impl Pointwise for MmsSource {
    fn residual(&self, p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
        let s = self.0.source(p.x, p.t);
        for (f, s) in f0.iter_mut().zip(s) {
            *f -= s;
        }
        Ok(())
    }
    fn jacobian(&self, _p: &Point, _shift: f64, _j: &mut PointJacobian) -> Result<(), DomainError> {
        Ok(())
    }
}
