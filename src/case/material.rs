//! `material:`: the neo-Hookean solid.

use super::*;

/// The solid: compressible neo-Hookean, σ_s = G J^{-5/3} dev B + κ (J − 1) I (formulation §2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Shear modulus G, in Pa. Required; finite and > 0.
    pub shear: f64,
    /// Bulk modulus κ, in Pa. Required; finite and > 0 (rubber-like: κ ≫ G).
    pub bulk: f64,
    /// Reference density ρ_s, in kg/m³. Required; finite and > 0.
    pub density: f64,
}

impl Material {
    /// Checks that the moduli and the density are > 0. `key` is `material`.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        check_positive(&format!("{key}.shear"), self.shear)?;
        check_positive(&format!("{key}.bulk"), self.bulk)?;
        check_positive(&format!("{key}.density"), self.density)
    }
}
