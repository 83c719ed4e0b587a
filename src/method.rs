//! What a discretization method gives the run harness ([`crate::run()`]).
//!
//! The harness owns everything a run has whatever the method: PETSc options and their checks, the
//! output directory and writer, `diagnostics.csv`, the banner, the stepper, the output schedule,
//! the work and energy bookkeeping, the failure report and `summary.json`. A method owns its mesh,
//! its unknowns and their meaning: the assembler TS solves, the initial state, the diagnostics
//! integrals, the output fields and the material points. Two implement it:
//! [`crate::eulerian::Eulerian`] (the phase-field / reference-map method) and
//! [`crate::lagrangian::Lagrangian`] (the total-Lagrangian reference solver).
use crate::diagnostics::Partial;
use crate::error::Error;
use crate::output::{FieldWriter, OutField};
use crate::petsc::{self, bdf::History, Vector};
use crate::problem::Assembler;
use mpi::topology::SimpleCommunicator;

/// How a method describes itself in the banner and `summary.json`.
pub struct Description {
    /// Shown after the version in the banner (`None` for the default, Eulerian, method).
    pub label: Option<&'static str>,
    /// The effects assembled, in order (banner and `active_effects`).
    pub effects: Vec<String>,
    /// Method-specific summary entries (merged into `summary.json` at the top level).
    pub summary: serde_json::Map<String, serde_json::Value>,
    /// The nodal field whose range the progress line shows (`phi` or `J`: `<field>_min/_max`).
    pub progress_field: &'static str,
}

/// Output fields: per vertex and per cell.
pub struct Fields {
    pub vertex: Vec<OutField>,
    pub cell: Vec<OutField>,
}

/// A discretization method, driven by the run harness between and inside TS steps.
pub trait Method {
    fn describe(&self) -> Description;

    /// The residual and Jacobian of the current mesh.
    fn assembler(&self) -> &Assembler;
    fn assembler_mut(&mut self) -> &mut Assembler;

    /// The state at `t = 0`, written into the global vector `u` of the current mesh.
    fn initial_state(&self, u: &mut Vector) -> Result<(), Error>;

    /// Local parts of the diagnostics of the local state `a` (with its boundary values) at `t`;
    /// the harness reduces them over the ranks. Exactly the columns of
    /// [`crate::run::diagnostics_columns`] between `ksp_its` and the harness's own columns.
    fn diagnostics(&mut self, t: f64, a: &[f64]) -> Partial;

    /// The current positions of the case's material points (collective), `None` for a point
    /// that is not found (never a previous position).
    fn points(&mut self, world: &SimpleCommunicator, a: &[f64]) -> Vec<Option<[f64; 2]>>;

    /// The fields written to `fields.h5`.
    fn fields(&self) -> Fields;

    /// Writes one output frame of the local state `a` through `w` (one `w.write` call).
    fn write_fields(&self, w: &mut FieldWriter, t: f64, a: &[f64]) -> petsc::Result<()>;

    /// At the end of a run: method-specific results for `summary.json` (key, value), given the
    /// final local state.
    fn finish(
        &mut self,
        _world: &SimpleCommunicator,
        _t: f64,
        _a: &[f64],
    ) -> Option<(String, serde_json::Value)> {
        None
    }

    /// The step adaptor's weighted local error `e` of the step just taken (a local array of the
    /// state's layout, [`crate::petsc::ts::TsRef::weighted_local_error`]) summarised as named local
    /// maxima, given the local state `a`; the harness reduces them over the ranks (exactly
    /// [`crate::run::local_error_columns`]). Default: none.
    fn local_error_maxima(&self, _e: &[f64], _a: &[f64]) -> Vec<(&'static str, f64)> {
        Vec::new()
    }

    /// Per-dof scale of the step adaptor's absolute tolerance (`time.atol` × scale) for the
    /// local state `a`, written into `scale` (a local array of the same layout). Default: 1 for
    /// every dof. The harness refreshes it after every accepted step.
    fn tolerance_scale(&self, _a: &[f64], scale: &mut [f64]) {
        scale.fill(1.0);
    }

    /// Whether [`Method::tolerance_scale`] weighs the velocity's error by the state's density
    /// (`time.velocity_error_by_density`); otherwise its scale is 1 and the harness keeps the
    /// scalar `time.atol` instead of refreshing a vector of ones after every step. Default: false.
    fn weighs_velocity_by_density(&self) -> bool {
        false
    }

    /// The leaves `(level, i, j)` of the adaptive forest of the current mesh (rank 0; `None`
    /// elsewhere and for a mesh made from the case alone), for a checkpoint.
    fn forest_leaves(&self) -> Option<Vec<[u32; 3]>> {
        None
    }

    /// The time before `t_end` at which the method wants to replace its mesh, if any. The harness
    /// integrates up to it, then calls [`Method::adapt`]. `None` (a fixed mesh) integrates to
    /// `t_end` in one TS solve.
    fn next_adaptation(&self, _t: f64) -> Option<f64> {
        None
    }

    /// Gauss points per direction on which [`Method::diagnostics`] measures the mass where the
    /// full rule does not resolve it (a checkpoint records it, `harness.mass_rule_points`).
    /// Default: 2, the full rule everywhere (the Lagrangian mass `∫ ρ₀` is exact on it).
    fn mass_rule_points(&self) -> usize {
        2
    }

    /// The largest `|v| / h` over this rank's interface nodes in the local state `a` (1/s; 0
    /// when none moves), for the interface Courant limit (`time.interface_courant`, formulation
    /// §5); `None` when the method has no interface (the Lagrangian reference solver) or no
    /// velocity unknown (a transport case).
    fn interface_rate(&self, _a: &[f64]) -> Option<f64> {
        None
    }

    /// Whether the method checks after every step that its mesh still suits the state
    /// ([`Method::needs_adaptation`]).
    fn follows(&self) -> bool {
        false
    }

    /// Whether the local state `a` (at an accepted step) has left what the mesh was made for
    /// (the interface near its band's edge), on this rank; the harness reduces over the ranks
    /// and, if any rank says so, adapts after this step.
    fn needs_adaptation(&self, _a: &[f64]) -> bool {
        false
    }

    /// Replaces the mesh between two steps: given the global state `u` at `t` (step `step`) on
    /// the current mesh, and the time integrator's history (the states of the two steps
    /// before), build the new mesh (and assembler) and return the state and the history
    /// transferred onto it with what was done (`None`: the mesh stays). The harness then
    /// continues on the new mesh with the history (BDF2 at second order), or restarts the time
    /// integrator without it (one first-order step).
    fn adapt(
        &mut self,
        _t: f64,
        _step: i32,
        _why: &'static str,
        _u: &Vector,
        _history: Option<&History>,
    ) -> Result<Option<Adapted>, Error> {
        Ok(None)
    }
}

/// What [`Method::adapt`] gives back: the state and the history on the new mesh.
pub struct Adapted {
    pub state: Vector,
    pub history: Option<History>,
    pub record: Adaptation,
}

/// One adaptation of the mesh, for `diagnostics.csv` and `summary.json` (global values).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Adaptation {
    pub t: f64,
    /// The last step on the old mesh.
    pub step: i32,
    /// `interval` (the schedule) or `band edge` (the interface neared its band's edge).
    pub reason: String,
    pub cells_before: usize,
    pub cells: usize,
    pub dofs: usize,
    pub hanging_vertices: usize,
    pub max_over_avg_cells: f64,
    /// The solid mass (transport: the phase volume ∫φ) of the state before and after the
    /// transfer.
    pub mass_before: f64,
    pub mass_after: f64,
    /// Gathering the old state and marking the new forest, on rank 0.
    pub mark_s: f64,
    /// Forest, topology and DAG on rank 0, `DMPlexCreateFromDAG` and `DMPlexSetTree`.
    pub build_s: f64,
    /// Both `DMPlexDistribute` calls.
    pub distribute_s: f64,
    /// The new discretization and assembler, the transfer and the new state.
    pub transfer_s: f64,
    pub total_s: f64,
}
