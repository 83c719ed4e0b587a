//! `background:`: the medium that fills Ω outside the solid.

use super::*;

/// Default background density as a fraction of `material.density`.
pub const DEFAULT_BACKGROUND_DENSITY_FRACTION: f64 = 1e-3;

/// Default background viscosity μ_b, in Pa·s.
pub const DEFAULT_BACKGROUND_VISCOSITY: f64 = 1e-3;

fn default_background_viscosity() -> f64 {
    DEFAULT_BACKGROUND_VISCOSITY
}

/// The background medium that fills Ω outside the solid (formulation §4.1): mixture density
/// ρ = H ρ_s / J + (1 − H) ρ_b, mixture stress σ = H σ_s + (1 − H) μ_b (∇v + ∇vᵀ).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Background {
    /// Density ρ_b, in kg/m³. Default (absent or null): 1e-3 × `material.density`; finite and
    /// >= 0. (Resolved while parsing; the serde default 0 is only a placeholder.)
    #[serde(default)]
    pub density: f64,
    /// Newtonian viscosity μ_b, in Pa·s. Default: 1e-3; finite and >= 0. Not both `density`
    /// and `viscosity` may be 0 (the velocity outside the solid would be undetermined).
    #[serde(default = "default_background_viscosity")]
    pub viscosity: f64,
    /// Bulk viscosity λ_b, in Pa·s: the background resists compression with the stress
    /// `(1 − H) λ_b (∇·v) I`, integrated with the one-point rule (as the solid's κ(J − 1), to
    /// avoid locking). A background that compresses freely is squeezed between a solid and a
    /// wall instead of flowing out, and the interface inherits its compressed reference map.
    /// Default 0 (off); finite and >= 0.
    #[serde(default)]
    pub bulk_viscosity: f64,
    /// Interface viscosity μ_i, in Pa·s: the stress `μ_i ω(φ) (∇v + ∇vᵀ)` in the light half of
    /// the diffuse interface, `ω = (1 − H) r(φ)` with `r` rising from 0 at φ = 1e-4 to 1 at
    /// φ = 1e-3 (formulation §4.3). It makes the interface's nodes move with the solid, so the
    /// background's compression (a solid advancing into it) stays below φ = 1e-3, where no stress
    /// reads ξ, instead of reaching the cells that straddle the stress gate. Default 0 (off);
    /// finite and >= 0.
    #[serde(default)]
    pub interface_viscosity: f64,
}

impl Default for Background {
    /// Placeholder density 0 (resolved while parsing from `material.density`), viscosity 1e-3.
    fn default() -> Self {
        Background {
            density: 0.0,
            viscosity: DEFAULT_BACKGROUND_VISCOSITY,
            bulk_viscosity: 0.0,
            interface_viscosity: 0.0,
        }
    }
}

impl Background {
    /// Checks `density` >= 0, `viscosity` >= 0, not both 0. `key` is `background`.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        check_non_negative(&format!("{key}.density"), self.density)?;
        check_non_negative(&format!("{key}.viscosity"), self.viscosity)?;
        check_non_negative(&format!("{key}.bulk_viscosity"), self.bulk_viscosity)?;
        check_non_negative(&format!("{key}.interface_viscosity"), self.interface_viscosity)?;
        if self.density == 0.0 && self.viscosity == 0.0 {
            return Err(CaseError::new(
                key,
                "density 0 and viscosity 0 leave the velocity undetermined outside the solid \
                 (formulation §4.1); give a positive density or viscosity",
            ));
        }
        Ok(())
    }
}
