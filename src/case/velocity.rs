//! `velocity:`: the prescribed velocity of the transport problem.

use super::*;

/// The prescribed velocity field v(x) that transports φ and ξ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum Velocity {
    /// A uniform velocity, in m/s; each component finite.
    Uniform([f64; 2]),
    /// A rigid rotation, counter-clockwise for `omega` > 0.
    Rotation {
        /// Centre of rotation, in m. Required; finite.
        center: [f64; 2],
        /// Angular velocity, in rad/s (counter-clockwise positive). Required; finite.
        omega: f64,
    },
}

impl Velocity {
    /// The velocity's kind as written in the case file (`uniform`, `rotation`).
    pub fn kind(&self) -> &'static str {
        match self {
            Velocity::Uniform(_) => "uniform",
            Velocity::Rotation { .. } => "rotation",
        }
    }

    /// Checks that all numbers are finite. `key` is `velocity`.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        match *self {
            Velocity::Uniform(v) => check_finite_pt(&format!("{key}.uniform"), v),
            Velocity::Rotation { center, omega } => {
                check_finite_pt(&format!("{key}.rotation.center"), center)?;
                check_finite(&format!("{key}.rotation.omega"), omega)
            }
        }
    }
}
