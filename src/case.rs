//! The typed case file of rmt-petsc.
//!
//! A case is a YAML file in SI units. This module reads it, applies `--set key.path=value`
//! overrides, deserialises it into [`Case`] (one struct per section), fills the defaults and
//! validates ranges and cross-checks. Every error is a [`CaseError`] that names the key path
//! (`time.dt`, `bodies[1].disc.radius`, ...), the offending value and what is allowed.
//!
//! A case describes one of two problems (formulation §1–§5):
//!
//! - the **transport problem**: a prescribed `velocity:` carries φ and ξ;
//! - the **solid-mechanics problem**: no `velocity:`, a `material:` section instead; the
//!   sections `background`, `gravity`, `drives`, `points` and `solver` belong to it only.
//!
//! Exactly one of `velocity` and `material` must be given.
//!
//! Pipeline of [`parse`] / [`load`]:
//!
//! 1. YAML text → `serde_yaml::Value` (syntax errors carry the file name, line and column);
//! 2. YAML tags used for enums (`!disc {..}`) are rewritten to the map form (`disc: {..}`);
//! 3. `--set` overrides are applied to the value tree ([`apply_set`]);
//! 4. the tree is checked for non-string keys and non-finite numbers (rejected everywhere),
//!    and for the problem's sections (`velocity` and `material` both given; a section of the
//!    solid-mechanics problem in a transport case);
//! 5. defaults that depend on other values (`name`, `output.dir`, `output.interval`,
//!    `time.dt_min`, `phase_field.width_cells`, `background.density`,
//!    `drives[i].relaxation_time`) and the sections of the solid-mechanics problem that are
//!    absent (`background`, `gravity`, `drives`, `points`, `solver`) are filled in the tree;
//! 6. the tree is deserialised through `serde_path_to_error` (static defaults come from
//!    `#[serde(default = ...)]`; unknown keys get a "did you mean" suggestion);
//! 7. [`Case::validate`] checks ranges and cross-checks.
//!
//! Extending: add a section struct with `#[serde(deny_unknown_fields)]` and `///` docs on every
//! field, add it to [`Case`] (and to [`SECTIONS`] to fix its place in the canonical order, and
//! to `impl Serialize for Case`, which writes the sections in that order and leaves out those of
//! the other problem), give it a `validate(&self, key, ...)` method and call that from
//! [`Case::validate`]. A section of the solid-mechanics problem only also goes into
//! [`MECHANICS_ONLY`]. Non-finite numbers and unknown keys are handled generically and need no
//! new code; a default that depends on other values is filled in `fill_dependent_defaults`.

use crate::physics::phasefield;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::ser::{SerializeMap, Serializer};
use serde::{Deserialize, Serialize};
use serde_yaml::{Mapping, Value};
use std::fmt;
use std::path::{Path, PathBuf};

// ------------------------------------------------------------------------------------------------
// Limits and defaults
// ------------------------------------------------------------------------------------------------

/// Largest number of cells per direction before refinement.
pub const MAX_CELLS: u32 = 4096;
/// Largest number of uniform refinement levels.
pub const MAX_REFINE: u32 = 6;
/// Default interface width in cells of the finest mesh.
pub const DEFAULT_WIDTH_CELLS: f64 = 1.0;
/// Default `time.dt_min` as a fraction of `time.t_end`: a run whose steps are cut to 1e-7 of its
/// length has stalled (it would need ten million steps), so it stops there with a reason.
pub const DEFAULT_DT_MIN_FRACTION: f64 = 1e-7;
/// Default `output.interval` as a fraction of `time.t_end`.
pub const DEFAULT_OUTPUT_FRACTION: f64 = 0.1;
/// Default relative and absolute tolerance of the step adaptor.
pub const DEFAULT_TOL: f64 = 1e-4;
/// Default `time.max_steps`.
pub const DEFAULT_MAX_STEPS: u64 = 1_000_000;
/// Default centre `a` of the smooth Heaviside.
pub const DEFAULT_HEAVISIDE_CENTER: f64 = 0.5;
/// Default slope width `h` of the smooth Heaviside.
pub const DEFAULT_HEAVISIDE_WIDTH: f64 = 0.1;
/// Default `phase_field.solid_threshold` (H_tol).
pub const DEFAULT_SOLID_THRESHOLD: f64 = 1e-3;
/// Default Allen–Cahn mobility L, in 1/s.
pub const DEFAULT_MOBILITY: f64 = 1.0;
/// Default background density as a fraction of `material.density`.
pub const DEFAULT_BACKGROUND_DENSITY_FRACTION: f64 = 1e-3;
/// Default background viscosity μ_b, in Pa·s.
pub const DEFAULT_BACKGROUND_VISCOSITY: f64 = 1e-3;
/// Default width of a drive's smoothed indicator, in cells of the finest mesh.
pub const DEFAULT_DRIVE_SMOOTHING: f64 = 2.0;
/// Default `drives[i].relaxation_time`: the time a pressure wave takes to cross one cell,
/// `h / c_p` with `c_p = √((κ + 4G/3)/ρ_s)` (so the drive holds the material against any elastic
/// stress the mesh can resolve). Only if the material or mesh cannot be read: min(this ×
/// `time.dt`, [`DRIVE_RELAXATION_T_END_FRACTION`] × `time.t_end`).
pub const DRIVE_RELAXATION_DT_FACTOR: f64 = 10.0;
/// See [`DRIVE_RELAXATION_DT_FACTOR`].
pub const DRIVE_RELAXATION_T_END_FRACTION: f64 = 1e-2;
/// Default `solver.background_map_diffusion`.
pub const DEFAULT_BACKGROUND_MAP_DIFFUSION: f64 = 1.0;

/// The top-level sections in their canonical order (errors are reported in this order).
pub const SECTIONS: &[&str] = &[
    "name",
    "domain",
    "mesh",
    "bodies",
    "phase_field",
    "stabilization",
    "velocity",
    "material",
    "background",
    "gravity",
    "contact",
    "time",
    "drives",
    "points",
    "solver",
    "mms",
    "output",
    "petsc",
];

/// The top-level sections that belong to the solid-mechanics problem only (besides `material`,
/// which selects it): not allowed in a transport case.
pub const MECHANICS_ONLY: &[&str] =
    &["background", "gravity", "contact", "drives", "points", "solver", "mms"];

fn default_true() -> bool {
    true
}
fn default_tol() -> f64 {
    DEFAULT_TOL
}
fn default_max_steps() -> u64 {
    DEFAULT_MAX_STEPS
}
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
fn default_background_viscosity() -> f64 {
    DEFAULT_BACKGROUND_VISCOSITY
}
fn default_drive_smoothing() -> f64 {
    DEFAULT_DRIVE_SMOOTHING
}
fn default_background_map_diffusion() -> f64 {
    DEFAULT_BACKGROUND_MAP_DIFFUSION
}

// ------------------------------------------------------------------------------------------------
// Error
// ------------------------------------------------------------------------------------------------

/// An error in a case file: the key path it concerns and a message saying what is wrong and
/// what is allowed. `key` is empty for file-level errors (unreadable file, malformed YAML);
/// the message then names the file (and line/column).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CaseError {
    /// Dotted key path, list entries as `[i]` (e.g. `bodies[1].disc.radius`); may be empty.
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl CaseError {
    /// An error about the key `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        CaseError { key: key.into(), message: message.into() }
    }

    /// A file-level error (no key).
    pub fn file(message: impl Into<String>) -> Self {
        CaseError::new("", message)
    }
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            f.write_str(&self.message)
        } else {
            write!(f, "{}: {}", self.key, self.message)
        }
    }
}

impl std::error::Error for CaseError {}

// ------------------------------------------------------------------------------------------------
// Schema
// ------------------------------------------------------------------------------------------------

/// A complete, resolved case: every default filled in.
///
/// Either the transport problem (`velocity` is `Some`, `material` is `None`, and the sections
/// of the solid-mechanics problem keep their defaults: `background` and `solver` default,
/// `gravity` `None`, `drives` and `points` empty) or the solid-mechanics problem (`velocity`
/// `None`, `material` `Some`). Serialised ([`Case::to_yaml`], [`Case::to_json`]) in the order
/// of [`SECTIONS`], without the sections of the other problem.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Case name, used in output paths and reports. Optional; default: the file stem of the
    /// case file. Must be non-empty.
    #[serde(default)]
    pub name: String,
    /// The fixed Eulerian box Ω. Required.
    pub domain: Domain,
    /// The mesh of the box. Required.
    pub mesh: Mesh,
    /// The solid, as a union of shapes in the initial (= reference) configuration. Required,
    /// non-empty.
    pub bodies: Vec<Body>,
    /// Phase-field parameters. Optional section; every key has a default.
    #[serde(default)]
    pub phase_field: PhaseField,
    /// Stabilization of the φ and ξ transport equations (formulation §6), both problems:
    /// `supg` or `none` (plain Galerkin). Default: `supg` for the transport problem, `none` for
    /// the solid-mechanics problem. Optional.
    #[serde(default)]
    pub stabilization: Stabilization,
    /// The prescribed velocity field: given for the transport problem, absent (or null) for
    /// the solid-mechanics problem. Exactly one of `velocity` and `material` must be given.
    #[serde(default)]
    pub velocity: Option<Velocity>,
    /// The solid's material: given for the solid-mechanics problem, absent for the transport
    /// problem. Exactly one of `velocity` and `material` must be given.
    #[serde(default)]
    pub material: Option<Material>,
    /// The background medium outside the solid (formulation §4.1). Solid-mechanics problem
    /// only; optional section, every key has a default. Left at its default (and not written)
    /// for the transport problem.
    #[serde(default)]
    pub background: Background,
    /// Gravity b, in m/s², each component finite. Solid-mechanics problem only; optional;
    /// absent or null: no gravity (the effect is off).
    #[serde(default)]
    pub gravity: Option<[f64; 2]>,
    /// Solid–wall contact: the walls repel the solid's material within a short range
    /// (`src/physics/contact.rs`). Solid-mechanics problem only; optional; absent or null: off
    /// (a solid may then press into the last cell above a wall, where the diffuse interface is
    /// crushed and creates energy).
    #[serde(default)]
    pub contact: Option<Contact>,
    /// Time integration. Required (`t_end` and `dt` have no default).
    pub time: Time,
    /// Material drives (formulation §4.6). Solid-mechanics problem only; optional; default:
    /// none.
    #[serde(default)]
    pub drives: Vec<Drive>,
    /// Material points to track. Solid-mechanics problem only; optional; default: none.
    #[serde(default)]
    pub points: Vec<Point>,
    /// Discretisation choices of the solid-mechanics problem. Solid-mechanics problem only;
    /// optional section, every key has a default. Left at its default (and not written) for the
    /// transport problem.
    #[serde(default)]
    pub solver: Solver,
    /// Method of manufactured solutions (verification, issue 4): an exact solution, its source
    /// terms and error norms. Solid-mechanics problem only; optional; absent or null: off.
    #[serde(default)]
    pub mms: Option<Mms>,
    /// Output. Optional section; every key has a default.
    #[serde(default)]
    pub output: Output,
    /// PETSc options passed to the solver, in order. Optional; default: none.
    #[serde(default)]
    pub petsc: PetscOptions,
}

impl Serialize for Case {
    /// The sections in the order of [`SECTIONS`]; `velocity` only when given; `material`,
    /// `background`, `gravity`, `drives`, `points` and `solver` only for the solid-mechanics
    /// problem (or when they differ from their defaults, so that nothing is hidden).
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mech = self.material.is_some();
        let mut map = serializer.serialize_map(None)?;
        map.serialize_entry("name", &self.name)?;
        map.serialize_entry("domain", &self.domain)?;
        map.serialize_entry("mesh", &self.mesh)?;
        map.serialize_entry("bodies", &self.bodies)?;
        map.serialize_entry("phase_field", &self.phase_field)?;
        map.serialize_entry("stabilization", &self.stabilization)?;
        if let Some(v) = &self.velocity {
            map.serialize_entry("velocity", v)?;
        }
        if let Some(m) = &self.material {
            map.serialize_entry("material", m)?;
        }
        if mech || self.background != Background::default() {
            map.serialize_entry("background", &self.background)?;
        }
        if mech || self.gravity.is_some() {
            map.serialize_entry("gravity", &self.gravity)?;
        }
        if let Some(c) = &self.contact {
            map.serialize_entry("contact", c)?;
        }
        map.serialize_entry("time", &self.time)?;
        if mech || !self.drives.is_empty() {
            map.serialize_entry("drives", &self.drives)?;
        }
        if mech || !self.points.is_empty() {
            map.serialize_entry("points", &self.points)?;
        }
        if mech || self.solver != Solver::default() {
            map.serialize_entry("solver", &self.solver)?;
        }
        if let Some(m) = &self.mms {
            map.serialize_entry("mms", m)?;
        }
        map.serialize_entry("output", &self.output)?;
        map.serialize_entry("petsc", &self.petsc)?;
        map.end()
    }
}

/// The fixed box Ω = [lower, upper], meshed once and never moved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Lower-left corner of the box, in m. Required; finite.
    pub lower: [f64; 2],
    /// Upper-right corner of the box, in m. Required; finite and > `lower` componentwise.
    pub upper: [f64; 2],
}

/// Element shape of the mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Element {
    /// Quadrilaterals (Q1).
    #[default]
    Quad,
    /// Triangles (P1). Accepted by the schema, rejected by [`Case::validate`] for now.
    Tri,
}

/// The structured mesh of the box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mesh {
    /// Number of cells per direction before refinement (dimensionless). Required; each in
    /// 1..=4096.
    pub cells: [u32; 2],
    /// Element shape: `quad` or `tri`. Default: `quad`. Only `quad` is available for now.
    #[serde(default)]
    pub element: Element,
    /// Number of uniform refinement levels (each halves the cell size). Default: 0; 0..=6.
    #[serde(default)]
    pub refine: u32,
}

/// One shape of the solid's initial configuration (the solid is the union of all bodies).
/// A body may extend past the domain (a bar clamped by the wall), but not lie entirely outside.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum Body {
    /// A disc.
    Disc {
        /// Centre of the disc, in m. Required; finite.
        center: [f64; 2],
        /// Radius of the disc, in m. Required; finite and > 0.
        radius: f64,
    },
    /// An axis-aligned rectangle.
    Rectangle {
        /// Lower-left corner, in m. Required; finite.
        lower: [f64; 2],
        /// Upper-right corner, in m. Required; finite and > `lower` componentwise.
        upper: [f64; 2],
    },
}

/// Phase-field parameters. Exactly one of `width` and `width_cells` is set after parsing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseField {
    /// Initial interface width w, in m. Optional; finite and > 0. Give exactly one of `width`
    /// and `width_cells`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Initial interface width w, in cells of the finest mesh (w = width_cells × smallest cell
    /// size). Default: 1.0 when `width` is not given; finite and > 0.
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

impl From<HeavisideKind> for phasefield::HeavisideKind {
    fn from(k: HeavisideKind) -> Self {
        match k {
            HeavisideKind::Rescaled => phasefield::HeavisideKind::Rescaled,
            HeavisideKind::Raw => phasefield::HeavisideKind::Raw,
        }
    }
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
    /// The Heaviside as the phase-field kernels see it.
    pub fn to_physics(&self) -> phasefield::Heaviside {
        phasefield::Heaviside::new(self.center, self.width, self.kind.into())
    }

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
}

impl Default for Background {
    /// Placeholder density 0 (resolved while parsing from `material.density`), viscosity 1e-3.
    fn default() -> Self {
        Background { density: 0.0, viscosity: DEFAULT_BACKGROUND_VISCOSITY, bulk_viscosity: 0.0 }
    }
}

impl Background {
    /// Checks `density` >= 0, `viscosity` >= 0, not both 0. `key` is `background`.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        check_non_negative(&format!("{key}.density"), self.density)?;
        check_non_negative(&format!("{key}.viscosity"), self.viscosity)?;
        check_non_negative(&format!("{key}.bulk_viscosity"), self.bulk_viscosity)?;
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

/// Volumetric integration of the κ (J − 1) term (formulation §4.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Volumetric {
    /// `reduced`: one-point quadrature per cell for the volumetric part (against locking).
    #[default]
    Reduced,
    /// `full`: the full quadrature for the whole stress.
    Full,
}

/// How the mixture density enters the momentum equation (formulation §4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DensityMode {
    /// `pointwise`: ρ = H ρ_s / J + (1 − H) ρ_b at each quadrature point.
    #[default]
    Pointwise,
    /// `field`: ρ is a nodal field, the L2 projection of the above (paper Eq. 22).
    Field,
}

/// How ξ is kept well defined in the background (formulation §4.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BackgroundMap {
    /// `diffuse`: transport plus a diffusive extension weighted by (1 − H). Experimental: in a
    /// stiff solid (κ = 2e8 Pa) the diffusion reaches into the interface and destabilises it.
    Diffuse,
    /// `transport`: pure transport everywhere (the paper's scheme). The background's ξ may fold;
    /// the solid stress is not evaluated there (`phase_field.solid_threshold`), so it does no harm.
    #[default]
    Transport,
}

/// Stabilization of the φ and ξ transport equations (formulation §6; `src/stabilization.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Stabilization {
    /// `supg` (default of the transport problem): test functions `w + τ v·∇w` on the strong
    /// transport residuals, `τ = ((2/t_end)² + (2|v|/h)² + (4 L ε²/h²)²)^{-1/2}`. Transport has
    /// no physical diffusion, so plain Galerkin rings with a sharp profile (a 1-cell disc carried
    /// once around: φ ∈ [−0.343, 1.071] without, [−0.023, 1.028] with); SUPG vanishes at rest
    /// and fades where the Allen–Cahn diffusion dominates.
    #[default]
    Supg,
    /// `none` (default of the solid-mechanics problem): plain Galerkin, the paper's scheme. In
    /// the measured solid scenes φ stayed within [−0.05, 1.05] without SUPG, and the solid mass
    /// drifted less (disc 1.6e-3 vs 2.5e-3; a disc carried at 1 m/s 4e-3 vs 2e-2).
    None,
}

/// Which solver runs a solid-mechanics case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// `eulerian`: phase field + reference map on the fixed box (the method of this code).
    #[default]
    Eulerian,
    /// `lagrangian`: total-Lagrangian reference solver on a mesh of the (single) body in its
    /// reference configuration, same kernels, drives, gravity and time integrator
    /// (`src/lagrangian/`); for comparisons. No contact with the walls.
    Lagrangian,
}

/// A wall of the box, for [`Contact::walls`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Wall {
    /// `x = domain.lower[0]`.
    Left,
    /// `x = domain.upper[0]`.
    Right,
    /// `y = domain.lower[1]`.
    Bottom,
    /// `y = domain.upper[1]`.
    Top,
}

fn all_walls() -> Vec<Wall> {
    vec![Wall::Left, Wall::Right, Wall::Bottom, Wall::Top]
}

/// Solid–wall contact: a body force `(H ρ_s / J) k (d_c − d)₊ n` on the solid's mass within the
/// distance `d_c` of each listed wall (`d` the distance from the wall, `n` its inward normal).
/// It derives from the potential `½ k (d_c − d)₊²` per unit mass, which the diagnostics count
/// as `contact_energy`. A material point arriving at speed v stops `v / √k` inside the range; a
/// body of mass M per unit depth arriving over a contact width b stops at a depth of about
/// `(3 M v² / (ρ_s k b))^{1/3}` (the high ball of tests/cases: 0.035 m estimated, 0.034 m
/// measured), which should stay well inside `d_c`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    /// Range d_c of the repulsion, in m. Required; > 0 and less than half the box in each
    /// direction normal to a listed wall. About 2 interface widths keeps the diffuse interface
    /// off the last cell.
    pub distance: f64,
    /// Stiffness k, in 1/s² (an acceleration per metre of penetration). Required; > 0.
    pub stiffness: f64,
    /// The walls that repel: any of `left`, `right`, `bottom`, `top`, each at most once.
    /// Optional; default: all four.
    #[serde(default = "all_walls")]
    pub walls: Vec<Wall>,
}

impl Contact {
    /// Checks `distance` > 0 and below half the box normal to each wall, `stiffness` > 0,
    /// `walls` non-empty without repeats, and that no body starts inside a listed wall's range
    /// (it would be pushed from the first step). `key` is `contact`.
    pub fn validate(&self, key: &str, domain: &Domain, bodies: &[Body]) -> Result<(), CaseError> {
        check_positive(&format!("{key}.distance"), self.distance)?;
        check_positive(&format!("{key}.stiffness"), self.stiffness)?;
        if self.walls.is_empty() {
            return Err(CaseError::new(
                format!("{key}.walls"),
                "an empty list is not allowed; give at least one of left, right, bottom, top, or \
                 leave `walls` out for all four",
            ));
        }
        for (i, w) in self.walls.iter().enumerate() {
            if self.walls[..i].contains(w) {
                return Err(CaseError::new(
                    format!("{key}.walls[{i}]"),
                    format!("{} is not allowed; it is listed twice; each wall at most once", wall_name(*w)),
                ));
            }
            let d = match w {
                Wall::Left | Wall::Right => 0,
                Wall::Bottom | Wall::Top => 1,
            };
            let half = 0.5 * (domain.upper[d] - domain.lower[d]);
            if self.distance >= half {
                return Err(CaseError::new(
                    format!("{key}.distance"),
                    format!(
                        "{} is not allowed; the {} wall's range must stay below half the box, {}",
                        fmt_num(self.distance),
                        wall_name(*w),
                        fmt_num(half)
                    ),
                ));
            }
            for (b, body) in bodies.iter().enumerate() {
                let (lo, hi) = body.bounding_box();
                let gap = match w {
                    Wall::Left => lo[0] - domain.lower[0],
                    Wall::Right => domain.upper[0] - hi[0],
                    Wall::Bottom => lo[1] - domain.lower[1],
                    Wall::Top => domain.upper[1] - hi[1],
                };
                // a body that ends exactly where the range begins is allowed (round-off aside)
                if gap < self.distance * (1.0 - 1e-9) {
                    let (wall, d) = (wall_name(*w), fmt_num(self.distance));
                    let why = if gap <= 0.0 {
                        format!("{d} is not allowed; bodies[{b}] reaches the {wall} wall, so the repulsion would push it from the first step; leave the {wall} wall out of `{key}.walls`")
                    } else {
                        let g = fmt_num(gap);
                        format!("{d} is not allowed; bodies[{b}] starts {g} from the {wall} wall, inside its range, and would be pushed from the first step; list only the walls the solid will meet in `{key}.walls`, or give a range below {g}")
                    };
                    return Err(CaseError::new(format!("{key}.distance"), why));
                }
            }
        }
        Ok(())
    }

    /// The repulsion this section asks for, in the box `domain`.
    pub fn repulsion(&self, domain: &Domain) -> crate::physics::contact::WallRepulsion {
        use crate::physics::contact::Wall as W;
        crate::physics::contact::WallRepulsion {
            lower: domain.lower,
            upper: domain.upper,
            distance: self.distance,
            stiffness: self.stiffness,
            walls: self
                .walls
                .iter()
                .map(|w| match w {
                    Wall::Left => W::Left,
                    Wall::Right => W::Right,
                    Wall::Bottom => W::Bottom,
                    Wall::Top => W::Top,
                })
                .collect(),
        }
    }
}

fn wall_name(w: Wall) -> &'static str {
    match w {
        Wall::Left => "left",
        Wall::Right => "right",
        Wall::Bottom => "bottom",
        Wall::Top => "top",
    }
}

/// Discretisation choices of the solid-mechanics problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    /// `reduced` (default) or `full` integration of κ (J − 1) (formulation §4.5).
    #[serde(default)]
    pub volumetric: Volumetric,
    /// Whether inertia includes the convective term H (∇v) v (formulation §5). Default: true.
    #[serde(default = "default_true")]
    pub convection: bool,
    /// Mixture density `pointwise` (default) or as the L2-projected `field` ρ (paper Eq. 22).
    #[serde(default)]
    pub density: DensityMode,
    /// How ξ is kept well defined in the background: `transport` (default) or `diffuse`
    /// (experimental) (formulation §4.3).
    #[serde(default)]
    pub background_map: BackgroundMap,
    /// Dimensionless coefficient c of the background ξ diffusion D = c h |v| (used with
    /// `background_map: diffuse`; 0 turns the diffusion off). Default: 1.0; finite and >= 0.
    #[serde(default = "default_background_map_diffusion")]
    pub background_map_diffusion: f64,
    /// `eulerian` (default) or `lagrangian` (the total-Lagrangian reference solver; its default
    /// `output.dir` is `out/<name>-lagrangian`).
    #[serde(default)]
    pub method: Method,
    /// φ and ξ on the no-slip walls: `galerkin` (default) or `exact`. See [`WallValues`].
    #[serde(default)]
    pub wall_values: WallValues,
}

/// φ and ξ at the nodes of the no-slip walls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WallValues {
    /// `galerkin` (default, the paper's scheme): the wall nodes keep their Galerkin transport
    /// equations. Their consistent mass couples them to the moving neighbours, so an interface
    /// that passes along the wall leaves an under- or overshoot there that no velocity can carry
    /// away (the high ball with a 0.094 m contact range: φ = −0.086 on the wall after the
    /// bounce; with 0.125 m, −0.018).
    #[default]
    Galerkin,
    /// `exact`: where `v = 0` the characteristics of φ_t + v·∇φ = 0 and ξ_t + (∇ξ) v = 0 stand
    /// still, so the exact solution on the wall is φ = φ₀, ξ = x; these are imposed as Dirichlet
    /// values (a characteristic boundary: nothing flows in or out). Measured on the same ball:
    /// φ ≥ −0.028 instead of −0.086.
    Exact,
}

impl Default for Solver {
    fn default() -> Self {
        Solver {
            volumetric: Volumetric::Reduced,
            convection: true,
            density: DensityMode::Pointwise,
            background_map: BackgroundMap::Transport,
            background_map_diffusion: DEFAULT_BACKGROUND_MAP_DIFFUSION,
            method: Method::Eulerian,
            wall_values: WallValues::Galerkin,
        }
    }
}

impl Solver {
    /// Checks `background_map_diffusion` >= 0. `key` is `solver`.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        check_non_negative(&format!("{key}.background_map_diffusion"), self.background_map_diffusion)
    }
}

/// Which exact solution a manufactured-solution run uses (families of
/// `scripts/mms_generate.py`; X = (x − x₀)/l_x, Y = (y − y₀)/l_y over the box).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MmsSolution {
    /// `bump`: φ = ½ + A_φ cos πX cos πY (2 + sin ωt)/3, a smooth displacement and a velocity
    /// that vanishes on ∂Ω; H(φ) varies in space everywhere. For convergence in space.
    Bump,
    /// `affine`: every field affine in x (Q1 represents it exactly), nonlinear in t; φ, v and ξ
    /// take the exact values on ∂Ω. For convergence in time.
    Affine,
}

/// Method of manufactured solutions (formulation §9 "Convergence"): the exact fields give the
/// initial state and the Dirichlet values, the sources (strong residuals of formulation §5,
/// generated by `scripts/mms_generate.py`) are added to the residual, and the L2 and H1 errors
/// of every field at `t_end` go to summary.json. `bodies` are not used (may be empty).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mms {
    /// The exact solution: `bump` or `affine`. Required.
    pub solution: MmsSolution,
    /// Amplitude A_φ of φ about ½ (dimensionless). Default: 0.3; in (0, 0.5), and the exact φ
    /// must keep H(φ) ≥ 2 × `phase_field.solid_threshold` (H(½ − A_φ) ≥ 2 H_tol) so that the
    /// solid stress weight is H itself.
    #[serde(default = "default_mms_phase_amplitude")]
    pub phase_amplitude: f64,
    /// Amplitude A_u of the displacement x − ξ, as a fraction of the box size
    /// (dimensionless). Default: 0.05; in [0, 1/(2π)) = [0, 0.159), which keeps det ∇ξ > 0.
    #[serde(default = "default_mms_displacement_amplitude")]
    pub displacement_amplitude: f64,
    /// Amplitude A_v of the velocity, in m/s. Default: 0.1; finite.
    #[serde(default = "default_mms_velocity_amplitude")]
    pub velocity_amplitude: f64,
    /// Angular frequency ω of the time dependence, in rad/s. Default: 2π; finite and >= 0.
    #[serde(default = "default_mms_frequency")]
    pub frequency: f64,
}

/// Largest `mms.displacement_amplitude` (exclusive): every entry of ∇u is bounded by π A_u,
/// so det ∇ξ ≥ 1 − 2π A_u.
pub const MMS_MAX_DISPLACEMENT_AMPLITUDE: f64 = 0.5 / std::f64::consts::PI;

fn default_mms_phase_amplitude() -> f64 {
    0.3
}
fn default_mms_displacement_amplitude() -> f64 {
    0.05
}
fn default_mms_velocity_amplitude() -> f64 {
    0.1
}
fn default_mms_frequency() -> f64 {
    2.0 * std::f64::consts::PI
}

impl Mms {
    /// Checks the amplitudes and what the exact solutions cover. `key` is `mms`.
    pub fn validate(&self, key: &str, case: &Case) -> Result<(), CaseError> {
        let k = |name: &str| format!("{key}.{name}");
        check_open_interval(&k("phase_amplitude"), self.phase_amplitude, 0.0, 0.5)?;
        let h_tol = case.phase_field.solid_threshold;
        let h_min = case.phase_field.heaviside.to_physics().value(0.5 - self.phase_amplitude);
        if h_min < 2.0 * h_tol {
            return Err(CaseError::new(
                k("phase_amplitude"),
                format!(
                    "{} is not allowed: the exact φ reaches {}, where H = {} < 2 × \
                     phase_field.solid_threshold = {} (the C¹ stress ramp would be active, \
                     which the sources do not model); use a smaller amplitude or a wider \
                     phase_field.heaviside.width",
                    fmt_num(self.phase_amplitude),
                    fmt_num(0.5 - self.phase_amplitude),
                    fmt_num(round_sig(h_min, 4)),
                    fmt_num(2.0 * h_tol)
                ),
            ));
        }
        let a = self.displacement_amplitude;
        check_finite(&k("displacement_amplitude"), a)?;
        if !(0.0..MMS_MAX_DISPLACEMENT_AMPLITUDE).contains(&a) {
            return Err(CaseError::new(
                k("displacement_amplitude"),
                format!(
                    "{} is not allowed; must be in [0, 1/(2π)) = [0, {}) so that det ∇ξ > 0",
                    fmt_num(a),
                    fmt_num(round_sig(MMS_MAX_DISPLACEMENT_AMPLITUDE, 6))
                ),
            ));
        }
        check_finite(&k("velocity_amplitude"), self.velocity_amplitude)?;
        check_non_negative(&k("frequency"), self.frequency)?;
        if !case.drives.is_empty() {
            return Err(CaseError::new(
                key,
                "drives are not part of the manufactured solutions; remove `drives` or `mms`",
            ));
        }
        if case.solver.background_map == BackgroundMap::Diffuse && case.solver.background_map_diffusion > 0.0
        {
            return Err(CaseError::new(
                key,
                "solver.background_map: diffuse is not part of the manufactured solutions; use \
                 `transport` (or background_map_diffusion: 0) with `mms`",
            ));
        }
        Ok(())
    }
}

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

/// Time integration (PETSc TS).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Time {
    /// Final time, in s. Required; finite and > 0.
    pub t_end: f64,
    /// Initial (or, when not adaptive, fixed) time step, in s. Required; > 0 and <= `t_end`.
    pub dt: f64,
    /// `true`: BDF2 with the basic step adaptor; `false`: fixed step `dt`. Default: true.
    #[serde(default = "default_true")]
    pub adaptive: bool,
    /// Smallest step the adaptor may take, in s: a step that fails and would be retried shorter
    /// than this ends the run (incomplete, with the reason). Default: min(1e-7 × `t_end`, `dt`);
    /// > 0 and <= `dt`. (Resolved while parsing; the serde default 0 is only a placeholder.)
    #[serde(default)]
    pub dt_min: f64,
    /// Largest step the adaptor may take, in s. Optional (null = no limit); >= `dt`.
    #[serde(default)]
    pub dt_max: Option<f64>,
    /// Relative tolerance of the step adaptor (dimensionless). Default: 1e-4; > 0.
    #[serde(default = "default_tol")]
    pub rtol: f64,
    /// Absolute tolerance of the step adaptor (units of the fields). Default: 1e-4; > 0.
    #[serde(default = "default_tol")]
    pub atol: f64,
    /// Largest number of time steps. Default: 1000000; >= 1 (and, with a fixed step, at least
    /// ceil(`t_end` / `dt`)).
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
}

/// Output of fields and reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Output directory (relative paths are relative to the working directory).
    /// Default: `out/<name>`; non-empty. (Resolved while parsing.)
    #[serde(default)]
    pub dir: PathBuf,
    /// Time between field outputs, in s. Default: `t_end` / 10; finite and > 0. The final
    /// state is always written. (Resolved while parsing; the serde default 0 is a placeholder.)
    #[serde(default)]
    pub interval: f64,
    /// Whether to write the fields (`fields.h5` / `fields.xmf`). Default: true.
    #[serde(default = "default_true")]
    pub fields: bool,
}

impl Default for Output {
    /// Placeholders for `dir` and `interval` (resolved while parsing), `fields: true`.
    fn default() -> Self {
        Output { dir: PathBuf::new(), interval: 0.0, fields: true }
    }
}

/// PETSc options, in the order given. Keys are normalised to start with `-`; a flag (given as
/// null or "" in the file) has the value "". In YAML: a map `name: value`, the name with or
/// without the leading `-`, the value a string, number or boolean, or null/"" for a flag.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct PetscOptions(pub Vec<(String, String)>);

// ------------------------------------------------------------------------------------------------
// PetscOptions: ordered map with normalised keys
// ------------------------------------------------------------------------------------------------

/// `ksp_type` → `-ksp_type`; `-ksp_type` stays.
pub fn normalise_petsc_key(key: &str) -> String {
    if key.starts_with('-') {
        key.to_string()
    } else {
        format!("-{key}")
    }
}

impl PetscOptions {
    /// The value of option `key` (with or without leading `-`), if set ("" for a flag).
    pub fn get(&self, key: &str) -> Option<&str> {
        let key = normalise_petsc_key(key);
        self.0.iter().find(|(k, _)| *k == key).map(|(_, v)| v.as_str())
    }

    /// Sets option `key` (with or without leading `-`), replacing an earlier value in place.
    pub fn set(&mut self, key: &str, value: &str) {
        let key = normalise_petsc_key(key);
        match self.0.iter_mut().find(|(k, _)| *k == key) {
            Some(slot) => slot.1 = value.to_string(),
            None => self.0.push((key, value.to_string())),
        }
    }

    /// Whether no option is set.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Command-line style arguments: `["-ksp_type", "preonly", "-snes_monitor", ...]`
    /// (a flag contributes only its name).
    pub fn args(&self) -> Vec<String> {
        let mut out = Vec::with_capacity(2 * self.0.len());
        for (k, v) in &self.0 {
            out.push(k.clone());
            if !v.is_empty() {
                out.push(v.clone());
            }
        }
        out
    }

    /// Checks the option names: non-empty, no whitespace, a single leading `-`, no duplicates.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        for (i, (k, v)) in self.0.iter().enumerate() {
            let body = k.strip_prefix('-').unwrap_or(k);
            if body.is_empty()
                || body.starts_with('-')
                || k.chars().any(|c| c.is_whitespace() || c.is_control())
            {
                return Err(CaseError::new(
                    format!("{key}.{k}"),
                    format!(
                        "option name {k:?} is not allowed; must be a non-empty PETSc option \
                         name without whitespace (e.g. `ksp_type` or `-ksp_type`)"
                    ),
                ));
            }
            if v.chars().any(|c| c.is_control()) {
                return Err(CaseError::new(
                    format!("{key}.{k}"),
                    format!("value {v:?} is not allowed; must not contain control characters"),
                ));
            }
            if self.0[..i].iter().any(|(e, _)| e == k) {
                return Err(CaseError::new(
                    format!("{key}.{k}"),
                    "option is given twice; give each option once",
                ));
            }
        }
        Ok(())
    }
}

impl Serialize for PetscOptions {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            if v.is_empty() {
                map.serialize_entry(k, &Option::<&str>::None)?;
            } else {
                map.serialize_entry(k, v)?;
            }
        }
        map.end()
    }
}

/// One PETSc option value: string, number or boolean as text, null → "".
struct PetscValue(String);

impl<'de> Deserialize<'de> for PetscValue {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = PetscValue;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a string, number or boolean, or null/\"\" for a flag")
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<PetscValue, E> {
                Ok(PetscValue(v.to_string()))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<PetscValue, E> {
                Ok(PetscValue(v.to_string()))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<PetscValue, E> {
                Ok(PetscValue(v.to_string()))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<PetscValue, E> {
                if v.is_finite() {
                    // Debug is the shortest representation that reads back exactly (1e-8, 0.5).
                    Ok(PetscValue(format!("{v:?}")))
                } else {
                    Err(E::custom(format!("{} is not allowed; numbers must be finite", fmt_num(v))))
                }
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<PetscValue, E> {
                Ok(PetscValue(v.to_string()))
            }
            fn visit_string<E: de::Error>(self, v: String) -> Result<PetscValue, E> {
                Ok(PetscValue(v))
            }
            fn visit_unit<E: de::Error>(self) -> Result<PetscValue, E> {
                Ok(PetscValue(String::new()))
            }
            fn visit_none<E: de::Error>(self) -> Result<PetscValue, E> {
                Ok(PetscValue(String::new()))
            }
        }
        deserializer.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for PetscOptions {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = PetscOptions;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a map of PETSc options (name: value)")
            }
            fn visit_unit<E: de::Error>(self) -> Result<PetscOptions, E> {
                Ok(PetscOptions::default())
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<PetscOptions, A::Error> {
                let mut out: Vec<(String, String)> = Vec::new();
                while let Some(key) = map.next_key::<String>()? {
                    let PetscValue(value) = map.next_value()?;
                    let key = normalise_petsc_key(&key);
                    if out.iter().any(|(k, _)| *k == key) {
                        return Err(de::Error::custom(format!(
                            "option `{key}` is given twice (with and without the leading '-'); \
                             give each option once"
                        )));
                    }
                    out.push((key, value));
                }
                Ok(PetscOptions(out))
            }
        }
        deserializer.deserialize_map(V)
    }
}

// ------------------------------------------------------------------------------------------------
// Geometry helpers
// ------------------------------------------------------------------------------------------------

impl Body {
    /// The body's kind as written in the case file (`disc`, `rectangle`).
    pub fn kind(&self) -> &'static str {
        match self {
            Body::Disc { .. } => "disc",
            Body::Rectangle { .. } => "rectangle",
        }
    }

    /// Signed distance from `x` to the body's boundary, in m (negative inside).
    pub fn signed_distance(&self, x: [f64; 2]) -> f64 {
        self.shape().signed_distance(&x.into())
    }

    /// The body as the phase-field kernels see it.
    pub fn shape(&self) -> phasefield::Shape {
        match *self {
            Body::Disc { center, radius } => phasefield::Shape::Disc { center: center.into(), radius },
            Body::Rectangle { lower, upper } => {
                phasefield::Shape::Rectangle { lower: lower.into(), upper: upper.into() }
            }
        }
    }

    /// Axis-aligned bounding box `(lower, upper)` of the body, in m.
    pub fn bounding_box(&self) -> ([f64; 2], [f64; 2]) {
        match *self {
            Body::Disc { center, radius } => {
                ([center[0] - radius, center[1] - radius], [center[0] + radius, center[1] + radius])
            }
            Body::Rectangle { lower, upper } => (lower, upper),
        }
    }

    /// Whether the body's interior overlaps the open box (lower, upper).
    pub fn overlaps_box(&self, lower: [f64; 2], upper: [f64; 2]) -> bool {
        match *self {
            Body::Disc { center, radius } => {
                let q = [
                    center[0].clamp(lower[0].min(upper[0]), upper[0].max(lower[0])),
                    center[1].clamp(lower[1].min(upper[1]), upper[1].max(lower[1])),
                ];
                (center[0] - q[0]).hypot(center[1] - q[1]) < radius
            }
            Body::Rectangle { lower: bl, upper: bu } => (0..2).all(|k| bl[k] < upper[k] && bu[k] > lower[k]),
        }
    }

    /// Checks the body's size and that it overlaps the domain. `key` is e.g. `bodies[1]`.
    pub fn validate(&self, key: &str, domain: &Domain) -> Result<(), CaseError> {
        let key = format!("{key}.{}", self.kind());
        match *self {
            Body::Disc { center, radius } => {
                check_finite_pt(&format!("{key}.center"), center)?;
                check_positive(&format!("{key}.radius"), radius)?;
            }
            Body::Rectangle { lower, upper } => {
                check_finite_pt(&format!("{key}.lower"), lower)?;
                check_finite_pt(&format!("{key}.upper"), upper)?;
                check_above(&format!("{key}.upper"), upper, &format!("{key}.lower"), lower)?;
            }
        }
        if !self.overlaps_box(domain.lower, domain.upper) {
            let what = match *self {
                Body::Disc { center, radius } => {
                    format!("disc with center {} and radius {}", fmt_pt(center), fmt_num(radius))
                }
                Body::Rectangle { lower, upper } => {
                    format!("rectangle from {} to {}", fmt_pt(lower), fmt_pt(upper))
                }
            };
            return Err(CaseError::new(
                key,
                format!(
                    "the {what} lies entirely outside the domain {} .. {}; a body must overlap \
                     the domain (it may extend past its boundary)",
                    fmt_pt(domain.lower),
                    fmt_pt(domain.upper)
                ),
            ));
        }
        Ok(())
    }
}

impl Velocity {
    /// The velocity at `x`, in m/s.
    pub fn at(&self, x: [f64; 2]) -> [f64; 2] {
        match *self {
            Velocity::Uniform(v) => v,
            Velocity::Rotation { center, omega } => [-omega * (x[1] - center[1]), omega * (x[0] - center[0])],
        }
    }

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

// ------------------------------------------------------------------------------------------------
// Section validation
// ------------------------------------------------------------------------------------------------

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

impl Mesh {
    /// Checks cell counts, refinement levels and the element. `key` is `mesh`.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        for (i, &n) in self.cells.iter().enumerate() {
            if !(1..=MAX_CELLS).contains(&n) {
                return Err(CaseError::new(
                    format!("{key}.cells[{i}]"),
                    format!("{n} is not allowed; must be in 1..={MAX_CELLS}"),
                ));
            }
        }
        if self.refine > MAX_REFINE {
            return Err(CaseError::new(
                format!("{key}.refine"),
                format!("{} is not allowed; must be in 0..={MAX_REFINE}", self.refine),
            ));
        }
        if self.element == Element::Tri {
            return Err(CaseError::new(
                format!("{key}.element"),
                "`tri` is not available yet (triangles arrive with interface-driven \
                 refinement); allowed: quad",
            ));
        }
        Ok(())
    }

    /// Cells per direction after refinement.
    pub fn fine_cells(&self) -> [f64; 2] {
        let f = 2f64.powi(self.refine.min(1000) as i32);
        [self.cells[0] as f64 * f, self.cells[1] as f64 * f]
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

impl Time {
    /// Checks the ranges and the relations between the step sizes. `key` is `time`.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        let k = |name: &str| format!("{key}.{name}");
        check_positive(&k("t_end"), self.t_end)?;
        check_positive(&k("dt"), self.dt)?;
        if self.dt > self.t_end {
            return Err(CaseError::new(
                k("dt"),
                format!(
                    "{} is not allowed; must be <= {} = {}",
                    fmt_num(self.dt),
                    k("t_end"),
                    fmt_num(self.t_end)
                ),
            ));
        }
        check_positive(&k("dt_min"), self.dt_min)?;
        if self.dt_min > self.dt {
            return Err(CaseError::new(
                k("dt_min"),
                format!(
                    "{} is not allowed; must be <= {} = {}",
                    fmt_num(self.dt_min),
                    k("dt"),
                    fmt_num(self.dt)
                ),
            ));
        }
        if let Some(dt_max) = self.dt_max {
            check_finite(&k("dt_max"), dt_max)?;
            if dt_max < self.dt {
                return Err(CaseError::new(
                    k("dt_max"),
                    format!(
                        "{} is not allowed; must be >= {} = {} (or null for no limit)",
                        fmt_num(dt_max),
                        k("dt"),
                        fmt_num(self.dt)
                    ),
                ));
            }
        }
        check_positive(&k("rtol"), self.rtol)?;
        check_positive(&k("atol"), self.atol)?;
        if self.max_steps < 1 {
            return Err(CaseError::new(
                k("max_steps"),
                format!("{} is not allowed; must be >= 1", self.max_steps),
            ));
        }
        if !self.adaptive {
            let needed = (self.t_end / self.dt * (1.0 - 1e-12)).ceil();
            if needed > self.max_steps as f64 {
                return Err(CaseError::new(
                    k("max_steps"),
                    format!(
                        "{} is not allowed; the fixed step {} = {} needs {} steps to reach {} = {}",
                        self.max_steps,
                        k("dt"),
                        fmt_num(self.dt),
                        fmt_num(needed),
                        k("t_end"),
                        fmt_num(self.t_end)
                    ),
                ));
            }
        }
        Ok(())
    }
}

impl Output {
    /// Checks the output interval and directory. `key` is `output`.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        if self.dir.as_os_str().is_empty() {
            return Err(CaseError::new(
                format!("{key}.dir"),
                "an empty path is not allowed; must name a directory",
            ));
        }
        check_positive(&format!("{key}.interval"), self.interval)
    }
}

impl Case {
    /// Checks ranges and cross-checks; the error names the key path, the value and what is
    /// allowed. Returns the first problem found, in the order of the sections.
    pub fn validate(&self) -> Result<(), CaseError> {
        if self.name.trim().is_empty() {
            return Err(CaseError::new(
                "name",
                format!("{:?} is not allowed; must be a non-empty name", self.name),
            ));
        }
        self.domain.validate("domain")?;
        self.mesh.validate("mesh")?;
        if self.bodies.is_empty() && self.mms.is_none() {
            return Err(CaseError::new(
                "bodies",
                "an empty list is not allowed; give at least one body (disc or rectangle)",
            ));
        }
        for (i, body) in self.bodies.iter().enumerate() {
            body.validate(&format!("bodies[{i}]"), &self.domain)?;
        }
        self.phase_field.validate("phase_field")?;
        match (&self.velocity, &self.material) {
            (Some(_), Some(_)) => return Err(both_problems_error()),
            (None, None) => {
                return Err(CaseError::new(
                    "velocity",
                    "neither `velocity` nor `material` is given; give exactly one: `velocity:` \
                     for the transport problem (a prescribed velocity) or `material:` for the \
                     solid-mechanics problem",
                ))
            }
            (Some(velocity), None) => {
                velocity.validate("velocity")?;
                let given = [
                    ("background", self.background != Background::default()),
                    ("gravity", self.gravity.is_some()),
                    ("contact", self.contact.is_some()),
                    ("drives", !self.drives.is_empty()),
                    ("points", !self.points.is_empty()),
                    ("solver", self.solver != Solver::default()),
                    ("mms", self.mms.is_some()),
                ];
                if let Some((key, _)) = given.iter().find(|(_, g)| *g) {
                    return Err(mechanics_only_error(key));
                }
            }
            (None, Some(material)) => {
                material.validate("material")?;
                self.background.validate("background")?;
                if let Some(g) = self.gravity {
                    check_finite_pt("gravity", g)?;
                }
                if let Some(c) = &self.contact {
                    c.validate("contact", &self.domain, &self.bodies)?;
                }
            }
        }
        self.time.validate("time")?;
        for (i, drive) in self.drives.iter().enumerate() {
            drive.validate(&format!("drives[{i}]"), &self.bodies)?;
        }
        for (i, point) in self.points.iter().enumerate() {
            let key = format!("points[{i}]");
            point.validate(&key, &self.bodies, &self.domain)?;
            if let Some(j) = self.points[..i].iter().position(|p| p.name == point.name) {
                return Err(CaseError::new(
                    format!("{key}.name"),
                    format!(
                        "{:?} is not allowed; points[{j}] has the same name (points[{j}] and \
                         points[{i}]); names must be unique",
                        point.name
                    ),
                ));
            }
        }
        self.solver.validate("solver")?;
        if let Some(m) = &self.mms {
            m.validate("mms", self)?;
            if self.stabilization == Stabilization::Supg {
                // SUPG's strong residual does not contain the manufactured source, so the exact
                // fields would not solve the stabilized equations.
                return Err(CaseError::new(
                    "stabilization",
                    "supg is not allowed with `mms:` (the manufactured source is not part of SUPG's \
                     strong residual); set `stabilization: none`",
                ));
            }
        }
        self.output.validate("output")?;
        self.petsc.validate("petsc")?;
        Ok(())
    }

    /// Whether the case is the solid-mechanics problem (no `velocity:`, a `material:` section).
    pub fn is_mechanics(&self) -> bool {
        self.velocity.is_none()
    }

    /// The resolved Allen–Cahn ε, in m, when `phase_field.relaxation` is on: the given value,
    /// or for `auto` the initial interface width w ([`Case::interface_width`]). `None` when the
    /// relaxation is off.
    pub fn epsilon(&self) -> Option<f64> {
        self.phase_field.relaxation.as_ref().map(|r| match r.epsilon {
            Epsilon::Auto => self.interface_width(),
            Epsilon::Value(e) => e,
        })
    }

    /// The resolved background density ρ_b, in kg/m³, for the solid-mechanics problem; `None`
    /// for the transport problem.
    pub fn background_density(&self) -> Option<f64> {
        self.material.as_ref().map(|_| self.background.density)
    }

    /// The background viscosity μ_b, in Pa·s, for the solid-mechanics problem; `None` for the
    /// transport problem.
    pub fn background_viscosity(&self) -> Option<f64> {
        self.material.as_ref().map(|_| self.background.viscosity)
    }

    /// The fully resolved case as YAML, in the layout of the documented schema (enums in map
    /// form, e.g. `- disc: {center: [0.3, 0.5], radius: 0.15}` style, lists of numbers inline).
    pub fn to_yaml(&self) -> String {
        match serde_yaml::to_value(self) {
            Ok(v) => {
                let mut out = String::new();
                emit_block(&untag(v), 0, &mut out);
                out
            }
            Err(e) => format!("# cannot write the case as YAML: {e}\n"),
        }
    }

    /// The fully resolved case as JSON (for summary.json).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }

    /// Size of the finest cells, in m: domain size / cells / 2^refine.
    pub fn cell_size(&self) -> [f64; 2] {
        let size = self.domain.size();
        let n = self.mesh.fine_cells();
        [size[0] / n[0], size[1] / n[1]]
    }

    /// Initial interface width w, in m: `width`, or `width_cells` × the smallest finest cell size.
    pub fn interface_width(&self) -> f64 {
        match (self.phase_field.width, self.phase_field.width_cells) {
            (Some(w), _) => w,
            (None, c) => {
                let h = self.cell_size();
                c.unwrap_or(DEFAULT_WIDTH_CELLS) * h[0].min(h[1])
            }
        }
    }

    /// Signed distance to the solid (union of the bodies), in m, negative inside.
    pub fn signed_distance(&self, x: [f64; 2]) -> f64 {
        self.bodies.iter().map(|b| b.signed_distance(x)).fold(f64::INFINITY, f64::min)
    }

    /// Initial phase field φ₀(x) = ½[1 − tanh(d(x) / (√2 w))].
    pub fn initial_phase(&self, x: [f64; 2]) -> f64 {
        phasefield::initial_profile(self.signed_distance(x), self.interface_width())
    }
}

// ------------------------------------------------------------------------------------------------
// Loading
// ------------------------------------------------------------------------------------------------

/// Reads the case file at `path` (errors name the path), applies the `--set key.path=value`
/// overrides, parses, fills the defaults (the default name is the file stem) and validates.
pub fn load(path: &Path, sets: &[String]) -> Result<Case, CaseError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CaseError::file(format!("cannot read case file `{}`: {e}", path.display())))?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "case".to_string());
    parse_from(&text, &stem, &path.display().to_string(), sets)
}

/// Parses case text: applies the `--set` overrides, fills the defaults (`default_name` when the
/// case has no `name`) and validates. Syntax errors name `default_name` as the source.
pub fn parse(yaml: &str, default_name: &str, sets: &[String]) -> Result<Case, CaseError> {
    parse_from(yaml, default_name, &format!("case `{default_name}`"), sets)
}

fn parse_from(yaml: &str, default_name: &str, origin: &str, sets: &[String]) -> Result<Case, CaseError> {
    let root: Value = serde_yaml::from_str(yaml).map_err(|e| yaml_error(origin, &e))?;
    let mut root = match untag(root) {
        Value::Mapping(m) => Value::Mapping(m),
        Value::Null if !sets.is_empty() => Value::Mapping(Mapping::new()),
        Value::Null => {
            return Err(CaseError::file(format!(
                "{origin}: the case file is empty; expected the sections {}",
                SECTIONS.join(", ")
            )))
        }
        other => {
            return Err(CaseError::file(format!(
                "{origin}: a case file must be a mapping of sections ({}), found {}",
                SECTIONS.join(", "),
                kind_of(&other)
            )))
        }
    };
    for set in sets {
        apply_set(&mut root, set)?;
    }
    let Value::Mapping(mut map) = root else {
        return Err(CaseError::file(format!("{origin}: a case file must be a mapping of sections")));
    };
    // A null section is an empty one (every key at its default).
    for section in
        ["domain", "mesh", "phase_field", "material", "background", "time", "solver", "output", "petsc"]
    {
        if let Some(v) = map.get_mut(section) {
            if v.is_null() {
                *v = Value::Mapping(Mapping::new());
            }
        }
    }
    for list in ["drives", "points"] {
        if let Some(v) = map.get_mut(list) {
            if v.is_null() {
                *v = Value::Sequence(Vec::new());
            }
        }
    }
    if let Some(Value::Mapping(pf)) = map.get_mut("phase_field") {
        if let Some(v) = pf.get_mut("heaviside") {
            if v.is_null() {
                *v = Value::Mapping(Mapping::new());
            }
        }
    }
    check_tree(&Value::Mapping(map.clone()), &mut String::new())?;
    check_problem(&map)?;
    fill_dependent_defaults(&mut map, default_name);
    let case = deserialize_case(Value::Mapping(canonical_order(map)))?;
    case.validate()?;
    Ok(case)
}

fn yaml_error(origin: &str, e: &serde_yaml::Error) -> CaseError {
    let msg = e.to_string();
    let msg = match msg.rfind(" at line ") {
        Some(i) if e.location().is_some() => msg.get(..i).unwrap_or(&msg).to_string(),
        _ => msg.clone(),
    };
    // serde_yaml cannot hold integers beyond 64 bits and reports them as a type error.
    let msg = match (msg.find("invalid type: integer `"), msg.find("` as u128").or(msg.find("` as i128"))) {
        (Some(a), Some(b)) if a < b => {
            let key = msg.get(..a).unwrap_or("").trim_end_matches(": ");
            let num = msg.get(a + "invalid type: integer `".len()..b).unwrap_or("");
            let what = format!(
                "integer {num} is out of range; integers must fit in 64 bits (write a float such \
                 as 1e20 where a real number is meant)"
            );
            if key.is_empty() {
                what
            } else {
                format!("{key}: {what}")
            }
        }
        _ => msg,
    };
    let what = if msg.contains("duplicate entry with key") {
        "a key is given twice in the mapping that starts"
    } else {
        "malformed YAML"
    };
    match e.location() {
        Some(loc) => CaseError::file(format!(
            "{origin}: {what} at line {}, column {}: {msg}",
            loc.line(),
            loc.column()
        )),
        None => CaseError::file(format!("{origin}: malformed YAML: {msg}")),
    }
}

/// Rewrites enum tags (`!disc {..}`) to the map form (`disc: {..}`), recursively.
fn untag(v: Value) -> Value {
    match v {
        Value::Tagged(t) => {
            let tag = t.tag.to_string();
            let name = tag.trim_start_matches('!').to_string();
            let mut m = Mapping::new();
            m.insert(Value::String(name), untag(t.value));
            Value::Mapping(m)
        }
        Value::Sequence(s) => Value::Sequence(s.into_iter().map(untag).collect()),
        Value::Mapping(m) => Value::Mapping(m.into_iter().map(|(k, v)| (k, untag(v))).collect()),
        other => other,
    }
}

/// A scalar, or a list of scalars, written on one line.
fn is_inline(v: &Value) -> bool {
    match v {
        Value::Sequence(s) => s.iter().all(|x| is_inline(x) && !x.is_sequence()),
        Value::Mapping(m) => m.is_empty(),
        Value::Tagged(_) => false,
        _ => true,
    }
}

fn emit_inline(v: &Value, in_flow: bool) -> String {
    match v {
        Value::Sequence(s) => {
            let items: Vec<String> = s.iter().map(|x| emit_inline(x, true)).collect();
            format!("[{}]", items.join(", "))
        }
        Value::Mapping(_) => "{}".to_string(),
        Value::String(text) => {
            let plain = serde_yaml::to_string(v).unwrap_or_default();
            let plain = plain.trim_end_matches('\n');
            if in_flow || plain.contains('\n') || plain.starts_with('|') || plain.starts_with('>') {
                serde_json::to_string(text).unwrap_or_else(|_| "''".to_string())
            } else {
                plain.to_string()
            }
        }
        other => serde_yaml::to_string(other)
            .map(|t| t.trim_end_matches('\n').to_string())
            .unwrap_or_else(|_| "null".to_string()),
    }
}

/// Writes `v` in block style at `indent` spaces (mappings and lists of mappings as blocks).
fn emit_block(v: &Value, indent: usize, out: &mut String) {
    let pad = " ".repeat(indent);
    match v {
        Value::Mapping(m) if !m.is_empty() => {
            for (k, item) in m {
                let key = emit_inline(k, false);
                if is_inline(item) {
                    out.push_str(&format!("{pad}{key}: {}\n", emit_inline(item, false)));
                } else {
                    out.push_str(&format!("{pad}{key}:\n"));
                    emit_block(item, indent + 2, out);
                }
            }
        }
        Value::Sequence(s) if !s.is_empty() => {
            for item in s {
                if is_inline(item) {
                    out.push_str(&format!("{pad}- {}\n", emit_inline(item, false)));
                } else {
                    let mut inner = String::new();
                    emit_block(item, indent + 2, &mut inner);
                    let inner = inner.get(indent + 2..).unwrap_or(&inner);
                    out.push_str(&format!("{pad}- {inner}"));
                }
            }
        }
        Value::Tagged(_) => {
            let text = serde_yaml::to_string(v).unwrap_or_default();
            for line in text.lines() {
                out.push_str(&format!("{pad}{line}\n"));
            }
        }
        other => out.push_str(&format!("{pad}{}\n", emit_inline(other, false))),
    }
}

/// What kind of YAML value `v` is, for error messages ("a list", "a number", ...).
pub(crate) fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Sequence(_) => "a list",
        Value::Mapping(_) => "a mapping",
        Value::Tagged(_) => "a tagged value",
    }
}

fn short(v: &Value) -> String {
    match v {
        Value::String(s) => format!("{s:?}"),
        Value::Number(n) => n.to_string(),
        Value::Bool(b) => b.to_string(),
        Value::Null => "null".to_string(),
        other => kind_of(other).to_string(),
    }
}

/// Rejects non-string keys and non-finite numbers anywhere in the tree.
fn check_tree(v: &Value, path: &mut String) -> Result<(), CaseError> {
    match v {
        Value::Number(n) => {
            if let Some(f) = n.as_f64() {
                if !f.is_finite() {
                    return Err(CaseError::new(
                        path.clone(),
                        format!("{} is not allowed; numbers must be finite", fmt_num(f)),
                    ));
                }
            }
        }
        Value::Sequence(s) => {
            for (i, item) in s.iter().enumerate() {
                let len = path.len();
                path.push_str(&format!("[{i}]"));
                check_tree(item, path)?;
                path.truncate(len);
            }
        }
        Value::Mapping(m) => {
            for (k, item) in m {
                let Value::String(k) = k else {
                    return Err(CaseError::new(
                        path.clone(),
                        format!("key {} ({}) is not allowed; keys must be names", short(k), kind_of(k)),
                    ));
                };
                let len = path.len();
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
                check_tree(item, path)?;
                path.truncate(len);
            }
        }
        Value::Tagged(t) => check_tree(&t.value, path)?,
        _ => {}
    }
    Ok(())
}

/// `h / c_p` from the raw case tree (see [`DRIVE_RELAXATION_DT_FACTOR`]); `None` if a value is
/// missing or unusable (validation then reports it).
fn drive_relaxation_default(root: &Mapping) -> Option<f64> {
    let num = |v: Option<&Value>| v.and_then(Value::as_f64);
    let material = root.get("material")?.as_mapping()?;
    let (g, k, rho) =
        (num(material.get("shear"))?, num(material.get("bulk"))?, num(material.get("density"))?);
    let domain = root.get("domain")?.as_mapping()?;
    let pair = |v: Option<&Value>| -> Option<[f64; 2]> {
        let s = v?.as_sequence()?;
        Some([s.first()?.as_f64()?, s.get(1)?.as_f64()?])
    };
    let (lo, hi) = (pair(domain.get("lower"))?, pair(domain.get("upper"))?);
    let mesh = root.get("mesh")?.as_mapping()?;
    let cells = pair(mesh.get("cells"))?;
    let refine = mesh.get("refine").and_then(Value::as_u64).unwrap_or(0).min(30) as i32;
    let h = ((hi[0] - lo[0]) / cells[0]).min((hi[1] - lo[1]) / cells[1]) / 2f64.powi(refine);
    let cp = ((k + 4.0 * g / 3.0) / rho).sqrt();
    let tau = h / cp;
    (tau.is_finite() && tau > 0.0).then_some(tau)
}

fn missing_or_null(m: &Mapping, key: &str) -> bool {
    m.get(key).is_none_or(Value::is_null)
}

/// The problem's sections, on the tree (so that an empty `drives: []` or `background: {}` in
/// a transport case is caught too): `velocity` (non-null) and `material` not both; in a
/// transport case none of [`MECHANICS_ONLY`]. That neither is given is left to
/// [`Case::validate`], after deserialisation has had the chance to point out a misspelt key.
fn check_problem(root: &Mapping) -> Result<(), CaseError> {
    if missing_or_null(root, "velocity") {
        return Ok(());
    }
    if root.contains_key("material") {
        return Err(both_problems_error());
    }
    match MECHANICS_ONLY.iter().find(|k| root.contains_key(**k)) {
        Some(key) => Err(mechanics_only_error(key)),
        None => Ok(()),
    }
}

/// Fills `name`, `output.dir`, `output.interval`, `time.dt_min`, `phase_field.width_cells`,
/// `background.density` and `drives[i].relaxation_time` where absent or null, and, for the
/// solid-mechanics problem, the absent sections `background`, `gravity` (null), `drives`,
/// `points` and `solver`. Leaves anything of the wrong type alone (deserialisation reports it).
fn fill_dependent_defaults(root: &mut Mapping, default_name: &str) {
    let mechanics = missing_or_null(root, "velocity") && root.contains_key("material");
    if missing_or_null(root, "stabilization") {
        // SUPG where it is needed: the transport problem carries sharp profiles at any speed;
        // in the measured solid scenes plain Galerkin stayed in bounds and conserved mass better
        // (see the `Stabilization` docs), and SUPG stiffened the background cushion of the ball.
        let s = if mechanics { "none" } else { "supg" };
        root.insert("stabilization".into(), s.into());
    }
    if mechanics {
        for (section, empty) in [
            ("background", Value::Mapping(Mapping::new())),
            ("gravity", Value::Null),
            ("drives", Value::Sequence(Vec::new())),
            ("points", Value::Sequence(Vec::new())),
            ("solver", Value::Mapping(Mapping::new())),
        ] {
            if !root.contains_key(section) {
                root.insert(section.into(), empty);
            }
        }
        let rho_s = root
            .get("material")
            .and_then(Value::as_mapping)
            .and_then(|m| m.get("density"))
            .and_then(Value::as_f64);
        if let (Some(rho_s), Some(Value::Mapping(bg))) = (rho_s, root.get_mut("background")) {
            if missing_or_null(bg, "density") {
                bg.insert("density".into(), (DEFAULT_BACKGROUND_DENSITY_FRACTION * rho_s).into());
            }
        }
    }

    if missing_or_null(root, "name") {
        root.insert("name".into(), Value::String(default_name.to_string()));
    }
    let name = root.get("name").and_then(Value::as_str).map(str::to_string);
    let time = root.get("time").and_then(Value::as_mapping);
    let t_end = time.and_then(|t| t.get("t_end")).and_then(Value::as_f64);
    let dt = time.and_then(|t| t.get("dt")).and_then(Value::as_f64);

    // the Lagrangian reference run must not overwrite the Eulerian run's results
    let lagrangian =
        root.get("solver").and_then(Value::as_mapping).and_then(|m| m.get("method")).and_then(Value::as_str)
            == Some("lagrangian");
    let root_snapshot = root.clone();
    if let (Some(t_end), Some(dt), Some(Value::Sequence(drives))) = (t_end, dt, root.get_mut("drives")) {
        let tau = drive_relaxation_default(&root_snapshot).unwrap_or_else(|| {
            (DRIVE_RELAXATION_DT_FACTOR * dt).min(DRIVE_RELAXATION_T_END_FRACTION * t_end)
        });
        for drive in drives.iter_mut() {
            if let Value::Mapping(d) = drive {
                if missing_or_null(d, "relaxation_time") {
                    d.insert("relaxation_time".into(), tau.into());
                }
            }
        }
    }

    if let Some(Value::Mapping(time)) = root.get_mut("time") {
        if missing_or_null(time, "dt_min") {
            if let Some(t_end) = t_end {
                let mut dt_min = DEFAULT_DT_MIN_FRACTION * t_end;
                if let Some(dt) = dt {
                    dt_min = dt_min.min(dt);
                }
                time.insert("dt_min".into(), dt_min.into());
            }
        }
    }

    if !root.contains_key("output") {
        root.insert("output".into(), Value::Mapping(Mapping::new()));
    }
    if let Some(Value::Mapping(out)) = root.get_mut("output") {
        if missing_or_null(out, "dir") {
            if let Some(name) = &name {
                let suffix = if lagrangian { "-lagrangian" } else { "" };
                out.insert("dir".into(), Value::String(format!("out/{name}{suffix}")));
            }
        }
        if missing_or_null(out, "interval") {
            if let Some(t_end) = t_end {
                out.insert("interval".into(), (DEFAULT_OUTPUT_FRACTION * t_end).into());
            }
        }
    }

    if !root.contains_key("phase_field") {
        root.insert("phase_field".into(), Value::Mapping(Mapping::new()));
    }
    if let Some(Value::Mapping(pf)) = root.get_mut("phase_field") {
        if missing_or_null(pf, "width") && missing_or_null(pf, "width_cells") {
            pf.insert("width_cells".into(), DEFAULT_WIDTH_CELLS.into());
        }
    }
}

/// Top-level keys: unknown keys first (a typo explains a missing section), then the sections
/// in the order of [`SECTIONS`].
fn canonical_order(root: Mapping) -> Mapping {
    let mut known = Mapping::new();
    let mut out = Mapping::new();
    for (k, v) in root {
        if k.as_str().is_some_and(|k| SECTIONS.contains(&k)) {
            known.insert(k, v);
        } else {
            out.insert(k, v);
        }
    }
    for s in SECTIONS {
        if let Some(v) = known.remove(*s) {
            out.insert(Value::String(s.to_string()), v);
        }
    }
    out
}

fn deserialize_case(v: Value) -> Result<Case, CaseError> {
    serde_path_to_error::deserialize::<_, Case>(ValueDe(v)).map_err(|e| {
        let segments: Vec<&serde_path_to_error::Segment> = e.path().iter().collect();
        let path = format_path(&segments);
        let (parent, last) = match segments.split_last() {
            Some((serde_path_to_error::Segment::Map { key }, parent)) => {
                (format_path(parent), Some(key.clone()))
            }
            _ => (path.clone(), None),
        };
        describe(path, parent, last, &e.into_inner().to_string())
    })
}

/// `bodies[1].disc.radius` style.
fn format_path(segments: &[&serde_path_to_error::Segment]) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for seg in segments {
        match seg {
            Segment::Seq { index } => out.push_str(&format!("[{index}]")),
            Segment::Map { key } => push_key(&mut out, key),
            Segment::Enum { variant } => push_key(&mut out, variant),
            Segment::Unknown => push_key(&mut out, "?"),
        }
    }
    out
}

fn push_key(out: &mut String, key: &str) {
    if !out.is_empty() {
        out.push('.');
    }
    out.push_str(key);
}

// ------------------------------------------------------------------------------------------------
// A deserializer over serde_yaml::Value that accepts externally tagged enums in map form
// (`disc: {..}`, `uniform: [..]`) as well as plain strings for unit variants. serde_yaml 0.9
// itself only accepts YAML tags (`!disc {..}`) for enums.
// ------------------------------------------------------------------------------------------------

type DeError = de::value::Error;

fn unexpected(v: &Value) -> de::Unexpected<'_> {
    match v {
        Value::Null => de::Unexpected::Unit,
        Value::Bool(b) => de::Unexpected::Bool(*b),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                de::Unexpected::Unsigned(u)
            } else if let Some(i) = n.as_i64() {
                de::Unexpected::Signed(i)
            } else {
                de::Unexpected::Float(n.as_f64().unwrap_or(f64::NAN))
            }
        }
        Value::String(s) => de::Unexpected::Str(s),
        Value::Sequence(_) => de::Unexpected::Seq,
        Value::Mapping(_) => de::Unexpected::Map,
        Value::Tagged(_) => de::Unexpected::Enum,
    }
}

fn tag_name(t: &serde_yaml::value::TaggedValue) -> String {
    t.tag.to_string().trim_start_matches('!').to_string()
}

struct ValueDe(Value);

impl<'de> Deserializer<'de> for ValueDe {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self.0 {
            Value::Null => visitor.visit_unit(),
            Value::Bool(b) => visitor.visit_bool(b),
            Value::Number(n) => {
                if let Some(u) = n.as_u64() {
                    visitor.visit_u64(u)
                } else if let Some(i) = n.as_i64() {
                    visitor.visit_i64(i)
                } else {
                    visitor.visit_f64(n.as_f64().unwrap_or(f64::NAN))
                }
            }
            Value::String(s) => visitor.visit_string(s),
            Value::Sequence(s) => {
                let len = s.len();
                let mut seq = SeqDe(s.into_iter());
                let out = visitor.visit_seq(&mut seq)?;
                if seq.0.len() == 0 {
                    Ok(out)
                } else {
                    Err(de::Error::invalid_length(len, &"fewer elements in the list"))
                }
            }
            Value::Mapping(m) => visitor.visit_map(MapDe { iter: m.into_iter(), value: None }),
            Value::Tagged(t) => {
                let mut m = Mapping::new();
                m.insert(Value::String(tag_name(&t)), t.value);
                ValueDe(Value::Mapping(m)).deserialize_any(visitor)
            }
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self.0 {
            Value::Null => visitor.visit_none(),
            other => visitor.visit_some(ValueDe(other)),
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, DeError> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, DeError> {
        let one_of = || variants.iter().map(|v| format!("`{v}`")).collect::<Vec<_>>().join(", ");
        match self.0 {
            Value::String(s) => visitor.visit_enum(EnumDe { variant: Value::String(s), value: None }),
            Value::Tagged(t) => {
                visitor.visit_enum(EnumDe { variant: Value::String(tag_name(&t)), value: Some(t.value) })
            }
            Value::Mapping(m) => {
                if m.len() != 1 {
                    let keys: Vec<String> = m.keys().map(short_key).collect();
                    let found = if keys.is_empty() {
                        "an empty mapping".to_string()
                    } else {
                        format!("{} keys ({})", keys.len(), keys.join(", "))
                    };
                    return Err(de::Error::custom(format!(
                        "found {found}; give exactly one of {}",
                        one_of()
                    )));
                }
                let mut it = m.into_iter();
                match it.next() {
                    Some((k, v)) => visitor.visit_enum(EnumDe { variant: k, value: Some(v) }),
                    None => Err(de::Error::custom("found an empty mapping")),
                }
            }
            Value::Null => {
                Err(de::Error::custom(format!("a value is missing (null); give one of {}", one_of())))
            }
            other => Err(de::Error::custom(format!(
                "invalid type: {}, expected one of {} (e.g. `{}: ...`)",
                unexpected(&other),
                one_of(),
                variants.first().copied().unwrap_or("kind")
            ))),
        }
    }

    fn deserialize_tuple<V: Visitor<'de>>(self, len: usize, visitor: V) -> Result<V::Value, DeError> {
        match &self.0 {
            Value::Sequence(s) if s.len() != len => {
                Err(de::Error::invalid_length(s.len(), &format!("a list of {len} entries").as_str()))
            }
            _ => self.deserialize_any(visitor),
        }
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        unit unit_struct seq tuple_struct map struct identifier ignored_any
    }
}

fn short_key(k: &Value) -> String {
    match k {
        Value::String(s) => s.clone(),
        other => short(other),
    }
}

struct SeqDe(std::vec::IntoIter<Value>);

impl<'de> de::SeqAccess<'de> for SeqDe {
    type Error = DeError;
    fn next_element_seed<T: de::DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, DeError> {
        match self.0.next() {
            Some(v) => seed.deserialize(ValueDe(v)).map(Some),
            None => Ok(None),
        }
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.0.len())
    }
}

struct MapDe {
    iter: serde_yaml::mapping::IntoIter,
    value: Option<Value>,
}

impl<'de> MapAccess<'de> for MapDe {
    type Error = DeError;
    fn next_key_seed<K: de::DeserializeSeed<'de>>(&mut self, seed: K) -> Result<Option<K::Value>, DeError> {
        match self.iter.next() {
            Some((k, v)) => {
                self.value = Some(v);
                seed.deserialize(ValueDe(k)).map(Some)
            }
            None => Ok(None),
        }
    }
    fn next_value_seed<T: de::DeserializeSeed<'de>>(&mut self, seed: T) -> Result<T::Value, DeError> {
        match self.value.take() {
            Some(v) => seed.deserialize(ValueDe(v)),
            None => Err(de::Error::custom("a mapping value is missing")),
        }
    }
}

struct EnumDe {
    variant: Value,
    value: Option<Value>,
}

impl<'de> de::EnumAccess<'de> for EnumDe {
    type Error = DeError;
    type Variant = VariantDe;
    fn variant_seed<S: de::DeserializeSeed<'de>>(self, seed: S) -> Result<(S::Value, VariantDe), DeError> {
        let v = seed.deserialize(ValueDe(self.variant))?;
        Ok((v, VariantDe(self.value)))
    }
}

struct VariantDe(Option<Value>);

impl<'de> de::VariantAccess<'de> for VariantDe {
    type Error = DeError;
    fn unit_variant(self) -> Result<(), DeError> {
        match self.0 {
            None | Some(Value::Null) => Ok(()),
            Some(other) => Err(de::Error::invalid_type(unexpected(&other), &"no value")),
        }
    }
    fn newtype_variant_seed<T: de::DeserializeSeed<'de>>(self, seed: T) -> Result<T::Value, DeError> {
        match self.0 {
            Some(v) => seed.deserialize(ValueDe(v)),
            None => Err(de::Error::invalid_type(
                de::Unexpected::UnitVariant,
                &"a value after the kind (e.g. `uniform: [0.1, 0]`)",
            )),
        }
    }
    fn tuple_variant<V: Visitor<'de>>(self, _len: usize, visitor: V) -> Result<V::Value, DeError> {
        match self.0 {
            Some(v) => ValueDe(v).deserialize_seq(visitor),
            None => Err(de::Error::invalid_type(de::Unexpected::UnitVariant, &"a list")),
        }
    }
    fn struct_variant<V: Visitor<'de>>(
        self,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, DeError> {
        match self.0 {
            Some(v) => ValueDe(v).deserialize_map(visitor),
            None => Err(de::Error::invalid_type(de::Unexpected::UnitVariant, &"a mapping of keys")),
        }
    }
}

fn join_key(parent: &str, child: &str) -> String {
    if parent.is_empty() {
        child.to_string()
    } else {
        format!("{parent}.{child}")
    }
}

/// Names quoted in backticks: "expected one of `a`, `b`" → [a, b].
fn backticked(s: &str) -> Vec<&str> {
    s.split('`').skip(1).step_by(2).collect()
}

/// The closest allowed name, if close enough to be a likely typo.
pub fn suggest<'a>(given: &str, allowed: &[&'a str]) -> Option<&'a str> {
    allowed
        .iter()
        .map(|a| (strsim::jaro_winkler(given, a), *a))
        .filter(|(score, _)| *score >= 0.8)
        .max_by(|x, y| x.0.total_cmp(&y.0))
        .map(|(_, a)| a)
}

/// Turns a serde error message at `path` into a [`CaseError`] with a helpful message.
/// `path` is where the error is; when its last segment is a map key, `parent` is the path
/// without it and `last` that key.
fn describe(path: String, parent: String, last: Option<String>, msg: &str) -> CaseError {
    // Unknown key: the path already ends with the unknown key.
    if let Some(rest) = msg.strip_prefix("unknown field `") {
        let (parent, given) = match last {
            Some(g) => (parent, g),
            None => (path.clone(), rest.split('`').next().unwrap_or(rest).to_string()),
        };
        let tail = rest.strip_prefix(given.as_str()).and_then(|t| t.strip_prefix("`, ")).unwrap_or(rest);
        let allowed = backticked(tail);
        let hint = match suggest(&given, &allowed) {
            Some(s) => format!("; did you mean `{s}`?"),
            None => ";".to_string(),
        };
        let m = if allowed.is_empty() {
            format!("unknown key `{given}`; this section takes no keys")
        } else {
            format!("unknown key `{given}`{hint} allowed: {}", allowed.join(", "))
        };
        return CaseError::new(join_key(&parent, &given), m);
    }
    if let Some(rest) = msg.strip_prefix("unknown variant `") {
        let (given, tail) = rest.split_once("`, ").unwrap_or((rest, ""));
        let allowed = backticked(tail);
        let what = match last.as_deref().unwrap_or(path.as_str()) {
            "velocity" => "velocity kind",
            "element" => "element",
            "kind" => "Heaviside kind",
            p if p.starts_with("bodies") => "body kind",
            _ => "value",
        };
        let mut m = format!("unknown {what} `{given}`");
        match suggest(given, &allowed) {
            Some(s) => m.push_str(&format!("; did you mean `{s}`? allowed: ")),
            None => m.push_str("; allowed: "),
        }
        m.push_str(&allowed.join(", "));
        return CaseError::new(path, m);
    }
    if let Some(rest) = msg.strip_prefix("missing field `") {
        let field = rest.split('`').next().unwrap_or(rest);
        let key = join_key(&path, field);
        let m = if path.is_empty() { "required section is missing" } else { "required key is missing" };
        return CaseError::new(key, m);
    }
    if let Some(rest) = msg.strip_prefix("invalid type: string \"") {
        if let Some((s, expected)) = rest.rsplit_once("\", expected ") {
            if matches!(expected, "f64" | "f32") {
                if let Ok(f) = s.trim().parse::<f64>() {
                    if !f.is_finite() {
                        return CaseError::new(
                            path,
                            format!("{s} is not allowed; numbers must be finite (|x| < 1.8e308)"),
                        );
                    }
                }
            }
        }
    }
    CaseError::new(path, msg)
}

// ------------------------------------------------------------------------------------------------
// --set overrides
// ------------------------------------------------------------------------------------------------

/// Applies one `key.path=value` override to a YAML tree. The path is dot-separated with numeric
/// list indices (`bodies.0.disc.radius`); the value is parsed as YAML; missing intermediate
/// mappings are created. Under `petsc`, a key matches an existing option with or without `-`.
pub fn apply_set(root: &mut Value, set: &str) -> Result<(), CaseError> {
    let Some((path, raw)) = set.split_once('=') else {
        return Err(CaseError::new(
            "--set",
            format!("`{set}` is not allowed; must be key.path=value (e.g. time.dt=0.005)"),
        ));
    };
    let path = path.trim();
    let segs: Vec<&str> = path.split('.').collect();
    if path.is_empty() || segs.iter().any(|s| s.is_empty()) {
        return Err(CaseError::new(
            "--set",
            format!(
                "`{set}` is not allowed; the key path `{path}` must be non-empty names or \
                 indices separated by single dots"
            ),
        ));
    }
    let value: Value = serde_yaml::from_str(raw)
        .map_err(|e| CaseError::new(path, format!("--set value `{raw}` is not valid YAML: {e}")))?;
    let value = untag(value);

    let mut node: &mut Value = root;
    for (i, seg) in segs.iter().enumerate() {
        let last = i + 1 == segs.len();
        let here = if i == 0 { "the case".to_string() } else { format!("`{}`", segs[..i].join(".")) };
        let is_index = seg.bytes().all(|b| b.is_ascii_digit());
        if node.is_null() && !is_index {
            *node = Value::Mapping(Mapping::new());
        }
        match node {
            Value::Mapping(m) => {
                if is_index {
                    return Err(CaseError::new(
                        path,
                        format!("--set: {here} is a mapping, not a list; it cannot be indexed with {seg}"),
                    ));
                }
                let mut key = Value::String(seg.to_string());
                if i == 1 && segs[0] == "petsc" {
                    let want = normalise_petsc_key(seg);
                    if let Some(k) =
                        m.keys().find(|k| k.as_str().map(normalise_petsc_key).as_deref() == Some(&want))
                    {
                        key = k.clone();
                    }
                }
                if last {
                    m.insert(key, value);
                    return Ok(());
                }
                node = m.entry(key).or_insert(Value::Null);
            }
            Value::Sequence(s) => {
                let len = s.len();
                if !is_index {
                    return Err(CaseError::new(
                        path,
                        format!("--set: {here} is a list; index it with a number (0..{len}), not `{seg}`"),
                    ));
                }
                let slot = seg.parse::<usize>().ok().and_then(|idx| s.get_mut(idx));
                let Some(slot) = slot else {
                    return Err(CaseError::new(
                        path,
                        format!("--set: index {seg} is out of range; {here} has {len} entries"),
                    ));
                };
                if last {
                    *slot = value;
                    return Ok(());
                }
                node = slot;
            }
            other => {
                let what = if is_index { "a list" } else { "a mapping" };
                let shown = match other {
                    Value::Bool(_) | Value::Number(_) | Value::String(_) => {
                        format!("{} ({})", kind_of(other), short(other))
                    }
                    _ => kind_of(other).to_string(),
                };
                return Err(CaseError::new(
                    path,
                    format!("--set: {here} is {shown}, not {what}; it cannot be indexed with `{seg}`"),
                ));
            }
        }
    }
    Ok(())
}

// ------------------------------------------------------------------------------------------------
// Small checks and formatting
// ------------------------------------------------------------------------------------------------

/// Formats a number for messages: `-0.01`, `1e-10`, `NaN`, `inf`.
pub fn fmt_num(v: f64) -> String {
    if v.is_nan() {
        "NaN".to_string()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.to_string()
    } else if v != 0.0 && (v.abs() < 1e-4 || v.abs() >= 1e7) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `v` rounded to `digits` significant digits (for derived numbers in messages).
fn round_sig(v: f64, digits: usize) -> f64 {
    format!("{v:.*e}", digits.saturating_sub(1)).parse().unwrap_or(v)
}

fn fmt_pt(p: [f64; 2]) -> String {
    format!("[{}, {}]", fmt_num(p[0]), fmt_num(p[1]))
}

fn check_finite(key: &str, v: f64) -> Result<(), CaseError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(CaseError::new(key, format!("{} is not allowed; must be a finite number", fmt_num(v))))
    }
}

fn check_finite_pt(key: &str, p: [f64; 2]) -> Result<(), CaseError> {
    for (i, &x) in p.iter().enumerate() {
        check_finite(&format!("{key}[{i}]"), x)?;
    }
    Ok(())
}

fn check_positive(key: &str, v: f64) -> Result<(), CaseError> {
    check_finite(key, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(CaseError::new(key, format!("{} is not allowed; must be > 0", fmt_num(v))))
    }
}

fn check_non_negative(key: &str, v: f64) -> Result<(), CaseError> {
    check_finite(key, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(CaseError::new(key, format!("{} is not allowed; must be >= 0", fmt_num(v))))
    }
}

/// `lo < v < hi`.
fn check_open_interval(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), CaseError> {
    check_finite(key, v)?;
    if lo < v && v < hi {
        Ok(())
    } else {
        Err(CaseError::new(
            key,
            format!(
                "{} is not allowed; must be in ({}, {}) (both ends excluded)",
                fmt_num(v),
                fmt_num(lo),
                fmt_num(hi)
            ),
        ))
    }
}

fn both_problems_error() -> CaseError {
    CaseError::new(
        "velocity",
        "`velocity` and `material` are both given; give exactly one: `velocity:` for the \
         transport problem (a prescribed velocity) or `material:` for the solid-mechanics problem",
    )
}

fn mechanics_only_error(key: &str) -> CaseError {
    CaseError::new(key, "only for the solid-mechanics problem (remove `velocity:` to solve it)")
}

/// `upper[i] > lower[i]` for each component.
fn check_above(key: &str, upper: [f64; 2], lower_key: &str, lower: [f64; 2]) -> Result<(), CaseError> {
    for i in 0..2 {
        if upper[i] <= lower[i] || upper[i].is_nan() || lower[i].is_nan() {
            return Err(CaseError::new(
                format!("{key}[{i}]"),
                format!(
                    "{} is not allowed; must be > {lower_key}[{i}] = {}",
                    fmt_num(upper[i]),
                    fmt_num(lower[i])
                ),
            ));
        }
    }
    Ok(())
}

// ------------------------------------------------------------------------------------------------
// Tests
// ------------------------------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;

    const VALID: &str = "\
name: translate-disc        # optional; default = file stem of the case file
domain:
  lower: [0.0, 0.0]         # m, box corner
  upper: [1.0, 1.0]
mesh:
  cells: [32, 32]
  element: quad
  refine: 1
bodies:
  - disc: {center: [0.3, 0.5], radius: 0.15}
  - rectangle: {lower: [0.1, 0.1], upper: [0.4, 0.3]}
phase_field:
  width_cells: 1.5
velocity:
  uniform: [0.2, 0.0]
time:
  t_end: 1.0
  dt: 0.01
  adaptive: true
  dt_max: null
  rtol: 1.0e-4
  max_steps: 1000000
output:
  fields: true
petsc:
  ksp_type: preonly
  -pc_type: lu
  snes_rtol: 1e-8
  snes_monitor:
  ts_adapt_monitor: ''
  snes_max_it: 20
  ts_exact_final_time: true
";

    const MINIMAL: &str = "\
domain: {lower: [0, 0], upper: [2, 1]}
mesh: {cells: [20, 10]}
bodies: [{disc: {center: [0.5, 0.5], radius: 0.2}}]
velocity: {rotation: {center: [1, 0.5], omega: 1}}
time: {t_end: 2, dt: 0.1}
";

    const MECH: &str = "\
name: stretch-bar
domain: {lower: [0.0, 0.0], upper: [1.2, 1.0]}
mesh: {cells: [24, 20], refine: 1}
bodies:
  - rectangle: {lower: [0.2, 0.4], upper: [1.0, 0.6]}
  - disc: {center: [0.6, 0.8], radius: 0.1}
phase_field:
  width_cells: 1.5
  heaviside: {center: 0.5, width: 0.1, kind: rescaled}
  relaxation: {mobility: 2.0, epsilon: auto}
  solid_threshold: 1.0e-3
material:                 # compressible neo-Hookean
  shear: 1.0e4
  bulk: 1.0e6
  density: 1000.0
background:
  viscosity: 2.0e-3
gravity: [0.0, -9.81]
drives:
  - region: {lower: [0.8, 0.4], upper: [1.0, 0.6]}
    velocity: [0.1, 0.0]
    release: 0.5
  - region: {lower: [0.2, 0.4], upper: [0.3, 0.6]}
    velocity: [0.0, 0.0]
    relaxation_time: 1.0e-4
    smoothing: 3
points:
  - name: tip
    at: [0.95, 0.5]
  - name: disc_centre
    at: [0.6, 0.8]
time:
  t_end: 1.0
  dt: 1.0e-4
solver:
  volumetric: full
  convection: false
output:
  fields: true
petsc:
  snes_rtol: 1e-8
";

    const MECH_MINIMAL: &str = "\
domain: {lower: [0, 0], upper: [1, 1]}
mesh: {cells: [10, 10]}
bodies: [{disc: {center: [0.5, 0.5], radius: 0.2}}]
material: {shear: 1.0e4, bulk: 1.0e6, density: 1000}
time: {t_end: 2, dt: 0.01}
";

    /// The top-level keys, as listed by unknown-key errors.
    const TOP: &str = "name, domain, mesh, bodies, phase_field, stabilization, velocity, material, \
                       background, gravity, contact, time, drives, points, solver, mms, output, petsc";

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    fn err(yaml: &str, sets: &[&str]) -> String {
        match parse(yaml, "test", &s(sets)) {
            Ok(c) => panic!("expected an error, got {c:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn valid_case_parses_and_resolves_defaults() {
        let c = parse(VALID, "ignored", &[]).unwrap();
        assert_eq!(c.name, "translate-disc");
        assert_eq!(c.domain.upper, [1.0, 1.0]);
        assert_eq!(c.mesh.cells, [32, 32]);
        assert_eq!(c.mesh.element, Element::Quad);
        assert_eq!(c.mesh.refine, 1);
        assert_eq!(c.bodies.len(), 2);
        assert_eq!(c.bodies[0], Body::Disc { center: [0.3, 0.5], radius: 0.15 });
        assert_eq!(c.phase_field.width_cells, Some(1.5));
        assert_eq!(c.phase_field.width, None);
        assert_eq!(c.velocity, Some(Velocity::Uniform([0.2, 0.0])));
        assert_eq!(c.time.dt_min, 1e-7);
        assert_eq!(c.time.dt_max, None);
        assert_eq!(c.time.atol, 1e-4);
        assert_eq!(c.output.dir, PathBuf::from("out/translate-disc"));
        assert!((c.output.interval - 0.1).abs() < 1e-15);
        assert!(c.output.fields);
        assert_eq!(
            c.petsc.0,
            vec![
                ("-ksp_type".to_string(), "preonly".to_string()),
                ("-pc_type".to_string(), "lu".to_string()),
                ("-snes_rtol".to_string(), "1e-8".to_string()),
                ("-snes_monitor".to_string(), "".to_string()),
                ("-ts_adapt_monitor".to_string(), "".to_string()),
                ("-snes_max_it".to_string(), "20".to_string()),
                ("-ts_exact_final_time".to_string(), "true".to_string()),
            ]
        );
        assert_eq!(c.petsc.get("pc_type"), Some("lu"));
        assert_eq!(&c.petsc.args()[..4], &["-ksp_type", "preonly", "-pc_type", "lu"]);
        let h = c.cell_size();
        assert!((h[0] - 1.0 / 64.0).abs() < 1e-15 && (h[1] - 1.0 / 64.0).abs() < 1e-15);
        assert!((c.interface_width() - 1.5 / 64.0).abs() < 1e-15);
        // φ₀ is 1 deep inside, ½ on the boundary, 0 far outside.
        assert!(c.initial_phase([0.3, 0.5]) > 0.999);
        assert!((c.initial_phase([0.45, 0.5]) - 0.5).abs() < 1e-12);
        assert!(c.initial_phase([0.9, 0.9]) < 1e-6);
        assert!(c.signed_distance([0.25, 0.2]) < 0.0);
    }

    #[test]
    fn minimal_case_fills_all_defaults() {
        let c = parse(MINIMAL, "spin", &[]).unwrap();
        assert_eq!(c.name, "spin");
        assert_eq!(c.mesh.element, Element::Quad);
        assert_eq!(c.mesh.refine, 0);
        assert_eq!(c.phase_field, PhaseField::default());
        assert!(c.time.adaptive);
        assert_eq!(c.time.dt_min, 2e-7);
        assert_eq!(c.time.rtol, 1e-4);
        assert_eq!(c.time.max_steps, 1_000_000);
        assert_eq!(c.output.dir, PathBuf::from("out/spin"));
        assert_eq!(c.output.interval, 0.2);
        assert!(c.output.fields);
        assert!(c.petsc.is_empty());
        assert_eq!(c.cell_size(), [0.1, 0.1]);
        assert!((c.interface_width() - 0.1).abs() < 1e-15);
        let v = c.velocity.as_ref().unwrap().at([1.0, 1.5]);
        assert_eq!(v, [-1.0, 0.0]); // counter-clockwise
                                    // Width in metres instead.
        let c = parse(MINIMAL, "spin", &s(&["phase_field.width=0.03"])).unwrap();
        assert_eq!(c.phase_field.width, Some(0.03));
        assert_eq!(c.phase_field.width_cells, None);
        assert_eq!(c.interface_width(), 0.03);
        // Tagged enum form is accepted too.
        let tagged = MINIMAL.replace("{disc: {center", "!disc {center");
        let tagged = tagged.replace("radius: 0.2}}]", "radius: 0.2}]");
        assert_eq!(parse(&tagged, "spin", &[]).unwrap().bodies, c.bodies);
    }

    #[test]
    fn round_trip_to_yaml_and_json() {
        for text in [VALID, MINIMAL] {
            let c = parse(text, "rt", &[]).unwrap();
            let y = c.to_yaml();
            assert!(y.contains("- disc:"), "{y}");
            assert!(y.contains("  lower: [0"), "{y}");
            assert!(!y.contains('!'), "{y}");
            let back = parse(&y, "other-name", &[]).unwrap_or_else(|e| panic!("{e}\n{y}"));
            assert_eq!(back, c, "{y}");
            let j = c.to_json();
            assert_eq!(j["name"], serde_json::json!(c.name));
            assert_eq!(j["time"]["t_end"], serde_json::json!(c.time.t_end));
        }
        let c = parse(VALID, "rt", &[]).unwrap();
        let j = c.to_json();
        assert_eq!(j["bodies"][0]["disc"]["radius"], serde_json::json!(0.15));
        assert_eq!(j["velocity"]["uniform"], serde_json::json!([0.2, 0.0]));
        assert_eq!(j["petsc"]["-pc_type"], serde_json::json!("lu"));
        assert_eq!(j["petsc"]["-snes_monitor"], serde_json::Value::Null);
    }

    #[test]
    fn unknown_keys_get_suggestions() {
        assert_eq!(
            err(&VALID.replace("  cells:", "  cels:"), &[]),
            "mesh.cels: unknown key `cels`; did you mean `cells`? allowed: cells, element, refine"
        );
        assert_eq!(
            err(&VALID.replace("time:", "tiem:"), &[]),
            format!("tiem: unknown key `tiem`; did you mean `time`? allowed: {TOP}")
        );
        assert_eq!(
            err(&format!("{VALID}colour: red\n"), &[]),
            format!("colour: unknown key `colour`; allowed: {TOP}")
        );
        assert_eq!(
            err(&VALID.replace("radius: 0.15", "radius: 0.15, radus: 1"), &[]),
            "bodies[0].disc.radus: unknown key `radus`; did you mean `radius`? allowed: center, radius"
        );
        assert_eq!(
            err(&VALID.replace("- disc:", "- disk:"), &[]),
            "bodies[0]: unknown body kind `disk`; did you mean `disc`? allowed: disc, rectangle"
        );
        assert_eq!(
            err(&VALID.replace("element: quad", "element: hex"), &[]),
            "mesh.element: unknown element `hex`; allowed: quad, tri"
        );
    }

    #[test]
    fn enum_shape_errors() {
        assert_eq!(
            err(VALID, &["velocity={uniform: [1, 0], rotation: {center: [0, 0], omega: 1}}"]),
            "velocity: found 2 keys (uniform, rotation); give exactly one of `uniform`, `rotation`"
        );
        assert_eq!(
            err(VALID, &["velocity={}"]),
            "velocity: found an empty mapping; give exactly one of `uniform`, `rotation`"
        );
        assert_eq!(
            err(VALID, &["velocity=[1, 2]"]),
            "velocity: invalid type: sequence, expected one of `uniform`, `rotation` (e.g. `uniform: ...`)"
        );
        assert_eq!(
            err(VALID, &["velocity.uniform=[1, 2, 3]"]),
            "velocity.uniform: invalid length 3, expected a list of 2 entries"
        );
        assert_eq!(
            err(VALID, &["velocity=uniform"]),
            "velocity.uniform: invalid type: unit variant, expected a value after the kind (e.g. `uniform: [0.1, 0]`)"
        );
        assert_eq!(
            err(&format!("{VALID}\"a.b\": 1\n"), &[]),
            format!("a.b: unknown key `a.b`; allowed: {TOP}")
        );
        assert_eq!(
            err(VALID, &["mesh.element=Quad"]),
            "mesh.element: unknown element `Quad`; did you mean `quad`? allowed: quad, tri"
        );
        assert_eq!(err(VALID, &["time="]), "time.t_end: required key is missing");
        assert_eq!(
            err(VALID, &["mesh.element=null"]),
            "mesh.element: a value is missing (null); give one of `quad`, `tri`"
        );
        assert_eq!(
            err(MECH, &["solver.volumetric="]),
            "solver.volumetric: a value is missing (null); give one of `reduced`, `full`"
        );
    }

    #[test]
    fn round_trip_awkward_strings() {
        let names = [
            "a: b # c",
            "x\ny",
            "- dash",
            "null",
            "true",
            "1.5",
            "'q'",
            "\"dq\"",
            "é ü 漢",
            "[x]",
            "{y}",
            "!tag",
            "&anchor",
            "*alias",
            "  padded  ",
            "tab\there",
            "%percent",
            "a long name with many words that a YAML emitter might want to fold over several \
             lines because it is longer than eighty characters",
        ];
        for name in names {
            let mut c = parse(VALID, "t", &[]).unwrap();
            c.name = name.to_string();
            c.output.dir = PathBuf::from(format!("out/{name}"));
            if !name.chars().any(char::is_control) {
                c.petsc.set("options_left", name);
            }
            c.petsc.set("x:y", "");
            c.validate().unwrap();
            let y = c.to_yaml();
            let back = parse(&y, "t", &[]).unwrap_or_else(|e| panic!("{e}\n{y}"));
            assert_eq!(back, c, "{y}");
        }
    }

    #[test]
    fn type_errors_name_the_path() {
        assert_eq!(
            err(&VALID.replace("dt: 0.01", "dt: abc"), &[]),
            "time.dt: invalid type: string \"abc\", expected f64"
        );
        assert_eq!(
            err(&VALID.replace("cells: [32, 32]", "cells: [32, x]"), &[]),
            "mesh.cells[1]: invalid type: string \"x\", expected u32"
        );
        assert_eq!(
            err(&VALID.replace("cells: [32, 32]", "cells: [32]"), &[]),
            "mesh.cells: invalid length 1, expected a list of 2 entries"
        );
        assert_eq!(
            err(&VALID.replace("radius: 0.15", "radius: 1e400"), &[]),
            "bodies[0].disc.radius: 1e400 is not allowed; numbers must be finite (|x| < 1.8e308)"
        );
        let e = err(
            &VALID.replace(
                "  uniform: [0.2, 0.0]",
                "  uniform: [0.2, 0.0]\n  rotation: {center: [0, 0], omega: 1}",
            ),
            &[],
        );
        assert!(e.starts_with("velocity: ") && e.contains("exactly one"), "{e}");
        let e = err(&VALID.replace("snes_max_it: 20", "snes_max_it: [1, 2]"), &[]);
        assert!(e.starts_with("petsc.snes_max_it: invalid type: sequence"), "{e}");
        assert_eq!(
            err(&VALID.replace("-pc_type: lu", "-pc_type: lu\n  pc_type: ilu"), &[]),
            "petsc: option `-pc_type` is given twice (with and without the leading '-'); give \
             each option once"
        );
        assert_eq!(
            err("domain: {lower: [0, 0], upper: [1, 1]}\n1: x\n", &[]),
            "key 1 (a number) is not allowed; keys must be names"
        );
    }

    #[test]
    fn missing_sections_and_keys() {
        assert_eq!(
            err(&MINIMAL.replace("time: {t_end: 2, dt: 0.1}\n", ""), &[]),
            "time: required section is missing"
        );
        assert_eq!(err(&MINIMAL.replace("t_end: 2, ", ""), &[]), "time.t_end: required key is missing");
        assert!(err("", &[]).contains("is empty"));
        assert!(err("- a\n- b\n", &[]).contains("must be a mapping of sections"));
    }

    #[test]
    fn range_errors_name_key_value_and_rule() {
        assert_eq!(
            err(&VALID.replace("dt: 0.01", "dt: -0.01"), &[]),
            "time.dt: -0.01 is not allowed; must be > 0"
        );
        assert_eq!(
            err(&VALID.replace("dt: 0.01", "dt: 2"), &[]),
            "time.dt: 2 is not allowed; must be <= time.t_end = 1"
        );
        assert_eq!(
            err(VALID, &["time.dt_max=0.001"]),
            "time.dt_max: 0.001 is not allowed; must be >= time.dt = 0.01 (or null for no limit)"
        );
        assert_eq!(
            err(VALID, &["time.dt_min=0.1"]),
            "time.dt_min: 0.1 is not allowed; must be <= time.dt = 0.01"
        );
        assert_eq!(
            err(VALID, &["time.adaptive=false", "time.max_steps=10"]),
            "time.max_steps: 10 is not allowed; the fixed step time.dt = 0.01 needs 100 steps to \
             reach time.t_end = 1"
        );
        assert!(parse(VALID, "t", &s(&["time.adaptive=false", "time.max_steps=100"])).is_ok());
        assert_eq!(
            err(VALID, &["domain.upper=[1, 0]"]),
            "domain.upper[1]: 0 is not allowed; must be > domain.lower[1] = 0"
        );
        assert_eq!(
            err(VALID, &["mesh.cells=[0, 32]"]),
            "mesh.cells[0]: 0 is not allowed; must be in 1..=4096"
        );
        assert_eq!(
            err(VALID, &["mesh.cells.1=5000"]),
            "mesh.cells[1]: 5000 is not allowed; must be in 1..=4096"
        );
        assert_eq!(err(VALID, &["mesh.refine=7"]), "mesh.refine: 7 is not allowed; must be in 0..=6");
        assert_eq!(
            err(VALID, &["bodies.1.rectangle.upper=[0.05, 0.3]"]),
            "bodies[1].rectangle.upper[0]: 0.05 is not allowed; must be > bodies[1].rectangle.lower[0] = 0.1"
        );
        assert_eq!(
            err(VALID, &["bodies.0.disc.radius=0"]),
            "bodies[0].disc.radius: 0 is not allowed; must be > 0"
        );
        assert_eq!(
            err(VALID, &["bodies=[]"]),
            "bodies: an empty list is not allowed; give at least one body (disc or rectangle)"
        );
        assert_eq!(
            err(VALID, &["phase_field.width=0.02"]),
            "phase_field: both `width` and `width_cells` are given; give exactly one (width in m, \
             or width_cells in cells of the finest mesh)"
        );
        assert_eq!(
            err(VALID, &["phase_field.width_cells=-1"]),
            "phase_field.width_cells: -1 is not allowed; must be > 0"
        );
        assert_eq!(err(VALID, &["output.interval=0"]), "output.interval: 0 is not allowed; must be > 0");
        assert_eq!(
            err(VALID, &["output.dir=''"]),
            "output.dir: an empty path is not allowed; must name a directory"
        );
        assert_eq!(err(VALID, &["name=' '"]), "name: \" \" is not allowed; must be a non-empty name");
        assert_eq!(err(VALID, &["time.rtol=0"]), "time.rtol: 0 is not allowed; must be > 0");
        assert_eq!(err(VALID, &["time.max_steps=0"]), "time.max_steps: 0 is not allowed; must be >= 1");
        let e = err(VALID, &["petsc.ksp type=gmres"]);
        assert!(e.starts_with("petsc.-ksp type: option name \"-ksp type\" is not allowed"), "{e}");
        let e = err(VALID, &["petsc.--x=1"]);
        assert!(e.starts_with("petsc.--x: option name"), "{e}");
    }

    #[test]
    fn missing_file_names_the_path() {
        let p = Path::new("/nonexistent/dir/no-such-case.yaml");
        let e = load(p, &[]).unwrap_err();
        assert_eq!(e.key, "");
        assert!(
            e.to_string().starts_with("cannot read case file `/nonexistent/dir/no-such-case.yaml`: "),
            "{e}"
        );
    }

    #[test]
    fn load_uses_file_stem_and_reports_yaml_location() {
        let dir = std::env::temp_dir().join(format!("rmt-case-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("my-disc.yaml");
        std::fs::write(&p, VALID.replace("name: translate-disc", "")).unwrap();
        let c = load(&p, &s(&["mesh.refine=0"])).unwrap();
        assert_eq!(c.name, "my-disc");
        assert_eq!(c.output.dir, PathBuf::from("out/my-disc"));
        assert_eq!(c.mesh.refine, 0);
        let bad = dir.join("bad.yaml");
        std::fs::write(&bad, "domain:\n  lower: [0, 0\n  upper: [1, 1]\nmesh: {cells: [1, 1]}\n").unwrap();
        let e = load(&bad, &[]).unwrap_err().to_string();
        assert!(e.starts_with(&format!("{}: malformed YAML at line ", bad.display())), "{e}");
        assert!(e.contains("column"), "{e}");
        let e = err("a: 1\na: 2\n", &[]);
        assert_eq!(
            e,
            "case `test`: a key is given twice in the mapping that starts at line 1, column 1: \
             duplicate entry with key \"a\""
        );
        let e = err(&VALID.replace("refine: 1", "refine: 99999999999999999999"), &[]);
        assert_eq!(
            e,
            "case `test`: malformed YAML at line 8, column 11: mesh.refine: integer \
             99999999999999999999 is out of range; integers must fit in 64 bits (write a float \
             such as 1e20 where a real number is meant)"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn set_overrides() {
        let c = parse(
            VALID,
            "t",
            &s(&[
                "time.dt=0.005",
                "mesh.cells=[64, 48]",
                "bodies.0.disc.radius=0.2",
                "bodies.1.rectangle.lower.1=0.05",
                "time.adaptive=false",
                "petsc.pc_type=ilu",
                "petsc.snes_type=newtonls",
                "petsc.-ts_monitor=",
                "velocity={rotation: {center: [0.5, 0.5], omega: 2}}",
                "name=renamed",
            ]),
        )
        .unwrap();
        assert_eq!(c.time.dt, 0.005);
        assert_eq!(c.mesh.cells, [64, 48]);
        assert_eq!(c.bodies[0], Body::Disc { center: [0.3, 0.5], radius: 0.2 });
        assert_eq!(c.bodies[1], Body::Rectangle { lower: [0.1, 0.05], upper: [0.4, 0.3] });
        assert!(!c.time.adaptive);
        // -pc_type replaced in place (file had `-pc_type`), new options appended.
        assert_eq!(c.petsc.0[1], ("-pc_type".to_string(), "ilu".to_string()));
        assert_eq!(c.petsc.get("snes_type"), Some("newtonls"));
        assert_eq!(c.petsc.get("-ts_monitor"), Some(""));
        assert_eq!(c.velocity, Some(Velocity::Rotation { center: [0.5, 0.5], omega: 2.0 }));
        assert_eq!(c.name, "renamed");
        assert_eq!(c.output.dir, PathBuf::from("out/renamed"));
        // Creating sections that are absent.
        let c = parse(MINIMAL, "m", &s(&["petsc.ksp_type=gmres", "output.interval=0.5"])).unwrap();
        assert_eq!(c.petsc.0, vec![("-ksp_type".to_string(), "gmres".to_string())]);
        assert_eq!(c.output.interval, 0.5);
        // Creating the whole case from nothing but overrides.
        let c = parse(
            "",
            "from-sets",
            &s(&[
                "domain={lower: [0, 0], upper: [1, 1]}",
                "mesh.cells=[8, 8]",
                "bodies=[{disc: {center: [0.5, 0.5], radius: 0.1}}]",
                "velocity.uniform=[1, 0]",
                "time.t_end=1",
                "time.dt=0.1",
            ]),
        )
        .unwrap();
        assert_eq!(c.mesh.cells, [8, 8]);
    }

    #[test]
    fn set_errors() {
        assert_eq!(
            err(VALID, &["time.dt"]),
            "--set: `time.dt` is not allowed; must be key.path=value (e.g. time.dt=0.005)"
        );
        assert!(err(VALID, &["=1"]).starts_with("--set: `=1` is not allowed"));
        assert!(err(VALID, &["time..dt=1"]).starts_with("--set: `time..dt=1` is not allowed"));
        assert_eq!(
            err(VALID, &["bodies.5.disc.radius=0.2"]),
            "bodies.5.disc.radius: --set: index 5 is out of range; `bodies` has 2 entries"
        );
        assert_eq!(
            err(VALID, &["mesh.0=1"]),
            "mesh.0: --set: `mesh` is a mapping, not a list; it cannot be indexed with 0"
        );
        assert_eq!(
            err(VALID, &["time.dt.x=1"]),
            "time.dt.x: --set: `time.dt` is a number (0.01), not a mapping; it cannot be indexed with `x`"
        );
        assert_eq!(
            err(VALID, &["bodies.first=1"]),
            "bodies.first: --set: `bodies` is a list; index it with a number (0..2), not `first`"
        );
        assert!(
            err(VALID, &["mesh.cells=[1,"]).starts_with("mesh.cells: --set value `[1,` is not valid YAML")
        );
        assert_eq!(err(VALID, &["time.dt=abc"]), "time.dt: invalid type: string \"abc\", expected f64");
        assert_eq!(
            err(VALID, &["bodies.99999999999999999999999=1"]),
            "bodies.99999999999999999999999: --set: index 99999999999999999999999 is out of range; `bodies` has 2 entries"
        );
    }

    #[test]
    fn bodies_outside_the_domain() {
        assert_eq!(
            err(VALID, &["bodies.0.disc.center=[1.5, 0.5]", "bodies.0.disc.radius=0.4"]),
            "bodies[0].disc: the disc with center [1.5, 0.5] and radius 0.4 lies entirely outside \
             the domain [0, 0] .. [1, 1]; a body must overlap the domain (it may extend past its \
             boundary)"
        );
        assert_eq!(
            err(VALID, &["bodies.1.rectangle={lower: [-1, 0.2], upper: [0, 0.4]}"]),
            "bodies[1].rectangle: the rectangle from [-1, 0.2] to [0, 0.4] lies entirely outside \
             the domain [0, 0] .. [1, 1]; a body must overlap the domain (it may extend past its \
             boundary)"
        );
        // Outside near a corner, although its bounding box overlaps.
        assert!(err(VALID, &["bodies.0.disc={center: [1.3, 1.3], radius: 0.4}"])
            .starts_with("bodies[0].disc: the disc"));
        // Partly outside (a bar clamped in the wall) is fine.
        let c = parse(
            VALID,
            "t",
            &s(&[
                "bodies.1.rectangle={lower: [-0.2, 0.4], upper: [0.6, 0.6]}",
                "bodies.0.disc.center=[1.0, 0.5]",
            ]),
        )
        .unwrap();
        assert_eq!(c.bodies.len(), 2);
    }

    #[test]
    fn tri_is_rejected() {
        assert_eq!(
            err(&VALID.replace("element: quad", "element: tri"), &[]),
            "mesh.element: `tri` is not available yet (triangles arrive with interface-driven \
             refinement); allowed: quad"
        );
    }

    #[test]
    fn non_finite_numbers_are_rejected() {
        assert_eq!(
            err(&VALID.replace("radius: 0.15", "radius: .nan"), &[]),
            "bodies[0].disc.radius: NaN is not allowed; numbers must be finite"
        );
        assert_eq!(
            err(VALID, &["time.t_end=.inf"]),
            "time.t_end: inf is not allowed; numbers must be finite"
        );
        assert_eq!(
            err(VALID, &["petsc.snes_rtol=-.inf"]),
            "petsc.snes_rtol: -inf is not allowed; numbers must be finite"
        );
        assert_eq!(
            err(VALID, &["velocity.uniform=[.nan, 0]"]),
            "velocity.uniform[0]: NaN is not allowed; numbers must be finite"
        );
        // Also for a case built in code.
        let mut c = parse(VALID, "t", &[]).unwrap();
        c.time.rtol = f64::NAN;
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "time.rtol: NaN is not allowed; must be a finite number"
        );
    }

    #[test]
    fn mechanics_case_parses_and_resolves_defaults() {
        let c = parse(MECH, "ignored", &[]).unwrap();
        assert!(c.is_mechanics());
        assert_eq!(c.velocity, None);
        assert_eq!(c.material, Some(Material { shear: 1e4, bulk: 1e6, density: 1000.0 }));
        assert_eq!(c.background, Background { density: 1.0, viscosity: 2e-3, bulk_viscosity: 0.0 });
        assert_eq!(c.background_density(), Some(1.0));
        assert_eq!(c.background_viscosity(), Some(2e-3));
        assert_eq!(c.gravity, Some([0.0, -9.81]));
        assert_eq!(c.phase_field.heaviside, Heaviside::default());
        assert_eq!(c.phase_field.relaxation, Some(Relaxation { mobility: 2.0, epsilon: Epsilon::Auto }));
        assert_eq!(c.epsilon(), Some(c.interface_width()));
        assert!((c.interface_width() - 1.5 * 0.025).abs() < 1e-15);
        assert_eq!(c.phase_field.solid_threshold, 1e-3);
        assert_eq!(c.drives.len(), 2);
        assert_eq!(
            c.drives[0],
            Drive {
                region: Region { lower: [0.8, 0.4], upper: [1.0, 0.6] },
                velocity: [0.1, 0.0],
                release: Some(0.5),
                // one pressure-wave transit of a cell: h / √((κ + 4G/3)/ρ_s)
                relaxation_time: c.drives[0].relaxation_time,
                smoothing: 2.0,
            }
        );
        let tau = 0.025 / ((1e6 + 4.0 * 1e4 / 3.0) / 1000.0f64).sqrt();
        assert!((c.drives[0].relaxation_time - tau).abs() <= 1e-12 * tau);
        assert_eq!(c.drives[1].release, None);
        assert_eq!(c.drives[1].relaxation_time, 1e-4);
        assert_eq!(c.drives[1].smoothing, 3.0);
        assert_eq!(
            c.points,
            vec![
                Point { name: "tip".into(), at: [0.95, 0.5] },
                Point { name: "disc_centre".into(), at: [0.6, 0.8] },
            ]
        );
        assert_eq!(
            c.solver,
            Solver {
                volumetric: Volumetric::Full,
                convection: false,
                density: DensityMode::Pointwise,
                background_map: BackgroundMap::Transport,
                background_map_diffusion: 1.0,
                method: Method::Eulerian,
                wall_values: WallValues::Galerkin,
            }
        );
        let h = c.phase_field.heaviside.to_physics();
        assert_eq!(h.value(0.0), 0.0);
        assert_eq!(h.value(1.0), 1.0);

        // Everything at its default.
        let c = parse(MECH_MINIMAL, "drop", &[]).unwrap();
        assert!(c.is_mechanics());
        assert_eq!(c.phase_field, PhaseField::default());
        assert_eq!(c.phase_field.heaviside.kind, HeavisideKind::Rescaled);
        assert_eq!((c.phase_field.heaviside.center, c.phase_field.heaviside.width), (0.5, 0.1));
        assert_eq!(c.epsilon(), None);
        assert_eq!(c.background, Background { density: 1.0, viscosity: 1e-3, bulk_viscosity: 0.0 });
        assert_eq!(c.gravity, None);
        assert!(c.drives.is_empty() && c.points.is_empty());
        assert_eq!(c.solver, Solver::default());
        assert_eq!(c.solver.volumetric, Volumetric::Reduced);
        assert!(c.solver.convection);
        assert_eq!(c.solver.background_map, BackgroundMap::Transport);
        // Defaults that depend on other values, also when given as null.
        let c = parse(
            MECH_MINIMAL,
            "drop",
            &s(&[
                "drives=[{region: {lower: [0.5, 0.5], upper: [1, 1]}, velocity: [0, 1], relaxation_time: null}]",
                "background={density: null, viscosity: 0}",
                "phase_field.relaxation={epsilon: 2.5e-3}",
                "phase_field.heaviside=null",
                "solver=null",
                "points=null",
            ]),
        )
        .unwrap();
        let m = c.material.clone().unwrap();
        let h = c.cell_size()[0].min(c.cell_size()[1]);
        let tau = h / ((m.bulk + 4.0 * m.shear / 3.0) / m.density).sqrt();
        assert!((c.drives[0].relaxation_time - tau).abs() <= 1e-15 * tau);
        assert_eq!(c.background, Background { density: 1.0, viscosity: 0.0, bulk_viscosity: 0.0 });
        assert_eq!(c.epsilon(), Some(2.5e-3));
        assert_eq!(c.phase_field.relaxation.as_ref().unwrap().mobility, 1.0);
        assert_eq!(c.phase_field.heaviside, Heaviside::default());
        assert_eq!(c.solver, Solver::default());
        assert!(c.points.is_empty());
        // `velocity: null` is no velocity.
        let c2 = parse(&format!("{MECH_MINIMAL}velocity: null\n"), "drop", &[]).unwrap();
        assert!(c2.is_mechanics());
        // The transport problem has none of it.
        let t = parse(VALID, "t", &[]).unwrap();
        assert!(!t.is_mechanics());
        assert_eq!(t.background_density(), None);
        assert_eq!(t.background_viscosity(), None);
        assert_eq!(t.epsilon(), None);
        assert_eq!(t.material, None);
        assert_eq!(t.background, Background::default());
        assert_eq!(t.solver, Solver::default());
    }

    #[test]
    fn exactly_one_problem() {
        let both = "velocity: `velocity` and `material` are both given; give exactly one: \
                    `velocity:` for the transport problem (a prescribed velocity) or `material:` \
                    for the solid-mechanics problem";
        assert_eq!(err(VALID, &["material={shear: 1, bulk: 100, density: 1}"]), both);
        assert_eq!(err(MECH, &["velocity.uniform=[1, 0]"]), both);
        assert_eq!(err(VALID, &["material=null"]), both);
        // Also for a case built in code.
        let mut c = parse(VALID, "t", &[]).unwrap();
        c.material = parse(MECH, "m", &[]).unwrap().material;
        assert_eq!(c.validate().unwrap_err().to_string(), both);
        let neither = "velocity: neither `velocity` nor `material` is given; give exactly one: \
                       `velocity:` for the transport problem (a prescribed velocity) or \
                       `material:` for the solid-mechanics problem";
        assert_eq!(
            err(&MINIMAL.replace("velocity: {rotation: {center: [1, 0.5], omega: 1}}\n", ""), &[]),
            neither
        );
        assert_eq!(err(VALID, &["velocity=null"]), neither);
        c.material = None;
        c.velocity = None;
        assert_eq!(c.validate().unwrap_err().to_string(), neither);
        // The sections of the solid-mechanics problem are not for the transport problem, even
        // when empty.
        for (set, key) in [
            ("background={viscosity: 1}", "background"),
            ("background=null", "background"),
            ("gravity=[0, -9.81]", "gravity"),
            ("gravity=null", "gravity"),
            ("drives=[]", "drives"),
            ("points=[{name: a, at: [0.3, 0.5]}]", "points"),
            ("solver.convection=false", "solver"),
        ] {
            assert_eq!(
                err(VALID, &[set]),
                format!("{key}: only for the solid-mechanics problem (remove `velocity:` to solve it)"),
                "{set}"
            );
        }
        let mut c = parse(VALID, "t", &[]).unwrap();
        c.gravity = Some([0.0, -1.0]);
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "gravity: only for the solid-mechanics problem (remove `velocity:` to solve it)"
        );
        c.gravity = None;
        c.solver.density = DensityMode::Field;
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "solver: only for the solid-mechanics problem (remove `velocity:` to solve it)"
        );
        // Phase-field relaxation is valid for transport too.
        let c = parse(VALID, "t", &s(&["phase_field.relaxation={mobility: 0.5, epsilon: 1e-4}"])).unwrap();
        assert_eq!(c.epsilon(), Some(1e-4));
        let c = parse(VALID, "t", &s(&["phase_field.relaxation={}"])).unwrap();
        assert_eq!(c.phase_field.relaxation, Some(Relaxation::default()));
        assert_eq!(c.epsilon(), Some(c.interface_width()));
        // A misspelt `material` gets its suggestion rather than "neither".
        assert!(
            err(&MECH.replace("material:", "materal:"), &[])
                .starts_with("materal: unknown key `materal`; did you mean `material`? allowed: "),
            "{}",
            err(&MECH.replace("material:", "materal:"), &[])
        );
    }

    #[test]
    fn mechanics_range_errors_name_key_value_and_rule() {
        let cases: &[(&[&str], &str)] = &[
            (&["material.shear=0"], "material.shear: 0 is not allowed; must be > 0"),
            (&["material.shear=-1e4"], "material.shear: -10000 is not allowed; must be > 0"),
            (&["material.bulk=0"], "material.bulk: 0 is not allowed; must be > 0"),
            (&["material.bulk=-5"], "material.bulk: -5 is not allowed; must be > 0"),
            (&["material.density=0"], "material.density: 0 is not allowed; must be > 0"),
            (&["material.density=-1"], "material.density: -1 is not allowed; must be > 0"),
            (
                &["background={density: 0, viscosity: 0}"],
                "background: density 0 and viscosity 0 leave the velocity undetermined outside \
                 the solid (formulation §4.1); give a positive density or viscosity",
            ),
            (&["background.density=-1"], "background.density: -1 is not allowed; must be >= 0"),
            (&["background.viscosity=-0.5"], "background.viscosity: -0.5 is not allowed; must be >= 0"),
            (
                &["phase_field.relaxation.epsilon=0"],
                "phase_field.relaxation.epsilon: 0 is not allowed; must be > 0 (a length in m) \
                 or `auto`",
            ),
            (
                &["phase_field.relaxation.epsilon=-1e-4"],
                "phase_field.relaxation.epsilon: -0.0001 is not allowed; must be > 0 (a length in \
                 m) or `auto`",
            ),
            (
                &["phase_field.relaxation.epsilon=foo"],
                "phase_field.relaxation.epsilon: `foo` is not allowed; give a length in m (> 0) \
                 or `auto`",
            ),
            (
                &["phase_field.relaxation.epsilon=true"],
                "phase_field.relaxation.epsilon: invalid type: boolean `true`, expected a length \
                 in m (> 0) or `auto`",
            ),
            (
                &["phase_field.relaxation.mobility=0"],
                "phase_field.relaxation.mobility: 0 is not allowed; must be > 0",
            ),
            (
                &["phase_field.heaviside.center=0"],
                "phase_field.heaviside.center: 0 is not allowed; must be in (0, 1) (both ends \
                 excluded)",
            ),
            (
                &["phase_field.heaviside.center=1"],
                "phase_field.heaviside.center: 1 is not allowed; must be in (0, 1) (both ends \
                 excluded)",
            ),
            (
                &["phase_field.heaviside.center=1.5"],
                "phase_field.heaviside.center: 1.5 is not allowed; must be in (0, 1) (both ends \
                 excluded)",
            ),
            (
                &["phase_field.heaviside.width=0"],
                "phase_field.heaviside.width: 0 is not allowed; must be > 0",
            ),
            (
                &["phase_field.solid_threshold=0.5"],
                "phase_field.solid_threshold: 0.5 is not allowed; must be in (0, 0.5) (both ends \
                 excluded)",
            ),
            (
                &["phase_field.solid_threshold=0"],
                "phase_field.solid_threshold: 0 is not allowed; must be in (0, 0.5) (both ends \
                 excluded)",
            ),
            (
                &["drives.0.region={lower: [2, 2], upper: [3, 3]}"],
                "drives[0].region: the rectangle from [2, 2] to [3, 3] (reference coordinates) \
                 does not overlap any body; the drive would act on nothing",
            ),
            // Touching a body's edge is no overlap.
            (
                &["drives.0.region={lower: [1.0, 0.4], upper: [1.1, 0.6]}"],
                "drives[0].region: the rectangle from [1, 0.4] to [1.1, 0.6] (reference \
                 coordinates) does not overlap any body; the drive would act on nothing",
            ),
            (
                &["drives.1.region.upper=[0.1, 0.6]"],
                "drives[1].region.upper[0]: 0.1 is not allowed; must be > \
                 drives[1].region.lower[0] = 0.2",
            ),
            (&["drives.0.release=0"], "drives[0].release: 0 is not allowed; must be > 0"),
            (&["drives.1.relaxation_time=-1"], "drives[1].relaxation_time: -1 is not allowed; must be > 0"),
            (&["drives.0.smoothing=0"], "drives[0].smoothing: 0 is not allowed; must be > 0"),
            (
                &["drives.0.velocity=[1, .nan]"],
                "drives[0].velocity[1]: NaN is not allowed; numbers must be finite",
            ),
            (
                &["points.0.at=[0.1, 0.5]"],
                "points[0].at: [0.1, 0.5] is not allowed; must lie inside a body (its signed \
                 distance to the solid is 0.1 m, must be < 0)",
            ),
            (
                &["points.1.at=[0.5, 0.6]"],
                "points[1].at: [0.5, 0.6] is not allowed; must lie inside a body (its signed \
                 distance to the solid is 0 m, must be < 0)",
            ),
            (
                &["bodies.0.rectangle.upper=[1.5, 0.6]", "points.0.at=[1.3, 0.5]"],
                "points[0].at: [1.3, 0.5] is not allowed; must lie inside the domain [0, 0] .. \
                 [1.2, 1] (the point is inside a body, but in its part outside the domain)",
            ),
            (
                &["points.1.name=tip"],
                "points[1].name: \"tip\" is not allowed; points[0] has the same name (points[0] \
                 and points[1]); names must be unique",
            ),
            (
                &["points.1.name=tip top"],
                "points[1].name: \"tip top\" is not allowed; must be a non-empty name of \
                 letters, digits and _ ([A-Za-z0-9_]+)",
            ),
            (
                &["points.0.name=''"],
                "points[0].name: \"\" is not allowed; must be a non-empty name of letters, \
                 digits and _ ([A-Za-z0-9_]+)",
            ),
            (&["points.0.name=1"], "points[0].name: invalid type: integer `1`, expected a string"),
            (
                &["solver.background_map_diffusion=-1"],
                "solver.background_map_diffusion: -1 is not allowed; must be >= 0",
            ),
            (&["gravity=[0, .inf]"], "gravity[1]: inf is not allowed; numbers must be finite"),
            (&["gravity=[0]"], "gravity: invalid length 1, expected a list of 2 entries"),
        ];
        for (sets, want) in cases {
            assert_eq!(err(MECH, sets), *want, "{sets:?}");
        }
        // Duplicates name both indices, also further apart.
        let e = err(
            &MECH.replace(
                "    at: [0.6, 0.8]
",
                "    at: [0.6, 0.8]
  - name: disc_centre
    at: [0.6, 0.75]
",
            ),
            &[],
        );
        assert_eq!(
            e,
            "points[2].name: \"disc_centre\" is not allowed; points[1] has the same name \
             (points[1] and points[2]); names must be unique"
        );
        // A drive region needs only to overlap some body, possibly partly.
        let c = parse(MECH, "m", &s(&["drives.0.region={lower: [0.95, 0.0], upper: [2, 0.45]}"])).unwrap();
        assert_eq!(c.drives[0].region.upper, [2.0, 0.45]);
        // Either ρ_b or μ_b may be 0 alone.
        assert!(parse(MECH, "m", &s(&["background={density: 0}"])).is_ok());
        assert!(parse(MECH, "m", &s(&["background={viscosity: 0}"])).is_ok());
        // Built in code, too.
        let mut c = parse(MECH, "m", &[]).unwrap();
        c.background = Background { density: 0.0, viscosity: 0.0, bulk_viscosity: 0.0 };
        assert!(c.validate().unwrap_err().to_string().starts_with("background: density 0 and viscosity 0"));
        c.background.viscosity = 1e-3;
        c.material.as_mut().unwrap().bulk = f64::NAN;
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "material.bulk: NaN is not allowed; must be a finite number"
        );
        c.material.as_mut().unwrap().bulk = 1e6;
        c.gravity = Some([f64::INFINITY, 0.0]);
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "gravity[0]: inf is not allowed; must be a finite number"
        );
    }

    #[test]
    fn mechanics_type_and_key_errors() {
        assert_eq!(
            err(MECH, &["material.shaer=1"]),
            "material.shaer: unknown key `shaer`; did you mean `shear`? allowed: shear, bulk, density"
        );
        assert_eq!(
            err(MECH_MINIMAL, &["material={shear: 1, bulk: 100}"]),
            "material.density: required key is missing"
        );
        assert_eq!(
            err(MECH, &["background.viscocity=1"]),
            "background.viscocity: unknown key `viscocity`; did you mean `viscosity`? allowed: \
             density, viscosity, bulk_viscosity"
        );
        assert_eq!(
            err(MECH, &["phase_field.heavyside.center=0.4"]),
            "phase_field.heavyside: unknown key `heavyside`; did you mean `heaviside`? allowed: \
             width, width_cells, heaviside, relaxation, solid_threshold"
        );
        assert_eq!(
            err(MECH, &["phase_field.heaviside.centre=0.4"]),
            "phase_field.heaviside.centre: unknown key `centre`; did you mean `center`? allowed: \
             center, width, kind"
        );
        assert_eq!(
            err(MECH, &["phase_field.heaviside.kind=rescale"]),
            "phase_field.heaviside.kind: unknown Heaviside kind `rescale`; did you mean \
             `rescaled`? allowed: rescaled, raw"
        );
        assert_eq!(
            err(MECH, &["phase_field.relaxation.mobilty=1"]),
            "phase_field.relaxation.mobilty: unknown key `mobilty`; did you mean `mobility`? \
             allowed: mobility, epsilon"
        );
        assert_eq!(
            err(MECH, &["drives.0.relese=1"]),
            "drives[0].relese: unknown key `relese`; did you mean `release`? allowed: region, \
             velocity, release, relaxation_time, smoothing"
        );
        assert_eq!(
            err(MECH, &["drives.0.region.lowr=[0, 0]"]),
            "drives[0].region.lowr: unknown key `lowr`; did you mean `lower`? allowed: lower, upper"
        );
        assert_eq!(
            err(MECH, &["drives.0={region: {lower: [0.8, 0.4], upper: [1, 0.6]}}"]),
            "drives[0].velocity: required key is missing"
        );
        assert_eq!(
            err(MECH, &["points.0.nme=x"]),
            "points[0].nme: unknown key `nme`; did you mean `name`? allowed: name, at"
        );
        assert_eq!(
            err(MECH, &["solver.volumetrc=full"]),
            "solver.volumetrc: unknown key `volumetrc`; did you mean `volumetric`? allowed: \
             volumetric, convection, density, background_map, background_map_diffusion, method, \
             wall_values"
        );
        assert_eq!(
            err(MECH, &["solver.density=fields"]),
            "solver.density: unknown value `fields`; did you mean `field`? allowed: pointwise, field"
        );
        assert_eq!(
            err(MECH, &["solver.background_map=advect"]),
            "solver.background_map: unknown value `advect`; allowed: diffuse, transport"
        );
        assert_eq!(
            err(MECH, &["solver.volumetric=Reduced"]),
            "solver.volumetric: unknown value `Reduced`; did you mean `reduced`? allowed: reduced, full"
        );
        assert_eq!(
            err(MECH, &["gravity=-9.81"]),
            "gravity: invalid type: floating point `-9.81`, expected an array of length 2"
        );
        assert_eq!(
            err(&format!("{MECH}gravty: [0, -1]\n"), &[]),
            format!("gravty: unknown key `gravty`; did you mean `gravity`? allowed: {TOP}")
        );
    }

    #[test]
    fn contact_parses_with_all_walls_by_default() {
        let c = parse(MECH_MINIMAL, "c", &s(&["contact={distance: 0.1, stiffness: 1e5}"])).unwrap();
        let k = c.contact.as_ref().unwrap();
        assert_eq!((k.distance, k.stiffness), (0.1, 1e5));
        assert_eq!(k.walls, vec![Wall::Left, Wall::Right, Wall::Bottom, Wall::Top]);
        let r = k.repulsion(&c.domain);
        // on the bottom wall of the unit box: k d_c upwards
        assert_eq!(r.acceleration([0.5, 0.0]), [0.0, 1e4]);
        let c = parse(MECH_MINIMAL, "c", &s(&["contact={distance: 0.1, stiffness: 1e5, walls: [bottom]}"]))
            .unwrap();
        assert_eq!(c.contact.as_ref().unwrap().walls, vec![Wall::Bottom]);
        assert!(c.to_yaml().contains("contact:"), "{}", c.to_yaml());
        assert_eq!(parse(MECH_MINIMAL, "c", &[]).unwrap().contact, None);
        assert_eq!(parse(MECH_MINIMAL, "c", &[]).unwrap().solver.wall_values, WallValues::Galerkin);
        let c = parse(MECH_MINIMAL, "c", &s(&["solver.wall_values=exact"])).unwrap();
        assert_eq!(c.solver.wall_values, WallValues::Exact);
    }

    #[test]
    fn bad_contact_is_refused_with_the_key_and_what_is_allowed() {
        let e = |set: &str| err(MECH_MINIMAL, &[set]);
        assert_eq!(
            e("contact={distance: 0, stiffness: 1e5}"),
            "contact.distance: 0 is not allowed; must be > 0"
        );
        assert_eq!(
            e("contact={distance: 0.1, stiffness: -1}"),
            "contact.stiffness: -1 is not allowed; must be > 0"
        );
        assert_eq!(
            e("contact={distance: 0.5, stiffness: 1e5, walls: [left]}"),
            "contact.distance: 0.5 is not allowed; the left wall's range must stay below half the box, 0.5"
        );
        assert_eq!(
            e("contact={distance: 0.1, stiffness: 1e5, walls: [bottom, bottom]}"),
            "contact.walls[1]: bottom is not allowed; it is listed twice; each wall at most once"
        );
        assert!(e("contact={distance: 0.1, stiffness: 1e5, walls: []}")
            .starts_with("contact.walls: an empty list is not allowed"));
        // the disc of MECH_MINIMAL spans [0.3, 0.7]²: 0.3 from every wall
        assert_eq!(
            e("contact={distance: 0.35, stiffness: 1e5, walls: [bottom, top]}"),
            "contact.distance: 0.35 is not allowed; bodies[0] starts 0.3 from the bottom wall, inside its range, and would be pushed from the first step; list only the walls the solid will meet in `contact.walls`, or give a range below 0.3"
        );
        assert!(parse(MECH_MINIMAL, "c", &s(&["contact={distance: 0.29, stiffness: 1e5}"])).is_ok());
        // MECH's bar spans x ∈ [0.2, 1.0] of a 1.2 m box; a body reaching a wall is named so
        assert_eq!(
            err(MECH, &["bodies.0.rectangle.lower=[0.0, 0.4]", "contact={distance: 0.05, stiffness: 1e5, walls: [left]}"]),
            "contact.distance: 0.05 is not allowed; bodies[0] reaches the left wall, so the repulsion would push it from the first step; leave the left wall out of `contact.walls`"
        );
        assert_eq!(
            e("contact={distance: 0.1, stiffness: 1e5, walls: [floor]}"),
            "contact.walls[0]: unknown value `floor`; allowed: left, right, bottom, top"
        );
        assert_eq!(e("contact={distance: 0.1}"), "contact.stiffness: required key is missing");
        assert!(
            e("contact.range=0.1").starts_with("contact.range: unknown key `range`"),
            "{}",
            e("contact.range=0.1")
        );
        assert_eq!(
            e("solver.wall_values=free"),
            "solver.wall_values: unknown value `free`; allowed: galerkin, exact"
        );
        assert!(
            err(VALID, &["contact={distance: 0.1, stiffness: 1e5}"])
                .starts_with("contact: only for the solid-mechanics problem"),
            "{}",
            err(VALID, &["contact={distance: 0.1, stiffness: 1e5}"])
        );
    }

    #[test]
    fn set_gravity_and_other_mechanics_keys() {
        let c = parse(MECH_MINIMAL, "g", &s(&["gravity=[0,-9.81]"])).unwrap();
        assert_eq!(c.gravity, Some([0.0, -9.81]));
        let c = parse(MECH, "g", &s(&["gravity=null"])).unwrap();
        assert_eq!(c.gravity, None);
        let c = parse(MECH, "g", &s(&["gravity.1=-1.62"])).unwrap();
        assert_eq!(c.gravity, Some([0.0, -1.62]));
        let c = parse(
            MECH,
            "g",
            &s(&[
                "material.shear=2e4",
                "phase_field.heaviside.kind=raw",
                "phase_field.relaxation.epsilon=1e-4",
                "drives.0.release=null",
                "points.0.at=[0.9, 0.45]",
                "solver.density=field",
                "solver.background_map=transport",
            ]),
        )
        .unwrap();
        assert_eq!(c.material.as_ref().unwrap().shear, 2e4);
        assert_eq!(c.phase_field.heaviside.kind, HeavisideKind::Raw);
        assert_eq!(c.epsilon(), Some(1e-4));
        assert_eq!(c.drives[0].release, None);
        assert_eq!(c.points[0].at, [0.9, 0.45]);
        assert_eq!(c.solver.density, DensityMode::Field);
        assert_eq!(c.solver.background_map, BackgroundMap::Transport);
        // Turning a transport case into a mechanics case from the command line.
        let c = parse(
            MINIMAL,
            "m",
            &s(&["velocity=null", "material={shear: 1, bulk: 100, density: 1}", "gravity=[0, -1]"]),
        )
        .unwrap();
        assert!(c.is_mechanics());
        assert_eq!(c.background_density(), Some(1e-3));
    }

    #[test]
    fn mechanics_round_trip() {
        for (text, sets) in [
            (MECH, vec![]),
            (MECH_MINIMAL, vec![]),
            (MECH, s(&["phase_field.relaxation.epsilon=1e-4", "phase_field.heaviside.kind=raw"])),
            (MECH, s(&["phase_field.width=0.02", "phase_field.width_cells=null"])),
            (VALID, s(&["phase_field.relaxation={mobility: 3}"])),
        ] {
            let c = parse(text, "rt", &sets).unwrap();
            let y = c.to_yaml();
            let back = parse(&y, "other-name", &[]).unwrap_or_else(|e| panic!("{e}\n{y}"));
            assert_eq!(back, c, "{y}");
            // The resolved case shows every default.
            assert!(y.contains("solid_threshold: 0.001"), "{y}");
            assert!(y.contains("  heaviside:\n    center: 0.5\n    width: 0.1\n    kind: "), "{y}");
            if c.is_mechanics() {
                for key in ["background:", "gravity:", "drives:", "points:", "solver:", "  density: 1"] {
                    assert!(y.contains(key), "{key}\n{y}");
                }
                assert!(!y.contains("velocity:\n"), "{y}");
            } else {
                for key in ["material", "background", "gravity", "drives", "points", "solver"] {
                    assert!(!y.contains(key), "{key}\n{y}");
                }
            }
            let j = c.to_json();
            assert_eq!(j["phase_field"]["solid_threshold"], serde_json::json!(1e-3));
        }
        let c = parse(MECH_MINIMAL, "rt", &[]).unwrap();
        let y = c.to_yaml();
        assert!(y.contains("\ngravity: null\n"), "{y}");
        assert!(y.contains("\ndrives: []\n"), "{y}");
        assert!(y.contains("  relaxation: null\n"), "{y}");
        assert!(y.contains("solver:\n  volumetric: reduced\n  convection: true\n  density: pointwise\n  background_map: transport\n  background_map_diffusion: 1.0\n"), "{y}");
        let c = parse(MECH, "rt", &[]).unwrap();
        let y = c.to_yaml();
        assert!(y.contains("drives:\n  - region:\n      lower: [0.8, 0.4]\n"), "{y}");
        assert!(y.contains("    epsilon: auto\n"), "{y}");
        let j = c.to_json();
        assert_eq!(j["phase_field"]["relaxation"]["epsilon"], serde_json::json!("auto"));
        assert_eq!(j["material"]["bulk"], serde_json::json!(1e6));
        assert_eq!(j["background"]["density"], serde_json::json!(1.0));
        assert_eq!(j["gravity"], serde_json::json!([0.0, -9.81]));
        assert_eq!(j["drives"][0]["release"], serde_json::json!(0.5));
        assert_eq!(j["drives"][1]["release"], serde_json::Value::Null);
        assert_eq!(j["points"][0]["name"], serde_json::json!("tip"));
        assert_eq!(j["solver"]["volumetric"], serde_json::json!("full"));
        assert!(j.get("velocity").is_none());
        // Point names that look like other YAML scalars.
        for name in
            ["1_000", "0x1F", "0o17", "1e5", "true", "null", "NaN", "inf", "_", "0", "Yes", "off", "y"]
        {
            let mut c = parse(MECH, "rt", &[]).unwrap();
            c.points[0].name = name.to_string();
            c.validate().unwrap();
            let y = c.to_yaml();
            let back = parse(&y, "rt", &[]).unwrap_or_else(|e| panic!("{e}\n{y}"));
            assert_eq!(back, c, "{y}");
        }
    }

    use crate::fuzz::{mutate, Rng};

    #[test]
    fn mutation_fuzz_never_panics() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let (mut ok, mut failed, mut ok_mech) = (0, 0, 0);
        for round in 0..600 {
            let base = if round % 2 == 0 { VALID } else { MECH };
            let mut text = base.to_string();
            for _ in 0..1 + round % 3 {
                text = mutate(&text, &mut rng);
            }
            let sets = match (round / 2) % 8 {
                0 => vec![],
                1 => s(&["bodies.1.rectangle.lower.0=-5"]),
                2 => s(&["mesh.cells.1=[1]"]),
                3 => s(&["petsc.x.y=1"]),
                4 => s(&["time=3"]),
                5 => s(&["gravity=[0,-9.81]"]),
                6 => s(&["phase_field.relaxation.epsilon=auto"]),
                _ => s(&["drives.0.release=2"]),
            };
            let t = text.clone();
            let result = std::panic::catch_unwind(move || parse(&t, "fuzz", &sets));
            match result {
                Ok(Ok(c)) => {
                    ok += 1;
                    if c.is_mechanics() {
                        ok_mech += 1;
                    }
                    // A case that parsed must round-trip.
                    let again = parse(&c.to_yaml(), "fuzz", &[]);
                    assert_eq!(again.as_ref().ok(), Some(&c), "round trip of mutated case:\n{text}");
                }
                Ok(Err(e)) => {
                    failed += 1;
                    if std::env::var_os("CASE_FUZZ_PRINT").is_some() {
                        println!("{e}");
                    }
                    assert!(!e.message.is_empty());
                }
                Err(_) => panic!("parse panicked on:\n{text}"),
            }
        }
        assert!(ok > 0 && failed > 0, "ok {ok}, failed {failed}");
        assert!(ok_mech > 0, "no mutated mechanics case parsed");
    }

    #[test]
    fn stabilization_key_in_both_problems() {
        // default supg for transport, none for mechanics, written in the resolved case; both
        // values accepted in both problems
        for (text, default, other) in [(VALID, "supg", "none"), (MECH_MINIMAL, "none", "supg")] {
            let c = parse(text, "t", &[]).unwrap();
            assert!(c.to_yaml().contains(&format!("\nstabilization: {default}\n")), "{}", c.to_yaml());
            let c2 = parse(text, "t", &s(&[&format!("stabilization={other}")])).unwrap();
            assert_ne!(c2.stabilization, c.stabilization);
            assert_eq!(parse(&c2.to_yaml(), "t", &[]).unwrap(), c2);
        }
        assert_eq!(parse(VALID, "t", &[]).unwrap().stabilization, Stabilization::Supg);
        assert_eq!(parse(MECH_MINIMAL, "t", &[]).unwrap().stabilization, Stabilization::None);
        assert_eq!(
            err(VALID, &["stabilization=sugp"]),
            "stabilization: unknown value `sugp`; did you mean `supg`? allowed: supg, none"
        );
        assert!(err(MECH, &["stabilization=true"])
            .starts_with("stabilization: invalid type: boolean `true`, expected one of `supg`, `none`"));
    }
}

#[cfg(test)]
mod mms_tests {
    //! The `mms:` section: defaults, round trip and clear errors (key, value, what is allowed).
    use super::*;

    const CASE: &str = "\
domain: {lower: [0, 0], upper: [1, 1]}
mesh: {cells: [8, 8]}
bodies: []
phase_field: {width: 0.1, heaviside: {width: 0.25}}
material: {shear: 1, bulk: 10, density: 1}
time: {t_end: 0.1, dt: 0.01}
stabilization: none
mms: {solution: bump}
";

    fn err(sets: &[&str]) -> String {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        match parse(CASE, "mms", &sets) {
            Ok(c) => panic!("expected an error, got {c:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn defaults_and_round_trip() {
        let c = parse(CASE, "mms", &[]).unwrap();
        let m = c.mms.as_ref().unwrap();
        assert_eq!(m.solution, MmsSolution::Bump);
        assert_eq!((m.phase_amplitude, m.displacement_amplitude, m.velocity_amplitude), (0.3, 0.05, 0.1));
        assert!((m.frequency - 2.0 * std::f64::consts::PI).abs() < 1e-15);
        let again = parse(&c.to_yaml(), "mms", &[]).unwrap();
        assert_eq!(again, c);
        // absent or null: off, and not written
        let off = parse(
            CASE,
            "mms",
            &["mms=null".to_string(), "bodies=[{disc: {center: [0.5, 0.5], radius: 0.2}}]".to_string()],
        )
        .unwrap();
        assert!(off.mms.is_none() && !off.to_yaml().contains("\nmms:"));
    }

    #[test]
    fn bad_values_are_named() {
        let e = err(&["mms.solution=wave"]);
        assert!(
            e.starts_with("mms.solution:")
                && e.contains("wave")
                && e.contains("bump")
                && e.contains("affine"),
            "{e}"
        );
        let e = err(&["mms.phase_amplitude=0.5"]);
        assert!(e.starts_with("mms.phase_amplitude:") && e.contains("0.5"), "{e}");
        // with the default Heaviside width 0.1, φ = 0.2 gives H = 2.4e-3 < 2 × 2e-3
        let e = err(&["phase_field.heaviside.width=0.1", "phase_field.solid_threshold=2e-3"]);
        assert!(e.starts_with("mms.phase_amplitude:") && e.contains("solid_threshold"), "{e}");
        let e = err(&["mms.displacement_amplitude=0.2"]);
        assert!(
            e.starts_with("mms.displacement_amplitude:") && e.contains("0.2") && e.contains("det"),
            "{e}"
        );
        assert!(err(&["stabilization=supg"]).starts_with("stabilization: supg is not allowed with `mms:`"));
        let e = err(&["mms.frequency=-1"]);
        assert!(e.starts_with("mms.frequency:") && e.contains("-1"), "{e}");
        let e = err(&["mms.amplitude=1"]);
        assert!(e.starts_with("mms") && e.contains("amplitude"), "{e}");
        let e = err(&["mms={}"]);
        assert!(e.contains("solution"), "{e}");
        let e = err(&["solver.background_map=diffuse"]);
        assert!(e.starts_with("mms:") && e.contains("diffuse"), "{e}");
        let e = err(&[
            "drives=[{region: {lower: [0, 0], upper: [1, 1]}, velocity: [0, 0]}]",
            "bodies=[{disc: {center: [0.5, 0.5], radius: 0.2}}]",
        ]);
        assert!(e.starts_with("mms:") && e.contains("drives"), "{e}");
    }

    #[test]
    fn transport_cases_have_no_mms() {
        let yaml = "domain: {lower: [0, 0], upper: [1, 1]}\nmesh: {cells: [8, 8]}\nbodies: [{disc: {center: [0.5, 0.5], radius: 0.2}}]\n\
                    velocity: {uniform: [1, 0]}\ntime: {t_end: 1, dt: 0.1}\nmms: {solution: bump}\n";
        let e = parse(yaml, "t", &[]).unwrap_err().to_string();
        assert!(e.starts_with("mms:") && e.contains("solid-mechanics"), "{e}");
        // without mms, an empty body list is still an error
        let e = parse(CASE, "mms", &["mms=null".to_string()]).unwrap_err().to_string();
        assert!(e.starts_with("bodies:"), "{e}");
    }
}
