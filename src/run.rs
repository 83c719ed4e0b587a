//! One run of a case: set-up, time integration, output, summary.
use crate::case::{self, Case};
use crate::diagnostics::{json_number, Partial, Reduce, Row};
use crate::error::Error;
use crate::fem::ElementKind;
use crate::fields::comp;
use crate::mesh::{Discretization, Mesh};
use crate::output::{write_atomically, FieldWriter, OutField};
use crate::petsc::ts::{CallbackError, Implicit, StepSettings, Stepper, TsRef};
use crate::petsc::{self, ffi, MatRef, VecRef, Vector};
use crate::problem::Assembler;
use crate::scene::{Physics, Scene};
use crate::solid::grad_xi;
use mpi::topology::{Communicator, SimpleCommunicator};
use std::path::{Path, PathBuf};
use std::time::Instant;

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

/// Loads the case (with `--set` overrides and `--out`), validated.
pub fn load_case(opts: &RunOptions) -> Result<Case, Error> {
    let mut c = case::load(&opts.case_path, &opts.sets)?;
    if let Some(out) = &opts.out {
        c.output.dir = out.clone();
    }
    Ok(c)
}

/// True on every rank iff `ok` on every rank (so that all ranks fail together, never hang).
pub(crate) fn all_ok(world: &SimpleCommunicator, ok: bool) -> bool {
    crate::comm::all(world, ok)
}

/// Runs a case to its end. Call after [`petsc::Runtime::init`], with the case-file PETSc
/// options not yet applied.
pub fn run(world: &SimpleCommunicator, case: &Case, progress: bool) -> Result<RunReport, Error> {
    if case.solver.method == case::Method::Lagrangian {
        return crate::lagrangian::run(world, case, progress);
    }
    let t0 = Instant::now();
    let rank = world.rank();
    for (k, v) in &case.petsc.0 {
        petsc::options_set_default(k, v)?;
    }
    let kind = match case.mesh.element {
        case::Element::Quad => ElementKind::Quad4,
        case::Element::Tri => ElementKind::Tri3,
    };
    let cells = [case.mesh.cells[0] as usize, case.mesh.cells[1] as usize];
    let mesh = Mesh::boxed(kind, cells, case.domain.lower, case.domain.upper, case.mesh.refine)?;
    let have_cells = mesh.local_cells() > 0;
    if !all_ok(world, have_cells) {
        let total = mesh.global_cells();
        return Err(Error::Input(format!(
            "mesh.cells: {:?} with refine {} gives {total} cells, fewer than some of the {} ranks can own; use fewer ranks or more cells",
            case.mesh.cells, case.mesh.refine, world.size()
        )));
    }
    let scene = Scene::from_case(case);
    let disc = Discretization::new(&mesh, scene.layout.clone())?;
    let Scene { physics, terms, boundary, effects, epsilon, .. } = scene;
    let asm = Assembler::new(mesh, disc, terms, boundary).map_err(Error::Run)?;
    // Initial state: φ₀ from the bodies' signed distance (formulation §3), v = v_p (or 0), ξ = x,
    // ρ the mixture density of the undeformed state.
    let w = case.interface_width();
    let mms = crate::mms::Manufactured::from_case(case);
    let dm = asm.dm().share()?;
    let mut u = dm.create_global_vector()?;
    u.set_name("solution")?;
    {
        let local = dm.get_local_vector()?;
        {
            let mut l = local.as_ref();
            let mut a = l.write()?;
            for (v, x) in asm.mesh.coords.iter().enumerate() {
                let o = asm.disc.vertex_offset[v];
                let vp = match &physics {
                    Physics::Transport { velocity } => velocity.at(*x),
                    Physics::Solid { .. } => [0.0, 0.0],
                };
                let phi = case.initial_phase(*x);
                a[o + comp::PHI] = phi;
                if let Physics::Solid { solid, background_density, density_field: true, .. } = &physics {
                    let h = solid.heaviside.value(phi);
                    a[o + comp::RHO] = h * solid.density + (1.0 - h) * background_density;
                }
                a[o + comp::V] = vp[0];
                a[o + comp::V + 1] = vp[1];
                a[o + comp::XI] = x[0];
                a[o + comp::XI + 1] = x[1];
                // a manufactured solution starts from its exact fields (crate::mms)
                if let Some(m) = &mms {
                    let nc = asm.disc.per_node();
                    a[o..o + nc].copy_from_slice(&m.exact(*x, 0.0).u[..nc]);
                }
            }
        }
        dm.local_to_global_insert(local.as_ref(), u.vec_ref())?;
    }

    let dofs = u.global_size()?;
    let cells_total = asm.mesh.global_cells();
    let base_summary = serde_json::json!({
        "case": case.to_json(),
        "ranks": world.size(),
        "cells": cells_total,
        "dofs": dofs,
        "element": format!("{kind:?}"),
        "interface_width": w,
        "active_effects": effects,
        "epsilon": epsilon.map(|(e, how)| serde_json::json!({"value": e, "chosen": how})),
        "version": env!("CARGO_PKG_VERSION"),
        "git": env!("RMT_GIT_VERSION"),
    });
    let jac = dm.create_matrix()?;
    let settings = StepSettings {
        t_end: case.time.t_end,
        dt: case.time.dt,
        adaptive: case.time.adaptive,
        dt_min: case.time.dt_min,
        dt_max: case.time.dt_max,
        rtol: case.time.rtol,
        atol: case.time.atol,
        max_steps: case.time.max_steps.min(i32::MAX as u64) as i32,
    };
    let scratch = u.duplicate()?;
    let points: Vec<(String, [f64; 2])> = case.points.iter().map(|p| (p.name.clone(), p.at)).collect();
    let driver = Driver {
        asm,
        physics,
        last_points: points.iter().map(|p| p.1).collect(),
        points,
        mass0: None,
        work: 0.0,
        prev_power: None,
        writer: None,
        csv: None,
        world: world.duplicate(),
        progress: progress && rank == 0,
        t_end: case.time.t_end,
        interval: case.output.interval,
        next_output: 0,
        prev_t: 0.0,
        prev_its: (0, 0),
        started: Instant::now(),
        output_s: 0.0,
        first: None,
        last: None,
        scratch,
        failure: None,
    };
    let stepper = Stepper::new(&dm, &jac, driver, &settings).map_err(|e| option_error(case, e))?;
    // Every solver object has read its options now: one that nothing read is a typo or belongs
    // to a solver this run does not use. Refused before anything is written.
    let unused = unused_options(case)?;
    if !unused.is_empty() {
        return Err(Error::Input(unused.join("; ")));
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
    let writer = if case.output.fields {
        let fields = vec![
            OutField { name: "phi", components: 1 },
            OutField { name: "v", components: 2 },
            OutField { name: "xi", components: 2 },
            OutField { name: "u", components: 2 },
            OutField { name: "H", components: 1 },
        ];
        let d = stepper.problem();
        let cell_fields = match d.physics {
            Physics::Transport { .. } => vec![],
            Physics::Solid { .. } => {
                vec![OutField { name: "J", components: 1 }, OutField { name: "von_mises", components: 1 }]
            }
        };
        Some(FieldWriter::create(&d.asm.mesh, fields, cell_fields, &out_dir)?)
    } else {
        None
    };
    let csv = if rank == 0 {
        Some(
            std::fs::File::create(out_dir.join("diagnostics.csv"))
                .map_err(|e| Error::Io(format!("diagnostics.csv: {e}")))?,
        )
    } else {
        None
    };
    {
        let mut d = stepper.problem_mut();
        d.writer = writer;
        d.csv = csv;
    }
    if rank == 0 {
        let mut s = base_summary.clone();
        s["complete"] = false.into();
        s["reason"] = "running".into();
        write_json(&out_dir.join("summary.json"), &s)?;
        println!(
            "rmt-petsc {}: case {:?}, {} ranks, {} cells ({kind:?}), {} dofs\n  effects: {}",
            env!("CARGO_PKG_VERSION"),
            case.name,
            world.size(),
            cells_total,
            dofs,
            effects.join("; ")
        );
    }

    let setup_s = t0.elapsed().as_secs_f64();
    let solve_start = Instant::now();
    let solved = stepper.solve(&mut u);
    let solve_s = solve_start.elapsed().as_secs_f64();
    let outcome = stepper.outcome()?;
    let (newton, linear) = stepper.ts().iteration_counts()?;
    let d = stepper.problem();
    let (complete, reason) = match &solved {
        Ok(o) if o.converged && (o.time - case.time.t_end).abs() <= 1e-9 * case.time.t_end => {
            (true, o.reason.clone())
        }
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
            let k = d.next_output;
            d.write_fields(k, outcome.time, u.vec_ref())?;
        }
    }
    let d = stepper.problem();
    if let Some(w) = &d.writer {
        if rank == 0 {
            w.write_xdmf().map_err(|e| Error::Io(format!("fields.xmf: {e}")))?;
        }
    }
    // Manufactured solution: error norms of every field at the final time (crate::mms).
    let mms_errors = match &mms {
        Some(m) => {
            let local = dm.get_local_vector()?;
            d.asm.to_local(u.vec_ref(), local.as_ref(), outcome.time, false)?;
            let lr = local.as_ref();
            let a = lr.read()?;
            let errs = crate::mms::errors(world, &d.asm, &a, outcome.time, m);
            if rank == 0 {
                println!(
                    "  manufactured solution `{}` at t = {:.6e}: errors (4x4 Gauss)",
                    m.name(),
                    outcome.time
                );
                for e in &errs {
                    println!(
                        "    {:4}  L2 {:.6e}  H1 {:.6e}  (|u*|_L2 {:.3e}, |grad u*|_L2 {:.3e})",
                        e.name, e.l2, e.h1, e.exact_l2, e.exact_h1
                    );
                }
            }
            Some(crate::mms::errors_json(m, outcome.time, &errs))
        }
        None => None,
    };
    let mut summary = base_summary;
    if let Some(e) = mms_errors {
        summary["mms"] = e;
    }
    summary["complete"] = complete.into();
    summary["reason"] = reason.clone().into();
    summary["steps"] = outcome.steps.into();
    summary["rejected_steps"] = outcome.rejected.into();
    summary["snes_failures"] = outcome.snes_failures.into();
    summary["newton_iterations"] = newton.into();
    summary["linear_iterations"] = linear.into();
    summary["t_final"] = json_number(outcome.time);
    if !complete {
        summary["last_good_state"] = serde_json::json!({
            "t": json_number(outcome.time),
            "written_to_fields": d.writer.as_ref().is_some_and(|w| frame_at(w, outcome.time)),
            "diagnostics_step": d.last.as_ref().and_then(|r| r.get("step")).map(json_number),
        });
    }
    summary["output_times"] =
        d.writer.as_ref().map(|w| w.times().iter().map(|t| json_number(*t)).collect::<Vec<_>>()).into();
    summary["initial"] = d.first.as_ref().map(Row::to_json).into();
    summary["final"] = d.last.as_ref().map(Row::to_json).into();
    summary["timings"] = serde_json::json!({
        "setup_s": setup_s,
        "solve_s": solve_s,
        "output_s": d.output_s,
        "total_s": t0.elapsed().as_secs_f64(),
    });
    if rank == 0 {
        write_json(&out_dir.join("summary.json"), &summary)?;
    }
    drop(d);
    Ok(RunReport { complete, reason, out_dir, summary })
}

/// A PETSc error while the solver objects are created from their options is bad input (nothing
/// else happens there): a value of the wrong type or out of range, an unknown solver type, a
/// solver package that cannot do what was asked. Names the case-file entry when it is one.
fn option_error(case: &Case, e: petsc::PetscError) -> Error {
    let msg = e.message.trim().trim_end_matches('.').to_string();
    let culprit = case.petsc.0.iter().find(|(_, v)| !v.is_empty() && msg.contains(v.as_str()));
    let source = match culprit {
        Some((k, v)) => format!("petsc.{} = {v} in the case file", k.trim_start_matches('-')),
        None => "the PETSc options (case file `petsc:` section or command line)".to_string(),
    };
    Error::Input(format!(
        "{source}: PETSc refused it: {msg}; see rmt-petsc CASE -help for each option's allowed values"
    ))
}

/// PETSc options that no solver object read, as messages naming the option, where it came from
/// and what to do. Options PETSc reads only later in a run (at the factorization, at the end,
/// at PetscFinalize) are not judged here.
fn unused_options(case: &Case) -> Result<Vec<String>, Error> {
    // Families read after set-up: solver packages' options at MatGetFactor, sub-solvers at
    // PCSetUp, Jacobian tests and colorings at the first Jacobian, viewers at the end of a
    // solve, and PETSc's own at PetscFinalize.
    const LATE_PREFIXES: [&str; 16] = [
        "mat_mumps_",
        "mat_superlu",
        "mat_umfpack_",
        "mat_cholmod_",
        "mat_klu_",
        "mat_strumpack_",
        "sub_",
        "fieldsplit_",
        "mg_levels_",
        "mg_coarse_",
        "redundant_",
        "options_",
        "snes_test_",
        "mat_fd_",
        "mat_coloring_",
        "ksp_compute_",
    ];
    const LATE_NAMES: [&str; 6] =
        ["malloc_dump", "malloc_view", "objects_dump", "log_view", "memory_view", "help"];
    let from_case: Vec<String> =
        case.petsc.0.iter().map(|(k, _)| k.trim_start_matches('-').to_string()).collect();
    let mut msgs = Vec::new();
    for (name, value) in petsc::options_unused()? {
        let late = LATE_PREFIXES.iter().any(|p| name.starts_with(p))
            || LATE_NAMES.contains(&name.as_str())
            || name.ends_with("_view")
            || name.contains("_view_");
        if late {
            continue;
        }
        let source = if from_case.contains(&name) {
            format!("petsc.{name} in the case file")
        } else {
            format!("-{name} on the command line")
        };
        let shown = value.map(|v| format!(" {v}")).unwrap_or_default();
        msgs.push(format!(
            "{source} (-{name}{shown}): no solver object of this run reads this PETSc option; check its spelling (rmt-petsc CASE -help lists the options each object reads) or remove it"
        ));
    }
    Ok(msgs)
}

/// `J = 1/det ∇ξ` statistics over the solid (`H > ½`); a folded map there is flagged.
fn j_stats(h: f64, det: f64, jmin: &mut f64, jmax: &mut f64, jdev: &mut f64, bad: &mut f64) {
    if h <= 0.5 {
        return;
    }
    if det > 0.0 {
        let j = 1.0 / det;
        *jmin = jmin.min(j);
        *jmax = jmax.max(j);
        *jdev = jdev.max((j - 1.0).abs());
    } else {
        *bad = 1.0;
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
    Ok(())
}

pub(crate) fn write_json(path: &Path, v: &serde_json::Value) -> Result<(), Error> {
    let text = serde_json::to_string_pretty(v).map_err(|e| Error::Io(e.to_string()))?;
    write_atomically(path, text.as_bytes()).map_err(|e| Error::Io(format!("{}: {e}", path.display())))
}

/// The TS callbacks: residual, Jacobian, and per-step diagnostics and output.
struct Driver {
    asm: Assembler,
    physics: Physics,
    /// Material points: name and reference position; their last located positions.
    points: Vec<(String, [f64; 2])>,
    last_points: Vec<[f64; 2]>,
    mass0: Option<f64>,
    /// Work done by gravity and drives so far (trapezoidal in time).
    work: f64,
    prev_power: Option<f64>,
    writer: Option<FieldWriter>,
    csv: Option<std::fs::File>,
    world: SimpleCommunicator,
    progress: bool,
    t_end: f64,
    interval: f64,
    next_output: usize,
    prev_t: f64,
    prev_its: (i32, i32),
    started: Instant,
    output_s: f64,
    first: Option<Row>,
    last: Option<Row>,
    scratch: Vector,
    failure: Option<String>,
}

impl Driver {
    fn failure_detail(&self) -> String {
        match (&self.asm.last_domain_error, &self.failure) {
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

    /// Diagnostics of the state `u` (global vector) at time `t` (formulation §8), local parts.
    /// `a` is the local (ghosted) state with its boundary values.
    fn diagnostics(&mut self, t: f64, a: &[f64]) -> Partial {
        let (mut pmin, mut pmax) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut finite = true;
        let mut xi_err = 0.0f64;
        for (v, x) in self.asm.mesh.coords.iter().enumerate() {
            let o = self.asm.disc.vertex_offset[v];
            let phi = a[o + comp::PHI];
            finite &= a[o..o + self.asm.disc.per_node()].iter().all(|z| z.is_finite());
            pmin = pmin.min(phi);
            pmax = pmax.max(phi);
            if let Physics::Transport { velocity } = &self.physics {
                let ex = velocity.exact_xi(*x, t);
                xi_err = xi_err.max((a[o + comp::XI] - ex[0]).abs().max((a[o + comp::XI + 1] - ex[1]).abs()));
            }
        }
        let mut p = Partial::new();
        p.add("phi_min", pmin, Reduce::Min);
        p.add("phi_max", pmax, Reduce::Max);
        let mut vol = 0.0;
        match &self.physics {
            Physics::Transport { .. } => {
                self.asm.for_each_point(a, |_x, uq, _g, jxw| vol += uq[comp::PHI] * jxw);
                p.add("phase_volume", vol, Reduce::Sum);
                p.add("xi_error_max", xi_err, Reduce::Max);
            }
            Physics::Solid {
                solid,
                background_density,
                reduced_volumetric,
                gravity,
                contact,
                drives,
                density_field,
            } => {
                let (mut mass, mut ke, mut ee, mut power, mut ce) = (0.0, 0.0, 0.0, 0.0, 0.0);
                let (mut jmin, mut jmax, mut jdev) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
                let mut bad = 0.0f64;
                let (s, rho_b, g, drives, field) =
                    (*solid, *background_density, *gravity, drives.clone(), *density_field);
                let contact = contact.clone();
                // The volumetric energy and J are measured with the rule the volumetric stress is
                // integrated with: at 2×2 points they would see the modes SRI leaves free.
                // (the solver's choice, not "some term is one-point": the background's bulk
                // viscosity is one too)
                let sri = *reduced_volumetric;
                self.asm.for_each_point(a, |x, uq, gq, jxw| {
                    let phi = uq[comp::PHI];
                    let h = s.heaviside.value(phi);
                    let pt = crate::fem::Point { t, x, h: 0.0, u: uq, u_t: uq, grad: gq };
                    let gx = grad_xi(&pt);
                    let det = gx.determinant();
                    vol += phi * jxw;
                    let m = h * s.density * det;
                    mass += m * jxw;
                    let v2 = uq[comp::V].powi(2) + uq[comp::V + 1].powi(2);
                    let rho = if field { uq[comp::RHO] } else { m + (1.0 - h) * rho_b };
                    ke += 0.5 * rho * v2 * jxw;
                    let hw = s.stress_weight(phi).0;
                    if hw > 0.0 {
                        let w = if sri {
                            s.material.strain_energy_deviatoric(&gx)
                        } else {
                            s.material.strain_energy(&gx)
                        };
                        match w {
                            Ok(w) => ee += hw * w * det * jxw,
                            Err(_) => bad = 1.0,
                        }
                    }
                    if !sri {
                        j_stats(h, det, &mut jmin, &mut jmax, &mut jdev, &mut bad);
                    }
                    if let Some(g) = g {
                        power += m * (g[0] * uq[comp::V] + g[1] * uq[comp::V + 1]) * jxw;
                    }
                    if let Some(c) = &contact {
                        // on the mass the repulsion acts on (solid::WallContact)
                        ce += s.stress_weight(phi).0 * s.density * det * c.potential(x) * jxw;
                    }
                    for d in &drives {
                        let f = d.force(&pt);
                        power += (f[0] * uq[comp::V] + f[1] * uq[comp::V + 1]) * jxw;
                    }
                });
                if sri {
                    self.asm.for_each_point_of(true, a, |x, uq, gq, jxw| {
                        let h = s.heaviside.value(uq[comp::PHI]);
                        let hw = s.stress_weight(uq[comp::PHI]).0;
                        let pt = crate::fem::Point { t, x, h: 0.0, u: uq, u_t: uq, grad: gq };
                        let gx = grad_xi(&pt);
                        let det = gx.determinant();
                        if hw > 0.0 {
                            match s.material.strain_energy_volumetric(&gx) {
                                Ok(w) => ee += hw * w * det * jxw,
                                Err(_) => bad = 1.0,
                            }
                        }
                        j_stats(h, det, &mut jmin, &mut jmax, &mut jdev, &mut bad);
                    });
                }
                p.add("mass", mass, Reduce::Sum);
                p.add("phase_volume", vol, Reduce::Sum);
                p.add("J_min", jmin, Reduce::Min);
                p.add("J_max", jmax, Reduce::Max);
                p.add("J_dev_max", jdev, Reduce::Max);
                p.add("kinetic_energy", ke, Reduce::Sum);
                p.add("elastic_energy", ee, Reduce::Sum);
                if contact.is_some() {
                    p.add("contact_energy", ce, Reduce::Sum);
                }
                p.add("external_power", power, Reduce::Sum);
                p.add("folded", bad, Reduce::Max);
            }
        }
        p.add("nonfinite", if finite { 0.0 } else { 1.0 }, Reduce::Max);
        p
    }

    fn write_fields(&mut self, step: usize, t: f64, u: VecRef) -> petsc::Result<()> {
        let Some(w) = self.writer.as_mut() else { return Ok(()) };
        let dm = self.asm.mesh.dm.share()?;
        let local = dm.get_local_vector()?;
        self.asm.to_local(u, local.as_ref(), t, false)?;
        let lr = local.as_ref();
        let a = lr.read()?;
        let (asm, o_phi, o_v, o_xi, o_u, o_h) = (
            &self.asm,
            w.vertex_offset(0),
            w.vertex_offset(1),
            w.vertex_offset(2),
            w.vertex_offset(3),
            w.vertex_offset(4),
        );
        let (o_j, o_vm) = (w.cell_offset(0), w.cell_offset(1));
        let solid = match &self.physics {
            Physics::Solid { solid, .. } => Some(*solid),
            Physics::Transport { .. } => None,
        };
        let hv = solid.map(|s| s.heaviside).unwrap_or_default();
        let nn = asm.mesh.kind.nodes();
        let center = match asm.mesh.kind {
            crate::fem::ElementKind::Quad4 => [0.0, 0.0],
            crate::fem::ElementKind::Tri3 => [1.0 / 3.0, 1.0 / 3.0],
        };
        w.write(
            step,
            t,
            |v, out| {
                let o = asm.disc.vertex_offset[v];
                let x = asm.mesh.coords[v];
                out[o_phi] = a[o + comp::PHI];
                out[o_v..o_v + 2].copy_from_slice(&a[o + comp::V..o + comp::V + 2]);
                out[o_xi..o_xi + 2].copy_from_slice(&a[o + comp::XI..o + comp::XI + 2]);
                out[o_u] = x[0] - a[o + comp::XI];
                out[o_u + 1] = x[1] - a[o + comp::XI + 1];
                out[o_h] = hv.value(a[o + comp::PHI]);
            },
            |c, out| {
                // J and von Mises stress at the cell centre (∇ξ is one value there for Q1/P1);
                // 0 where there is no solid or the map is folded (never NaN in the output).
                let Some(s) = solid else { return };
                let mut xe = [[0.0; 2]; 4];
                asm.mesh.cell_coords(c, &mut xe[..nn]);
                let Some(geo) = crate::fem::Geometry::new(
                    asm.mesh.kind,
                    &crate::fem::Quadrature { points: vec![center], weights: vec![1.0] },
                    &xe[..nn],
                ) else {
                    return;
                };
                let (mut gx, mut phi) = (nalgebra::Matrix2::zeros(), 0.0);
                for (k, &vtx) in asm.mesh.cell(c).iter().enumerate() {
                    let o = asm.disc.vertex_offset[vtx];
                    phi += geo.n[0][k] * a[o + comp::PHI];
                    for i in 0..2 {
                        for d in 0..2 {
                            gx[(i, d)] += a[o + comp::XI + i] * geo.dn[0][k][d];
                        }
                    }
                }
                let det = gx.determinant();
                out[o_j] = if det > 0.0 { 1.0 / det } else { 0.0 };
                out[o_vm] =
                    if s.stress_weight(phi).0 > 0.0 { s.material.von_mises(&gx).unwrap_or(0.0) } else { 0.0 };
            },
        )?;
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
        self.asm.residual(t, u, u_t, f)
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
        self.asm.jacobian(t, u, u_t, shift, a, p)
    }

    fn below_dt_min(&mut self, t: f64, dt: f64, dt_min: f64) {
        let why = match &self.asm.last_domain_error {
            Some(e) => format!("the last attempt left the model's domain: {e}"),
            None => "Newton did not converge (see -snes_converged_reason)".to_string(),
        };
        self.failure = Some(format!(
            "the step from t = {t:.6e} (step {}) was cut to dt = {dt:.3e}, below time.dt_min = {dt_min:.3e}; {why}",
            self.last.as_ref().and_then(|r| r.get("step")).map(|s| s as i64 + 1).unwrap_or(0)
        ));
    }

    fn monitor(&mut self, ts: TsRef, step: i32, t: f64, u: VecRef) -> Result<(), CallbackError> {
        // TSSolve monitors the last state again after a failed step: one row per accepted step
        if self.last.as_ref().and_then(|r| r.get("step")) == Some(step as f64) {
            return Ok(());
        }
        // a domain error of a retried, then accepted step is not this run's failure
        self.asm.last_domain_error = None;
        let (newton, linear) = ts.iteration_counts()?;
        let dt = t - self.prev_t;
        let out_start = Instant::now();
        // Field outputs at the requested times inside the step just taken (dense output).
        while let Some(t_out) = self.output_time(self.next_output) {
            if t_out > t * (1.0 + 1e-12) + 1e-300 {
                break;
            }
            let k = self.next_output;
            if (t_out - t).abs() <= 1e-12 * self.t_end.max(t) {
                self.write_fields(k, t_out, u)?;
            } else {
                ts.interpolate(t_out, &mut self.scratch)?;
                let scratch = self.scratch.share()?;
                self.write_fields(k, t_out, scratch.vec_ref())?;
            }
            self.next_output += 1;
        }
        self.output_s += out_start.elapsed().as_secs_f64();
        // one scatter of the state serves the diagnostics and the material points
        let dm = self.asm.dm().share()?;
        let local = dm.get_local_vector()?;
        self.asm.to_local(u, local.as_ref(), t, false)?;
        let lr = local.as_ref();
        let a = lr.read()?;
        let partial = self.diagnostics(t, &a);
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
        if !self.points.is_empty() {
            let targets: Vec<[f64; 2]> = self.points.iter().map(|p| p.1).collect();
            let found = crate::points::locate(&self.world, &self.asm.mesh, &self.asm.disc, &a, &targets);
            for (i, x) in found.iter().enumerate() {
                // a point that left the solid keeps its last position (never NaN in the output)
                if x[0].is_finite() {
                    self.last_points[i] = *x;
                }
                row.push(format!("{}_x", self.points[i].0), self.last_points[i][0]);
                row.push(format!("{}_y", self.points[i].0), self.last_points[i][1]);
            }
        }
        row.push("wall_s", wall);
        let progress =
            self.progress.then_some(("phi", newton - self.prev_its.0, linear - self.prev_its.1, self.t_end));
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

/// The diagnostics.csv columns a run of `case` writes (the harness's own list; a
/// study warns when a run's header differs, and tests/study.rs fails on that warning).
pub fn diagnostics_columns(case: &Case) -> Vec<String> {
    let mut c: Vec<String> = ["step", "t", "dt", "snes_its", "ksp_its", "phi_min", "phi_max"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    if case.is_mechanics() {
        for s in ["mass", "phase_volume", "J_min", "J_max", "J_dev_max", "kinetic_energy", "elastic_energy"] {
            c.push(s.into());
        }
        if case.contact.is_some() {
            c.push("contact_energy".into());
        }
        for s in ["external_power", "folded", "nonfinite", "mass_drift", "external_work", "total_energy"] {
            c.push(s.into());
        }
        for p in &case.points {
            c.push(format!("{}_x", p.name));
            c.push(format!("{}_y", p.name));
        }
    } else {
        for s in ["phase_volume", "xi_error_max", "nonfinite"] {
            c.push(s.into());
        }
    }
    c.push("wall_s".into());
    c
}
