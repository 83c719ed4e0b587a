//! `phase_field:`: interface width, the smooth Heaviside and the Allen–Cahn relaxation (ε).

use super::*;
use serde::de::{self, Deserializer, Visitor};

/// Default interface width in cells of the finest mesh.
pub const DEFAULT_WIDTH_CELLS: f64 = 1.0;

/// The narrowest initial interface accepted, in finest cells (the larger side): below it the
/// profile is a step between nodes ([`Case::check_interface_resolved`]).
pub const MIN_WIDTH_CELLS: f64 = 0.5;

/// Default centre `a` of the smooth Heaviside.
pub const DEFAULT_HEAVISIDE_CENTER: f64 = 0.5;

/// Default slope width `h` of the smooth Heaviside.
pub const DEFAULT_HEAVISIDE_WIDTH: f64 = 0.1;

/// Default `phase_field.solid_threshold` (H_tol).
pub const DEFAULT_SOLID_THRESHOLD: f64 = 1e-3;

/// Default Allen–Cahn mobility L, in 1/s.
pub const DEFAULT_MOBILITY: f64 = 1.0;

fn default_heaviside_center() -> f64 {
    DEFAULT_HEAVISIDE_CENTER
}

fn default_heaviside_width() -> f64 {
    DEFAULT_HEAVISIDE_WIDTH
}

fn default_solid_threshold() -> f64 {
    DEFAULT_SOLID_THRESHOLD
}

fn default_mobility() -> f64 {
    DEFAULT_MOBILITY
}

/// Phase-field parameters. Exactly one of `width` and `width_cells` is set after parsing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseField {
    /// Initial interface width w, in m. Optional; finite and at least [`MIN_WIDTH_CELLS`] of
    /// the finest cell's larger side. Give exactly one of `width` and `width_cells`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Initial interface width w, in cells of the finest mesh (w = width_cells × smallest cell
    /// size). Default: 1.0 when `width` is not given; finite, and w at least
    /// [`MIN_WIDTH_CELLS`] of the finest cell's larger side.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width_cells: Option<f64>,
    /// The smooth Heaviside H(φ) that weights the solid (formulation §3). Optional
    /// sub-section; every key has a default.
    #[serde(default)]
    pub heaviside: Heaviside,
    /// Allen–Cahn relaxation of φ (the right-hand side of formulation §3/§5). Optional;
    /// absent or null: off (φ is only transported); `{}`: on with every default. Allowed for
    /// both problems.
    #[serde(default)]
    pub relaxation: Option<Relaxation>,
    /// H_tol (dimensionless): the solid stress is evaluated only where H(φ) > H_tol
    /// (formulation §2, §4.3). Default: 1e-3; in (0, 0.5).
    #[serde(default = "default_solid_threshold")]
    pub solid_threshold: f64,
}

impl Default for PhaseField {
    fn default() -> Self {
        PhaseField {
            width: None,
            width_cells: Some(DEFAULT_WIDTH_CELLS),
            heaviside: Heaviside::default(),
            relaxation: None,
            solid_threshold: DEFAULT_SOLID_THRESHOLD,
        }
    }
}

impl PhaseField {
    /// Checks that exactly one of `width`, `width_cells` is given and positive.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        match (self.width, self.width_cells) {
            (Some(_), Some(_)) => Err(CaseError::new(
                key,
                "both `width` and `width_cells` are given; give exactly one (width in m, or \
                 width_cells in cells of the finest mesh)",
            )),
            (None, None) => {
                Err(CaseError::new(key, "neither `width` nor `width_cells` is given; give exactly one"))
            }
            (Some(w), None) => check_positive(&format!("{key}.width"), w),
            (None, Some(c)) => check_positive(&format!("{key}.width_cells"), c),
        }?;
        self.heaviside.validate(&format!("{key}.heaviside"))?;
        if let Some(r) = &self.relaxation {
            r.validate(&format!("{key}.relaxation"))?;
        }
        check_open_interval(&format!("{key}.solid_threshold"), self.solid_threshold, 0.0, 0.5)
    }
}

/// Which form of the smooth Heaviside to use (formulation §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HeavisideKind {
    /// `rescaled`: Ĥ = (H(φ) − H(0)) / (H(1) − H(0)), exactly 0 and 1 at the pure phases.
    #[default]
    Rescaled,
    /// `raw`: the paper's H(φ) = ½[tanh((φ − a)/h) + 1] (Eq. 13); H(0) > 0.
    Raw,
}

/// The smooth Heaviside H(φ) = ½[tanh((φ − a)/h) + 1], raw or rescaled (formulation §3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Heaviside {
    /// Centre a (dimensionless, a value of φ). Default: 0.5; in (0, 1).
    #[serde(default = "default_heaviside_center")]
    pub center: f64,
    /// Slope width h (dimensionless, in units of φ). Default: 0.1; finite and > 0.
    #[serde(default = "default_heaviside_width")]
    pub width: f64,
    /// `rescaled` (default; exactly 0 and 1 at φ = 0 and φ = 1) or `raw` (the paper's form).
    #[serde(default)]
    pub kind: HeavisideKind,
}

impl Default for Heaviside {
    fn default() -> Self {
        Heaviside {
            center: DEFAULT_HEAVISIDE_CENTER,
            width: DEFAULT_HEAVISIDE_WIDTH,
            kind: HeavisideKind::Rescaled,
        }
    }
}

impl Heaviside {
    /// Checks `center` in (0, 1) and `width` > 0. `key` is `phase_field.heaviside`.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        check_open_interval(&format!("{key}.center"), self.center, 0.0, 1.0)?;
        check_positive(&format!("{key}.width"), self.width)
    }
}

/// The Allen–Cahn interface parameter ε: a length, or `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Epsilon {
    /// `auto`: ε = the initial interface width w ([`Case::interface_width`]), for which the
    /// initial profile φ₀ = ½[1 − tanh(d/(√2 w))] is the equilibrium of ε² φ'' = W'(φ).
    #[default]
    Auto,
    /// ε in m; finite and > 0 (the paper uses 1e-4).
    Value(f64),
}

impl Serialize for Epsilon {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match *self {
            Epsilon::Auto => serializer.serialize_str("auto"),
            Epsilon::Value(v) => serializer.serialize_f64(v),
        }
    }
}

impl<'de> Deserialize<'de> for Epsilon {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Epsilon;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a length in m (> 0) or `auto`")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Epsilon, E> {
                Ok(Epsilon::Value(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Epsilon, E> {
                Ok(Epsilon::Value(v as f64))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Epsilon, E> {
                Ok(Epsilon::Value(v))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Epsilon, E> {
                if v == "auto" {
                    Ok(Epsilon::Auto)
                } else {
                    Err(E::custom(format!("`{v}` is not allowed; give a length in m (> 0) or `auto`")))
                }
            }
        }
        deserializer.deserialize_any(V)
    }
}

/// Allen–Cahn relaxation of the phase field: `L ε² ∫ ∇w·∇φ + L ∫ w W'(φ)` in R_φ
/// (formulation §5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Relaxation {
    /// Mobility L, in 1/s. Default: 1.0; finite and > 0.
    #[serde(default = "default_mobility")]
    pub mobility: f64,
    /// Interface parameter ε, in m: a number (finite, > 0) or `auto` (= the initial interface
    /// width w). Default: `auto`. See [`Case::epsilon`] for the resolved value.
    #[serde(default)]
    pub epsilon: Epsilon,
}

impl Default for Relaxation {
    fn default() -> Self {
        Relaxation { mobility: DEFAULT_MOBILITY, epsilon: Epsilon::Auto }
    }
}

impl Relaxation {
    /// Checks `mobility` > 0 and `epsilon` > 0. `key` is `phase_field.relaxation`.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        check_positive(&format!("{key}.mobility"), self.mobility)?;
        if let Epsilon::Value(e) = self.epsilon {
            let k = format!("{key}.epsilon");
            check_finite(&k, e)?;
            if e <= 0.0 {
                return Err(CaseError::new(
                    k,
                    format!("{} is not allowed; must be > 0 (a length in m) or `auto`", fmt_num(e)),
                ));
            }
        }
        Ok(())
    }
}
