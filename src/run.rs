//! The run harness: one run of a case, whatever its method ([`crate::method::Method`]).
//!
//! It owns the PETSc options (the case's `petsc:` section as defaults; the option-error and
//! unused-option checks, in `options`), the output directory and its lock (`lock`),
//! `fields.h5`/`fields.xmf`, `diagnostics.csv`, the banner, the stepper, the output schedule, the
//! work and energy bookkeeping, the checkpoints and the restart from one ([`crate::checkpoint`]),
//! the stop on a signal, the failure report and the typed [`Summary`] with its heartbeat
//! (`heartbeat`). The method owns the mesh and what the unknowns mean.
use crate::case::{self, Case};
use crate::checkpoint::{self, Harness, Loaded, SavedRow};
use crate::diagnostics::{Partial, Reduce, Row};
use crate::error::Error;
use crate::method::{Adaptation, Adapted, Method};
use crate::output::{write_atomically, FieldWriter};
use crate::petsc::bdf::History;
use crate::petsc::ts::{CallbackError, Implicit, Outcome, StepSettings, Stepper, TsRef};
use crate::petsc::{self, ffi, MatRef, VecRef, Vector};
use mpi::topology::{Communicator, SimpleCommunicator};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub(crate) mod heartbeat;
pub mod lock;
mod options;
use heartbeat::Heartbeat;
use lock::OutputLock;
use options::OptionSources;

/// What the command line asks of a run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub case_path: PathBuf,
    pub out: Option<PathBuf>,
    pub sets: Vec<String>,
    /// Print one progress line per step (rank 0).
    pub progress: bool,
    /// Continue the run in this output directory from its last checkpoint (`--restart DIR`).
    pub restart: Option<PathBuf>,
}

/// The end of a run, as written to `summary.json`.
#[derive(Debug, Clone)]
pub struct RunReport {
    pub complete: bool,
    pub reason: String,
    pub out_dir: PathBuf,
    pub summary: serde_json::Value,
}

/// `summary.json`: written with `complete: false` before the first step, and again at the end.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The case as run (defaults filled in).
    pub case: serde_json::Value,
    pub ranks: i32,
    pub cells: usize,
    pub dofs: usize,
    pub element: String,
    pub active_effects: Vec<String>,
    pub version: &'static str,
    pub git: &'static str,
    /// The BLAS in use (`crate::blas::in_use`), e.g. `openblas-pthread, 1 thread (/usr/lib/…)`.
    pub blas: String,
    /// The linear solver rmt-petsc chose because the case and the command line chose none
    /// ([`REUSED_LU_SOLVER`], [`LAGGED_LU_SOLVER`] or [`PHYSICS_SPLIT_SOLVER`]); absent when they chose.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub default_solver: Option<String>,
    /// The method's own entries (Eulerian: `interface_width`, `epsilon`; Lagrangian: `method`, `body`).
    #[serde(flatten)]
    pub method: serde_json::Map<String, serde_json::Value>,
    /// True only for a run that reached `t_end`.
    pub complete: bool,
    pub reason: String,
    /// The process that writes this file (rank 0) and where, and when it last wrote it: a
    /// running run rewrites it every few seconds (`run::heartbeat`).
    pub pid: u32,
    pub host: String,
    pub updated_at: String,
    /// The checkpoint a restarted run continued from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub restarted_from: Option<String>,
    #[serde(flatten)]
    pub end: Option<EndOfRun>,
}

/// What `summary.json` holds once the run has ended.
#[derive(Debug, Clone, Serialize)]
pub struct EndOfRun {
    pub steps: i32,
    pub rejected_steps: i32,
    pub snes_failures: i32,
    pub newton_iterations: i32,
    pub linear_iterations: i32,
    /// Rebuilds of a lagged preconditioner after a linear solve that took more than
    /// `PC_REFRESH_ITS` iterations (this run's, not those before a restart).
    pub preconditioner_refreshes: u64,
    /// Jacobians (and LU factorisations) built by the default solver's Newton on a reused
    /// Jacobian (`solver.reuse_jacobian`; this run's, not those before a restart); `null` when
    /// Newton builds one at every iteration.
    pub jacobian_builds: Option<u64>,
    /// The default solver's estimate of a Jacobian build and MUMPS factorisation in the work of
    /// a Newton iteration on a kept Jacobian, at the last build (formulation §5, "Newton on a
    /// reused Jacobian"); `null` when not known.
    pub jacobian_build_cost: Option<f64>,
    /// Why those Jacobians were rebuilt, per reason (`first`, `failed`, `slow`, `shift`,
    /// `stalled`, `count`, `cost`: formulation §5); empty when Newton builds one at every iteration.
    pub jacobian_builds_by_reason: std::collections::BTreeMap<&'static str, u64>,
    pub t_final: f64,
    /// Only for a run that did not complete: where its last accepted state is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub last_good_state: Option<LastGoodState>,
    /// `null` when fields are not written.
    pub output_times: Option<Vec<f64>>,
    /// The HDF5 files of the fields, one per mesh that has frames (`fields.h5`, then
    /// `fields_1.h5`, … on an adaptive mesh); `null` when fields are not written.
    pub field_files: Option<Vec<String>>,
    pub initial: Option<serde_json::Value>,
    #[serde(rename = "final")]
    pub last: Option<serde_json::Value>,
    pub timings: Timings,
    /// The last checkpoint written (`null`: none).
    pub checkpoint: Option<String>,
    /// An adaptive mesh's adaptations during the run (`null` for a fixed mesh).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adaptations: Option<Adaptations>,
    /// The method's results (a manufactured solution's `mms` errors).
    #[serde(flatten)]
    pub results: serde_json::Map<String, serde_json::Value>,
}

/// `summary.json`'s `adaptations`.
#[derive(Debug, Clone, Serialize)]
pub struct Adaptations {
    pub count: usize,
    /// Σ (mass after − mass before) over the transfers (transport: of the phase volume).
    pub mass_change: f64,
    /// Seconds spent adapting (mark, build, distribute, transfer) over the run.
    pub total_s: f64,
    /// The cells and dofs of the final mesh.
    pub final_cells: usize,
    pub final_dofs: usize,
    pub list: Vec<Adaptation>,
}

#[derive(Debug, Clone, Serialize)]
pub struct LastGoodState {
    pub t: f64,
    pub written_to_fields: bool,
    pub diagnostics_step: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Timings {
    pub setup_s: f64,
    pub solve_s: f64,
    pub output_s: f64,
    pub total_s: f64,
}

impl Summary {
    fn to_json(&self) -> Result<serde_json::Value, Error> {
        serde_json::to_value(self).map_err(|e| Error::Io(format!("summary.json: {e}")))
    }
}

/// Loads the case (with `--set` overrides and `--out`), validated.
pub fn load_case(opts: &RunOptions) -> Result<Case, Error> {
    let mut c = case::load(&opts.case_path, &opts.sets)?;
    case::check_expect_columns(&c, &diagnostics_columns(&c))?;
    if let Some(out) = &opts.out {
        c.output.dir = out.clone();
        // what the case may write depends on the output directory (case::files)
        c.validate()?;
    }
    if let Some(dir) = &opts.restart {
        if opts.out.as_ref().is_some_and(|o| o != dir) {
            return Err(Error::Input(format!(
                "--out {} with --restart {}: a restarted run continues in its own directory; give --restart alone",
                opts.out.as_ref().map(|o| o.display().to_string()).unwrap_or_default(),
                dir.display()
            )));
        }
        c.output.dir = dir.clone();
    }
    Ok(c)
}

/// True on every rank iff `ok` on every rank (so that all ranks fail together, never hang).
pub(crate) fn all_ok(world: &SimpleCommunicator, ok: bool) -> bool {
    crate::comm::all(world, ok)
}

/// What must be set right whatever way a run ends (rank 0): the lock of the output directory
/// and, once written, `summary.json`'s final reason.
#[derive(Default)]
struct Ending {
    lock: Option<OutputLock>,
    heartbeat: Option<Heartbeat>,
}

/// Runs a case to its end with the method it asks for (or continues it from the last checkpoint
/// in `restart`, its output directory). Call after [`petsc::Runtime::init`], with the case-file
/// PETSc options not yet applied. An error or a panic after `summary.json` was written leaves it
/// with `"complete": false` and the error as its reason.
pub fn run(
    world: &SimpleCommunicator,
    case: &Case,
    progress: bool,
    restart: Option<&Path>,
) -> Result<RunReport, Error> {
    let mut ending = Ending::default();
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_inner(world, case, progress, restart, &mut ending)
    }));
    let r = r.unwrap_or_else(|p| {
        Err(Error::Run(format!("internal error (panic): {}", petsc::panic_message(p.as_ref()))))
    });
    if let (Err(e), Some(hb)) = (&r, ending.heartbeat.as_mut()) {
        let _ = hb.finish(false, &format!("error: {e}"));
    }
    drop(ending.lock.take());
    r
}

fn run_inner(
    world: &SimpleCommunicator,
    case: &Case,
    progress: bool,
    restart: Option<&Path>,
    ending: &mut Ending,
) -> Result<RunReport, Error> {
    let t0 = Instant::now();
    let (sources, chosen) = apply_case_options(case)?;
    let loaded = match restart {
        Some(dir) => Some(load_checkpoint(world, dir, case)?),
        None => None,
    };
    let leaves = loaded.as_ref().and_then(|l| l.header.leaves.as_deref());
    let method: Box<dyn Method> = match case.solver.method {
        case::Method::Eulerian => Box::new(crate::eulerian::Eulerian::setup_on(world, case, leaves)?),
        case::Method::Lagrangian => Box::new(crate::lagrangian::Lagrangian::setup(world, case)?),
    };
    drive(world, case, &sources, chosen, method, progress, t0, loaded, ending)
}

/// The linear solver of a solid-mechanics run whose case, command line and `PETSC_OPTIONS`
/// choose none (no `ksp_type`, no `pc_type`), below [`SPLIT_MIN_DOFS`] unknowns: GMRES on
/// MUMPS's LU, lagged over 4 Newton iterations and rebuilt early when it no longer fits
/// (`solver.refresh_preconditioner`), with `solver.reuse_jacobian: false` or Newton options
/// given ([`NEWTON_OPTIONS`]). PETSc's own default, GMRES on ILU(0), fails on the shipped cases
/// (issue 15: the bar at 128 × 64 took 80 steps instead of 20, with a different answer).
pub const LAGGED_LU_SOLVER: [(&str, &str); 4] = [
    ("-ksp_type", "gmres"),
    ("-pc_type", "lu"),
    ("-pc_factor_mat_solver_type", "mumps"),
    ("-snes_lag_preconditioner", "4"),
];

/// The default linear solver of a solid-mechanics run below [`SPLIT_MIN_DOFS`] unknowns with
/// `solver.reuse_jacobian` (the default): MUMPS's LU applied once per Newton iteration, on a
/// Jacobian that [`petsc::newton`] keeps across steps and rebuilds when it no longer fits. A
/// full step (`basic`): a line search on a kept Jacobian's direction would stop Newton early.
pub const REUSED_LU_SOLVER: [(&str, &str); 4] = [
    ("-ksp_type", "preonly"),
    ("-pc_type", "lu"),
    ("-pc_factor_mat_solver_type", "mumps"),
    ("-snes_linesearch_type", "basic"),
];

/// The default linear solver from [`SPLIT_MIN_DOFS`] unknowns up (and with
/// `solver.preconditioning_matrix: condensed`): FGMRES on a Schur field split by physics. (φ, ξ)
/// are eliminated with block-Jacobi ILU(0) of their transport blocks; the velocity's Schur
/// complement is preconditioned by BoomerAMG on the condensed velocity block
/// ([`crate::fem::assemble::Condensation`]); every other block is the Jacobian's. Each of its
/// operations costs linearly in the mesh, but its iterations grow with it: per Newton
/// iteration dofs^1.22 against the LU's dofs^1.34 on the bar from 328k to 656k unknowns (README
/// "Solvers and their cost").
pub const PHYSICS_SPLIT_SOLVER: [(&str, &str); 15] = [
    ("-ksp_type", "fgmres"),
    ("-pc_type", "fieldsplit"),
    ("-pc_fieldsplit_type", "schur"),
    ("-pc_fieldsplit_0_fields", "0,2"),
    ("-pc_fieldsplit_1_fields", "1"),
    ("-pc_fieldsplit_schur_fact_type", "full"),
    ("-pc_fieldsplit_schur_precondition", "a11"),
    ("-pc_fieldsplit_diag_use_amat", "true"),
    ("-pc_fieldsplit_off_diag_use_amat", "true"),
    ("-fieldsplit_0_ksp_type", "preonly"),
    ("-fieldsplit_0_pc_type", "bjacobi"),
    ("-fieldsplit_0_sub_pc_type", "ilu"),
    ("-fieldsplit_v_ksp_type", "preonly"),
    ("-fieldsplit_v_pc_type", "hypre"),
    ("-fieldsplit_v_pc_hypre_type", "boomeramg"),
];

/// From this many unknowns up, the default LU solvers ([`REUSED_LU_SOLVER`],
/// [`LAGGED_LU_SOLVER`]) factor with MUMPS's block low-rank compression ([`BLR_OPTIONS`]): on the
/// stretched bar it takes 27 % off the time per step at 328k unknowns (2 ranks, 22 % on 1) and
/// 35 % off the factorisation at 656k, with the same Newton iterations and Jacobians, and 3–8 %
/// at 164k; below that MUMPS's fronts are too small to compress (at 41k nothing is), so it
/// would only move the answers by round-off (README "Solvers and their cost").
pub const BLR_MIN_DOFS: usize = 150_000;

/// MUMPS's block low-rank factorisation (`ICNTL(35) = 2`: compressed factors, used in the solve
/// too) with a relative dropping threshold `CNTL(7) = 1e-6`. The factor is then an
/// approximation of the Jacobian's to 1e-6, far closer than a Jacobian kept across Newton
/// iterations and steps is to the current one, which the default solvers live with anyway.
pub const BLR_OPTIONS: [(&str, &str); 2] = [("-mat_mumps_icntl_35", "2"), ("-mat_mumps_cntl_7", "1e-6")];

/// The default solver's options: `solver`'s, with [`BLR_OPTIONS`] for an LU of
/// [`BLR_MIN_DOFS`] unknowns or more.
fn default_options(
    solver: &[(&'static str, &'static str)],
    dofs: usize,
) -> Vec<(&'static str, &'static str)> {
    let lu = solver.contains(&("-pc_type", "lu"));
    let blr = if lu && dofs >= BLR_MIN_DOFS { &BLR_OPTIONS[..] } else { &[] };
    solver.iter().chain(blr).copied().collect()
}

/// From this many unknowns up, a solid-mechanics run without a chosen solver gets
/// [`PHYSICS_SPLIT_SOLVER`] (`solver.preconditioning_matrix: auto`): where, on 2 ranks, the
/// split beat the lagged LU on both the stretched bar (from 328k unknowns) and the falling ball
/// (at 1.3M; it lost at 328k) (README "Solvers and their cost").
pub const SPLIT_MIN_DOFS: usize = 1_200_000;

/// Puts the case file's `petsc:` options into PETSc's database under those of the command line
/// and `PETSC_OPTIONS` (which win), and tells where each came from and whether any of them
/// chooses the linear solver (`ksp_type` or `pc_type`).
fn apply_case_options(case: &Case) -> Result<(OptionSources, bool), Error> {
    let sources = OptionSources::of_process(&case.petsc)?;
    for (k, v) in &case.petsc.0 {
        petsc::options_set_default(k, v)?;
    }
    let chosen = petsc::options_present("-ksp_type")? || petsc::options_present("-pc_type")?;
    Ok((sources, chosen))
}

/// Whether an Eulerian solid-mechanics run with `dofs` unknowns builds its preconditioner from
/// the condensed matrix: as `solver.preconditioning_matrix` says, and with `auto` where the
/// options choose no solver (`chosen` false) and the mesh has [`SPLIT_MIN_DOFS`] or more.
fn condenses(choice: case::PreconditioningMatrix, chosen: bool, dofs: usize) -> bool {
    use case::PreconditioningMatrix as P;
    match choice {
        P::Condensed => true,
        P::Jacobian => false,
        P::Auto => !chosen && dofs >= SPLIT_MIN_DOFS,
    }
}

/// Whether a run of `case` with `dofs` unknowns builds its preconditioner from the condensed
/// matrix (`solver.preconditioning_matrix`, Eulerian solid mechanics only), and, for a
/// solid-mechanics case whose options choose no solver (`chosen` false), the default solver it
/// puts into PETSc's database (its options not given): whether it reuses its Jacobian
/// ([`REUSED_LU_SOLVER`]), and the solver said in the third value.
fn default_solver(case: &Case, chosen: bool, dofs: usize) -> Result<(bool, bool, Option<String>), Error> {
    let eulerian = case.is_mechanics() && case.solver.method == case::Method::Eulerian;
    let condensed = eulerian && condenses(case.solver.preconditioning_matrix, chosen, dofs);
    if !case.is_mechanics() || chosen {
        return Ok((condensed, false, None));
    }
    // Newton's own tolerances or lagging, given anywhere, ask for PETSc's Newton
    let mut newton_chosen = None;
    for o in NEWTON_OPTIONS {
        if petsc::options_present(o)? {
            newton_chosen = Some(o);
            break;
        }
    }
    let reuse = !condensed && case.solver.reuse_jacobian && newton_chosen.is_none();
    let (options, which): (&[(&str, &str)], String) = match (condensed, reuse) {
        (true, _) => (&PHYSICS_SPLIT_SOLVER, "the field split by physics".into()),
        (false, true) => (&REUSED_LU_SOLVER, "LU on a Jacobian reused across steps".into()),
        (false, false) => (
            &LAGGED_LU_SOLVER,
            match newton_chosen {
                Some(o) => format!("the lagged LU ({o} given: PETSc's Newton)"),
                None => "the lagged LU".into(),
            },
        ),
    };
    let mut set = Vec::new();
    for (k, v) in default_options(options, dofs) {
        if !petsc::options_present(k)? {
            petsc::options_set_default(k, v)?;
            set.push(format!("{k} {v}"));
        }
    }
    Ok((
        condensed,
        reuse,
        Some(format!(
            "rmt-petsc's default for solid mechanics (no ksp_type or pc_type given), {which}: {}",
            set.join(" ")
        )),
    ))
}

/// Options that set PETSc's Newton convergence test or its Jacobian lagging. Given anywhere,
/// they turn `solver.reuse_jacobian` off: its Newton has a test and a lagging of its own.
pub const NEWTON_OPTIONS: [&str; 7] = [
    "-snes_rtol",
    "-snes_atol",
    "-snes_stol",
    "-snes_type",
    "-snes_lag_jacobian",
    "-snes_lag_preconditioner",
    "-snes_linesearch_type",
];

/// `check`'s share of the run's PETSc-option checks: the time stepper, its Newton and linear
/// solvers and its step adaptor read the options (case file and command line) as the run's
/// would, without a mesh, and a value PETSc refuses is the run's error, word for word. Call
/// after [`petsc::Runtime::init`].
pub fn check_petsc_options(case: &Case) -> Result<(), Error> {
    let (sources, chosen) = apply_case_options(case)?;
    // no mesh here: the default of the smallest mesh (the split's options are PETSc's own)
    default_solver(case, chosen, 0)?;
    let unused_before = petsc::options_unused()?;
    petsc::ts::probe_options(&settings(case, false))
        .map_err(|e| options::option_error(&sources, &unused_before, e))
}

/// What a restart may change in the case: the end time, the output, the expectations and the
/// solver's choices, which hold no state (the PETSc options, and rmt-petsc's Newton control:
/// `solver.reuse_jacobian`, `solver.rebuild_by_cost`). A key covers the keys below it.
pub const RESTART_MAY_CHANGE: &[&str] =
    &["time.t_end", "output", "expect", "solver.reuse_jacobian", "solver.rebuild_by_cost", "petsc"];

/// [`RESTART_MAY_CHANGE`] as the refusal names it.
pub(crate) fn restart_may_change_text() -> String {
    let name = |k: &&str| match *k {
        "petsc" => "PETSc options".to_string(),
        "output" => "output.*".to_string(),
        _ => k.to_string(),
    };
    let names: Vec<String> = RESTART_MAY_CHANGE.iter().map(name).collect();
    let (last, rest) = names.split_last().expect("not empty");
    format!("{} and {last}", rest.join(", "))
}

/// The last checkpoint in `dir` (rank 0 reads it; every rank gets its header), checked against
/// `case`: only the keys of [`RESTART_MAY_CHANGE`] may differ, and `t_end` must lie after the
/// checkpoint.
fn load_checkpoint(world: &SimpleCommunicator, dir: &Path, case: &Case) -> Result<Loaded, Error> {
    use mpi::traits::Root;
    let root = world.process_at_rank(0);
    let read = (world.rank() == 0).then(|| checkpoint::read_latest(dir).map_err(|e| e.to_string()));
    let mine = crate::comm::root_result(world, read).map_err(Error::Input)?;
    let mut bytes =
        mine.as_ref().map(|l| serde_json::to_vec(&l.header).unwrap_or_default()).unwrap_or_default();
    let mut n = bytes.len() as u64;
    root.broadcast_into(&mut n);
    bytes.resize(n as usize, 0);
    root.broadcast_into(&mut bytes[..]);
    let header: checkpoint::Header = serde_json::from_slice(&bytes)
        .map_err(|e| Error::Input(format!("--restart: checkpoint header: {e}")))?;
    let now = case.to_json();
    let differ = checkpoint::differing_keys(&header.case, &now, RESTART_MAY_CHANGE);
    if !differ.is_empty() {
        let show = |v: Option<&serde_json::Value>| v.map_or("absent".to_string(), |v| v.to_string());
        let detail: Vec<String> = differ
            .iter()
            .map(|k| {
                format!(
                    "{k} ({} in the checkpoint, {} now)",
                    show(checkpoint::value_at(&header.case, k)),
                    show(checkpoint::value_at(&now, k))
                )
            })
            .collect();
        return Err(Error::Input(format!(
            "--restart {}: the case differs from the checkpoint's in {}; a restart may change only {} (a default that follows time.t_end, such as time.dt_min, must then be set in the case)",
            dir.display(),
            detail.join(", "),
            restart_may_change_text()
        )));
    }
    let old_t_end = checkpoint::value_at(&header.case, "time.t_end").and_then(|v| v.as_f64());
    if world.rank() == 0
        && case.stabilization == case::Stabilization::Supg
        && old_t_end != Some(case.time.t_end)
    {
        eprintln!(
            "warning: time.t_end differs from the checkpoint's ({:?} there): SUPG's tau uses T = t_end, so the stabilization changes from the checkpoint on",
            old_t_end
        );
    }
    if case.time.t_end <= header.t * (1.0 + 1e-12) {
        return Err(Error::Input(format!(
            "time.t_end: {} is not allowed with --restart {}; must be after the checkpoint's t = {:e}",
            case.time.t_end,
            dir.display(),
            header.t
        )));
    }
    Ok(match mine {
        Some(l) => l,
        None => Loaded { header, path: PathBuf::new(), keys: vec![], values: vec![], components: 0 },
    })
}

/// The run's step settings; `reuse_jacobian`: it solves with [`REUSED_LU_SOLVER`].
fn settings(case: &Case, reuse_jacobian: bool) -> StepSettings {
    StepSettings {
        t_end: case.time.t_end,
        dt: case.time.dt,
        adaptive: case.time.adaptive,
        dt_min: case.time.dt_min,
        dt_max: case.time.dt_max,
        rtol: case.time.rtol,
        atol: case.time.atol,
        max_steps: case.time.max_steps.min(i32::MAX as u64) as i32,
        refresh_preconditioner: case.solver.refresh_preconditioner,
        reuse_jacobian,
        rebuild_by_cost: case.solver.rebuild_by_cost,
    }
}

/// Adds a stepper's rebuilds per reason to the run's.
fn add_reasons(so_far: &mut std::collections::BTreeMap<&'static str, u64>, segment: &[(&'static str, u64)]) {
    for &(why, n) in segment {
        *so_far.entry(why).or_insert(0) += n;
    }
}

/// Jacobian builds of the segments so far and of one more (`None`: none reused its Jacobian).
fn add_builds(so_far: Option<u64>, segment: Option<u64>) -> Option<u64> {
    match (so_far, segment) {
        (None, None) => None,
        (a, b) => Some(a.unwrap_or(0) + b.unwrap_or(0)),
    }
}

/// Test hook: `RANK:STEP` makes that rank panic in the monitor of that step (tests/failure.rs).
pub const PANIC_VAR: &str = "RMT_PETSC_TEST_PANIC_AT";

/// Test hook: `MS` makes every rank sleep that many milliseconds after each accepted step, so a
/// short run lasts long enough to be signalled (tests/restart.rs); the results are unchanged.
pub const STEP_DELAY_VAR: &str = "RMT_PETSC_TEST_STEP_DELAY_MS";

/// The harness proper: stepper, checks, outputs, time integration (in segments between the
/// method's adaptations and the checkpoints), summary. `loaded`: the checkpoint a restart
/// continues from; `chosen`: the options choose the linear solver ([`apply_case_options`]).
#[allow(clippy::too_many_arguments)]
fn drive(
    world: &SimpleCommunicator,
    case: &Case,
    sources: &OptionSources,
    chosen: bool,
    mut method: Box<dyn Method>,
    progress: bool,
    t0: Instant,
    loaded: Option<Loaded>,
    ending: &mut Ending,
) -> Result<RunReport, Error> {
    let rank = world.rank();
    let desc = method.describe();
    let element = format!("{:?}", method.assembler().mesh.kind);
    let dm = method.assembler().dm().share()?;
    let mut u = dm.create_global_vector()?;
    u.set_name("solution")?;
    let restored_history = match &loaded {
        Some(l) => restore_state(world, method.as_ref(), l, &mut u)?,
        None => {
            method.initial_state(&mut u)?;
            None
        }
    };
    let dofs = u.global_size()?;
    let cells = method.assembler().mesh.global_cells();
    let (condensed, reuse, default_solver) = default_solver(case, chosen, dofs)?;
    if condensed {
        method.assembler_mut().set_condensation(Some(crate::eulerian::condensation()));
    }
    let mut summary = Summary {
        case: case.to_json(),
        ranks: world.size(),
        cells,
        dofs,
        element: element.clone(),
        active_effects: desc.effects.clone(),
        version: env!("CARGO_PKG_VERSION"),
        git: env!("RMT_GIT_VERSION"),
        blas: crate::blas::in_use(),
        default_solver,
        method: desc.summary.clone(),
        complete: false,
        reason: "running".into(),
        pid: std::process::id(),
        host: crate::petsc::signals::hostname(),
        updated_at: heartbeat::now_utc(),
        restarted_from: loaded.as_ref().map(|l| l.path.display().to_string()),
        end: None,
    };
    let jac = dm.create_matrix()?;
    let pmat = condensed.then(|| dm.create_matrix()).transpose()?;
    let settings = settings(case, reuse);
    let mut driver = Driver {
        scratch: u.duplicate()?,
        atol: None,
        base_atol: case.time.atol,
        density_weights: false,
        atol_scale: Vec::new(),
        adaptive_step: case.time.adaptive,
        interface_courant: case.time.interface_courant.filter(|_| case.time.adaptive),
        step_cap: None,
        local_error_names: local_error_columns(case),
        fixed_dt: case.time.dt,
        method,
        point_names: case.points.iter().map(|p| p.name.clone()).collect(),
        mass0: None,
        work: 0.0,
        prev_power: None,
        writer: None,
        csv: None,
        world: world.duplicate(),
        progress: progress.then_some(desc.progress_field).filter(|_| rank == 0),
        t_end: case.time.t_end,
        interval: case.output.interval,
        next_output: 0,
        prev_t: 0.0,
        prev_its: (0, 0),
        started: Instant::now(),
        wall_offset: 0.0,
        output_s: 0.0,
        first: None,
        last: None,
        failure: None,
        adaptive: adapts(case),
        cells,
        dofs,
        adaptations: Vec::new(),
        heartbeat: None,
        stop: None,
        wall_checkpoint: case.output.checkpoint_wall_s,
        last_checkpoint: Instant::now(),
        panic_at: std::env::var(PANIC_VAR).ok().and_then(|v| {
            let (r, s) = v.split_once(':')?;
            Some((r.parse().ok()?, s.parse().ok()?))
        }),
        step_delay: std::env::var(STEP_DELAY_VAR)
            .ok()
            .and_then(|v| v.parse().ok())
            .map(std::time::Duration::from_millis),
    };
    let mut totals = Counts::default();
    if let Some(l) = &loaded {
        driver.restore(&l.header.harness);
        driver.rebase_mass(&l.header.harness, u.vec_ref(), l.header.t)?;
        totals = Counts::of(l.header.harness.counts);
    }
    // what the solver objects read while they are created tells which option PETSc refused
    let unused_before = petsc::options_unused()?;
    let mut stepper = Stepper::new(&dm, &jac, pmat.as_ref(), driver, &settings)
        .map_err(|e| options::option_error(sources, &unused_before, e))?;
    if let Some(l) = &loaded {
        stepper.restart_at(l.header.t, l.header.step, l.header.dt_next)?;
        // with BDF2's history the run goes on as the one that wrote the checkpoint did
        let continued = match &restored_history {
            Some(h) => stepper.continue_with(&u, h)?,
            None => false,
        };
        if restored_history.is_some() && !continued {
            let factor = if case.time.adaptive { RESTART_STEP } else { 1.0 };
            stepper.restart_at(l.header.t, l.header.step, l.header.dt_next * factor)?;
        }
    }
    weigh_errors(&mut stepper, &u, &case.time)?;
    // Every solver object has read its options now: one that nothing read is a typo or belongs
    // to a solver this run does not use. From the command line it is refused before anything is
    // written; from the case file it is a warning (a command-line choice may have made it
    // irrelevant). Options PETSc reads later in the run are not judged.
    let unused = options::judge_unused(sources, &petsc::options_unused()?);
    if !unused.refused.is_empty() {
        return Err(Error::Input(unused.refused.join("; ")));
    }
    if rank == 0 {
        for w in &unused.warnings {
            eprintln!("warning: {w}");
        }
    }
    // Output directory: locked, created and checked before anything is written into it.
    let out_dir = case.output.dir.clone();
    let dir = if rank == 0 { prepare_dir(&out_dir, loaded.is_some()).map(Some) } else { Ok(None) };
    let dir_ok = all_ok(world, dir.is_ok());
    match dir {
        Ok(lock) => ending.lock = lock,
        Err(e) => return Err(Error::Input(e)),
    }
    if !dir_ok {
        // only rank 0 prints, and it has the reason
        return Err(Error::Input(format!("output.dir: {} cannot be created or written", out_dir.display())));
    }
    {
        let mut d = stepper.problem_mut();
        if case.output.fields {
            let f = d.method.fields();
            let saved = loaded.as_ref().and_then(|l| l.header.harness.files.clone());
            d.writer = Some(match &loaded {
                Some(_) => FieldWriter::resume(
                    &d.method.assembler().mesh,
                    f.vertex,
                    f.cell,
                    &out_dir,
                    saved.as_deref().unwrap_or(&[]),
                    rank == 0,
                )?,
                None => FieldWriter::create(&d.method.assembler().mesh, f.vertex, f.cell, &out_dir)?,
            });
        }
        if rank == 0 {
            let csv = out_dir.join("diagnostics.csv");
            d.csv = Some(match &loaded {
                Some(l) => continue_csv(&csv, l.header.harness.csv_bytes)?,
                None => {
                    std::fs::File::create(&csv).map_err(|e| Error::Io(format!("diagnostics.csv: {e}")))?
                }
            });
        }
    }
    if rank == 0 {
        let mut hb = Heartbeat::new(out_dir.join("summary.json"), summary.to_json()?);
        hb.write(serde_json::json!({"t": loaded.as_ref().map_or(0.0, |l| l.header.t)}))?;
        ending.heartbeat = Some(hb.clone());
        stepper.problem_mut().heartbeat = Some(hb);
        println!(
            "rmt-petsc {}{}: case {:?}, {} ranks, {} cells ({}), {} dofs\n  effects: {}\n  BLAS: {}",
            env!("CARGO_PKG_VERSION"),
            desc.label.map(|l| format!(" ({l})")).unwrap_or_default(),
            case.name,
            world.size(),
            cells,
            element,
            dofs,
            desc.effects.join("; "),
            summary.blas
        );
        if let Some(d) = &summary.default_solver {
            println!("  solver: {d}");
        }
        if let Some(l) = &loaded {
            println!(
                "  restarted from {} at t = {:.6e} (step {})",
                l.path.display(),
                l.header.t,
                l.header.step
            );
        }
    }

    let setup_s = t0.elapsed().as_secs_f64();
    let solve_start = Instant::now();
    let t_end = case.time.t_end;
    let mut ck = Checkpoints {
        interval: case.output.checkpoint_interval,
        on: case.output.checkpoint_interval.is_some() || case.output.checkpoint_wall_s.is_some(),
        next_index: loaded.as_ref().map_or(0, |l| l.header.index + 1),
        last: None,
    };
    // Where BDF2's history cannot be carried on, BDF restarts through a first-order half step,
    // whose error would reject the step TSAdapt proposed for second order: an adaptive run
    // restarts at a fraction of it
    let restart_factor = if case.time.adaptive { RESTART_STEP } else { 1.0 };
    // Time integration, in segments: to the method's next adaptation, the next checkpoint (or
    // t_end), then the method may replace its mesh and state (a new stepper continues from
    // there) and a checkpoint is written where BDF2 restarts.
    let mut seen = Counts::default();
    let mut refreshes = 0;
    let mut builds = None;
    let mut reasons = std::collections::BTreeMap::new();
    let mut interrupted: Option<(i32, PathBuf)> = None;
    let (solved, outcome) = loop {
        let t_now = stepper.outcome()?.time;
        let adapt_at = stepper.problem().method.next_adaptation(t_now).filter(|&ta| ta > t_now && ta < t_end);
        let ckpt_at = ck.next_time(t_now).filter(|&tc| tc > t_now && tc < t_end);
        let stop = [adapt_at, ckpt_at].into_iter().flatten().reduce(f64::min);
        stepper.set_max_time(stop.unwrap_or(t_end))?;
        let solved = stepper.solve(&mut u);
        let outcome = stepper.outcome()?;
        totals.add_since(&mut seen, &outcome, stepper.ts().iteration_counts()?);
        let why = stepper.problem_mut().stop.take();
        let at = |s: Option<f64>| s.is_some_and(|x| (outcome.time - x).abs() <= 1e-9 * t_end);
        let (adapt_now, ckpt_now) = (at(adapt_at), at(ckpt_at));
        let go_on = matches!(&solved, Ok(o) if o.converged) && outcome.time < t_end * (1.0 - 1e-9);
        if !go_on {
            break (solved, outcome);
        }
        if let Some(Stop::Signal(sig)) = why {
            let dt_next = stepper.time_step()? * restart_factor;
            let name = crate::petsc::signals::name(sig);
            let path = ck.write(world, &stepper, &u, &outcome, dt_next, &name, &totals, case)?;
            interrupted = Some((sig, path));
            break (solved, outcome);
        }
        let (band, wall) = (why == Some(Stop::Band), why == Some(Stop::Wall));
        if !(adapt_now || ckpt_now || band || wall) {
            break (solved, outcome);
        }
        let dt_proposed = stepper.time_step()?;
        let dt_next = dt_proposed * restart_factor;
        let mut restarted = false;
        if adapt_now || band {
            // the method adapts between two steps; on a new mesh a new stepper continues, with
            // BDF2's history transferred like the state (or restarting BDF2 without it)
            let why = if adapt_now { "interval" } else { "band edge" };
            let history = stepper.history()?;
            let adapted =
                stepper.problem_mut().method.adapt(outcome.time, outcome.steps, why, &u, history.as_ref())?;
            if let Some(Adapted { state, history, record }) = adapted {
                refreshes += stepper.preconditioner_refreshes();
                builds = add_builds(builds, stepper.jacobian_builds());
                add_reasons(&mut reasons, &stepper.jacobian_builds_by_reason());
                let mut driver = stepper.into_problem()?;
                u = state;
                driver.scratch = u.duplicate()?;
                driver.prev_its = (0, 0);
                driver.cells = record.cells;
                driver.dofs = record.dofs;
                if let Some(w) = driver.writer.as_mut() {
                    w.remesh(&driver.method.assembler().mesh)?;
                }
                if rank == 0 && progress {
                    println!(
                        "  adapted at t = {:.6e} (step {}, {why}): {} -> {} cells, {} dofs, mass {:.9e} -> {:.9e}, {:.3} s",
                        record.t,
                        record.step,
                        record.cells_before,
                        record.cells,
                        record.dofs,
                        record.mass_before,
                        record.mass_after,
                        record.total_s
                    );
                }
                driver.adaptations.push(record);
                let new_dm = driver.method.assembler().dm().share()?;
                let new_jac = new_dm.create_matrix()?;
                let new_pmat = condensed.then(|| new_dm.create_matrix()).transpose()?;
                stepper = Stepper::new(&new_dm, &new_jac, new_pmat.as_ref(), driver, &settings)?;
                stepper.restart_at(outcome.time, outcome.steps, dt_proposed)?;
                let continued = match &history {
                    Some(h) => stepper.continue_with(&u, h)?,
                    None => false,
                };
                if !continued {
                    stepper.restart_at(outcome.time, outcome.steps, dt_next)?;
                }
                weigh_errors(&mut stepper, &u, &case.time)?;
                seen = Counts::default();
                restarted = !continued;
            }
        }
        if ckpt_now || wall {
            if !restarted && stepper.history()?.is_none() {
                // where a restart from this checkpoint restarts BDF2, this run does too
                stepper.restart_at(outcome.time, outcome.steps, dt_next)?;
                stepper.restart_order()?;
            }
            let reason = if ckpt_now { "interval" } else { "wall clock" };
            ck.write(world, &stepper, &u, &outcome, dt_next, reason, &totals, case)?;
        }
    };
    let solve_s = solve_start.elapsed().as_secs_f64();
    // The solves are over: an option exempted above because PETSc reads it during a solve and
    // still unread now had no effect (a typo in a monitor's name, an option PETSc lacks).
    if solved.is_ok() && rank == 0 {
        for w in options::unread_at_end(sources, &petsc::options_unused()?) {
            eprintln!("warning: {w}");
        }
    }
    let d = stepper.problem();
    let (complete, reason) = match (&solved, &interrupted) {
        (_, Some((sig, path))) => (
            false,
            format!(
                "interrupted by {} at t = {:.6e} (step {}); checkpoint {}; continue with --restart {}",
                crate::petsc::signals::name(*sig),
                outcome.time,
                outcome.steps,
                path.display(),
                out_dir.display()
            ),
        ),
        (Ok(o), None) if o.converged && (o.time - t_end).abs() <= 1e-9 * t_end => (true, o.reason.clone()),
        (Ok(o), None) => {
            (false, format!("TS stopped at t = {:.6e} ({}){}", o.time, o.reason, d.failure_detail()))
        }
        (Err(e), None) => match options::refused_at_run(sources, &e.to_string()) {
            Some(who) => (false, format!("{who}: PETSc refused it when the solve first read it: {e}")),
            None => (false, format!("{e}{}", d.failure_detail())),
        },
    };
    drop(d);
    // A run that reached t_end with checkpoints on ends with one, from which a longer t_end
    // continues.
    if complete && ck.on {
        let dt_next = stepper.time_step()? * restart_factor;
        ck.write(world, &stepper, &u, &outcome, dt_next, "end", &totals, case)?;
    }
    // The last accepted state (TS keeps it in `u`) as a final output frame, so that a failed
    // run can be inspected where it stopped.
    let frame_at = |w: &FieldWriter, t: f64| {
        w.times().last().is_some_and(|&tw| (tw - t).abs() <= 1e-12 * t.abs().max(1e-300))
    };
    if !complete && solved.is_ok() {
        let mut d = stepper.problem_mut();
        if d.writer.as_ref().is_some_and(|w| !frame_at(w, outcome.time)) {
            d.write_fields(outcome.time, u.vec_ref())?;
        }
    }
    let mut d = stepper.problem_mut();
    if let Some(w) = d.writer.as_mut() {
        if rank == 0 {
            w.write_xdmf().map_err(|e| Error::Io(format!("fields.xmf: {e}")))?;
        }
    }
    let mut results = serde_json::Map::new();
    {
        let dm = d.method.assembler().dm().share()?;
        let local = dm.get_local_vector()?;
        d.method.assembler().to_local(u.vec_ref(), local.as_ref(), outcome.time, false)?;
        let lr = local.as_ref();
        let a = lr.read()?;
        if let Some((k, v)) = d.method.finish(world, outcome.time, &a) {
            results.insert(k, v);
        }
    }
    summary.complete = complete;
    summary.reason = reason.clone();
    summary.updated_at = heartbeat::now_utc();
    add_reasons(&mut reasons, &stepper.jacobian_builds_by_reason());
    summary.end = Some(EndOfRun {
        steps: outcome.steps,
        rejected_steps: totals.rejected,
        snes_failures: totals.snes_failures,
        newton_iterations: totals.newton,
        linear_iterations: totals.linear,
        preconditioner_refreshes: refreshes + stepper.preconditioner_refreshes(),
        jacobian_builds: add_builds(builds, stepper.jacobian_builds()),
        jacobian_builds_by_reason: reasons,
        jacobian_build_cost: stepper.jacobian_build_cost(),
        t_final: outcome.time,
        last_good_state: (!complete).then(|| LastGoodState {
            t: outcome.time,
            written_to_fields: d.writer.as_ref().is_some_and(|w| frame_at(w, outcome.time)),
            diagnostics_step: d.last.as_ref().and_then(|r| r.get("step")),
        }),
        output_times: d.writer.as_ref().map(|w| w.times().to_vec()),
        field_files: d.writer.as_ref().map(FieldWriter::files),
        initial: d.first.as_ref().map(Row::to_json),
        last: d.last.as_ref().map(Row::to_json),
        timings: Timings { setup_s, solve_s, output_s: d.output_s, total_s: t0.elapsed().as_secs_f64() },
        checkpoint: ck.last.as_ref().map(|p| p.display().to_string()),
        adaptations: d.adaptive.then(|| Adaptations {
            count: d.adaptations.len(),
            // fold from +0.0: an empty float `sum()` is -0.0
            mass_change: d.adaptations.iter().fold(0.0, |s, a| s + (a.mass_after - a.mass_before)),
            total_s: d.adaptations.iter().fold(0.0, |s, a| s + a.total_s),
            final_cells: d.cells,
            final_dofs: d.dofs,
            list: d.adaptations.clone(),
        }),
        results,
    });
    let mut summary = summary.to_json()?;
    let expect = case.run_expectations();
    // diagnostics.csv, read once for the drives' slips and the expectations
    let table = (rank == 0 && !(case.drives.is_empty() && expect.is_empty()))
        .then(|| case::read_csv(&out_dir.join("diagnostics.csv")))
        .flatten();
    if rank == 0 && !case.drives.is_empty() {
        // how well each drive held its material (README, "The drive slips")
        let held = table.as_ref().map(|(h, r)| case::drives_held(&case.drives, h, r)).unwrap_or_default();
        for h in &held {
            let d = &case.drives[h.drive];
            let holding = case
                .material
                .as_ref()
                .and_then(|m| case::holding_relaxation_time(d, &case.bodies, m, case.time.t_end));
            if let Some(w) = h.warning(d.relaxation_time, holding) {
                eprintln!("warning: {w}");
            }
        }
        summary["drives"] =
            serde_json::to_value(&held).map_err(|e| Error::Io(format!("summary.json: {e}")))?;
    }
    if rank == 0 && !expect.is_empty() {
        // the case's expected results, measured (case::expect)
        summary["expectations"] = case::evaluate(&expect, &summary, table.as_ref());
    }
    if rank == 0 {
        write_json(&out_dir.join("summary.json"), &summary)?;
    }
    // the final summary is written: an error now must not overwrite it
    ending.heartbeat = None;
    Ok(RunReport { complete, reason, out_dir, summary })
}

/// The first step after an adaptation, as a fraction of the step TSAdapt proposed: TSBDF
/// restarts with a BDF1 half step, and TSAdapt cut the step it proposed to 0.42–0.43 of it
/// when a restart began there (tests/cases/adapt_translate.yaml, rotate_disc_adapt.yaml).
const RESTART_STEP: f64 = 0.4;

/// Step and iteration counts over all the steppers of a run (one per mesh).
#[derive(Default, Clone, Copy)]
struct Counts {
    rejected: i32,
    snes_failures: i32,
    newton: i32,
    linear: i32,
}

impl Counts {
    fn of(c: [i32; 4]) -> Counts {
        Counts { rejected: c[0], snes_failures: c[1], newton: c[2], linear: c[3] }
    }

    fn array(&self) -> [i32; 4] {
        [self.rejected, self.snes_failures, self.newton, self.linear]
    }

    /// Adds what a stepper counted (cumulatively, over its solves) since `seen`, its counts at
    /// the last call, and updates `seen`.
    fn add_since(&mut self, seen: &mut Counts, o: &Outcome, (newton, linear): (i32, i32)) {
        let now = Counts { rejected: o.rejected, snes_failures: o.snes_failures, newton, linear };
        self.rejected += now.rejected - seen.rejected;
        self.snes_failures += now.snes_failures - seen.snes_failures;
        self.newton += now.newton - seen.newton;
        self.linear += now.linear - seen.linear;
        *seen = now;
    }
}

/// Why a solve stopped after an accepted step ([`Implicit::post_step`]).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stop {
    /// The interface neared its band's edge: adapt.
    Band,
    /// A wall-clock checkpoint is due.
    Wall,
    /// SIGTERM, SIGINT or SIGUSR1 reached some rank: checkpoint and end.
    Signal(i32),
}

/// The run's checkpoints: when they are due and what was written.
struct Checkpoints {
    /// `output.checkpoint_interval`.
    interval: Option<f64>,
    /// Whether the run writes checkpoints at all (then also one at the end).
    on: bool,
    next_index: u64,
    last: Option<PathBuf>,
}

impl Checkpoints {
    /// The next checkpoint time after `t` (multiples of the interval, as for adaptations).
    fn next_time(&self, t: f64) -> Option<f64> {
        let dt = self.interval?;
        let k = (t / dt * (1.0 + 1e-12) + 1e-9).floor() + 1.0;
        Some(k * dt)
    }

    /// Writes a checkpoint of the state `u` at the end of `o` (collective): the current field
    /// file is closed first, so every file it lists is complete. With BDF2's history (the
    /// stepper goes on without a restart) the checkpoint holds it and the step the stepper
    /// takes next; without it, `dt_restart`, the step a restart begins with.
    #[allow(clippy::too_many_arguments)]
    fn write(
        &mut self,
        world: &SimpleCommunicator,
        stepper: &Stepper<Driver>,
        u: &Vector,
        o: &Outcome,
        dt_restart: f64,
        reason: &str,
        totals: &Counts,
        case: &Case,
    ) -> Result<PathBuf, Error> {
        let history = stepper.history()?;
        let dt_next = if history.is_some() { stepper.time_step()? } else { dt_restart };
        let mut d = stepper.problem_mut();
        let start = Instant::now();
        if let Some(w) = d.writer.as_mut() {
            w.close_file();
        }
        let mut states = vec![(o.time, u)];
        if let Some(h) = &history {
            states.extend(h.times.iter().copied().zip(h.states.iter()));
        }
        let (keys, values, nc) = gather_state(world, d.method.as_ref(), &states)?;
        let leaves = d.method.forest_leaves();
        let index = self.next_index;
        let written = (world.rank() == 0).then(|| {
            let csv_bytes = d.csv.as_ref().and_then(|f| f.metadata().ok()).map_or(0, |m| m.len());
            let header = checkpoint::Header {
                index,
                reason: reason.to_string(),
                t: o.time,
                step: o.steps,
                dt_next,
                history_times: history.as_ref().map(|h| h.times),
                ranks: world.size(),
                written_at: heartbeat::now_utc(),
                harness: d.harness(*totals, csv_bytes),
                leaves,
                case: case.to_json(),
            };
            checkpoint::write(&case.output.dir, &header, &keys, &values, nc).map_err(|e| e.to_string())
        });
        let path = crate::comm::root_result(world, written).map_err(Error::Io)?;
        self.next_index += 1;
        d.last_checkpoint = Instant::now();
        d.output_s += start.elapsed().as_secs_f64();
        let path = path.unwrap_or_else(|| checkpoint::path_of(&case.output.dir, index));
        let (t, step) = (o.time, o.steps);
        if let Some(hb) = d.heartbeat.as_mut() {
            hb.write(serde_json::json!({"t": t, "step": step, "checkpoint": path.display().to_string()}))?;
        }
        if world.rank() == 0 && d.progress.is_some() {
            println!("  checkpoint {} at t = {t:.6e} (step {step}, {reason})", path.display());
        }
        self.last = Some(path.clone());
        Ok(path)
    }
}

/// Vertex keys, values, values per vertex (rank 0).
type GatheredState = (Vec<[i64; 2]>, Vec<f64>, usize);

/// The states (the state at its time, then BDF2's history at theirs) at the owned, non-hanging
/// vertices (with boundary values), gathered on rank 0: their keys ([`checkpoint::key`]), their
/// values (every state's at a vertex together, the state first), and the values per vertex.
fn gather_state(
    world: &SimpleCommunicator,
    method: &dyn Method,
    states: &[(f64, &Vector)],
) -> Result<GatheredState, Error> {
    let asm = method.assembler();
    let nc = asm.disc.per_node();
    let width = nc * states.len();
    let dm = asm.dm().share()?;
    let mesh = &asm.mesh;
    let owned: Vec<usize> = mesh.owned_vertices()?.into_iter().filter(|&v| !mesh.hanging[v]).collect();
    let mut values = vec![0.0; owned.len() * width];
    for (s, &(t, u)) in states.iter().enumerate() {
        let local = dm.get_local_vector()?;
        asm.to_local(u.vec_ref(), local.as_ref(), t, false)?;
        let lr = local.as_ref();
        let a = lr.read()?;
        for (k, &v) in owned.iter().enumerate() {
            let o = asm.disc.vertex_offset[v];
            values[k * width + s * nc..k * width + (s + 1) * nc].copy_from_slice(&a[o..o + nc]);
        }
    }
    let keys: Vec<i64> =
        owned.iter().flat_map(|&v| checkpoint::key(mesh.coords[v], mesh.lower, mesh.upper)).collect();
    let keys = crate::comm::gather_to_root(world, &keys);
    let values = crate::comm::gather_to_root(world, &values);
    Ok((keys.chunks_exact(2).map(|k| [k[0], k[1]]).collect(), values, width))
}

/// Fills the global state `u` of the method's (new, any-rank-count) mesh from checkpoint `l`:
/// each rank asks rank 0 for the values at its vertices' keys (collective).
/// With BDF2's history in the checkpoint, returns it on the new mesh as well.
fn restore_state(
    world: &SimpleCommunicator,
    method: &dyn Method,
    l: &Loaded,
    u: &mut Vector,
) -> Result<Option<History>, Error> {
    let asm = method.assembler();
    let nc = asm.disc.per_node();
    let mesh = &asm.mesh;
    // the state, or the state and the history
    let states = if l.header.history_times.is_some() { 3 } else { 1 };
    let width = nc * states;
    let split = |k: i64| [(k as u64 >> 32) as u32, k as u64 as u32];
    let keys: Vec<u32> = mesh
        .coords
        .iter()
        .flat_map(|&x| {
            let [a, b] = checkpoint::key(x, mesh.lower, mesh.upper);
            let (a, b) = (split(a), split(b));
            [a[0], a[1], b[0], b[1]]
        })
        .collect();
    let ok = world.rank() != 0 || l.components == width;
    if !all_ok(world, ok) {
        return Err(Error::Input(format!(
            "--restart: {} holds {} values per vertex, this case's mesh {width} ({nc} unknowns × {states})",
            l.path.display(),
            l.components
        )));
    }
    let mine = crate::comm::ask_root(world, &keys, 4, width, |all| {
        let index: std::collections::HashMap<[i64; 2], usize> =
            l.keys.iter().enumerate().map(|(i, k)| (*k, i)).collect();
        let join = |h: u32, lo: u32| ((h as u64) << 32 | lo as u64) as i64;
        let mut out = Vec::with_capacity(all.len() / 4 * width);
        for k in all.chunks_exact(4) {
            match index.get(&[join(k[0], k[1]), join(k[2], k[3])]) {
                Some(&i) => out.extend_from_slice(&l.values[i * width..(i + 1) * width]),
                None => out.extend(std::iter::repeat_n(f64::NAN, width)),
            }
        }
        out
    });
    // a hanging vertex has no value of its own (its parents' give it)
    let missing = (0..mesh.coords.len()).any(|v| !mesh.hanging[v] && !mine[v * width].is_finite());
    if !all_ok(world, !missing) {
        return Err(Error::Input(
            "--restart: the checkpoint has no state at some vertex of this case's mesh (a checkpoint of another mesh?)"
                .into(),
        ));
    }
    let mut restored = asm.globals_from_vertex_values(&mine, states)?.into_iter();
    let state = restored.next().expect("the state is restored first");
    u.copy_from(&state)?;
    let Some(times) = l.header.history_times else { return Ok(None) };
    let (a, b) = (restored.next().expect("two history states"), restored.next().expect("two history states"));
    Ok(Some(History { times, states: [a, b] }))
}

/// `diagnostics.csv` of a restarted run: cut back to the checkpoint's rows (an interrupted run
/// wrote rows after it, which the restart computes again) and opened for appending.
fn continue_csv(path: &Path, bytes: u64) -> Result<std::fs::File, Error> {
    let io = |e: std::io::Error| Error::Io(format!("diagnostics.csv: {e}"));
    let f = std::fs::OpenOptions::new().read(true).write(true).open(path).map_err(io)?;
    let len = f.metadata().map_err(io)?.len();
    if len < bytes {
        return Err(Error::Input(format!(
            "--restart: {} holds {len} bytes, fewer than the {bytes} of the checkpoint's rows",
            path.display()
        )));
    }
    f.set_len(bytes).map_err(io)?;
    use std::io::Seek;
    let mut f = f;
    f.seek(std::io::SeekFrom::End(0)).map_err(io)?;
    Ok(f)
}

/// Creates the output directory, takes its lock, checks it is writable and, for a new run,
/// removes the results and checkpoints of an earlier one; one that cannot be removed is an
/// error (it would pass for this run's). A restart keeps them (it continues them).
pub(crate) fn prepare_dir(dir: &Path, restart: bool) -> Result<OutputLock, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("output.dir: cannot create {}: {e}", dir.display()))?;
    let lock = OutputLock::acquire(dir)?;
    let probe = dir.join(".rmt-petsc-write-test");
    std::fs::write(&probe, b"").map_err(|e| format!("output.dir: {} is not writable: {e}", dir.display()))?;
    let _ = std::fs::remove_file(probe);
    if restart {
        return Ok(lock);
    }
    let stale = |what: &str, e: std::io::Error| {
        format!(
            "output.dir: cannot remove {what} of an earlier run in {}: {e}; remove it by hand or choose another --out",
            dir.display()
        )
    };
    for f in ["summary.json", "diagnostics.csv", "fields.h5", "fields.xmf"] {
        match std::fs::remove_file(dir.join(f)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(stale(f, e)),
            _ => {}
        }
    }
    // an adaptive run's further meshes (fields_1.h5, …)
    crate::output::remove_field_files(dir, 0).map_err(|e| stale("a field file", e))?;
    match std::fs::remove_dir_all(dir.join(checkpoint::SUBDIR)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(stale("the checkpoints", e)),
        _ => {}
    }
    Ok(lock)
}

pub(crate) fn write_json(path: &Path, v: &serde_json::Value) -> Result<(), Error> {
    let text = serde_json::to_string_pretty(v).map_err(|e| Error::Io(e.to_string()))?;
    write_atomically(path, text.as_bytes()).map_err(|e| Error::Io(format!("{}: {e}", path.display())))
}

/// The TS callbacks: the method's residual and Jacobian; per-step diagnostics and output.
struct Driver {
    method: Box<dyn Method>,
    point_names: Vec<String>,
    mass0: Option<f64>,
    /// Work done by gravity and drives so far (trapezoidal in time).
    work: f64,
    prev_power: Option<f64>,
    writer: Option<FieldWriter>,
    csv: Option<std::fs::File>,
    world: SimpleCommunicator,
    /// The progress line's field (rank 0, when asked).
    progress: Option<&'static str>,
    t_end: f64,
    interval: f64,
    next_output: usize,
    prev_t: f64,
    /// Cumulative iteration counts of this stepper at the last accepted step.
    prev_its: (i32, i32),
    started: Instant,
    /// The `wall_s` of the run before a restart.
    wall_offset: f64,
    output_s: f64,
    first: Option<Row>,
    last: Option<Row>,
    scratch: Vector,
    /// Per-dof absolute tolerances of the step adaptor (`time.atol` × the method's scale ×
    /// `atol_scale`); `None` unless the case weighs the velocity's error by
    /// density (`time.velocity_error_by_density`), names `time.field_atol` or the mesh is
    /// adapted (adaptive steps only).
    atol: Option<Vector>,
    base_atol: f64,
    /// Whether `atol` follows the state (density weights): refreshed after every accepted step.
    density_weights: bool,
    /// The state-independent part of `atol`'s scale (local layout): [`Assembler::error_norm_scale`]
    /// on an adapted mesh times [`Assembler::field_tolerance_scale`] with `time.field_atol`;
    /// empty with neither.
    atol_scale: Vec<f64>,
    /// `time.adaptive` and `time.dt`: a fixed-step run grows back to `dt` after a cut.
    adaptive_step: bool,
    /// `time.interface_courant` (adaptive steps only), and the step limit it set after the last
    /// accepted step.
    interface_courant: Option<f64>,
    step_cap: Option<f64>,
    /// [`local_error_columns`]: 0 at step 0, empty where a step has no error estimate.
    local_error_names: Vec<String>,
    fixed_dt: f64,
    failure: Option<String>,
    /// Whether the mesh adapts (the adaptation columns are written).
    adaptive: bool,
    /// The current mesh's cells and dofs.
    cells: usize,
    dofs: usize,
    adaptations: Vec<Adaptation>,
    /// Rank 0's `summary.json` writer while the run goes on.
    heartbeat: Option<Heartbeat>,
    /// Why the last solve stopped after a step, when [`Implicit::post_step`] stopped it.
    stop: Option<Stop>,
    /// `output.checkpoint_wall_s` and when the last checkpoint (or the run) started.
    wall_checkpoint: Option<f64>,
    last_checkpoint: Instant,
    /// [`PANIC_VAR`]: (rank, step).
    panic_at: Option<(i32, i32)>,
    /// [`STEP_DELAY_VAR`].
    step_delay: Option<std::time::Duration>,
}

impl Driver {
    /// Recomputes the step adaptor's per-dof tolerances from the local state `a`
    /// ([`Method::tolerance_scale`] when the density weighs them, times `atol_scale`); the TS
    /// holds the same vector, so the next error norm uses it.
    fn refresh_tolerances(&mut self, a: &[f64]) -> petsc::Result<()> {
        let Some(atol) = self.atol.as_ref() else { return Ok(()) };
        let dm = self.method.assembler().dm().share()?;
        let local = dm.get_local_vector()?;
        {
            let mut l = local.as_ref();
            let mut w = l.write()?;
            if self.density_weights {
                self.method.tolerance_scale(a, &mut w);
            } else {
                w.fill(1.0);
            }
            if !self.atol_scale.is_empty() {
                w.iter_mut().zip(&self.atol_scale).for_each(|(x, s)| *x *= s);
            }
            w.iter_mut().for_each(|x| *x *= self.base_atol);
        }
        dm.local_to_global_insert(local.as_ref(), atol.vec_ref())
    }

    /// The accumulators a checkpoint keeps.
    fn harness(&self, counts: Counts, csv_bytes: u64) -> Harness {
        Harness {
            mass0: self.mass0,
            mass_rule_points: self.method.mass_rule_points(),
            work: self.work,
            prev_power: self.prev_power,
            next_output: self.next_output,
            prev_t: self.prev_t,
            wall_s: self.wall_offset + self.started.elapsed().as_secs_f64(),
            output_s: self.output_s,
            first: self.first.as_ref().map(SavedRow::of),
            last: self.last.as_ref().map(SavedRow::of),
            adaptations: self.adaptations.clone(),
            cells: self.cells,
            dofs: self.dofs,
            counts: counts.array(),
            csv_bytes,
            files: self.writer.as_ref().map(FieldWriter::saved_files),
        }
    }

    /// Takes the accumulators of a checkpoint over (a restart).
    fn restore(&mut self, h: &Harness) {
        self.mass0 = h.mass0;
        self.work = h.work;
        self.prev_power = h.prev_power;
        self.next_output = h.next_output;
        self.prev_t = h.prev_t;
        self.wall_offset = h.wall_s;
        self.output_s = h.output_s;
        self.first = h.first.as_ref().map(SavedRow::row);
        self.last = h.last.as_ref().map(SavedRow::row);
        self.adaptations = h.adaptations.clone();
        self.cells = h.cells;
        self.dofs = h.dofs;
    }

    /// After [`Driver::restore`] from `h`, a checkpoint whose mass was measured on another rule
    /// than the method's (an Eulerian one from before 2026-12-24: 2×2 everywhere; a Lagrangian
    /// one's is the same then and now): keeps its signed drift at the checkpoint and sets
    /// `mass(0)` so that the restored state `u` at `t`, measured on this rule, has it; rank 0 says
    /// so (collective).
    fn rebase_mass(&mut self, h: &Harness, u: VecRef, t: f64) -> Result<(), Error> {
        let rule = h.mass_rule_points;
        let last = h.last.as_ref().and_then(|r| r.row().get("mass"));
        let (Some(m0), Some(m)) = (h.mass0, last) else { return Ok(()) };
        let n = self.method.mass_rule_points();
        if rule == n {
            return Ok(());
        }
        let d = if m0 != 0.0 { (m - m0) / m0 } else { 0.0 };
        let dm = self.method.assembler().dm().share()?;
        let local = dm.get_local_vector()?;
        self.method.assembler().to_local(u, local.as_ref(), t, false)?;
        let lr = local.as_ref();
        let a = lr.read()?;
        let mass = self.method.diagnostics(t, &a).reduce(&self.world).get("mass");
        self.mass0 = mass.map(|m| m / (1.0 + d));
        if self.world.rank() == 0 {
            eprintln!(
                "warning: the checkpoint measured the mass on {rule}×{rule} points per cell; its \
                 mass_drift up to t = {t} is carried over, and measured on {n}×{n} points in the \
                 interface's cells from there (formulation §8)"
            );
        }
        Ok(())
    }

    fn failure_detail(&self) -> String {
        match (&self.method.assembler().last_domain_error, &self.failure) {
            (_, Some(f)) => format!("; {f}"),
            (Some(e), None) => format!("; last domain error: {e}"),
            _ => String::new(),
        }
    }

    /// Output times: multiples of the interval before `t_end`, then `t_end` itself.
    fn output_time(&self, k: usize) -> Option<f64> {
        let t = k as f64 * self.interval;
        if t < self.t_end * (1.0 - 1e-9) {
            Some(t)
        } else if (k as f64 - 1.0) * self.interval < self.t_end * (1.0 - 1e-9) {
            Some(self.t_end)
        } else {
            None
        }
    }

    /// One output frame of the global state `u` at `t`, and the XDMF index that lists it.
    fn write_fields(&mut self, t: f64, u: VecRef) -> petsc::Result<()> {
        let Some(w) = self.writer.as_mut() else { return Ok(()) };
        let asm = self.method.assembler();
        let dm = asm.dm().share()?;
        let local = dm.get_local_vector()?;
        asm.to_local(u, local.as_ref(), t, false)?;
        let lr = local.as_ref();
        let a = lr.read()?;
        let room = if self.world.rank() == 0 { w.room_for_frame() } else { Ok(()) };
        if !crate::comm::all(&self.world, room.is_ok()) {
            return Err(petsc::PetscError {
                code: ffi::PETSC_ERR_FILE_WRITE as i32,
                message: format!(
                    "fields: frame at t = {t:.6e} not written: {}",
                    room.err().unwrap_or_else(|| "no room on rank 0".into())
                ),
            });
        }
        let mut r = self.method.write_fields(w, t, &a);
        if r.is_ok() && self.world.rank() == 0 {
            r = w.write_xdmf().map_err(|e| petsc::PetscError {
                code: ffi::PETSC_ERR_FILE_WRITE as i32,
                message: format!("fields.xmf: {e}"),
            });
        }
        // a write that failed on one rank (its part of the file, or rank 0's fields.xmf) fails
        // on all, so that no rank goes on into the next collective call alone
        if crate::comm::all(&self.world, r.is_ok()) {
            return Ok(());
        }
        r.and(Err(petsc::PetscError {
            code: ffi::PETSC_ERR_FILE_WRITE as i32,
            message: format!("writing the fields at t = {t:.6e} failed on another rank"),
        }))
    }
}

impl Implicit for Driver {
    fn ifunction(&mut self, t: f64, u: VecRef, u_t: VecRef, f: VecRef) -> Result<(), CallbackError> {
        self.method.assembler_mut().residual(t, u, u_t, f)
    }

    fn ijacobian(
        &mut self,
        t: f64,
        u: VecRef,
        u_t: VecRef,
        shift: f64,
        a: MatRef,
        p: MatRef,
    ) -> Result<(), CallbackError> {
        self.method.assembler_mut().jacobian(t, u, u_t, shift, a, p)
    }

    fn below_dt_min(&mut self, t: f64, dt: f64, dt_min: f64) {
        let why = match &self.method.assembler().last_domain_error {
            Some(e) => format!("the last attempt left the model's domain: {e}"),
            None => "Newton did not converge (see -snes_converged_reason)".to_string(),
        };
        self.failure = Some(format!(
            "the step from t = {t:.6e} (step {}) was cut to dt = {dt:.3e}, below time.dt_min = {dt_min:.3e}; {why}",
            self.last.as_ref().and_then(|r| r.get("step")).map(|s| s as i64 + 1).unwrap_or(0)
        ));
    }

    fn fixed_step(&self) -> Option<f64> {
        (!self.adaptive_step).then_some(self.fixed_dt)
    }

    fn step_cap(&self) -> Option<f64> {
        self.step_cap
    }

    /// After every accepted step: refresh the step adaptor's tolerances, ask a method that
    /// follows its state (on every rank) whether the mesh must change now, and whether a signal
    /// or a wall-clock checkpoint stops the run here: a signal on any rank, or rank 0's clock,
    /// decides for all ranks, so that every rank stops at this step.
    fn post_step(&mut self, t: f64, u: VecRef) -> Result<bool, CallbackError> {
        let follows = self.method.follows();
        let courant = self.interface_courant;
        let band = if follows || self.density_weights || courant.is_some() {
            let dm = self.method.assembler().dm().share()?;
            let local = dm.get_local_vector()?;
            self.method.assembler().to_local(u, local.as_ref(), t, false)?;
            let lr = local.as_ref();
            let a = lr.read()?;
            if self.density_weights {
                self.refresh_tolerances(&a)?;
            }
            if let Some(c) = courant {
                let rate = self.method.interface_rate(&a).unwrap_or(0.0);
                let rate = crate::comm::max(&self.world, rate);
                self.step_cap = (rate > 0.0).then(|| c / rate);
            }
            follows && crate::comm::any(&self.world, self.method.needs_adaptation(&a))
        } else {
            false
        };
        let signal = crate::petsc::signals::pending().unwrap_or(0);
        let wall = self.world.rank() == 0
            && self.wall_checkpoint.is_some_and(|w| self.last_checkpoint.elapsed().as_secs_f64() >= w);
        let g = crate::comm::max_all(&self.world, &[signal, wall as i32]);
        self.stop = match (g[0], g[1] != 0, band) {
            (s, _, _) if s != 0 => Some(Stop::Signal(s)),
            (_, true, _) => Some(Stop::Wall),
            (_, _, true) => Some(Stop::Band),
            _ => None,
        };
        Ok(self.stop.is_some())
    }

    fn monitor(&mut self, ts: TsRef, step: i32, t: f64, u: VecRef) -> Result<(), CallbackError> {
        if self.panic_at == Some((self.world.rank(), step)) {
            panic!("{PANIC_VAR} asked rank {} to panic at step {step}", self.world.rank());
        }
        if let Some(d) = self.step_delay {
            std::thread::sleep(d);
        }
        // TSSolve monitors the last state again after a failed step, and a new stepper (after
        // an adaptation) its first: one row per accepted step
        if self.last.as_ref().and_then(|r| r.get("step")) == Some(step as f64) {
            return Ok(());
        }
        // a domain error of a retried, then accepted step is not this run's failure
        self.method.assembler_mut().last_domain_error = None;
        let (newton, linear) = ts.iteration_counts()?;
        let dt = t - self.prev_t;
        let out_start = Instant::now();
        // Field outputs at the requested times inside the step just taken (dense output).
        while let Some(t_out) = self.output_time(self.next_output) {
            if t_out > t * (1.0 + 1e-12) + 1e-300 {
                break;
            }
            if (t_out - t).abs() <= 1e-12 * self.t_end.max(t) {
                self.write_fields(t_out, u)?;
            } else {
                ts.interpolate(t_out, &mut self.scratch)?;
                let scratch = self.scratch.share()?;
                self.write_fields(t_out, scratch.vec_ref())?;
            }
            self.next_output += 1;
        }
        self.output_s += out_start.elapsed().as_secs_f64();
        // one scatter of the state serves the diagnostics and the material points
        let dm = self.method.assembler().dm().share()?;
        let local = dm.get_local_vector()?;
        self.method.assembler().to_local(u, local.as_ref(), t, false)?;
        let lr = local.as_ref();
        let a = lr.read()?;
        let partial = self.method.diagnostics(t, &a);
        let positions =
            if self.point_names.is_empty() { vec![] } else { self.method.points(&self.world, &a) };
        let wall = self.wall_offset + self.started.elapsed().as_secs_f64();
        let mut row = Row::default();
        row.push("step", step as f64);
        row.push("t", t);
        row.push("dt", dt);
        row.push("snes_its", (newton - self.prev_its.0) as f64);
        row.push("ksp_its", (linear - self.prev_its.1) as f64);
        let reduced = partial.reduce(&self.world);
        for (n, v) in &reduced.columns {
            row.push(n.clone(), *v);
        }
        if self.adaptive {
            row.push("cells", self.cells as f64);
            row.push("dofs", self.dofs as f64);
            row.push("adaptations", self.adaptations.len() as f64);
            if let Some(mass) = reduced.get("mass") {
                // the last transfer's (before the first: the state's own mass, twice)
                let last = self.adaptations.last();
                row.push("adapt_mass_before", last.map_or(mass, |a| a.mass_before));
                row.push("adapt_mass_after", last.map_or(mass, |a| a.mass_after));
                row.push(
                    "adapt_mass_change",
                    self.adaptations.iter().map(|a| a.mass_after - a.mass_before).sum::<f64>(),
                );
            }
        }
        if let Some(mass) = reduced.get("mass") {
            let m0 = *self.mass0.get_or_insert(mass);
            row.push("mass_drift", if m0 != 0.0 { (mass - m0).abs() / m0.abs() } else { 0.0 });
            let power = reduced.get("external_power").unwrap_or(0.0);
            if let Some(p0) = self.prev_power {
                self.work += 0.5 * (p0 + power) * dt;
            }
            self.prev_power = Some(power);
            row.push("external_work", self.work);
            // the walls' repulsion is conservative: its potential is energy, not external work
            let e = ["kinetic_energy", "elastic_energy", "contact_energy"]
                .iter()
                .map(|c| reduced.get(c).unwrap_or(0.0))
                .sum::<f64>();
            row.push("total_energy", e);
        }
        for (name, x) in self.point_names.iter().zip(&positions) {
            // a point not found: no position (an empty field in diagnostics.csv, null in JSON)
            let [px, py] = x.unwrap_or([f64::NAN; 2]);
            row.push(format!("{name}_x"), px);
            row.push(format!("{name}_y"), py);
            row.push(format!("{name}_found"), if x.is_some() { 1.0 } else { 0.0 });
        }
        if self.adaptive_step && !self.local_error_names.is_empty() {
            // which unknowns, and where, set the step: the adaptor's weighted local error
            // (into the scratch vector: the dense output above is done with it)
            let maxima = if ts.weighted_local_error(&mut self.scratch)? {
                let le = dm.get_local_vector()?;
                let mut lr = le.as_ref();
                lr.set_all(0.0)?; // constrained dofs have no error estimate
                dm.global_to_local(self.scratch.vec_ref(), le.as_ref())?;
                let r = lr.read()?;
                Some(self.method.local_error_maxima(&r, &a))
            } else {
                None
            };
            match maxima {
                Some(m) => {
                    let mut p = Partial::new();
                    m.into_iter().for_each(|(n, v)| p.add(n, v, Reduce::Max));
                    p.reduce(&self.world).columns.into_iter().for_each(|(n, v)| row.push(n, v));
                }
                // step 0 is the given state, without error; later, no estimate is no value
                None => {
                    let none = if step == 0 { 0.0 } else { f64::NAN };
                    self.local_error_names.iter().for_each(|n| row.push(n.clone(), none));
                }
            }
        }
        row.push("wall_s", wall);
        let progress =
            self.progress.map(|f| (f, newton - self.prev_its.0, linear - self.prev_its.1, self.t_end));
        let mut recorded =
            crate::diagnostics::record_step(self.csv.as_mut(), self.first.is_none(), &row, progress);
        if recorded.is_ok() {
            if let Some(hb) = self.heartbeat.as_mut().filter(|h| h.due()) {
                recorded = hb.write(serde_json::json!({"t": t, "step": step})).map_err(|e| e.to_string());
            }
        }
        // rank 0 writes the files: its failure stops every rank here, not in the next collective
        if !crate::comm::all(&self.world, recorded.is_ok()) {
            let e = recorded
                .err()
                .unwrap_or_else(|| "writing diagnostics.csv or summary.json failed on rank 0".into());
            self.failure = Some(e.clone());
            return Err(CallbackError::Fatal(e));
        }
        self.prev_t = t;
        self.prev_its = (newton, linear);
        if self.first.is_none() {
            self.first = Some(row.clone());
        }
        self.last = Some(row);
        Ok(())
    }
}

/// Whether a run of `case` adapts its mesh (and writes the adaptation columns): the Eulerian
/// method on `mesh.adapt`.
/// With an adaptive step, gives the stepper per-dof tolerances (formulation §5) when the case
/// weighs the velocity's error by density (`time.velocity_error_by_density`, for the state `u`
/// at the stepper's time; every accepted step refreshes them), names tolerances per field
/// (`time.field_atol`, [`Assembler::field_tolerance_scale`]), or the mesh is adapted and the
/// error norm is PETSc's default RMS (each dof weighed by the area it stands for,
/// [`Assembler::error_norm_scale`]; the infinity norm needs no weights).
fn weigh_errors(stepper: &mut Stepper<Driver>, u: &Vector, time: &case::Time) -> Result<(), Error> {
    let density = time.adaptive
        && time.velocity_error_by_density
        && stepper.problem_mut().method.weighs_velocity_by_density();
    let adapted = stepper.problem_mut().method.assembler().mesh.adapt.is_some();
    let area = time.adaptive && adapted && rms_error_norm()?;
    let fields = time.adaptive && !time.field_atol.is_empty();
    if !density && !area && !fields {
        return Ok(());
    }
    let t = stepper.outcome()?.time;
    let (atol, rtol) = {
        let mut d = stepper.problem_mut();
        let dm = d.method.assembler().dm().share()?;
        d.density_weights = density;
        let norm_scale = if area { d.method.assembler().error_norm_scale()? } else { Vec::new() };
        let field_scale = if fields {
            d.method.assembler().field_tolerance_scale(time.atol, &time.field_atol)?
        } else {
            Vec::new()
        };
        d.atol_scale = match (norm_scale.is_empty(), field_scale.is_empty()) {
            (_, true) => norm_scale.clone(),
            (true, false) => field_scale,
            (false, false) => norm_scale.iter().zip(&field_scale).map(|(n, f)| n * f).collect(),
        };
        let atol = dm.create_global_vector()?;
        let held = atol.share()?;
        d.atol = Some(atol);
        let local = dm.get_local_vector()?;
        // the relative tolerances depend on the mesh only: set once (the TS keeps the vector)
        let rtol = if area {
            let v = dm.create_global_vector()?;
            {
                let mut l = local.as_ref();
                let mut w = l.write()?;
                w.iter_mut().zip(&norm_scale).for_each(|(x, s)| *x = s * time.rtol);
            }
            dm.local_to_global_insert(local.as_ref(), v.vec_ref())?;
            Some(v)
        } else {
            None
        };
        d.method.assembler().to_local(u.vec_ref(), local.as_ref(), t, false)?;
        let lr = local.as_ref();
        let a = lr.read()?;
        d.refresh_tolerances(&a)?;
        (held, rtol)
    };
    stepper.set_tolerances(&atol, rtol.as_ref(), time.rtol)?;
    Ok(())
}

/// Whether the step adaptor's error norm is the RMS (2-)norm, PETSc's default, rather than
/// `-ts_adapt_wnormtype infinity`.
fn rms_error_norm() -> Result<bool, Error> {
    let v = petsc::options_value("-ts_adapt_wnormtype")?;
    Ok(v.is_none_or(|v| v.trim() == "2"))
}

fn adapts(case: &Case) -> bool {
    case.mesh.adapt.is_some() && case.solver.method == case::Method::Eulerian
}

/// The diagnostics.csv columns a run of `case` writes: the step's, the method's, the energy
/// bookkeeping's (when the method measures a mass), the material points', the wall time. A
/// study checks its quantities against this list and warns when a run's header differs.
pub fn diagnostics_columns(case: &Case) -> Vec<String> {
    let mut c: Vec<String> =
        ["step", "t", "dt", "snes_its", "ksp_its"].iter().map(|s| s.to_string()).collect();
    let method = match case.solver.method {
        case::Method::Eulerian => crate::eulerian::columns(case),
        case::Method::Lagrangian => crate::lagrangian::columns(case),
    };
    let mass = method.iter().any(|m| m == "mass");
    c.extend(method);
    if adapts(case) {
        c.extend(["cells", "dofs", "adaptations"].iter().map(|s| s.to_string()));
        if mass {
            c.extend(
                ["adapt_mass_before", "adapt_mass_after", "adapt_mass_change"].iter().map(|s| s.to_string()),
            );
        }
    }
    if mass {
        c.extend(["mass_drift", "external_work", "total_energy"].iter().map(|s| s.to_string()));
    }
    for p in &case.points {
        c.push(format!("{}_x", p.name));
        c.push(format!("{}_y", p.name));
        c.push(format!("{}_found", p.name));
    }
    if case.time.adaptive {
        c.extend(local_error_columns(case));
    }
    c.push("wall_s".into());
    c
}

/// The step adaptor's local-error columns of `case` (adaptive steps only): the largest weighted
/// local error of the step per field and per region (the Eulerian method's
/// [`Method::local_error_maxima`]; none for the Lagrangian method).
pub fn local_error_columns(case: &Case) -> Vec<String> {
    match case.solver.method {
        case::Method::Eulerian => crate::eulerian::local_error_columns(case),
        case::Method::Lagrangian => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use case::PreconditioningMatrix as P;

    /// The local-error columns follow the case's fields (v for solid mechanics, ρ as a field),
    /// none for the Lagrangian method, and appear just before `wall_s` with adaptive steps only.
    #[test]
    fn the_local_error_columns_follow_the_fields_and_the_step() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let case = |file: &str, sets: &[&str]| {
            let text = std::fs::read_to_string(root.join(file)).unwrap();
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            case::parse(&text, "t", &sets).unwrap()
        };
        let regions = ["lte_solid", "lte_interface", "lte_background"];
        let cols = |c: &Case| local_error_columns(c);
        let transport = case("tests/cases/translate.yaml", &[]);
        assert_eq!(cols(&transport), [&["lte_phi", "lte_xi"][..], &regions].concat());
        let solid = case("tests/cases/bar.yaml", &[]);
        assert_eq!(cols(&solid), [&["lte_phi", "lte_v", "lte_xi"][..], &regions].concat());
        let field = case("tests/cases/bar.yaml", &["solver.density=field"]);
        assert_eq!(cols(&field), [&["lte_phi", "lte_v", "lte_xi", "lte_rho"][..], &regions].concat());
        assert!(cols(&case("tests/cases/bar.yaml", &["solver.method=lagrangian"])).is_empty());
        // in diagnostics.csv just before wall_s, and only with adaptive steps
        let all = diagnostics_columns(&solid);
        assert_eq!(all[all.len() - 7..], [&cols(&solid)[..], &["wall_s".to_string()]].concat()[..]);
        let fixed = case("tests/cases/bar.yaml", &["time.adaptive=false"]);
        assert!(!diagnostics_columns(&fixed).iter().any(|c| c.starts_with("lte_")));
    }

    /// The default LU compresses its factors from `BLR_MIN_DOFS` unknowns up; the split has no
    /// factorisation to compress.
    #[test]
    fn the_default_lu_compresses_its_factors_only_on_large_meshes() {
        for lu in [&REUSED_LU_SOLVER, &LAGGED_LU_SOLVER] {
            assert_eq!(default_options(lu, BLR_MIN_DOFS - 1), lu.to_vec());
            let large = default_options(lu, BLR_MIN_DOFS);
            assert_eq!(&large[..lu.len()], &lu[..]);
            assert_eq!(&large[lu.len()..], &BLR_OPTIONS[..]);
        }
        assert_eq!(
            default_options(&PHYSICS_SPLIT_SOLVER, 10 * SPLIT_MIN_DOFS),
            PHYSICS_SPLIT_SOLVER.to_vec()
        );
    }

    /// `auto` takes the split only for a default solver on a mesh of `SPLIT_MIN_DOFS` or more;
    /// the explicit choices hold at every size and whatever the options.
    #[test]
    fn the_default_solver_switches_to_the_split_at_its_size() {
        assert!(!condenses(P::Auto, false, SPLIT_MIN_DOFS - 1));
        assert!(condenses(P::Auto, false, SPLIT_MIN_DOFS));
        assert!(!condenses(P::Auto, true, 10 * SPLIT_MIN_DOFS), "the options chose a solver");
        for (chosen, dofs) in [(false, 0), (true, 0), (false, 10 * SPLIT_MIN_DOFS)] {
            assert!(condenses(P::Condensed, chosen, dofs));
            assert!(!condenses(P::Jacobian, chosen, dofs));
        }
    }
}
