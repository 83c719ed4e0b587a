//! Total-Lagrangian reference solver (`solver.method: lagrangian`): the same solid, drives,
//! gravity and time integrator as the Eulerian method, on a mesh of the body in its reference
//! configuration, for comparisons with the Eulerian material points.
//!
//! Unknowns at the nodes of the reference mesh: displacement `u` and velocity `v`, as a
//! first-order system (see [`crate::model::lagrangian`]): `ρ₀ v_t − Div P(F) − ρ₀ b − f_drive = 0`, `u_t − v = 0`,
//! `F = I + ∇_X u`. The stress is the neo-Hookean solid of formulation §2 as a first
//! Piola–Kirchhoff stress `P = J σ_s F⁻ᵀ` with an exact tangent; under `solver.volumetric:
//! reduced` (the default) its volumetric part `κ (J − 1) cof F` is integrated at one point per
//! cell, as the Eulerian `κ (J − 1)` (§4.5). Drives are the Eulerian penalty of §4.6 with
//! `H = 1` and `ξ = X` (same smoothing width, release ramp and `β = ρ_s/τ`); gravity is `ρ₀ b`.
//! TS BDF2 with the case's adaptive-step tolerances, through the same [`crate::petsc::ts::Stepper`].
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

use crate::case::{self, Case};
use crate::diagnostics::{DrivenMotion, Partial, Reduce};
use crate::error::Error;
use crate::mesh::Discretization;
use crate::method::{Description, Fields, Method};
use crate::model::diagnostics::{self as diag, kinetic_energy, strain_energy, EnergyPart, JStats};
use crate::model::lagrangian::{Gravity, Inertia, Kinematic, LagrangianDrive, Part, PiolaStress, U, V};
use crate::model::Layout;
use crate::output::{FieldWriter, OutField};
use crate::petsc::{self, Vector};
use crate::physics::neohookean::{deformation, NeoHookean};
use crate::problem::{Assembler, Boundary, Term};
use body::Probe;
use mpi::topology::{Communicator, SimpleCommunicator};
use nalgebra::Matrix2;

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
struct Model {
    material: NeoHookean,
    density: f64,
    gravity: Option<[f64; 2]>,
    drives: Vec<LagrangianDrive>,
    reduced: bool,
}

/// The total-Lagrangian reference method on a mesh of the body.
pub struct Lagrangian {
    asm: Assembler,
    model: Model,
    effects: Vec<String>,
    body: serde_json::Value,
    /// The case's material points (reference positions).
    points: Vec<[f64; 2]>,
    /// This rank's cell of each point (if it holds it) and how many ranks hold it.
    probes: Vec<Option<Probe>>,
    holders: Vec<f64>,
}

/// The Lagrangian method's diagnostics columns (formulation §8 in the reference frame).
pub fn columns(case: &Case) -> Vec<String> {
    let c = [
        "mass",
        "J_min",
        "J_max",
        "J_dev_max",
        "kinetic_energy",
        "elastic_energy",
        "external_power",
        "folded",
    ];
    // the driven material's mean velocity, as the Eulerian method's (Lagrangian::diagnostics)
    let drives = DrivenMotion::columns(case.drives.len());
    c.into_iter().map(String::from).chain(drives).chain(["nonfinite".to_string()]).collect()
}

impl Lagrangian {
    /// Meshes the case's body, builds the terms and locates the material points. What the method
    /// cannot run (wall contact, a free body under gravity, several bodies) the case's validation
    /// has refused (`crate::case::validate`); a mesh with fewer cells than ranks is refused here.
    pub fn setup(world: &SimpleCommunicator, case: &Case) -> Result<Lagrangian, Error> {
        let Some(material) = case.material.as_ref() else {
            return Err(Error::Input(
                "solver.method: `lagrangian` solves the solid-mechanics problem, but this is a transport case (it has `velocity:`); use `eulerian`".into(),
            ));
        };
        let kind = case.mesh.element.kind();
        let (mesh, info) = body::mesh_body(case, kind)?;
        if !crate::comm::all(world, mesh.local_cells() > 0) {
            return Err(Error::Input(format!(
                "mesh.cells: the Lagrangian mesh of bodies[0] has {} cells, fewer than some of the {} ranks can own; use fewer ranks or more cells",
                mesh.global_cells(),
                world.size()
            )));
        }
        mesh.dm.set_name("mesh")?;

        // physics: the same constants as the Eulerian scene (src/scene.rs)
        let nm = NeoHookean::new(material.shear, material.bulk);
        let hv = case.phase_field.heaviside.to_physics();
        let drives: Vec<LagrangianDrive> =
            crate::scene::drives(case, material.density, hv).into_iter().map(LagrangianDrive).collect();
        let reduced = case.solver.volumetric == case::Volumetric::Reduced;
        let mut terms =
            vec![Term::Full(Box::new(Kinematic)), Term::Full(Box::new(Inertia(material.density)))];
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
        effects.push("no background medium (Eulerian-only: rho_b, mu_b, lambda_b, mu_i)".into());
        let model = Model { material: nm, density: material.density, gravity: case.gravity, drives, reduced };

        let disc = Discretization::new(&mesh, Layout::lagrangian())?;
        let named: Vec<(String, [f64; 2])> = case.points.iter().map(|p| (p.name.clone(), p.at)).collect();
        let (probes, holders) = body::locate_all(world, &mesh, &named)?;
        let asm = Assembler::new(mesh, disc, terms, Box::new(Clamped)).map_err(Error::Run)?;
        Ok(Lagrangian {
            asm,
            model,
            effects,
            body: info.json,
            points: case.points.iter().map(|p| p.at).collect(),
            probes,
            holders,
        })
    }
}

/// `∇ξ = F⁻¹` for the energy kernels (which take the Eulerian argument), and `J`.
fn inverse(f: &Matrix2<f64>) -> Option<(Matrix2<f64>, f64)> {
    deformation(f).ok().map(|(j, finv_t)| (finv_t.transpose(), j))
}

impl Method for Lagrangian {
    fn describe(&self) -> Description {
        let mut summary = serde_json::Map::new();
        summary.insert("method".into(), "lagrangian".into());
        summary.insert("body".into(), self.body.clone());
        Description { label: Some("lagrangian"), effects: self.effects.clone(), summary, progress_field: "J" }
    }

    fn assembler(&self) -> &Assembler {
        &self.asm
    }

    fn assembler_mut(&mut self) -> &mut Assembler {
        &mut self.asm
    }

    /// The reference state: `u = 0`, `v = 0`.
    fn initial_state(&self, u: &mut Vector) -> Result<(), Error> {
        u.set_all(0.0)?;
        Ok(())
    }

    /// Local parts of the diagnostics (formulation §8 in the reference frame): mass `∫ ρ₀`,
    /// kinetic energy `½∫ ρ₀ |v|²`, elastic energy `∫ W_s(F)` (volumetric part and `J` at the
    /// one-point rule under SRI, as the Eulerian run), power of gravity and drives.
    fn diagnostics(&mut self, t: f64, a: &[f64]) -> Partial {
        let finite = a.iter().all(|z| z.is_finite());
        let m = &self.model;
        let (mut mass, mut ke, mut ee, mut power, mut bad) = (0.0, 0.0, 0.0, 0.0, false);
        let mut js = JStats::default();
        let mut driven = DrivenMotion::new(m.drives.len());
        let grad_f =
            |gq: &[[f64; 2]]| Matrix2::new(1.0 + gq[U][0], gq[U][1], gq[U + 1][0], 1.0 + gq[U + 1][1]);
        let full_rule_part = if m.reduced { EnergyPart::Deviatoric } else { EnergyPart::Full };
        self.asm.for_each_point(a, |x, uq, gq, jxw| {
            let v = [uq[V], uq[V + 1]];
            mass += m.density * jxw;
            ke += kinetic_energy(m.density, v) * jxw;
            match inverse(&grad_f(gq)) {
                Some((g, j)) => {
                    ee += strain_energy(&m.material, &g, full_rule_part).unwrap_or(0.0) * jxw;
                    if !m.reduced {
                        js.add(j);
                    }
                }
                None => bad = true,
            }
            if let Some(g) = m.gravity {
                power += m.density * diag::power(g, v) * jxw;
            }
            for (i, d) in m.drives.iter().enumerate() {
                let w = d.0.indicator(x).0; // χ_R(X): H = 1 on the reference body
                power += diag::power(d.force_with(w, t, v), v) * jxw;
                driven.add(i, w * jxw, v);
            }
        });
        if m.reduced {
            self.asm.for_each_point_of(true, a, |_x, _uq, gq, jxw| match inverse(&grad_f(gq)) {
                Some((g, j)) => {
                    ee += strain_energy(&m.material, &g, EnergyPart::Volumetric).unwrap_or(0.0) * jxw;
                    js.add(j);
                }
                None => bad = true,
            });
        }
        let mut p = Partial::new();
        p.add("mass", mass, Reduce::Sum);
        p.add("J_min", js.min, Reduce::Min);
        p.add("J_max", js.max, Reduce::Max);
        p.add("J_dev_max", js.dev, Reduce::Max);
        p.add("kinetic_energy", ke, Reduce::Sum);
        p.add("elastic_energy", ee, Reduce::Sum);
        p.add("external_power", power, Reduce::Sum);
        p.add("folded", if bad { 1.0 } else { 0.0 }, Reduce::Max);
        driven.add_to(&mut p);
        p.add("nonfinite", if finite { 0.0 } else { 1.0 }, Reduce::Max);
        p
    }

    /// Current positions `x = X + u(X)` of the material points (averaged over the ranks that
    /// hold a point, which agree: u is continuous). Always found: every point is in the
    /// reference mesh (checked at set-up) and stays there.
    fn points(&mut self, world: &SimpleCommunicator, a: &[f64]) -> Vec<Option<[f64; 2]>> {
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
        let sum = crate::comm::sum_all(world, &mine);
        self.points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                Some([p[0] + sum[2 * i] / self.holders[i], p[1] + sum[2 * i + 1] / self.holders[i]])
            })
            .collect()
    }

    fn fields(&self) -> Fields {
        Fields {
            vertex: vec![OutField { name: "u", components: 2 }, OutField { name: "v", components: 2 }],
            cell: vec![OutField { name: "J", components: 1 }],
        }
    }

    fn write_fields(&self, w: &mut FieldWriter, t: f64, a: &[f64]) -> petsc::Result<()> {
        let asm = &self.asm;
        let (o_u, o_v, o_j) = (w.vertex_offset(0), w.vertex_offset(1), w.cell_offset(0));
        w.write(
            t,
            |v, out| {
                let o = asm.disc.vertex_offset[v];
                out[o_u..o_u + 2].copy_from_slice(&a[o + U..o + U + 2]);
                out[o_v..o_v + 2].copy_from_slice(&a[o + V..o + V + 2]);
            },
            |c, out| {
                // J = det F at the cell centre; 0 where inverted (never NaN in the output)
                let Some(at) = asm.at_center(c, a) else { return };
                let f = Matrix2::<f64>::identity() + at.gradient2(U);
                out[o_j] = f.determinant().max(0.0);
            },
        )
    }
}
