//! `domain:`: the fixed Eulerian box Ω.

use super::*;

/// The fixed box Ω = [lower, upper], meshed once and never moved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Lower-left corner of the box, in m. Required; finite.
    pub lower: [f64; 2],
    /// Upper-right corner of the box, in m. Required; finite and > `lower` componentwise.
    pub upper: [f64; 2],
}

impl Domain {
    /// Checks `upper > lower` componentwise. `key` is `domain`.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        check_finite_pt(&format!("{key}.lower"), self.lower)?;
        check_finite_pt(&format!("{key}.upper"), self.upper)?;
        check_above(&format!("{key}.upper"), self.upper, &format!("{key}.lower"), self.lower)
    }

    /// Box size `upper - lower`, in m.
    pub fn size(&self) -> [f64; 2] {
        [self.upper[0] - self.lower[0], self.upper[1] - self.lower[1]]
    }
}
