//! Manufactured solutions (formulation §9 "Convergence"; issue 4).
//!
//! A case with an `mms:` section solves the full coupled system (φ, v, ξ, and ρ as a field)
//! with the source `S = R_strong(U*)` subtracted, so that the exact fields `U*` of the chosen
//! family solve it. The exact fields and the sources are generated symbolically by
//! `scripts/mms_generate.py` into [`generated`]; this module turns a case into their
//! parameters, and provides the source term, the Dirichlet values and the error norms.
//!
//! Boundary: the Dirichlet values are the exact fields. For `bump` the exact `v` vanishes on ∂Ω
//! (no-slip walls, as in every scene) and only `v` is constrained. The `affine` family has
//! `v·n ≠ 0` on ∂Ω (an affine `v` cannot vanish on a box without vanishing everywhere), so its
//! inflow boundary constrains φ and ξ to the exact values as well.
pub mod generated;

use crate::case::{self, Case};
use crate::fem::{ElementKind, Geometry, Interpolated, Quadrature};
use crate::model::layout::eulerian::{FIELD_PHI, FIELD_V, FIELD_XI};
use crate::model::Layout;
use crate::problem::{Assembler, Boundary};
use generated::{Exact, Params};
use mpi::topology::SimpleCommunicator;

/// The family of exact solutions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Smooth bump, `H` varying in space: convergence in space.
    Bump,
    /// Affine in space (Q1-exact), nonlinear in time: convergence in time.
    Affine,
}

/// A manufactured solution: the family and the parameters of its exact fields and sources.
#[derive(Debug, Clone, Copy)]
pub struct Manufactured {
    pub family: Family,
    pub params: Params,
    /// Whether ρ is a field (its error is then reported too).
    pub density_field: bool,
}

impl Manufactured {
    /// The manufactured solution a case asks for (`None` without an `mms:` section or for the
    /// transport problem). Physical parameters are the case's own, so that the sources are
    /// those of the terms the scene assembles.
    pub fn from_case(case: &Case) -> Option<Manufactured> {
        let m = case.mms.as_ref()?;
        let mat = case.material.as_ref()?;
        let hv = case.phase_field.heaviside.to_physics();
        let (h_offset, h_scale) = hv.rescaling();
        let size = case.domain.size();
        let g = case.gravity.unwrap_or([0.0, 0.0]);
        let params = Params {
            a_phi: m.phase_amplitude,
            a_u: m.displacement_amplitude,
            a_v: m.velocity_amplitude,
            omega: m.frequency,
            x0: case.domain.lower[0],
            y0: case.domain.lower[1],
            lx: size[0],
            ly: size[1],
            shear: mat.shear,
            bulk: mat.bulk,
            rho_s: mat.density,
            rho_b: case.background.density,
            mu_b: case.background.viscosity,
            mobility: case.phase_field.relaxation.as_ref().map_or(0.0, |r| r.mobility),
            epsilon: case.epsilon().unwrap_or(0.0),
            h_center: hv.center(),
            h_width: hv.width(),
            h_offset,
            h_scale,
            convection: if case.solver.convection { 1.0 } else { 0.0 },
            gx: g[0],
            gy: g[1],
        };
        let family = match m.solution {
            case::MmsSolution::Bump => Family::Bump,
            case::MmsSolution::Affine => Family::Affine,
        };
        Some(Manufactured { family, params, density_field: case.solver.density == case::DensityMode::Field })
    }

    pub fn name(&self) -> &'static str {
        match self.family {
            Family::Bump => "bump",
            Family::Affine => "affine",
        }
    }

    /// Exact fields at `(x, t)`.
    pub fn exact(&self, x: [f64; 2], t: f64) -> Exact {
        match self.family {
            Family::Bump => generated::bump_exact(&self.params, x[0], x[1], t),
            Family::Affine => generated::affine_exact(&self.params, x[0], x[1], t),
        }
    }

    /// Strong residuals `S` at `(x, t)`, components in node order (φ, v, ξ, ρ).
    pub fn source(&self, x: [f64; 2], t: f64) -> [f64; 6] {
        match self.family {
            Family::Bump => generated::bump_source(&self.params, x[0], x[1], t),
            Family::Affine => generated::affine_source(&self.params, x[0], x[1], t),
        }
    }

    /// Field indices (of the layout φ, v, ξ, ρ) with Dirichlet values: see the module docs.
    pub fn dirichlet_fields(&self) -> Vec<usize> {
        match self.family {
            Family::Bump => vec![FIELD_V],
            Family::Affine => vec![FIELD_PHI, FIELD_V, FIELD_XI],
        }
    }

    /// The names and (offset, components) of the fields whose errors are reported.
    fn fields(&self) -> Vec<(&'static str, usize, usize)> {
        let l = Layout::eulerian(self.density_field);
        l.names.iter().enumerate().map(|(f, n)| (*n, l.offset(f), l.components[f])).collect()
    }
}

/// Dirichlet values = the exact fields (and their time derivatives).
pub struct MmsBoundary(pub Manufactured);

impl Boundary for MmsBoundary {
    fn value(&self, x: [f64; 2], t: f64, c: usize) -> f64 {
        self.0.exact(x, t).u[c]
    }
    fn rate(&self, x: [f64; 2], t: f64, c: usize) -> f64 {
        self.0.exact(x, t).u_t[c]
    }
}

/// Gauss–Legendre rule with `n` points per direction on the reference square [−1, 1]²
/// (n = 4 is exact for degree 7 per direction, above the 2×2 rule of the assembly).
pub fn gauss_square(n: usize) -> Quadrature {
    let (pts, wts): (&[f64], &[f64]) = match n {
        2 => (&[-0.5773502691896257, 0.5773502691896257], &[1.0, 1.0]),
        3 => (&[-0.7745966692414834, 0.0, 0.7745966692414834], &[5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0]),
        _ => (
            &[-0.8611363115940526, -0.3399810435848563, 0.3399810435848563, 0.8611363115940526],
            &[0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538],
        ),
    };
    let mut q = Quadrature { points: Vec::new(), weights: Vec::new() };
    for (i, &a) in pts.iter().enumerate() {
        for (j, &b) in pts.iter().enumerate() {
            q.points.push([a, b]);
            q.weights.push(wts[i] * wts[j]);
        }
    }
    q
}

/// Error norms of one field: `‖u_h − u*‖_L2` and the H1 seminorm `‖∇(u_h − u*)‖_L2`, and the
/// norms of the exact field for scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldError {
    pub name: &'static str,
    pub l2: f64,
    pub h1: f64,
    pub exact_l2: f64,
    pub exact_h1: f64,
}

/// The errors of every field of the local state `a` (ghosted, with its boundary values) at `t`,
/// integrated with 4×4 Gauss points per cell and summed over the ranks (each cell belongs to
/// exactly one rank). Collective.
pub fn errors(
    world: &SimpleCommunicator,
    asm: &Assembler,
    a: &[f64],
    t: f64,
    m: &Manufactured,
) -> Vec<FieldError> {
    let fields = m.fields();
    let nc = asm.disc.per_node();
    let kind = asm.mesh.kind;
    let quad = match kind {
        ElementKind::Quad4 => gauss_square(4),
        // triangles are rejected by the case validation; the assembly rule keeps this total
        ElementKind::Tri3 => kind.quadrature(),
    };
    let nn = kind.nodes();
    let mut xe = vec![[0.0; 2]; nn];
    // [l2², h1², exact l2², exact h1²] per field
    let mut sums = vec![0.0f64; 4 * fields.len()];
    for c in 0..asm.mesh.local_cells() {
        asm.mesh.cell_coords(c, &mut xe);
        let Some(geo) = Geometry::new(kind, &quad, &xe) else { continue };
        let ue = asm.cell_values(c, a);
        for q in 0..geo.points() {
            let ex = m.exact(geo.x[q], t);
            let at = Interpolated::at(&geo, q, &ue, nc);
            for (f, &(_, off, ncomp)) in fields.iter().enumerate() {
                for i in off..off + ncomp {
                    let (uh, gh) = (at.u[i], at.grad[i]);
                    let w = geo.jxw[q];
                    let (e0, e1, e2) = (uh - ex.u[i], gh[0] - ex.grad[i][0], gh[1] - ex.grad[i][1]);
                    sums[4 * f] += w * e0 * e0;
                    sums[4 * f + 1] += w * (e1 * e1 + e2 * e2);
                    sums[4 * f + 2] += w * ex.u[i] * ex.u[i];
                    sums[4 * f + 3] += w * (ex.grad[i][0].powi(2) + ex.grad[i][1].powi(2));
                }
            }
        }
    }
    debug_assert!(fields.iter().all(|f| f.1 + f.2 <= nc));
    let total = crate::comm::sum_all(world, &sums);
    fields
        .iter()
        .enumerate()
        .map(|(f, &(name, _, _))| FieldError {
            name,
            l2: total[4 * f].sqrt(),
            h1: total[4 * f + 1].sqrt(),
            exact_l2: total[4 * f + 2].sqrt(),
            exact_h1: total[4 * f + 3].sqrt(),
        })
        .collect()
}

/// The errors as summary.json's `mms` object: `{solution, t, phi: {l2, h1, exact_l2, exact_h1}, ...}`.
pub fn errors_json(m: &Manufactured, t: f64, errs: &[FieldError]) -> serde_json::Value {
    let mut o = serde_json::json!({ "solution": m.name(), "t": t });
    for e in errs {
        o[e.name] =
            serde_json::json!({ "l2": e.l2, "h1": e.h1, "exact_l2": e.exact_l2, "exact_h1": e.exact_h1 });
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::assemble::{Point, Pointwise};
    use crate::model::mms::MmsSource;
    use crate::problem::Term;
    use crate::scene::Scene;

    fn case(solution: &str, extra: &[&str]) -> Case {
        let yaml = format!(
            "domain: {{lower: [0.1, -0.2], upper: [1.3, 0.8]}}\nmesh: {{cells: [8, 8]}}\nbodies: []\n\
             phase_field: {{width: 0.1, heaviside: {{width: 0.25}}, relaxation: {{mobility: 0.7, epsilon: 0.2}}}}\n\
             material: {{shear: 2.0, bulk: 30.0, density: 1.5}}\nbackground: {{density: 0.4, viscosity: 0.3}}\n\
             gravity: [0.2, -1.0]\ntime: {{t_end: 1.0, dt: 0.1}}\nstabilization: none\n\
             mms: {{solution: {solution}, phase_amplitude: 0.3, displacement_amplitude: 0.1, velocity_amplitude: 0.4, frequency: 3.0}}\n"
        );
        let sets: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
        case::parse(&yaml, "mms-test", &sets).unwrap()
    }

    /// `f0 − ∇·f1` of all the scene's terms (the manufactured source included) at the exact
    /// fields, `f1` differentiated by central differences: zero if the generated source is the
    /// strong form of exactly the terms the scene assembles.
    fn strong_residual(scene: &Scene, m: &Manufactured, x: [f64; 2], t: f64, nc: usize) -> (Vec<f64>, f64) {
        let eval = |x: [f64; 2]| {
            let ex = m.exact(x, t);
            let p = Point { t, x, h: 0.1, u: &ex.u[..nc], u_t: &ex.u_t[..nc], grad: &ex.grad[..nc] };
            let (mut f0, mut f1) = (vec![0.0; nc], vec![[0.0; 2]; nc]);
            for term in &scene.terms {
                let t: &dyn Pointwise = match term {
                    Term::Full(b) | Term::Reduced(b) => b.as_ref(),
                };
                t.residual(&p, &mut f0, &mut f1).unwrap();
            }
            (f0, f1)
        };
        let (f0, f1) = eval(x);
        let d = 1e-5;
        let mut r = f0.clone();
        for dir in 0..2 {
            let (mut xp, mut xm) = (x, x);
            xp[dir] += d;
            xm[dir] -= d;
            let (fp, fm) = (eval(xp).1, eval(xm).1);
            for i in 0..nc {
                r[i] -= (fp[i][dir] - fm[i][dir]) / (2.0 * d);
            }
        }
        // scale: the size of the terms that cancel (the source, and the fluxes)
        let scale = m.source(x, t).iter().map(|v| v.abs()).fold(0.0, f64::max)
            + f1.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
        (r, scale)
    }

    #[test]
    fn exact_fields_solve_the_assembled_strong_form() {
        for solution in ["bump", "affine"] {
            for extra in [
                vec![],
                vec!["solver.density=field"],
                vec!["solver.convection=false", "solver.volumetric=full", "phase_field.heaviside.kind=raw"],
                vec!["phase_field.relaxation=null", "gravity=null", "background.viscosity=0"],
            ] {
                let c = case(solution, &extra);
                let m = Manufactured::from_case(&c).unwrap();
                let scene = Scene::from_case(&c);
                let nc = scene.layout.per_node();
                for (x, t) in [([0.3, 0.1], 0.2), ([1.1, 0.7], 0.9), ([0.7, -0.1], 0.0)] {
                    let (r, scale) = strong_residual(&scene, &m, x, t, nc);
                    let worst = r.iter().map(|v| v.abs()).fold(0.0, f64::max);
                    eprintln!(
                        "{solution} {extra:?} at {x:?}, t = {t}: |residual| / scale = {:.1e}",
                        worst / scale
                    );
                    // measured ≤ 4e-10 relative (the central differences of f1)
                    assert!(
                        worst < 1e-7 * scale,
                        "{solution} {extra:?} at {x:?}, t = {t}: residual {r:?} (scale {scale})"
                    );
                    assert!(scale > 1e-2, "{solution}: nothing was checked");
                }
            }
        }
    }

    #[test]
    fn the_check_detects_a_wrong_source() {
        // without the convective term in the physics but with it in the source, the same check fails
        let c = case("bump", &["solver.convection=false"]);
        let mut m = Manufactured::from_case(&c).unwrap();
        m.params.convection = 1.0;
        let mut scene = Scene::from_case(&c);
        scene.terms.pop(); // the scene's own source (last term)
        scene.terms.push(Term::Full(Box::new(MmsSource(m))));
        let (r, scale) = strong_residual(&scene, &m, [0.3, 0.1], 0.2, scene.layout.per_node());
        let worst = r.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(worst > 1e-4 * scale, "a wrong source passed: {r:?}");
    }

    #[test]
    fn exact_maps_stay_invertible_and_start_as_given() {
        for solution in ["bump", "affine"] {
            let c = case(solution, &["mms.displacement_amplitude=0.158"]);
            let m = Manufactured::from_case(&c).unwrap();
            let mut worst = f64::INFINITY;
            for i in 0..=20 {
                for j in 0..=20 {
                    for k in 0..=20 {
                        let x = [0.1 + 1.2 * i as f64 / 20.0, -0.2 + j as f64 / 20.0];
                        let e = m.exact(x, k as f64 * 0.11);
                        let det = e.grad[3][0] * e.grad[4][1] - e.grad[3][1] * e.grad[4][0];
                        worst = worst.min(det);
                        // bound of the case validation: det ∇ξ ≥ 1 − 2π A_u
                        assert!(det >= 1.0 - 2.0 * std::f64::consts::PI * 0.158 - 1e-12);
                        assert!((e.u[0] - 0.5).abs() <= 0.3 + 1e-12);
                    }
                }
            }
            assert!(worst > 0.0);
        }
        // the bump's velocity vanishes on the walls
        let m = Manufactured::from_case(&case("bump", &[])).unwrap();
        for s in [0.0, 0.37, 1.0] {
            for x in [[0.1, -0.2 + s], [1.3, -0.2 + s], [0.1 + 1.2 * s, -0.2], [0.1 + 1.2 * s, 0.8]] {
                let e = m.exact(x, 0.4);
                assert!(e.u[1].abs() < 1e-15 && e.u[2].abs() < 1e-15 && e.u_t[1].abs() < 1e-15);
            }
        }
    }

    #[test]
    fn higher_gauss_rules_integrate_polynomials() {
        for n in [2, 3, 4] {
            let q = gauss_square(n);
            let deg = 2 * n - 1;
            let s: f64 = q
                .points
                .iter()
                .zip(&q.weights)
                .map(|(p, w)| w * p[0].powi(deg as i32 - 1) * p[1].powi(2))
                .sum();
            // ∫∫ x^(deg−1) y² over [−1, 1]² = 2/deg · 2/3 (deg − 1 even)
            assert!((s - 2.0 / deg as f64 * 2.0 / 3.0).abs() < 1e-14, "n = {n}");
        }
    }
}
