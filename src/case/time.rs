//! `time:`: time integration (PETSc TS).

use super::*;

/// Default `time.dt_min` as a fraction of `time.t_end`: a run whose steps are cut to 1e-7 of its
/// length has stalled (it would need ten million steps), so it stops there with a reason.
pub const DEFAULT_DT_MIN_FRACTION: f64 = 1e-7;

/// Default relative and absolute tolerance of the step adaptor.
pub const DEFAULT_TOL: f64 = 1e-4;

/// Default `time.max_steps`.
pub const DEFAULT_MAX_STEPS: u64 = 1_000_000;

fn default_tol() -> f64 {
    DEFAULT_TOL
}

/// Default `time.interface_courant`: a tenth of a cell per step (with the velocity's error
/// weighed by density, formulation §5).
pub const DEFAULT_INTERFACE_COURANT: f64 = 0.1;

fn default_interface_courant() -> Option<f64> {
    Some(DEFAULT_INTERFACE_COURANT)
}

fn default_max_steps() -> u64 {
    DEFAULT_MAX_STEPS
}

/// Time integration (PETSc TS).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Time {
    /// Final time, in s. Required; finite and > 0.
    pub t_end: f64,
    /// Initial (or, when not adaptive, fixed) time step, in s. Required; > 0 and <= `t_end`.
    pub dt: f64,
    /// `true`: BDF2 with the basic step adaptor; `false`: fixed step `dt` (after a failed Newton
    /// solve has cut it, each accepted step doubles it again up to `dt`). Default: true.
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
    /// Absolute tolerances of single fields, in each field's own units, replacing `atol` for the
    /// fields named (formulation §5): `phi` (–), `v` (m/s), `xi` (m), `rho` (kg/m³, with
    /// `solver.density: field`); `u` (m) and `v` with `solver.method: lagrangian`. A scene whose
    /// lengths are not of order 1 m needs `xi` (and `v`) on its own scale. Default: none (every
    /// field on `atol`); each > 0.
    #[serde(default)]
    pub field_atol: std::collections::BTreeMap<String, f64>,
    /// `true`: the step adaptor weighs the velocity's error by the node's density (its tolerance
    /// is `atol` × ρ_s / ρ: m/s of solid), so a near-void background does not set the step (a
    /// light, stiff solid in a near-void: `cases/beam_stiff_adapt.yaml`), except within `contact`'s
    /// range of a wall, where it stays `atol`; `false`: every velocity dof on `atol`, so the
    /// background's flow sets the step too (formulation §5). Default: true, with
    /// `interface_courant` holding the steps to the interface's motion (the test ball's drift
    /// 0.47 % in 107 steps, against 0.46 % in 267 with `false`).
    #[serde(default = "default_true")]
    pub velocity_error_by_density: bool,
    /// The interface Courant limit: with an adaptive step, each step is at most this many finest
    /// cells of the interface's travel, `dt ≤ C h / max |v|` over the nodes with φ in [0.01,
    /// 0.99] at the step before (formulation §5). BDF2's error norm, an RMS over every dof,
    /// hardly sees the interface's few nodes; a step that moves them a cell loses mass (the
    /// clamped bar: 0.66 % drift at 1.2 cells per step). Solid mechanics only (a transport
    /// case's velocity is given). Default: 0.1; null = no limit; finite and > 0.
    #[serde(default = "default_interface_courant")]
    pub interface_courant: Option<f64>,
    /// Largest number of time steps. Default: 1000000; >= 1 (and, with a fixed step, at least
    /// ceil(`t_end` / `dt`)).
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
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
        if let Some(c) = self.interface_courant {
            check_positive(&k("interface_courant"), c)?;
        }
        check_positive(&k("rtol"), self.rtol)?;
        check_positive(&k("atol"), self.atol)?;
        for (name, &a) in &self.field_atol {
            check_positive(&format!("{key}.field_atol.{name}"), a)?;
        }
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
