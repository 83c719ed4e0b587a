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
//!
//! Layout: this file holds [`Case`], [`CaseError`] and the top-level validation; each section
//! has its own file with its struct, defaults, constants and `validate` (`domain.rs`,
//! `mesh.rs`, `bodies.rs`, `phase_field.rs`, `stabilization.rs`, `velocity.rs`, `material.rs`,
//! `background.rs`, `contact.rs`, `time.rs`, `drives.rs`, `points.rs`, `solver.rs`, `mms.rs`,
//! `output.rs`, `petsc.rs`). The pipeline: `load.rs` (steps 1, 2, 4, 5), `set.rs` (step 3),
//! `describe.rs` and `de.rs` (step 6); `emit.rs` writes [`Case::to_yaml`]; `check.rs` has the
//! small range checks and number formatting of the messages; `physics.rs` turns case values
//! into what the solver uses (phase-field shapes, the Heaviside, φ₀, ε, the wall repulsion).
//! Everything public is re-exported here, so the paths are `crate::case::X`.

mod background;
mod bodies;
mod check;
mod contact;
mod de;
mod describe;
mod domain;
mod drives;
mod emit;
mod expect;
mod files;
mod limits;
mod load;
mod material;
mod mesh;
mod mms;
mod output;
mod petsc;
mod phase_field;
mod physics;
mod points;
mod set;
mod solver;
mod stabilization;
#[cfg(test)]
mod test_cases;
#[cfg(test)]
mod tests;
mod time;
mod validate;
mod velocity;

pub use background::*;
pub use bodies::*;
pub use check::*;
pub use contact::*;
pub use describe::*;
pub use domain::*;
pub use drives::*;
pub use expect::*;
pub use files::inside_dir;
pub use limits::*;
pub use load::*;
pub use material::*;
pub use mesh::*;
pub use mms::*;
pub use output::*;
pub use petsc::*;
pub use phase_field::*;
pub use points::*;
pub use set::*;
pub use solver::*;
pub use stabilization::*;
pub use time::*;
pub use validate::points_outside_mesh;
pub use velocity::*;

use serde::ser::{SerializeMap, Serializer};
use serde::{Deserialize, Serialize};
use std::fmt;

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
    "expect",
];

/// The top-level sections that belong to the solid-mechanics problem only (besides `material`,
/// which selects it): not allowed in a transport case.
pub const MECHANICS_ONLY: &[&str] =
    &["background", "gravity", "contact", "drives", "points", "solver", "mms"];

fn default_true() -> bool {
    true
}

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
    /// The results the case states it gives, checked at the end of every run and reported in
    /// `summary.json` (`expectations`, with the measured values); `scripts/check_cases.sh` runs
    /// every shipped case and fails on any that does not hold. Optional list; default: none.
    /// Each entry: `quantity` and either `value` with `tolerance` or `min` and/or `max`.
    #[serde(default)]
    pub expect: Vec<Expectation>,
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
        if !self.expect.is_empty() {
            map.serialize_entry("expect", &self.expect)?;
        }
        map.end()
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
        if self.name.contains(['/', '\\']) || self.name.contains("..") {
            // the default output.dir is out/<name>: a name must not lead out of out/
            return Err(CaseError::new(
                "name",
                format!(
                    "{:?} is not allowed; must not contain a path separator (/ or \\) or `..` \
                     (the default output.dir is out/<name>)",
                    self.name
                ),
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
        if self.mms.is_none() {
            self.check_interface_resolved()?;
        }
        if let Some(a) = &self.mesh.adapt {
            let width = self.interface_width() / self.min_cell_size();
            if a.interface && (a.buffer as f64) < width {
                return Err(CaseError::new(
                    "mesh.adapt.buffer",
                    format!(
                        "{} is not allowed; the band must be at least as wide as the initial \
                         interface, {width:.3} finest cells (phase_field width / finest cell \
                         size): give at least {}",
                        a.buffer,
                        width.ceil()
                    ),
                ));
            }
        }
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
        let fields = self.field_names();
        if let Some(name) = self.time.field_atol.keys().find(|n| !fields.contains(&n.as_str())) {
            return Err(CaseError::new(
                format!("time.field_atol.{name}"),
                format!("`{name}` is not a field of this problem; allowed: {}", fields.join(", ")),
            ));
        }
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
        self.output.validate("output", self.time.t_end)?;
        self.validate_limits()?;
        let adaptive = self.mesh.adapt.is_some() && self.solver.method == Method::Eulerian;
        for (i, e) in self.expect.iter().enumerate() {
            e.validate(&format!("expect[{i}]"), self.mms.is_some(), adaptive)?;
        }
        self.petsc.validate("petsc")?;
        self.petsc.validate_targets("petsc", &self.output.dir)?;
        // what a method refuses of a case that is valid otherwise (the run and `check` alike)
        validate::for_method(self)
    }

    /// The names of the run's nodal fields ([`crate::model::Layout`]), which `time.field_atol`
    /// may name.
    pub fn field_names(&self) -> Vec<&'static str> {
        if self.solver.method == Method::Lagrangian {
            crate::model::Layout::lagrangian().names
        } else {
            crate::model::Layout::eulerian(self.is_mechanics() && self.solver.density == DensityMode::Field)
                .names
        }
    }

    /// Whether the case is the solid-mechanics problem (no `velocity:`, a `material:` section).
    pub fn is_mechanics(&self) -> bool {
        self.velocity.is_none()
    }

    /// The fully resolved case as JSON (for summary.json).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }
}
