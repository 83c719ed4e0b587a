//! The Eulerian method (formulation §1–§8): φ, v, ξ (and ρ) on a fixed box mesh, the terms of
//! [`Scene::from_case`], the diagnostics of §8, material points found by inverting ξ.
mod adapt;

use crate::case::Case;
use crate::diagnostics::{DrivenMotion, Partial, Reduce};
use crate::error::Error;
use crate::mesh::{Discretization, Mesh};
use crate::method::{Adaptation, Adapted, Description, Fields, Method};
use crate::mms::Manufactured;
use crate::model::diagnostics::{
    self as diag, kinetic_energy, solid_mass, strain_energy, EnergyPart, JStats,
};
use crate::model::layout::eulerian as comp;
use crate::model::solid::grad_xi;
use crate::output::{FieldWriter, OutField};
use crate::petsc::{self, bdf::History, Vector};
use crate::problem::Assembler;
use crate::scene::{Physics, Scene};
use mpi::topology::{Communicator, SimpleCommunicator};

/// The interface nodes of the interface Courant limit (`time.interface_courant`): φ within
/// this of neither phase.
pub const COURANT_BAND: f64 = 0.01;

pub struct Eulerian {
    asm: Assembler,
    physics: Physics,
    mms: Option<Manufactured>,
    /// The case, for the initial phase field φ₀ (its bodies and interface width).
    case: Box<Case>,
    effects: Vec<String>,
    epsilon: Option<(f64, &'static str)>,
    /// The adaptive mesh's settings and state (`mesh.adapt`).
    adaptive: Option<adapt::Adaptive>,
}

impl Eulerian {
    /// The box mesh of `mesh.cells` refined `mesh.refine` times, distributed, and the scene's terms.
    pub fn setup(world: &SimpleCommunicator, case: &Case) -> Result<Eulerian, Error> {
        Eulerian::setup_on(world, case, None)
    }

    /// [`Eulerian::setup`] on an adaptive forest given by its leaves `(level, i, j)` (rank 0; a
    /// checkpoint's) instead of the one marked from the initial phase field.
    pub fn setup_on(
        world: &SimpleCommunicator,
        case: &Case,
        leaves: Option<&[[u32; 3]]>,
    ) -> Result<Eulerian, Error> {
        let kind = case.mesh.element.kind();
        let cells = [case.mesh.cells[0] as usize, case.mesh.cells[1] as usize];
        let restored = case.mesh.adapt.as_ref().filter(|_| crate::comm::any(world, leaves.is_some()));
        let (mesh, tree) = match &case.mesh.adapt {
            None => (Mesh::boxed(kind, cells, case.domain.lower, case.domain.upper, case.mesh.refine)?, None),
            Some(a) if restored.is_some() => {
                let forest = (world.rank() == 0).then(|| {
                    adapt::forest_of_leaves(
                        case.mesh.cells,
                        case.domain.lower,
                        case.domain.upper,
                        a,
                        leaves.unwrap_or(&[]),
                    )
                });
                let forest = crate::comm::root_result(world, forest)
                    .map_err(|e| Error::Input(format!("--restart: the checkpoint's mesh: {e}")))?;
                let tree = forest.map(|forest| {
                    let topo = crate::amr::Topology::new(&forest);
                    crate::mesh::Tree { forest, topo }
                });
                Mesh::from_forest(
                    tree,
                    case.domain.lower,
                    case.domain.upper,
                    a.levels,
                    std::time::Instant::now(),
                )?
            }
            Some(a) => Mesh::adapted(
                case.mesh.cells,
                case.domain.lower,
                case.domain.upper,
                &a.mark_params(),
                a.max_cells as usize,
                |x| case.initial_phase(x),
            )?,
        };
        if !crate::comm::all(world, mesh.local_cells() > 0) {
            let total = mesh.global_cells();
            return Err(Error::Input(format!(
                "mesh.cells: {:?} with refine {} gives {total} cells, fewer than some of the {} ranks can own; use fewer ranks or more cells",
                case.mesh.cells, case.mesh.refine, world.size()
            )));
        }
        let adaptive = case.mesh.adapt.as_ref().map(|a| adapt::Adaptive::new(a, tree, &mesh, world));
        let (asm, (physics, effects, epsilon)) = assembler(mesh, case)?;
        Ok(Eulerian {
            asm,
            physics,
            mms: Manufactured::from_case(case),
            case: Box::new(case.clone()),
            effects,
            epsilon,
            adaptive,
        })
    }

    fn adapt_with(
        &mut self,
        ad: &mut adapt::Adaptive,
        t: f64,
        step: i32,
        why: &'static str,
        u: &Vector,
        history: Option<&History>,
    ) -> Result<Option<Adapted>, Error> {
        let world = SimpleCommunicator::world();
        let t0 = std::time::Instant::now();
        let nc = self.asm.disc.per_node();
        let cells_before = self.asm.mesh.global_cells();
        // the old state and the history, each with its boundary values, at the owned vertices
        // that carry dofs: one value of width `nc × states` per vertex, the state first
        let mut states: Vec<(f64, &Vector)> = vec![(t, u)];
        if let Some(h) = history {
            states.extend(h.times.iter().copied().zip(h.states.iter()));
        }
        let width = nc * states.len();
        let (keys, values, mass_before) = {
            let dm = self.asm.dm().share()?;
            let mesh = &self.asm.mesh;
            let owned: Vec<usize> =
                mesh.owned_vertices()?.into_iter().filter(|&v| !mesh.hanging[v]).collect();
            let keys: Vec<u32> = owned.iter().flat_map(|&v| mesh.vertex_lattice(v)).collect();
            let mut values = vec![0.0; owned.len() * width];
            let mut mass = 0.0;
            for (s, &(ts, vec)) in states.iter().enumerate() {
                let local = dm.get_local_vector()?;
                self.asm.to_local(vec.vec_ref(), local.as_ref(), ts, false)?;
                let lr = local.as_ref();
                let a = lr.read()?;
                if s == 0 {
                    mass = self.conserved(t, &a);
                }
                for (k, &v) in owned.iter().enumerate() {
                    let o = self.asm.disc.vertex_offset[v];
                    values[k * width + s * nc..k * width + (s + 1) * nc].copy_from_slice(&a[o..o + nc]);
                }
            }
            (keys, values, mass)
        };
        let all_keys = crate::comm::gather_to_root(&world, &keys);
        let all_values = crate::comm::gather_to_root(&world, &values);
        let rebuilt =
            (world.rank() == 0).then(|| adapt::rebuild(ad, &all_keys, &all_values, width, comp::PHI));
        drop((all_keys, all_values));
        let rebuilt = crate::comm::root_result(&world, rebuilt)
            .map_err(|e| Error::Run(format!("adaptation at t = {t:.6e}: {e}")))?;
        let mark_s = crate::comm::max(&world, t0.elapsed().as_secs_f64());
        // the state still fits the mesh it is on: keep both (and BDF2's history)
        if crate::comm::any(&world, rebuilt.as_ref().is_some_and(|r| r.tree.is_none())) {
            return Ok(None);
        }
        let (tree, new_values) = match rebuilt {
            Some(r) => (r.tree, r.values),
            None => (None, Vec::new()),
        };
        let (mesh, tree) = Mesh::from_forest(
            tree,
            self.case.domain.lower,
            self.case.domain.upper,
            ad.params.levels as u32,
            std::time::Instant::now(),
        )?;
        let info = mesh.adapt.clone().expect("an adapted mesh");
        let t1 = std::time::Instant::now();
        // every rank's vertices' values from rank 0's transfer
        let keys: Vec<u32> = (0..mesh.coords.len()).flat_map(|v| mesh.vertex_lattice(v)).collect();
        let new_tree = tree.as_ref();
        let mine = crate::comm::ask_root(&world, &keys, 2, width, |all| {
            let topo = &new_tree.expect("rank 0 has the new tree").topo;
            let mut out = Vec::with_capacity(all.len() / 2 * width);
            for p in all.chunks_exact(2) {
                // every vertex of the new mesh is one of the new topology's (NaN: a bug, refused below)
                match topo.vertex_at([p[0], p[1]]) {
                    Some(k) => out.extend_from_slice(&new_values[k * width..(k + 1) * width]),
                    None => out.extend(std::iter::repeat_n(f64::NAN, width)),
                }
            }
            out
        });
        if !crate::comm::all(&world, mine.iter().all(|x| x.is_finite())) {
            return Err(Error::Run(format!(
                "adaptation at t = {t:.6e}: a vertex of the new mesh is not in its forest"
            )));
        }
        ad.tree = tree;
        ad.near_edge = ad.edge_flags(&world, &mesh);
        let (mut asm, _) = assembler(mesh, &self.case)?;
        asm.set_condensation(self.asm.take_condensation());
        self.asm = asm;
        let dm = self.asm.dm().share()?;
        let local = dm.get_local_vector()?;
        let new_states = self.asm.globals_from_vertex_values(&mine, states.len())?;
        let mut new_states = new_states.into_iter();
        let state = new_states.next().expect("the state is transferred first");
        state.set_name("solution")?;
        let history = match (history, new_states.next(), new_states.next()) {
            (Some(h), Some(a), Some(b)) => Some(History { times: h.times, states: [a, b] }),
            _ => None,
        };
        let mass_after = {
            self.asm.to_local(state.vec_ref(), local.as_ref(), t, false)?;
            let lr = local.as_ref();
            let a = lr.read()?;
            self.conserved(t, &a)
        };
        let transfer_s = crate::comm::max(&world, t1.elapsed().as_secs_f64());
        let record = Adaptation {
            t,
            step,
            reason: why.to_string(),
            cells_before,
            cells: info.cells,
            dofs: state.global_size()?,
            hanging_vertices: info.hanging_vertices,
            max_over_avg_cells: info.max_over_avg_cells,
            mass_before,
            mass_after,
            mark_s,
            build_s: info.build_s,
            distribute_s: info.distribute_s,
            transfer_s,
            total_s: crate::comm::max(&world, t0.elapsed().as_secs_f64()),
        };
        Ok(Some(Adapted { state, history, record }))
    }

    /// Whether local cell `c` of the local state `a` holds the interface ([`crate::amr::mark`]'s
    /// rule on its vertices' φ).
    fn cell_holds_interface(&self, c: usize, a: &[f64], eps: f64) -> bool {
        let mut phi = [0.0; 4];
        for (p, &v) in phi.iter_mut().zip(self.asm.mesh.cell(c)) {
            *p = a[self.asm.disc.vertex_offset[v] + comp::PHI];
        }
        crate::amr::holds_interface(&phi, eps)
    }

    /// The solid mass (transport: the phase volume) of the local state `a` (collective).
    fn conserved(&mut self, t: f64, a: &[f64]) -> f64 {
        let world = SimpleCommunicator::world();
        let row = self.diagnostics(t, a).reduce(&world);
        row.get("mass").or_else(|| row.get("phase_volume")).unwrap_or(0.0)
    }
}

/// The physics, effects and ε of the scene.
type SceneInfo = (Physics, Vec<String>, Option<(f64, &'static str)>);

/// The scene's terms assembled on `mesh` (at set-up and after each adaptation).
fn assembler(mesh: Mesh, case: &Case) -> Result<(Assembler, SceneInfo), Error> {
    let Scene { physics, layout, terms, boundary, effects, epsilon } = Scene::from_case(case);
    let disc = Discretization::new(&mesh, layout)?;
    let asm = Assembler::new(mesh, disc, terms, boundary).map_err(Error::Run)?;
    Ok((asm, (physics, effects, epsilon)))
}

/// The condensed preconditioning matrix of the Eulerian unknowns: φ and ξ are transported by v
/// (formulation §5, `R_φ` and `R_ξ`).
pub fn condensation() -> crate::fem::assemble::Condensation {
    use crate::model::layout::eulerian::{PHI, V, XI};
    crate::fem::assemble::Condensation { velocity: [V, V + 1], transported: vec![PHI, XI, XI + 1] }
}

/// Gauss points per direction of the diagnostic mass in a cell where `H` turns (formulation §8).
/// `H` rises from 0.12 to 0.88 within φ ∈ [0.4, 0.6], a fifth to a third of a cell at 1–1.5
/// cells per interface width, which the 2×2 rule does not resolve: on `cases/bar_necking.yaml`
/// it measured a largest drift of 0.52 % where 4, 6 and 12 points per direction give 0.145,
/// 0.142 and 0.142 %, and its error swings with the interface's position in its cells (by up to
/// 0.011 cells of solid per planar interface at w = 1.5 cells, 0.033 at w = 1; 6 points agree
/// with 16 to 1e-4 cells at both; docs/accuracy.md, "The measured mass and its quadrature").
pub const MASS_RULE_POINTS: usize = 6;

/// The spread of `H` over a cell's vertices above which its mass takes the finer rule. Below it
/// `H` is nearly linear in a nearly exponential φ, which the 2×2 rule integrates to a few 1e-9
/// of a cell's mass per interface (1D profiles at w = 1, 1.5 and 3 cells, against the finer rule
/// everywhere); `det ∇ξ` of a Q1 map on a parallelogram is of degree 1 per direction, exact.
/// So 5–11 cells across each interface take the finer rule, not the 30–60 of the profile's tail.
pub const MASS_RULE_H_SPREAD: f64 = 1e-4;

/// The regions of [`Method::local_error_maxima`], by the node's φ: the solid (φ ≥ 1 − ε), the
/// diffuse interface, the background (φ ≤ ε), with ε = [`LTE_REGION_EPS`].
pub const LTE_REGIONS: [&str; 3] = ["lte_solid", "lte_interface", "lte_background"];

/// The φ that bounds the interface region of [`LTE_REGIONS`] (`mesh.adapt.eps`'s default).
pub const LTE_REGION_EPS: f64 = 1e-3;

/// Which of [`LTE_REGIONS`] a node of phase `phi` lies in.
fn lte_region(phi: f64) -> usize {
    if phi >= 1.0 - LTE_REGION_EPS {
        0
    } else if phi > LTE_REGION_EPS {
        1
    } else {
        2
    }
}

#[cfg(test)]
#[test]
fn a_nodes_region_is_set_by_its_phase() {
    let eps = LTE_REGION_EPS;
    for (phi, region) in
        [(1.0, 0), (1.0 - eps, 0), (0.5, 1), (1.001 * eps, 1), (eps, 2), (0.0, 2), (-1e-5, 2)]
    {
        assert_eq!(lte_region(phi), region, "phi = {phi}");
    }
}

/// The fields of [`Method::local_error_maxima`]: (column, first component, components); v for
/// solid mechanics, ρ when the density is a field.
fn lte_fields(solid: bool, density_field: bool) -> Vec<(&'static str, usize, usize)> {
    let mut f = vec![("lte_phi", comp::PHI, 1)];
    if solid {
        f.push(("lte_v", comp::V, 2));
    }
    f.push(("lte_xi", comp::XI, 2));
    if solid && density_field {
        f.push(("lte_rho", comp::RHO, 1));
    }
    f
}

/// The local-error columns of an adaptive-step run of `case` ([`Method::local_error_maxima`]).
pub fn local_error_columns(case: &Case) -> Vec<String> {
    let density_field = case.solver.density == crate::case::DensityMode::Field;
    let fields = lte_fields(case.is_mechanics(), density_field).into_iter().map(|f| f.0);
    fields.chain(LTE_REGIONS).map(String::from).collect()
}

/// The Eulerian method's diagnostics columns for `case` (formulation §8).
pub fn columns(case: &Case) -> Vec<String> {
    let mut c = vec!["phi_min", "phi_max"];
    let mut drives = vec![];
    if case.is_mechanics() {
        c.extend(["mass", "phase_volume", "J_min", "J_max", "J_dev_max", "kinetic_energy", "elastic_energy"]);
        if case.contact.is_some() {
            c.push("contact_energy");
        }
        c.extend(["external_power", "folded"]);
        // the driven material's mean velocity, after `folded` (Eulerian::diagnostics)
        drives = DrivenMotion::columns(case.drives.len()).collect();
    } else {
        c.extend(["phase_volume", "xi_error_max"]);
    }
    let mut c: Vec<String> = c.into_iter().map(String::from).chain(drives).collect();
    c.push("nonfinite".into());
    if case.mesh.adapt.as_ref().is_some_and(|a| a.interface) {
        c.push("coarse_interface_cells".into());
    }
    c
}

impl Method for Eulerian {
    fn describe(&self) -> Description {
        let mut summary = serde_json::Map::new();
        summary.insert("interface_width".into(), self.case.interface_width().into());
        if let Some(a) = &self.asm.mesh.adapt {
            summary.insert(
                "adapt".into(),
                serde_json::json!({
                    "levels": a.levels,
                    "cells": a.cells,
                    "hanging_vertices": a.hanging_vertices,
                    "build_s": a.build_s,
                    "distribute_s": a.distribute_s,
                    "max_over_avg_cells": a.max_over_avg_cells,
                }),
            );
        }
        summary.insert(
            "epsilon".into(),
            self.epsilon.map(|(e, how)| serde_json::json!({"value": e, "chosen": how})).into(),
        );
        Description { label: None, effects: self.effects.clone(), summary, progress_field: "phi" }
    }

    fn assembler(&self) -> &Assembler {
        &self.asm
    }

    fn assembler_mut(&mut self) -> &mut Assembler {
        &mut self.asm
    }

    /// φ₀ from the bodies' signed distance (formulation §3), v = v_p (or 0), ξ = x, ρ the mixture
    /// density of the undeformed state; a manufactured solution starts from its exact fields.
    fn initial_state(&self, u: &mut Vector) -> Result<(), Error> {
        let dm = self.asm.dm();
        let local = dm.get_local_vector()?;
        {
            let mut l = local.as_ref();
            let mut a = l.write()?;
            for (v, x) in self.asm.mesh.coords.iter().enumerate() {
                let o = self.asm.disc.vertex_offset[v];
                let vp = match &self.physics {
                    Physics::Transport { velocity } => velocity.at(*x),
                    Physics::Solid { .. } => [0.0, 0.0],
                };
                let phi = self.case.initial_phase(*x);
                a[o + comp::PHI] = phi;
                if let Physics::Solid { solid, background_density, density_field: true, .. } = &self.physics {
                    let h = solid.heaviside.value(phi);
                    a[o + comp::RHO] = h * solid.density + (1.0 - h) * background_density;
                }
                a[o + comp::V] = vp[0];
                a[o + comp::V + 1] = vp[1];
                a[o + comp::XI] = x[0];
                a[o + comp::XI + 1] = x[1];
                if let Some(m) = &self.mms {
                    let nc = self.asm.disc.per_node();
                    a[o..o + nc].copy_from_slice(&m.exact(*x, 0.0).u[..nc]);
                }
            }
        }
        dm.local_to_global_insert(local.as_ref(), u.vec_ref())?;
        Ok(())
    }

    /// Diagnostics of the state at `t` (formulation §8), local parts. The mass `∫ H ρ_s det ∇ξ`
    /// is integrated on [`MASS_RULE_POINTS`]² Gauss points in the cells where `H` turns (the full
    /// 2×2 rule elsewhere, where it is exact); every other quantity on the residual's rules.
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
                let mut driven = DrivenMotion::new(drives.len());
                let mut js = JStats::default();
                let mut bad = false;
                let (s, rho_b, g, field) = (*solid, *background_density, *gravity, *density_field);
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
                    let m = solid_mass(h, s.density, det);
                    mass += m * jxw;
                    let v = [uq[comp::V], uq[comp::V + 1]];
                    let rho = if field { uq[comp::RHO] } else { m + (1.0 - h) * rho_b };
                    ke += kinetic_energy(rho, v) * jxw;
                    let hw = s.stress_weight(phi).0;
                    if hw > 0.0 {
                        let part = if sri { EnergyPart::Deviatoric } else { EnergyPart::Full };
                        match strain_energy(&s.material, &gx, part) {
                            Ok(w) => ee += hw * w * det * jxw,
                            Err(_) => bad = true,
                        }
                    }
                    if !sri {
                        js.add_eulerian(h, det);
                    }
                    if let Some(g) = g {
                        power += m * diag::power(g, v) * jxw;
                    }
                    if let Some(c) = contact {
                        // on the mass the repulsion acts on (solid::WallContact)
                        ce += s.stress_weight(phi).0 * s.density * det * c.potential(x) * jxw;
                    }
                    for (i, d) in drives.iter().enumerate() {
                        let w = d.weight(&pt);
                        power += diag::power(d.force_with(w, &pt), v) * jxw;
                        driven.add(i, w * jxw, v);
                    }
                });
                // the mass on a rule that resolves H where it turns within a cell (§8)
                let nc = self.asm.disc.per_node();
                let mixed = |ue: &[f64]| {
                    let (lo, hi) = ue.chunks(nc).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), n| {
                        (lo.min(n[comp::PHI]), hi.max(n[comp::PHI]))
                    });
                    // φ of a Q1 or P1 cell lies between its vertices' values, and H is monotone
                    s.heaviside.value(hi) - s.heaviside.value(lo) > MASS_RULE_H_SPREAD
                };
                self.asm.for_each_point_refined(a, MASS_RULE_POINTS, mixed, |x, uq, gq, w| {
                    let pt = crate::fem::Point { t, x, h: 0.0, u: uq, u_t: uq, grad: gq };
                    let det = grad_xi(&pt).determinant();
                    mass += solid_mass(s.heaviside.value(uq[comp::PHI]), s.density, det) * w;
                });
                if sri {
                    self.asm.for_each_point_of(true, a, |x, uq, gq, jxw| {
                        let h = s.heaviside.value(uq[comp::PHI]);
                        let hw = s.stress_weight(uq[comp::PHI]).0;
                        let pt = crate::fem::Point { t, x, h: 0.0, u: uq, u_t: uq, grad: gq };
                        let gx = grad_xi(&pt);
                        let det = gx.determinant();
                        if hw > 0.0 {
                            match strain_energy(&s.material, &gx, EnergyPart::Volumetric) {
                                Ok(w) => ee += hw * w * det * jxw,
                                Err(_) => bad = true,
                            }
                        }
                        js.add_eulerian(h, det);
                    });
                }
                p.add("mass", mass, Reduce::Sum);
                p.add("phase_volume", vol, Reduce::Sum);
                p.add("J_min", js.min, Reduce::Min);
                p.add("J_max", js.max, Reduce::Max);
                p.add("J_dev_max", js.dev, Reduce::Max);
                p.add("kinetic_energy", ke, Reduce::Sum);
                p.add("elastic_energy", ee, Reduce::Sum);
                if contact.is_some() {
                    p.add("contact_energy", ce, Reduce::Sum);
                }
                p.add("external_power", power, Reduce::Sum);
                p.add("folded", if bad || js.folded { 1.0 } else { 0.0 }, Reduce::Max);
                driven.add_to(&mut p);
            }
        }
        p.add("nonfinite", if finite { 0.0 } else { 1.0 }, Reduce::Max);
        if let (Some(ad), Some(info)) =
            (self.adaptive.as_ref().filter(|a| a.params.interface), &self.asm.mesh.adapt)
        {
            // cells holding the interface below the finest level: 0 while the mesh keeps up
            let coarse = (0..self.asm.mesh.local_cells())
                .filter(|&c| (info.cell_level[c] as u32) < info.levels)
                .filter(|&c| self.cell_holds_interface(c, a, ad.params.eps_a))
                .count();
            p.add("coarse_interface_cells", coarse as f64, Reduce::Sum);
        }
        p
    }

    /// The material points found by inverting ξ in every cell (crate::points), whatever φ is
    /// there; `None` where no cell of the mesh holds `ξ(x) = X`.
    fn points(&mut self, world: &SimpleCommunicator, a: &[f64]) -> Vec<Option<[f64; 2]>> {
        if self.case.points.is_empty() {
            return vec![];
        }
        let targets: Vec<[f64; 2]> = self.case.points.iter().map(|p| p.at).collect();
        crate::points::locate(world, &self.asm.mesh, &self.asm.disc, a, &targets)
    }

    fn fields(&self) -> Fields {
        let vertex = vec![
            OutField { name: "phi", components: 1 },
            OutField { name: "v", components: 2 },
            OutField { name: "xi", components: 2 },
            OutField { name: "u", components: 2 },
            OutField { name: "H", components: 1 },
        ];
        let mut cell = match self.physics {
            Physics::Transport { .. } => vec![],
            Physics::Solid { .. } => {
                vec![OutField { name: "J", components: 1 }, OutField { name: "von_mises", components: 1 }]
            }
        };
        if self.asm.mesh.adapt.is_some() {
            cell.push(OutField { name: "level", components: 1 });
        }
        Fields { vertex, cell }
    }

    fn write_fields(&self, w: &mut FieldWriter, t: f64, a: &[f64]) -> petsc::Result<()> {
        let (asm, o_phi, o_v, o_xi, o_u, o_h) = (
            &self.asm,
            w.vertex_offset(0),
            w.vertex_offset(1),
            w.vertex_offset(2),
            w.vertex_offset(3),
            w.vertex_offset(4),
        );
        let solid = match &self.physics {
            Physics::Solid { solid, .. } => Some(*solid),
            Physics::Transport { .. } => None,
        };
        let (o_j, o_vm) = if solid.is_some() { (w.cell_offset(0), w.cell_offset(1)) } else { (0, 0) };
        let level = self
            .asm
            .mesh
            .adapt
            .as_ref()
            .map(|a| (&a.cell_level, w.cell_offset(if solid.is_some() { 2 } else { 0 })));
        let hv = solid.map(|s| s.heaviside).unwrap_or_default();
        w.write(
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
                if let Some((levels, o_level)) = level {
                    out[o_level] = levels[c] as f64;
                }
                // J and von Mises stress at the cell centre (∇ξ is one value there for Q1/P1);
                // 0 where there is no solid or the map is folded (never NaN in the output).
                let Some(s) = solid else { return };
                let Some(at) = asm.at_center(c, a) else { return };
                let phi = at.value(comp::PHI);
                let gx = at.gradient2(comp::XI);
                let det = gx.determinant();
                out[o_j] = if det > 0.0 { 1.0 / det } else { 0.0 };
                out[o_vm] =
                    if s.stress_weight(phi).0 > 0.0 { s.material.von_mises(&gx).unwrap_or(0.0) } else { 0.0 };
            },
        )
    }

    fn forest_leaves(&self) -> Option<Vec<[u32; 3]>> {
        let tree = self.adaptive.as_ref()?.tree.as_ref()?;
        Some(tree.forest.leaves.iter().map(|l| [l.level as u32, l.i, l.j]).collect())
    }

    fn next_adaptation(&self, t: f64) -> Option<f64> {
        self.adaptive.as_ref()?.next_time(t)
    }

    fn follows(&self) -> bool {
        self.adaptive.as_ref().is_some_and(|a| a.follow)
    }

    /// Largest weighted local error per field ([`lte_fields`]) and per region of the node's φ
    /// ([`LTE_REGIONS`], formulation §8): which unknowns, and where, set the step
    /// (docs/accuracy.md, "The stiff beam: what sets its step").
    fn local_error_maxima(&self, e: &[f64], a: &[f64]) -> Vec<(&'static str, f64)> {
        let (solid, density_field) = match &self.physics {
            Physics::Solid { density_field, .. } => (true, *density_field),
            _ => (false, false),
        };
        let fields = lte_fields(solid, density_field);
        let mut field_max = vec![0.0_f64; fields.len()];
        let mut region_max = [0.0_f64; 3];
        for &o in &self.asm.disc.vertex_offset {
            let mut node = 0.0_f64;
            for (m, &(_, c, n)) in field_max.iter_mut().zip(&fields) {
                let v = e[o + c..o + c + n].iter().fold(0.0_f64, |x, &y| x.max(y));
                *m = m.max(v);
                node = node.max(v);
            }
            let r = &mut region_max[lte_region(a[o + comp::PHI])];
            *r = r.max(node);
        }
        let mut out: Vec<(&'static str, f64)> = fields.iter().map(|f| f.0).zip(field_max).collect();
        out.extend(LTE_REGIONS.iter().copied().zip(region_max));
        out
    }

    /// `max |v| / h` over the nodes with φ in [[`COURANT_BAND`], 1 − [`COURANT_BAND`]], h the
    /// finest cell's smaller side: the interface's cells per second (formulation §5).
    fn interface_rate(&self, a: &[f64]) -> Option<f64> {
        let Physics::Solid { .. } = &self.physics else { return None };
        let h = self.case.min_cell_size();
        let mut rate = 0.0_f64;
        for &o in &self.asm.disc.vertex_offset {
            let phi = a[o + comp::PHI];
            if (COURANT_BAND..=1.0 - COURANT_BAND).contains(&phi) {
                rate = rate.max(a[o + comp::V].hypot(a[o + comp::V + 1]) / h);
            }
        }
        Some(rate)
    }

    fn weighs_velocity_by_density(&self) -> bool {
        matches!(self.physics, Physics::Solid { .. })
    }

    fn mass_rule_points(&self) -> usize {
        MASS_RULE_POINTS
    }

    /// v's tolerance follows the node's density (formulation §5,
    /// [`crate::physics::mixture::velocity_tolerance_scale`]), except within the walls' contact
    /// range, where the squeezed film's flow is part of the impact; φ, ξ and ρ keep `time.atol`.
    fn tolerance_scale(&self, a: &[f64], scale: &mut [f64]) {
        scale.fill(1.0);
        let Physics::Solid { solid, background_density, density_field, contact, .. } = &self.physics else {
            return;
        };
        for (v, &o) in self.asm.disc.vertex_offset.iter().enumerate() {
            if contact.as_ref().is_some_and(|c| c.within_range(self.asm.mesh.coords[v])) {
                continue;
            }
            let rho = if *density_field {
                a[o + comp::RHO]
            } else {
                let h = solid.heaviside.value(a[o + comp::PHI]);
                h * solid.density + (1.0 - h) * background_density
            };
            let s = crate::physics::mixture::velocity_tolerance_scale(rho, solid.density);
            scale[o + comp::V] = s;
            scale[o + comp::V + 1] = s;
        }
    }

    /// The interface inside a local cell within half the buffer of its band's edge.
    fn needs_adaptation(&self, a: &[f64]) -> bool {
        let Some(ad) = self.adaptive.as_ref().filter(|ad| ad.follow) else { return false };
        (0..self.asm.mesh.local_cells())
            .filter(|&c| ad.near_edge[c])
            .any(|c| self.cell_holds_interface(c, a, ad.params.eps_a))
    }

    /// Marks, builds and distributes the new mesh and transfers φ, v, ξ (and ρ) onto it
    /// (formulation §10).
    fn adapt(
        &mut self,
        t: f64,
        step: i32,
        why: &'static str,
        u: &Vector,
        history: Option<&History>,
    ) -> Result<Option<Adapted>, Error> {
        let Some(mut ad) = self.adaptive.take() else { return Ok(None) };
        let out = self.adapt_with(&mut ad, t, step, why, u, history);
        self.adaptive = Some(ad);
        out
    }

    /// A manufactured solution's error norms of every field at the final time (crate::mms).
    fn finish(
        &mut self,
        world: &SimpleCommunicator,
        t: f64,
        a: &[f64],
    ) -> Option<(String, serde_json::Value)> {
        let m = self.mms.as_ref()?;
        let errs = crate::mms::errors(world, &self.asm, a, t, m);
        if world.rank() == 0 {
            println!("  manufactured solution `{}` at t = {:.6e}: errors (4x4 Gauss)", m.name(), t);
            for e in &errs {
                println!(
                    "    {:4}  L2 {:.6e}  H1 {:.6e}  (|u*|_L2 {:.3e}, |grad u*|_L2 {:.3e})",
                    e.name, e.l2, e.h1, e.exact_l2, e.exact_h1
                );
            }
        }
        Some(("mms".into(), crate::mms::errors_json(m, t, &errs)))
    }
}
