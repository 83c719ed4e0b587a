//! `background:`: the medium that fills Ω outside the solid.

use super::*;

/// Default background density as a fraction of `material.density`.
pub const DEFAULT_BACKGROUND_DENSITY_FRACTION: f64 = 1e-3;

/// The background viscosity where the solid's cell viscosity cannot be formed, in Pa·s.
pub const DEFAULT_BACKGROUND_VISCOSITY: f64 = 1e-3;

/// Default μ_b as a fraction of the solid's cell viscosity μ* = √(ρ_s G) h (formulation §4.1).
pub const DEFAULT_BACKGROUND_VISCOSITY_FACTOR: f64 = 5e-4;

/// Default μ_i as a fraction of the solid's cell viscosity μ* = √(ρ_s G) h (formulation §4.3).
pub const DEFAULT_INTERFACE_VISCOSITY_FACTOR: f64 = 2e-3;

/// NaN marks an absent viscosity until [`resolve_viscosities`] sets its default.
fn absent() -> f64 {
    f64::NAN
}

/// The solid's cell viscosity `μ* = √(ρ_s G) h`, h the smallest side of the finest cell: the
/// viscosity whose stress at a shear wave's rate over one cell, `c_s / h`, equals G. A
/// background of `c μ*` resists a cell-scale shear wave with the fraction c of its elastic
/// stress, and the solid's own, slower motion with less. `None` without a material.
pub fn cell_viscosity(case: &Case) -> Option<f64> {
    let m = case.material.as_ref()?;
    let mu = (m.density * m.shear).sqrt() * case.min_cell_size();
    (mu.is_finite() && mu > 0.0).then_some(mu)
}

/// For the solid-mechanics problem, sets an absent `background.viscosity` to 5e-4 μ* and an
/// absent `background.interface_viscosity` to 2e-3 μ* ([`cell_viscosity`], three significant
/// digits), or to [`DEFAULT_BACKGROUND_VISCOSITY`] and 0 where μ* cannot be formed (validation
/// then names the material's fault). A manufactured solution models no interface viscosity, so
/// its default there is 0. The transport problem keeps them absent.
pub(super) fn resolve_viscosities(case: &mut Case) {
    if case.material.is_none() {
        return;
    }
    let mu = cell_viscosity(case);
    let mms = case.mms.is_some();
    let bg = &mut case.background;
    if bg.viscosity.is_nan() {
        bg.viscosity = mu.map_or(DEFAULT_BACKGROUND_VISCOSITY, |mu| {
            round_sig(DEFAULT_BACKGROUND_VISCOSITY_FACTOR * mu, 3)
        });
    }
    if bg.interface_viscosity.is_nan() {
        bg.interface_viscosity = match mu {
            Some(mu) if !mms => round_sig(DEFAULT_INTERFACE_VISCOSITY_FACTOR * mu, 3),
            _ => 0.0,
        };
    }
}

/// The background medium that fills Ω outside the solid (formulation §4.1): mixture density
/// ρ = H ρ_s / J + (1 − H) ρ_b, mixture stress σ = H σ_s + (1 − H) μ_b (∇v + ∇vᵀ).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Background {
    /// Density ρ_b, in kg/m³. Default (absent or null): 1e-3 × `material.density`; finite and
    /// >= 0. (Resolved while parsing; the serde default 0 is only a placeholder.)
    #[serde(default)]
    pub density: f64,
    /// Newtonian viscosity μ_b, in Pa·s. Default (absent or null): 5e-4 μ*, where
    /// μ* = √(ρ_s G) h is the solid's cell viscosity on the finest cell's smallest side h
    /// (formulation §4.1); finite and >= 0. Not both `density` and `viscosity` may be 0 (the
    /// velocity outside the solid would be undetermined).
    #[serde(default = "absent")]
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
    /// reads ξ, instead of reaching the cells that straddle the stress gate. Default (absent or
    /// null): 2e-3 μ* (see `viscosity`; 0 with `mms`); 0 turns it off; finite and >= 0.
    #[serde(default = "absent")]
    pub interface_viscosity: f64,
}

/// Field by field, an absent (NaN) viscosity equal to an absent one, so that `==
/// Background::default()` tells a section nothing was given to (the transport problem's).
impl PartialEq for Background {
    fn eq(&self, other: &Self) -> bool {
        let same = |a: f64, b: f64| a == b || (a.is_nan() && b.is_nan());
        same(self.density, other.density)
            && same(self.viscosity, other.viscosity)
            && same(self.bulk_viscosity, other.bulk_viscosity)
            && same(self.interface_viscosity, other.interface_viscosity)
    }
}

impl Default for Background {
    /// Placeholder density 0 (resolved while parsing from `material.density`); the viscosities
    /// absent (NaN until [`resolve_viscosities`]).
    fn default() -> Self {
        Background { density: 0.0, viscosity: absent(), bulk_viscosity: 0.0, interface_viscosity: absent() }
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
