//! `drives:`: material drives on reference-coordinate regions.

use super::*;

/// Default width of a drive's smoothed indicator, in cells of the finest mesh.
pub const DEFAULT_DRIVE_SMOOTHING: f64 = 2.0;

/// Default `drives[i].relaxation_time`: the time a pressure wave takes to cross one cell,
/// `h / c_p` with `c_p = √((κ + 4G/3)/ρ_s)` (so the drive holds the material against any elastic
/// stress the mesh can resolve). Only if the material or mesh cannot be read: min(this ×
/// `time.dt`, [`DRIVE_RELAXATION_T_END_FRACTION`] × `time.t_end`).
pub const DRIVE_RELAXATION_DT_FACTOR: f64 = 10.0;

/// See [`DRIVE_RELAXATION_DT_FACTOR`].
pub const DRIVE_RELAXATION_T_END_FRACTION: f64 = 1e-2;

fn default_drive_smoothing() -> f64 {
    DEFAULT_DRIVE_SMOOTHING
}

/// An axis-aligned rectangle [lower, upper].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// Lower-left corner, in m. Required; finite.
    pub lower: [f64; 2],
    /// Upper-right corner, in m. Required; finite and > `lower` componentwise.
    pub upper: [f64; 2],
}

/// A material drive (formulation §4.6): the penalty force
/// f_drive = −β H(φ) χ_R(ξ) (v − v_drive), β = ρ_s / τ_drive, on the material that started in
/// `region`; it moves with the material because χ_R is evaluated at ξ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drive {
    /// The driven material: a rectangle in reference coordinates, in m. Required; finite,
    /// `upper` > `lower`, and it must overlap a body.
    pub region: Region,
    /// Drive velocity v_drive, in m/s. Required; finite.
    pub velocity: [f64; 2],
    /// Time t_release, in s, after which the drive is off. Optional (null: never released);
    /// finite and > 0.
    #[serde(default)]
    pub release: Option<f64>,
    /// Relaxation time τ_drive, in s (penalty β = ρ_s / τ_drive); should be far shorter than
    /// the scene's time scale. Default (absent or null): one pressure-wave transit of the finest
    /// cell, h / √((κ + 4G/3)/ρ_s); finite and > 0. (Resolved while parsing; the serde default 0 is
    /// only a placeholder.)
    #[serde(default)]
    pub relaxation_time: f64,
    /// Width of the smoothed indicator χ_R, in cells of the finest mesh. Default: 2.0; finite
    /// and > 0.
    #[serde(default = "default_drive_smoothing")]
    pub smoothing: f64,
}

impl Drive {
    /// Checks the region (and that it overlaps a body), the velocity, `release`,
    /// `relaxation_time` and `smoothing`. `key` is e.g. `drives[0]`.
    pub fn validate(&self, key: &str, bodies: &[Body]) -> Result<(), CaseError> {
        let r = &self.region;
        let rk = format!("{key}.region");
        check_finite_pt(&format!("{rk}.lower"), r.lower)?;
        check_finite_pt(&format!("{rk}.upper"), r.upper)?;
        check_above(&format!("{rk}.upper"), r.upper, &format!("{rk}.lower"), r.lower)?;
        if !bodies.iter().any(|b| b.overlaps_box(r.lower, r.upper)) {
            return Err(CaseError::new(
                rk,
                format!(
                    "the rectangle from {} to {} (reference coordinates) does not overlap any \
                     body; the drive would act on nothing",
                    fmt_pt(r.lower),
                    fmt_pt(r.upper)
                ),
            ));
        }
        check_finite_pt(&format!("{key}.velocity"), self.velocity)?;
        if let Some(t) = self.release {
            check_positive(&format!("{key}.release"), t)?;
        }
        check_positive(&format!("{key}.relaxation_time"), self.relaxation_time)?;
        check_positive(&format!("{key}.smoothing"), self.smoothing)
    }
}
