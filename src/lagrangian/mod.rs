//! Total-Lagrangian reference solver (`solver.method: lagrangian`): the same solid, drives,
//! gravity and time integrator as the Eulerian method, on a mesh of the body in its reference
//! configuration, for comparisons with the Eulerian material points.
//!
//! Unknowns at the nodes of the reference mesh: displacement `u` and velocity `v`, as a
//! first-order system (see [`terms`]): `ρ₀ v_t − Div P(F) − ρ₀ b − f_drive = 0`, `u_t − v = 0`,
//! `F = I + ∇_X u`. The stress is the neo-Hookean solid of formulation §2 as a first
//! Piola–Kirchhoff stress `P = J σ_s F⁻ᵀ` with an exact tangent; under `solver.volumetric:
//! reduced` (the default) its volumetric part `κ (J − 1) cof F` is integrated at one point per
//! cell, as the Eulerian `κ (J − 1)` (§4.5). Drives are the Eulerian penalty of §4.6 with
//! `H = 1` and `ξ = X` (same smoothing width, release ramp and `β = ρ_s/τ`); gravity is `ρ₀ b`.
//! TS BDF2 with the case's adaptive-step tolerances, through the same [`Stepper`].
//!
//! The body is the case's single `bodies:` entry meshed with cells of the Eulerian cell size
//! ([`body::mesh_body`]): a rectangle is clipped to the box and clamped (`u = v = 0`) where it
//! reaches a wall, as the Eulerian walls (`v = 0`) hold a body that extends past them; a disc
//! inside the box is a free body. Out of scope: contact with the walls (a free body under
//! gravity, the bouncing ball, is rejected), several bodies, and the background medium (no
//! `ρ_b`, `μ_b`: the Eulerian run's background is the one modelling difference left).
//!
//! Output as the Eulerian run: `diagnostics.csv` with the same column names (without the
//! phase-field columns; `<point>_x`, `<point>_y` are the current positions `X + u(X)` of the
//! case's points), `summary.json` (complete flag, reason, first and final rows), and
//! `fields.h5`/`fields.xmf` on the reference mesh (`u`, `v`, cell `J`; warp by `u` in ParaView).
pub mod body;
pub mod terms;

use crate::case::{self, Case};
use crate::diagnostics::{json_number, Partial, Reduce, Row};
use crate::error::Error;
use crate::fem::ElementKind;
use crate::mesh::{Discretization, FieldLayout};
use crate::output::{FieldWriter, OutField};
use crate::petsc::ts::{CallbackError, Implicit, StepSettings, Stepper, TsRef};
use crate::petsc::{self, ffi, MatRef, VecRef, Vector};
use crate::physics::neohookean::{deformation, NeoHookean};
use crate::problem::{Assembler, Boundary, Term};
use crate::run::{all_ok, prepare_dir, write_json, RunReport};
use body::Probe;
use mpi::collective::{CommunicatorCollectives, SystemOperation};
use mpi::topology::{Communicator, SimpleCommunicator};
use nalgebra::Matrix2;
use std::time::Instant;
use terms::{Gravity, Inertia, Kinematic, LagrangianDrive, Part, PiolaStress, U, V};

/// Clamped nodes: `u = 0`, `v = 0` (the Eulerian walls' `v = 0` on the material there).
struct Clamped;

impl Boundary for Clamped {
    fn value(&self, _x: [f64; 2], _t: f64, _c: usize) -> f64 {
        0.0
    }
    fn rate(&self, _x: [f64; 2], _t: f64, _c: usize) -> f64 {
        0.0
    }
}

/// The physical constants the diagnostics need.
#[derive(Clone)]
struct Model {
    material: NeoHookean,
    density: f64,
    gravity: Option<[f64; 2]>,
    drives: Vec<LagrangianDrive>,
    reduced: bool,
}

/// Runs a solid-mechanics case with the total-Lagrangian solver (`solver.method: lagrangian`).
/// Call as [`crate::run::run`] (which dispatches here).
pub fn run(world: &SimpleCommunicator, case: &Case, progress: bool) -> Result<RunReport, Error> {
    let t0 = Instant::now();
    let rank = world.rank();
    let Some(material) = case.material.as_ref() else {
        return Err(Error::Input(
            "solver.method: `lagrangian` solves the solid-mechanics problem, but this is a transport case (it has `velocity:`); use `eulerian`".into(),
        ));
    };
    if case.contact.is_some() {
        return Err(Error::Input(
            "contact: not modelled by solver.method: lagrangian (its mesh is the body, which it does not bring near a wall, so a bouncing ball is not supported); remove `contact` or use the eulerian method".into(),
        ));
    }
    for (k, v) in &case.petsc.0 {
        petsc::options_set_default(k, v)?;
    }
    let kind = match case.mesh.element {
        case::Element::Quad => ElementKind::Quad4,
        case::Element::Tri => ElementKind::Tri3,
    };
    let (mesh, info) = body::mesh_body(case, kind)?;
    if !all_ok(world, mesh.local_cells() > 0) {
        return Err(Error::Input(format!(
            "mesh.cells: the Lagrangian mesh of bodies[0] has {} cells, fewer than some of the {} ranks can own; use fewer ranks or more cells",
            mesh.global_cells(),
            world.size()
        )));
    }
    // a vertex shared by ranks counts once per rank: only whether any is clamped matters here
    let local_clamped = mesh.on_boundary.iter().filter(|b| **b).count() as u64;
    let mut clamped = 0u64;
    world.all_reduce_into(&local_clamped, &mut clamped, SystemOperation::sum());
    let falls = case.gravity.is_some_and(|g| g != [0.0, 0.0]);
    if clamped == 0 && falls {
        return Err(Error::Input(
            "solver.method: lagrangian: bodies[0] touches no wall and gravity is on, so it falls until it meets a wall, and contact with the walls is not modelled by the Lagrangian solver (the bouncing-ball scene is not supported); use the eulerian method, or clamp the body by letting it extend past a wall".into(),
        ));
    }
    mesh.dm.set_name("mesh")?;

    // physics: the same constants as the Eulerian scene (src/scene.rs)
    let nm = NeoHookean::new(material.shear, material.bulk);
    let hv = crate::scene::heaviside(case);
    let drives: Vec<LagrangianDrive> =
        crate::scene::drives(case, material.density, hv).into_iter().map(LagrangianDrive).collect();
    let reduced = case.solver.volumetric == case::Volumetric::Reduced;
    let mut terms = vec![Term::Full(Box::new(Kinematic)), Term::Full(Box::new(Inertia(material.density)))];
    let mut effects = vec![
        "total-Lagrangian reference solver".to_string(),
        format!("body: {}", info.description),
        format!(
            "neo-Hookean solid (G = {:e} Pa, kappa = {:e} Pa), first Piola-Kirchhoff stress",
            material.shear, material.bulk
        ),
        "inertia".into(),
    ];
    if reduced {
        terms.push(Term::Full(Box::new(PiolaStress { material: nm, part: Part::Deviatoric })));
        terms.push(Term::Reduced(Box::new(PiolaStress { material: nm, part: Part::Volumetric })));
        effects.push("selective reduced integration of kappa(J-1)".into());
    } else {
        terms.push(Term::Full(Box::new(PiolaStress { material: nm, part: Part::Full })));
    }
    if let Some(g) = case.gravity {
        terms.push(Term::Full(Box::new(Gravity { density: material.density, g })));
        effects.push(format!("gravity ({}, {}) m/s^2", g[0], g[1]));
    }
    for (i, d) in drives.iter().enumerate() {
        terms.push(Term::Full(Box::new(*d)));
        effects.push(format!(
            "drive {i} (v = ({}, {}) m/s{})",
            d.0.velocity[0],
            d.0.velocity[1],
            d.0.release.map(|r| format!(", released at {r} s")).unwrap_or_default()
        ));
    }
    effects.push("no background medium (Eulerian-only: rho_b, mu_b)".into());
    let model = Model { material: nm, density: material.density, gravity: case.gravity, drives, reduced };

    let layout = FieldLayout { names: vec!["u", "v"], components: vec![2, 2], dirichlet: vec![0, 1] };
    let disc = Discretization::new(&mesh, layout)?;
    let points: Vec<(String, [f64; 2])> = case.points.iter().map(|p| (p.name.clone(), p.at)).collect();
    let (probes, holders) = body::locate_all(world, &mesh, &points)?;
    let asm = Assembler::new(mesh, disc, terms, Box::new(Clamped)).map_err(Error::Run)?;
    let dm = asm.dm().share()?;
    // the reference state: u = 0, v = 0
    let mut u = dm.create_global_vector()?;
    u.set_name("solution")?;
    u.set_all(0.0)?;

    let out_dir = case.output.dir.clone();
    let dir = if rank == 0 { prepare_dir(&out_dir) } else { Ok(()) };
    if !all_ok(world, dir.is_ok()) {
        return Err(Error::Input(
            dir.err()
                .unwrap_or_else(|| format!("output.dir: {} cannot be created or written", out_dir.display())),
        ));
    }
    let writer = if case.output.fields {
        let fields = vec![OutField { name: "u", components: 2 }, OutField { name: "v", components: 2 }];
        Some(FieldWriter::create(&asm.mesh, fields, vec![OutField { name: "J", components: 1 }], &out_dir)?)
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
    let dofs = u.global_size()?;
    let cells_total = asm.mesh.global_cells();
    let base_summary = serde_json::json!({
        "case": case.to_json(),
        "method": "lagrangian",
        "body": info.json,
        "ranks": world.size(),
        "cells": cells_total,
        "dofs": dofs,
        "element": format!("{kind:?}"),
        "active_effects": effects,
        "version": env!("CARGO_PKG_VERSION"),
        "git": env!("RMT_GIT_VERSION"),
    });
    if rank == 0 {
        let mut s = base_summary.clone();
        s["complete"] = false.into();
        s["reason"] = "running".into();
        write_json(&out_dir.join("summary.json"), &s)?;
        println!(
            "rmt-petsc {} (lagrangian): case {:?}, {} ranks, {} cells ({kind:?}), {} dofs\n  effects: {}",
            env!("CARGO_PKG_VERSION"),
            case.name,
            world.size(),
            cells_total,
            dofs,
            effects.join("; ")
        );
    }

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
    let driver = Driver {
        asm,
        model,
        points,
        probes,
        holders,
        work: 0.0,
        prev_power: None,
        mass0: None,
        writer,
        csv,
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
        scratch: u.duplicate()?,
        failure: None,
    };
    let setup_s = t0.elapsed().as_secs_f64();
    let stepper = Stepper::new(&dm, &jac, driver, &settings)?;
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
    if let Some(w) = &d.writer {
        if rank == 0 {
            w.write_xdmf().map_err(|e| Error::Io(format!("fields.xmf: {e}")))?;
        }
    }
    let mut summary = base_summary;
    summary["complete"] = complete.into();
    summary["reason"] = reason.clone().into();
    summary["steps"] = outcome.steps.into();
    summary["rejected_steps"] = outcome.rejected.into();
    summary["snes_failures"] = outcome.snes_failures.into();
    summary["newton_iterations"] = newton.into();
    summary["linear_iterations"] = linear.into();
    summary["t_final"] = json_number(outcome.time);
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

/// The TS callbacks of the Lagrangian problem: residual, Jacobian, diagnostics and output.
struct Driver {
    asm: Assembler,
    model: Model,
    points: Vec<(String, [f64; 2])>,
    /// This rank's cell of each point (if it holds it) and how many ranks hold it.
    probes: Vec<Option<Probe>>,
    holders: Vec<f64>,
    work: f64,
    prev_power: Option<f64>,
    mass0: Option<f64>,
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

/// `∇ξ = F⁻¹` for the energy kernels (which take the Eulerian argument), and `J`.
fn inverse(f: &Matrix2<f64>) -> Option<(Matrix2<f64>, f64)> {
    deformation(f).ok().map(|(j, finv_t)| (finv_t.transpose(), j))
}

impl Driver {
    fn failure_detail(&self) -> String {
        match (&self.asm.last_domain_error, &self.failure) {
            (_, Some(f)) => format!("; {f}"),
            (Some(e), None) => format!("; last domain error: {e}"),
            _ => String::new(),
        }
    }

    /// Output times: multiples of the interval before `t_end`, then `t_end` (as the Eulerian run).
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

    /// Local parts of the diagnostics (formulation §8 in the reference frame): mass `∫ ρ₀`,
    /// kinetic energy `½∫ ρ₀ |v|²`, elastic energy `∫ W_s(F)` (volumetric part and `J` at the
    /// one-point rule under SRI, as the Eulerian run), power of gravity and drives.
    fn diagnostics(&mut self, t: f64, a: &[f64]) -> Partial {
        let finite = a.iter().all(|z| z.is_finite());
        let m = self.model.clone();
        let (mut mass, mut ke, mut ee, mut power, mut bad) = (0.0, 0.0, 0.0, 0.0, 0.0f64);
        let (mut jmin, mut jmax, mut jdev) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        let mut jstat = |j: f64| {
            jmin = jmin.min(j);
            jmax = jmax.max(j);
            jdev = jdev.max((j - 1.0).abs());
        };
        let grad_f =
            |gq: &[[f64; 2]]| Matrix2::new(1.0 + gq[U][0], gq[U][1], gq[U + 1][0], 1.0 + gq[U + 1][1]);
        let mut jfull = Vec::new();
        self.asm.for_each_point(a, |x, uq, gq, jxw| {
            let v = [uq[V], uq[V + 1]];
            mass += m.density * jxw;
            ke += 0.5 * m.density * (v[0] * v[0] + v[1] * v[1]) * jxw;
            match inverse(&grad_f(gq)) {
                Some((g, j)) => {
                    let w = if m.reduced {
                        m.material.strain_energy_deviatoric(&g)
                    } else {
                        m.material.strain_energy(&g)
                    };
                    ee += w.unwrap_or(0.0) * jxw;
                    if !m.reduced {
                        jfull.push(j);
                    }
                }
                None => bad = 1.0,
            }
            if let Some(g) = m.gravity {
                power += m.density * (g[0] * v[0] + g[1] * v[1]) * jxw;
            }
            for d in &m.drives {
                let f = d.force(x, t, v);
                power += (f[0] * v[0] + f[1] * v[1]) * jxw;
            }
        });
        if m.reduced {
            self.asm.for_each_point_of(true, a, |_x, _uq, gq, jxw| match inverse(&grad_f(gq)) {
                Some((g, j)) => {
                    ee += m.material.strain_energy_volumetric(&g).unwrap_or(0.0) * jxw;
                    jfull.push(j);
                }
                None => bad = 1.0,
            });
        }
        jfull.into_iter().for_each(&mut jstat);
        let mut p = Partial::new();
        p.add("mass", mass, Reduce::Sum);
        p.add("J_min", jmin, Reduce::Min);
        p.add("J_max", jmax, Reduce::Max);
        p.add("J_dev_max", jdev, Reduce::Max);
        p.add("kinetic_energy", ke, Reduce::Sum);
        p.add("elastic_energy", ee, Reduce::Sum);
        p.add("external_power", power, Reduce::Sum);
        p.add("folded", bad, Reduce::Max);
        p.add("nonfinite", if finite { 0.0 } else { 1.0 }, Reduce::Max);
        p
    }

    /// Current positions `x = X + u(X)` of the material points (averaged over the ranks that
    /// hold a point, which agree: u is continuous).
    fn point_positions(&self, a: &[f64]) -> Vec<[f64; 2]> {
        let mesh = &self.asm.mesh;
        let (kind, nn) = (mesh.kind, mesh.kind.nodes());
        let (mut n, mut dn) = ([0.0; 4], [[0.0; 2]; 4]);
        let mut mine = vec![0.0; 2 * self.points.len()];
        for (i, probe) in self.probes.iter().enumerate() {
            let Some(pr) = probe else { continue };
            kind.shape(pr.r, &mut n, &mut dn);
            for (k, &vtx) in mesh.cell(pr.cell).iter().enumerate().take(nn) {
                let o = self.asm.disc.vertex_offset[vtx];
                mine[2 * i] += n[k] * a[o + U];
                mine[2 * i + 1] += n[k] * a[o + U + 1];
            }
        }
        let mut sum = vec![0.0; mine.len()];
        if !mine.is_empty() {
            self.world.all_reduce_into(&mine[..], &mut sum[..], SystemOperation::sum());
        }
        self.points
            .iter()
            .enumerate()
            .map(|(i, p)| [p.1[0] + sum[2 * i] / self.holders[i], p.1[1] + sum[2 * i + 1] / self.holders[i]])
            .collect()
    }

    fn write_fields(&mut self, step: usize, t: f64, u: VecRef) -> petsc::Result<()> {
        let Some(w) = self.writer.as_mut() else { return Ok(()) };
        let dm = self.asm.mesh.dm.share()?;
        let local = dm.get_local_vector()?;
        self.asm.to_local(u, local.as_ref(), t, false)?;
        let lr = local.as_ref();
        let a = lr.read()?;
        let asm = &self.asm;
        let (o_u, o_v, o_j) = (w.vertex_offset(0), w.vertex_offset(1), w.cell_offset(0));
        let (kind, nn) = (asm.mesh.kind, asm.mesh.kind.nodes());
        let center = match kind {
            ElementKind::Quad4 => [0.0, 0.0],
            ElementKind::Tri3 => [1.0 / 3.0, 1.0 / 3.0],
        };
        w.write(
            step,
            t,
            |v, out| {
                let o = asm.disc.vertex_offset[v];
                out[o_u..o_u + 2].copy_from_slice(&a[o + U..o + U + 2]);
                out[o_v..o_v + 2].copy_from_slice(&a[o + V..o + V + 2]);
            },
            |c, out| {
                // J = det F at the cell centre; 0 where inverted (never NaN in the output)
                let mut xe = [[0.0; 2]; 4];
                asm.mesh.cell_coords(c, &mut xe[..nn]);
                let Some(geo) = crate::fem::Geometry::new(
                    kind,
                    &crate::fem::Quadrature { points: vec![center], weights: vec![1.0] },
                    &xe[..nn],
                ) else {
                    return;
                };
                let mut f = Matrix2::<f64>::identity();
                for (k, &vtx) in asm.mesh.cell(c).iter().enumerate() {
                    let o = asm.disc.vertex_offset[vtx];
                    for i in 0..2 {
                        for d in 0..2 {
                            f[(i, d)] += a[o + U + i] * geo.dn[0][k][d];
                        }
                    }
                }
                out[o_j] = f.determinant().max(0.0);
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

    fn monitor(&mut self, ts: TsRef, step: i32, t: f64, u: VecRef) -> Result<(), CallbackError> {
        let (newton, linear) = ts.iteration_counts()?;
        let dt = t - self.prev_t;
        let out_start = Instant::now();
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
        let dm = self.asm.dm().share()?;
        let local = dm.get_local_vector()?;
        self.asm.to_local(u, local.as_ref(), t, false)?;
        let lr = local.as_ref();
        let a = lr.read()?;
        let partial = self.diagnostics(t, &a);
        let positions = self.point_positions(&a);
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
        let mass = reduced.get("mass").unwrap_or(0.0);
        let m0 = *self.mass0.get_or_insert(mass);
        row.push("mass_drift", if m0 != 0.0 { (mass - m0).abs() / m0.abs() } else { 0.0 });
        let power = reduced.get("external_power").unwrap_or(0.0);
        if let Some(p0) = self.prev_power {
            self.work += 0.5 * (p0 + power) * dt;
        }
        self.prev_power = Some(power);
        row.push("external_work", self.work);
        row.push(
            "total_energy",
            reduced.get("kinetic_energy").unwrap_or(0.0) + reduced.get("elastic_energy").unwrap_or(0.0),
        );
        for (p, x) in self.points.iter().zip(&positions) {
            row.push(format!("{}_x", p.0), x[0]);
            row.push(format!("{}_y", p.0), x[1]);
        }
        row.push("wall_s", wall);
        let progress =
            self.progress.then_some(("J", newton - self.prev_its.0, linear - self.prev_its.1, self.t_end));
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
