//! The run harness: one run of a case, whatever its method ([`crate::method::Method`]).
//!
//! It owns the PETSc options (the case's `petsc:` section as defaults; the option-error and
//! unused-option checks, in `options`), the output directory, `fields.h5`/`fields.xmf`,
//! `diagnostics.csv`, the banner, the stepper, the output schedule, the work and energy
//! bookkeeping, the failure report and the typed [`Summary`]. The method owns the mesh and what
//! the unknowns mean.
use crate::case::{self, Case};
use crate::diagnostics::Row;
use crate::error::Error;
use crate::method::{Adaptation, Method};
use crate::output::{write_atomically, FieldWriter};
use crate::petsc::ts::{CallbackError, Implicit, Outcome, StepSettings, Stepper, TsRef};
use crate::petsc::{self, ffi, MatRef, VecRef, Vector};
use mpi::topology::{Communicator, SimpleCommunicator};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

mod options;
use options::OptionSources;

/// What the command line asks of a run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub case_path: PathBuf,
    pub out: Option<PathBuf>,
    pub sets: Vec<String>,
    /// Print one progress line per step (rank 0).
    pub progress: bool,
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
    /// The method's own entries (Eulerian: `interface_width`, `epsilon`; Lagrangian: `method`, `body`).
    #[serde(flatten)]
    pub method: serde_json::Map<String, serde_json::Value>,
    /// True only for a run that reached `t_end`.
    pub complete: bool,
    pub reason: String,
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
    Ok(c)
}

/// True on every rank iff `ok` on every rank (so that all ranks fail together, never hang).
pub(crate) fn all_ok(world: &SimpleCommunicator, ok: bool) -> bool {
    crate::comm::all(world, ok)
}

/// Runs a case to its end with the method it asks for. Call after [`petsc::Runtime::init`],
/// with the case-file PETSc options not yet applied.
pub fn run(world: &SimpleCommunicator, case: &Case, progress: bool) -> Result<RunReport, Error> {
    let t0 = Instant::now();
    let sources = OptionSources::of_process(&case.petsc)?;
    for (k, v) in &case.petsc.0 {
        petsc::options_set_default(k, v)?;
    }
    let method: Box<dyn Method> = match case.solver.method {
        case::Method::Eulerian => Box::new(crate::eulerian::Eulerian::setup(world, case)?),
        case::Method::Lagrangian => Box::new(crate::lagrangian::Lagrangian::setup(world, case)?),
    };
    drive(world, case, &sources, method, progress, t0)
}

fn settings(case: &Case) -> StepSettings {
    StepSettings {
        t_end: case.time.t_end,
        dt: case.time.dt,
        adaptive: case.time.adaptive,
        dt_min: case.time.dt_min,
        dt_max: case.time.dt_max,
        rtol: case.time.rtol,
        atol: case.time.atol,
        max_steps: case.time.max_steps.min(i32::MAX as u64) as i32,
    }
}

/// The harness proper: stepper, checks, outputs, time integration (in segments between the
/// method's adaptations), summary.
fn drive(
    world: &SimpleCommunicator,
    case: &Case,
    sources: &OptionSources,
    method: Box<dyn Method>,
    progress: bool,
    t0: Instant,
) -> Result<RunReport, Error> {
    let rank = world.rank();
    let desc = method.describe();
    let element = format!("{:?}", method.assembler().mesh.kind);
    let dm = method.assembler().dm().share()?;
    let mut u = dm.create_global_vector()?;
    u.set_name("solution")?;
    method.initial_state(&mut u)?;
    let dofs = u.global_size()?;
    let cells = method.assembler().mesh.global_cells();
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
        method: desc.summary.clone(),
        complete: false,
        reason: "running".into(),
        end: None,
    };
    let jac = dm.create_matrix()?;
    let settings = settings(case);
    let driver = Driver {
        scratch: u.duplicate()?,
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
        output_s: 0.0,
        first: None,
        last: None,
        failure: None,
        adaptive: adapts(case),
        cells,
        dofs,
        adaptations: Vec::new(),
    };
    // what the solver objects read while they are created tells which option PETSc refused
    let unused_before = petsc::options_unused()?;
    let mut stepper = Stepper::new(&dm, &jac, driver, &settings)
        .map_err(|e| options::option_error(sources, &unused_before, e))?;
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
    // Output directory: created and checked before anything is written into it.
    let out_dir = case.output.dir.clone();
    let dir = if rank == 0 { prepare_dir(&out_dir) } else { Ok(()) };
    if !all_ok(world, dir.is_ok()) {
        // only rank 0 prints, and it has the reason
        return Err(Error::Input(
            dir.err()
                .unwrap_or_else(|| format!("output.dir: {} cannot be created or written", out_dir.display())),
        ));
    }
    {
        let mut d = stepper.problem_mut();
        if case.output.fields {
            let f = d.method.fields();
            d.writer = Some(FieldWriter::create(&d.method.assembler().mesh, f.vertex, f.cell, &out_dir)?);
        }
        if rank == 0 {
            d.csv = Some(
                std::fs::File::create(out_dir.join("diagnostics.csv"))
                    .map_err(|e| Error::Io(format!("diagnostics.csv: {e}")))?,
            );
        }
    }
    if rank == 0 {
        write_json(&out_dir.join("summary.json"), &summary.to_json()?)?;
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
    }

    let setup_s = t0.elapsed().as_secs_f64();
    let solve_start = Instant::now();
    let t_end = case.time.t_end;
    // Time integration, in segments: to the method's next adaptation (or t_end), then the method
    // replaces its mesh and state, and a new stepper continues from there.
    let mut totals = Counts::default();
    let (solved, outcome) = loop {
        let t_now = stepper.outcome()?.time;
        let stop = stepper.problem().method.next_adaptation(t_now).filter(|&ta| ta > t_now && ta < t_end);
        stepper.set_max_time(stop.unwrap_or(t_end))?;
        let solved = stepper.solve(&mut u);
        let outcome = stepper.outcome()?;
        totals.add(&outcome, stepper.ts().iteration_counts()?);
        let band = outcome.stopped_after_step;
        let scheduled = stop.is_some_and(|ta| (outcome.time - ta).abs() <= 1e-9 * t_end);
        let go_on = matches!(&solved, Ok(o) if o.converged) && outcome.time < t_end * (1.0 - 1e-9);
        if !(go_on && (scheduled || band)) {
            break (solved, outcome);
        }
        // the method adapts between two steps; on a new mesh a new stepper continues
        let why = if scheduled { "interval" } else { "band edge" };
        // BDF restarts through a first-order half step, whose error would reject the step
        // TSAdapt proposed for second order: an adaptive run restarts at a fraction of it
        let dt_next = stepper.time_step()? * if case.time.adaptive { RESTART_STEP } else { 1.0 };
        let adapted = stepper.problem_mut().method.adapt(outcome.time, outcome.steps, why, &u)?;
        let Some((state, record)) = adapted else { continue };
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
        stepper = Stepper::new(&new_dm, &new_jac, driver, &settings)?;
        stepper.restart_at(outcome.time, outcome.steps, dt_next)?;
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
    let (complete, reason) = match &solved {
        Ok(o) if o.converged && (o.time - t_end).abs() <= 1e-9 * t_end => (true, o.reason.clone()),
        Ok(o) => (false, format!("TS stopped at t = {:.6e} ({}){}", o.time, o.reason, d.failure_detail())),
        Err(e) => (false, format!("{e}{}", d.failure_detail())),
    };
    drop(d);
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
    if let Some(w) = &d.writer {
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
    summary.end = Some(EndOfRun {
        steps: outcome.steps,
        rejected_steps: totals.rejected,
        snes_failures: totals.snes_failures,
        newton_iterations: totals.newton,
        linear_iterations: totals.linear,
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
        adaptations: d.adaptive.then(|| Adaptations {
            count: d.adaptations.len(),
            mass_change: d.adaptations.iter().map(|a| a.mass_after - a.mass_before).sum(),
            total_s: d.adaptations.iter().map(|a| a.total_s).sum(),
            final_cells: d.cells,
            final_dofs: d.dofs,
            list: d.adaptations.clone(),
        }),
        results,
    });
    let mut summary = summary.to_json()?;
    let expect = case.run_expectations();
    if rank == 0 && !expect.is_empty() {
        // the case's expected results, measured (case::expect)
        summary["expectations"] = case::evaluate(&expect, &summary, &out_dir.join("diagnostics.csv"));
    }
    if rank == 0 {
        write_json(&out_dir.join("summary.json"), &summary)?;
    }
    Ok(RunReport { complete, reason, out_dir, summary })
}

/// The first step after an adaptation, as a fraction of the step TSAdapt proposed: TSBDF
/// restarts with a BDF1 half step, and TSAdapt cut the step it proposed to 0.42–0.43 of it
/// when a restart began there (tests/cases/adapt_translate.yaml, rotate_disc_adapt.yaml).
const RESTART_STEP: f64 = 0.4;

/// Step and iteration counts over all the steppers of a run (one per mesh).
#[derive(Default)]
struct Counts {
    rejected: i32,
    snes_failures: i32,
    newton: i32,
    linear: i32,
}

impl Counts {
    fn add(&mut self, o: &Outcome, (newton, linear): (i32, i32)) {
        self.rejected += o.rejected;
        self.snes_failures += o.snes_failures;
        self.newton += newton;
        self.linear += linear;
    }
}

pub(crate) fn prepare_dir(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("output.dir: cannot create {}: {e}", dir.display()))?;
    let probe = dir.join(".rmt-petsc-write-test");
    std::fs::write(&probe, b"").map_err(|e| format!("output.dir: {} is not writable: {e}", dir.display()))?;
    let _ = std::fs::remove_file(probe);
    // stale results of an earlier run must not pass for this one's
    for f in ["summary.json", "diagnostics.csv", "fields.h5", "fields.xmf"] {
        let _ = std::fs::remove_file(dir.join(f));
    }
    // an adaptive run's further meshes (fields_1.h5, …)
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let numbered = name
                .strip_prefix("fields_")
                .and_then(|r| r.strip_suffix(".h5"))
                .is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()));
            if numbered {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    Ok(())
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
    output_s: f64,
    first: Option<Row>,
    last: Option<Row>,
    scratch: Vector,
    failure: Option<String>,
    /// Whether the mesh adapts (the adaptation columns are written).
    adaptive: bool,
    /// The current mesh's cells and dofs.
    cells: usize,
    dofs: usize,
    adaptations: Vec<Adaptation>,
}

impl Driver {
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
        self.method.write_fields(w, t, &a)?;
        if self.world.rank() == 0 {
            w.write_xdmf().map_err(|e| petsc::PetscError {
                code: ffi::PETSC_ERR_FILE_WRITE as i32,
                message: format!("fields.xmf: {e}"),
            })?;
        }
        Ok(())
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

    /// After every accepted step of a method that follows its state: ask it (on every rank)
    /// whether the mesh must change now.
    fn post_step(&mut self, t: f64, u: VecRef) -> Result<bool, CallbackError> {
        if !self.method.follows() {
            return Ok(false);
        }
        let dm = self.method.assembler().dm().share()?;
        let local = dm.get_local_vector()?;
        self.method.assembler().to_local(u, local.as_ref(), t, false)?;
        let lr = local.as_ref();
        let a = lr.read()?;
        Ok(crate::comm::any(&self.world, self.method.needs_adaptation(&a)))
    }

    fn monitor(&mut self, ts: TsRef, step: i32, t: f64, u: VecRef) -> Result<(), CallbackError> {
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
        let wall = self.started.elapsed().as_secs_f64();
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
        row.push("wall_s", wall);
        let progress =
            self.progress.map(|f| (f, newton - self.prev_its.0, linear - self.prev_its.1, self.t_end));
        if let Err(e) =
            crate::diagnostics::record_step(self.csv.as_mut(), self.first.is_none(), &row, progress)
        {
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
    c.push("wall_s".into());
    c
}
