//! `points:`: material points to track.

use super::*;

/// A material point whose position and fields are reported over time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Point {
    /// Name in reports. Required; non-empty, letters, digits and `_` only, unique.
    pub name: String,
    /// Reference coordinates (where the material starts), in m. Required; finite, inside a
    /// body (signed distance < 0) and inside the domain.
    pub at: [f64; 2],
}

impl Point {
    /// Checks the name's characters and that `at` lies inside a body and the domain. `key` is
    /// e.g. `points[0]`. (Uniqueness of names is checked by [`Case::validate`].)
    pub fn validate(&self, key: &str, bodies: &[Body], domain: &Domain) -> Result<(), CaseError> {
        if self.name.is_empty() || !self.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(CaseError::new(
                format!("{key}.name"),
                format!(
                    "{:?} is not allowed; must be a non-empty name of letters, digits and _ \
                     ([A-Za-z0-9_]+)",
                    self.name
                ),
            ));
        }
        let k = format!("{key}.at");
        check_finite_pt(&k, self.at)?;
        let d = bodies.iter().map(|b| b.signed_distance(self.at)).fold(f64::INFINITY, f64::min);
        if d >= 0.0 || d.is_nan() {
            return Err(CaseError::new(
                k,
                format!(
                    "{} is not allowed; must lie inside a body (its signed distance to the \
                     solid is {} m, must be < 0)",
                    fmt_pt(self.at),
                    fmt_num(round_sig(d, 6))
                ),
            ));
        }
        if (0..2).any(|i| self.at[i] < domain.lower[i] || self.at[i] > domain.upper[i]) {
            return Err(CaseError::new(
                k,
                format!(
                    "{} is not allowed; must lie inside the domain {} .. {} (the point is \
                     inside a body, but in its part outside the domain)",
                    fmt_pt(self.at),
                    fmt_pt(domain.lower),
                    fmt_pt(domain.upper)
                ),
            ));
        }
        Ok(())
    }
}
