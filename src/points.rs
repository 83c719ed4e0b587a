//! Material points: where the material that started at `X` is now, found by inverting ξ.
//!
//! A point is looked for in every cell, whatever φ is there: ξ is the cell's Q1 (or P1)
//! interpolant of its corner values as they are in the local vector (on an adapted mesh the
//! hanging vertices' values are already the constrained ones), and [`invert_cell`] solves
//! `ξ(r) = X` in closed form. A point is found when some cell of the mesh holds a solution;
//! otherwise it is *not found* (`None`), never a previous position.
//!
//! Where `ξ(x) = X` has several solutions (a folded map out in the background; and the same
//! point found in every cell around an edge or a vertex), the one with the largest φ(x) wins,
//! ties by the smallest x, then the smallest y: a choice that depends on the solutions only,
//! not on how the cells are numbered or distributed, so 1 and 2 ranks pick the same one.
use crate::fem::basis::ElementKind;
use crate::mesh::{Discretization, Mesh};
use crate::model::layout::eulerian::{PHI, XI};
use mpi::topology::SimpleCommunicator;

/// How far outside the closed reference cell a solution may lie and still count (it is then
/// moved onto the cell's edge): a point on an edge between two cells is found in both.
pub const EDGE_TOL: f64 = 1e-9;

/// The solutions `r` of `Σ_a N_a(r) y_a = target` in the closed reference cell of `kind`
/// (nodal values `y`, counter-clockwise). A Q1 map has at most two (two only where the cell
/// is folded); a P1 map one. Both eliminations of the bilinear system give a quadratic in one
/// reference coordinate, solved in closed form (no starting guess that could miss a solution)
/// and polished by Newton; a solution is kept when its residual is within round-off of the
/// cell's extent and it lies within [`EDGE_TOL`] of the cell (then clamped onto it). A cell
/// whose values all coincide (no extent) has no solution.
pub fn invert_cell(kind: ElementKind, y: &[[f64; 2]], target: [f64; 2]) -> Vec<[f64; 2]> {
    let nn = kind.nodes();
    let y = &y[..nn];
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for ya in y {
        for k in 0..2 {
            lo[k] = lo[k].min(ya[k]);
            hi[k] = hi[k].max(ya[k]);
        }
    }
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    if !(extent > 0.0 && extent.is_finite() && target.iter().all(|t| t.is_finite())) {
        return vec![];
    }
    // the map is a convex combination of the nodal values: nothing outside their box
    let pad = 1e-6 * extent;
    if (0..2).any(|k| target[k] < lo[k] - pad || target[k] > hi[k] + pad) {
        return vec![];
    }
    match kind {
        ElementKind::Tri3 => invert_p1(y, target, extent).into_iter().collect(),
        ElementKind::Quad4 => invert_q1(y, target, extent),
    }
}

fn cross(u: [f64; 2], w: [f64; 2]) -> f64 {
    u[0] * w[1] - u[1] * w[0]
}

fn invert_p1(y: &[[f64; 2]], target: [f64; 2], extent: f64) -> Option<[f64; 2]> {
    let e1 = [y[1][0] - y[0][0], y[1][1] - y[0][1]];
    let e2 = [y[2][0] - y[0][0], y[2][1] - y[0][1]];
    let det = cross(e1, e2);
    if det.abs() <= 1e-14 * extent * extent {
        return None;
    }
    let p = [target[0] - y[0][0], target[1] - y[0][1]];
    let r = [cross(p, e2) / det, cross(e1, p) / det];
    let tol = EDGE_TOL;
    if r[0] < -tol || r[1] < -tol || r[0] + r[1] > 1.0 + tol {
        return None;
    }
    // onto the closed triangle
    let (mut a, mut b) = (r[0].max(0.0), r[1].max(0.0));
    let s = a + b;
    if s > 1.0 {
        a /= s;
        b /= s;
    }
    Some([a, b])
}

/// The real roots of `a t² + b t + c = 0` (cancellation-free; a linear equation when `a` is
/// negligible against `b` and `c`, which the stable formula covers: one root is then huge).
fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    let scale = a.abs().max(b.abs()).max(c.abs());
    if scale == 0.0 {
        return vec![];
    }
    let mut disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        // a double root perturbed by round-off
        if disc >= -1e-12 * (b * b + (4.0 * a * c).abs()) {
            disc = 0.0;
        } else {
            return vec![];
        }
    }
    let q = -0.5 * (b + if b >= 0.0 { disc.sqrt() } else { -disc.sqrt() });
    let mut out = Vec::with_capacity(2);
    if q != 0.0 {
        out.push(c / q);
        if a != 0.0 {
            out.push(q / a);
        }
    } else if a != 0.0 {
        // b = 0 and c = 0
        out.push(0.0);
    }
    out.retain(|t| t.is_finite());
    out
}

fn invert_q1(y: &[[f64; 2]], target: [f64; 2], extent: f64) -> Vec<[f64; 2]> {
    // ξ(r, s) = m + b r + c s + d r s with the nodes at (∓1, ∓1) counter-clockwise
    let comb = |w: [f64; 4]| {
        [
            0.25 * (w[0] * y[0][0] + w[1] * y[1][0] + w[2] * y[2][0] + w[3] * y[3][0]),
            0.25 * (w[0] * y[0][1] + w[1] * y[1][1] + w[2] * y[2][1] + w[3] * y[3][1]),
        ]
    };
    let m = comb([1.0, 1.0, 1.0, 1.0]);
    let b = comb([-1.0, 1.0, 1.0, -1.0]);
    let c = comb([-1.0, -1.0, 1.0, 1.0]);
    let d = comb([1.0, -1.0, 1.0, -1.0]);
    let p = [m[0] - target[0], m[1] - target[1]];
    let map = |r: [f64; 2]| {
        [
            p[0] + b[0] * r[0] + c[0] * r[1] + d[0] * r[0] * r[1],
            p[1] + b[1] * r[0] + c[1] * r[1] + d[1] * r[0] * r[1],
        ]
    };
    // the other coordinate from the linear equation (p + e t) + o (f + d t) = 0, least squares
    let other = |t: f64, e: [f64; 2], f: [f64; 2]| {
        let w = [f[0] + d[0] * t, f[1] + d[1] * t];
        let ww = w[0] * w[0] + w[1] * w[1];
        if ww <= 1e-24 * extent * extent {
            return None;
        }
        Some(-((p[0] + e[0] * t) * w[0] + (p[1] + e[1] * t) * w[1]) / ww)
    };
    let mut candidates: Vec<[f64; 2]> = Vec::with_capacity(4);
    // eliminating s: (p + b r) × (c + d r) = 0
    for r in quadratic_roots(cross(b, d), cross(p, d) + cross(b, c), cross(p, c)) {
        if let Some(s) = other(r, b, c) {
            candidates.push([r, s]);
        }
    }
    // eliminating r: (p + c s) × (b + d s) = 0
    for s in quadratic_roots(cross(c, d), cross(p, d) + cross(c, b), cross(p, b)) {
        if let Some(r) = other(s, c, b) {
            candidates.push([r, s]);
        }
    }
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(2);
    let lim = 1.0 + EDGE_TOL;
    for mut r in candidates {
        if !(r[0].abs() <= 1.0 + 1e-3 && r[1].abs() <= 1.0 + 1e-3) {
            continue;
        }
        // Newton on the bilinear map: the closed form's round-off to full precision
        for _ in 0..3 {
            let f = map(r);
            let jr = [b[0] + d[0] * r[1], b[1] + d[1] * r[1]];
            let js = [c[0] + d[0] * r[0], c[1] + d[1] * r[0]];
            let det = cross(jr, js);
            if det.abs() <= 1e-14 * extent * extent {
                break;
            }
            let dr = [cross(f, js) / det, cross(jr, f) / det];
            r = [r[0] - dr[0], r[1] - dr[1]];
            if dr[0].abs().max(dr[1].abs()) < 1e-15 {
                break;
            }
        }
        let f = map(r);
        if !(f[0].abs().max(f[1].abs()) <= 1e-10 * extent && r[0].abs() <= lim && r[1].abs() <= lim) {
            continue;
        }
        let r = [r[0].clamp(-1.0, 1.0), r[1].clamp(-1.0, 1.0)];
        if out.iter().all(|q| (q[0] - r[0]).abs().max((q[1] - r[1]).abs()) > 1e-7) {
            out.push(r);
        }
    }
    out
}

/// A solution of `ξ(x) = X`: where, and φ there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Found {
    pub x: [f64; 2],
    pub phi: f64,
}

impl Found {
    /// Whether `self` is preferred to `other`: the larger φ, then the smaller x, then y.
    fn better_than(&self, other: &Found) -> bool {
        (self.phi, -self.x[0], -self.x[1]) > (other.phi, -other.x[0], -other.x[1])
    }
}

/// One cell's corner values (the first `kind.nodes()` entries): ξ, the spatial position x and φ.
#[derive(Debug, Clone, Copy, Default)]
pub struct CellValues {
    pub xi: [[f64; 2]; 4],
    pub x: [[f64; 2]; 4],
    pub phi: [f64; 4],
}

/// The preferred solution of `ξ(x) = X` over `cells` (module documentation), `None` if none
/// of them holds one.
pub fn locate_in(
    kind: ElementKind,
    cells: impl IntoIterator<Item = CellValues>,
    target: [f64; 2],
) -> Option<Found> {
    let nn = kind.nodes();
    let (mut n, mut dn) = ([0.0; 4], [[0.0; 2]; 4]);
    let mut best: Option<Found> = None;
    for cell in cells {
        for r in invert_cell(kind, &cell.xi[..nn], target) {
            kind.shape(r, &mut n, &mut dn);
            let mut f = Found { x: [0.0; 2], phi: 0.0 };
            for a in 0..nn {
                f.x[0] += n[a] * cell.x[a][0];
                f.x[1] += n[a] * cell.x[a][1];
                f.phi += n[a] * cell.phi[a];
            }
            if best.is_none_or(|b| f.better_than(&b)) {
                best = Some(f);
            }
        }
    }
    best
}

/// [`locate_in`] the cells of this rank, every one whatever φ is there, with the values of the
/// local vector `u`.
pub fn locate_local(mesh: &Mesh, disc: &Discretization, u: &[f64], target: [f64; 2]) -> Option<Found> {
    let nn = mesh.kind.nodes();
    let cells = (0..mesh.local_cells()).map(|c| {
        let mut v = CellValues::default();
        for (a, &vtx) in mesh.cell(c).iter().enumerate().take(nn) {
            let o = disc.vertex_offset[vtx];
            v.xi[a] = [u[o + XI], u[o + XI + 1]];
            v.x[a] = mesh.coords[vtx];
            v.phi[a] = u[o + PHI];
        }
        v
    });
    locate_in(mesh.kind, cells, target)
}

/// [`locate_local`] over all ranks (collective): each point's preferred solution over the
/// whole mesh, `None` where no cell of any rank holds one (the point is not found).
pub fn locate(
    world: &SimpleCommunicator,
    mesh: &Mesh,
    disc: &Discretization,
    u: &[f64],
    targets: &[[f64; 2]],
) -> Vec<Option<[f64; 2]>> {
    let local: Vec<Option<Found>> = targets.iter().map(|t| locate_local(mesh, disc, u, *t)).collect();
    // the largest φ, then among the ranks that hold it the smallest x, then y
    let phi: Vec<f64> = local.iter().map(|c| c.map_or(f64::NEG_INFINITY, |f| f.phi)).collect();
    let phi = crate::comm::max_all(world, &phi);
    let top = |i: usize| local[i].filter(|f| f.phi >= phi[i]);
    let x0: Vec<f64> = (0..targets.len()).map(|i| top(i).map_or(f64::INFINITY, |f| f.x[0])).collect();
    let x0 = crate::comm::min_all(world, &x0);
    let x1: Vec<f64> = (0..targets.len())
        .map(|i| top(i).filter(|f| f.x[0] <= x0[i]).map_or(f64::INFINITY, |f| f.x[1]))
        .collect();
    let x1 = crate::comm::min_all(world, &x1);
    (0..targets.len()).map(|i| (phi[i] > f64::NEG_INFINITY).then_some([x0[i], x1[i]])).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Q1 map of nodal values `y` at `r`.
    fn forward(y: &[[f64; 2]], r: [f64; 2]) -> [f64; 2] {
        let (mut n, mut dn) = ([0.0; 4], [[0.0; 2]; 4]);
        ElementKind::Quad4.shape(r, &mut n, &mut dn);
        (0..4).fold([0.0, 0.0], |x, a| [x[0] + n[a] * y[a][0], x[1] + n[a] * y[a][1]])
    }

    fn close(a: [f64; 2], b: [f64; 2], tol: f64) -> bool {
        (a[0] - b[0]).abs().max((a[1] - b[1]).abs()) <= tol
    }

    #[test]
    fn inverts_a_skewed_cell_inside_on_its_edges_and_corners() {
        // a sheared, stretched cell of a deformed reference map (no two opposite sides parallel)
        let y = [[0.10, 0.20], [0.31, 0.24], [0.36, 0.47], [0.05, 0.41]];
        for r0 in [
            [0.3, -0.6],
            [0.0, 0.0],
            [-0.95, 0.9],
            // on the edges and at the corners: the point between two cells is in both
            [1.0, 0.25],
            [-1.0, -0.4],
            [0.7, 1.0],
            [-0.2, -1.0],
            [1.0, 1.0],
            [-1.0, -1.0],
        ] {
            let x = forward(&y, r0);
            let r = invert_cell(ElementKind::Quad4, &y, x);
            assert_eq!(r.len(), 1, "{r0:?}: {r:?}");
            assert!(close(r[0], r0, 1e-12), "{r0:?}: {:?}", r[0]);
            assert!(r[0].iter().all(|v| v.abs() <= 1.0), "clamped onto the cell: {:?}", r[0]);
        }
        // just outside an edge (1e-6 of the reference cell): not this cell's
        assert!(invert_cell(ElementKind::Quad4, &y, forward(&y, [1.0 + 1e-6, 0.1])).is_empty());
        // inside the nodal values' box but outside the cell
        assert!(invert_cell(ElementKind::Quad4, &y, [0.33, 0.22]).is_empty());
        // far outside
        assert!(invert_cell(ElementKind::Quad4, &y, [5.0, 5.0]).is_empty());
    }

    #[test]
    fn inverts_axis_aligned_parallelogram_and_degenerate_cells() {
        // a rectangle (no rs term: both quadratics degenerate to linear equations)
        let y = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]];
        let r = invert_cell(ElementKind::Quad4, &y, [1.5, 0.25]);
        assert_eq!(r.len(), 1);
        assert!(close(r[0], [0.5, -0.5], 1e-14), "{r:?}");
        // on the edge x = 2 of this cell and of its right neighbour
        let right = [[2.0, 0.0], [4.0, 0.0], [4.0, 1.0], [2.0, 1.0]];
        let a = invert_cell(ElementKind::Quad4, &y, [2.0, 0.75]);
        let b = invert_cell(ElementKind::Quad4, &right, [2.0, 0.75]);
        assert_eq!((a.len(), b.len()), (1, 1));
        assert!(close(a[0], [1.0, 0.5], 1e-14) && close(b[0], [-1.0, 0.5], 1e-14), "{a:?} {b:?}");
        // a parallelogram
        let y = [[0.0, 0.0], [1.0, 0.5], [1.5, 1.5], [0.5, 1.0]];
        let x = forward(&y, [-0.3, 0.8]);
        assert!(close(invert_cell(ElementKind::Quad4, &y, x)[0], [-0.3, 0.8], 1e-13));
        // a cell collapsed to a point: nothing to invert
        let p = [[0.5, 0.5]; 4];
        assert!(invert_cell(ElementKind::Quad4, &p, [0.5, 0.5]).is_empty());
    }

    #[test]
    fn finds_both_solutions_of_a_folded_cell() {
        // ξ(r, s) = (r s, r + s): folded along r = s, every value it takes off the fold twice
        let y = [[1.0, -2.0], [-1.0, 0.0], [1.0, 2.0], [-1.0, 0.0]];
        let x = forward(&y, [0.5, -0.5]);
        let r = invert_cell(ElementKind::Quad4, &y, x);
        assert_eq!(r.len(), 2, "{r:?}");
        for q in &r {
            assert!(close(forward(&y, *q), x, 1e-12), "{q:?}");
        }
        assert!(r.iter().any(|q| close(*q, [0.5, -0.5], 1e-12)), "{r:?}");
        assert!(r.iter().any(|q| close(*q, [-0.5, 0.5], 1e-12)), "{r:?}");
    }

    /// A 3 × 2 grid of unit cells on [0, 3] × [0, 2] whose ξ is x − u(x), u a smooth shift and
    /// shear sampled at the vertices, φ = 1 in the left column of cells only.
    fn grid() -> Vec<CellValues> {
        let u = |x: [f64; 2]| [0.2 + 0.05 * x[1] + 0.02 * x[0] * x[1], -0.1 + 0.03 * x[0] * x[0]];
        let mut cells = Vec::new();
        for j in 0..2 {
            for i in 0..3 {
                let (x0, y0) = (i as f64, j as f64);
                let mut v = CellValues::default();
                for (a, d) in [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]].iter().enumerate() {
                    let x = [x0 + d[0], y0 + d[1]];
                    let ua = u(x);
                    v.x[a] = x;
                    v.xi[a] = [x[0] - ua[0], x[1] - ua[1]];
                    v.phi[a] = if x[0] <= 1.0 { 1.0 } else { 0.0 };
                }
                cells.push(v);
            }
        }
        cells
    }

    #[test]
    fn locates_in_any_cell_on_shared_edges_and_reports_points_outside_every_cell() {
        let cells = grid();
        let k = ElementKind::Quad4;
        // inside a cell where φ = 0 (the old search skipped those)
        let c = &cells[5];
        let r0 = [0.3, -0.2];
        let target = forward(&c.xi, r0);
        let f = locate_in(k, cells.iter().copied(), target).expect("found");
        let want = forward(&c.x, r0);
        assert!(close(f.x, want, 1e-12), "{f:?} vs {want:?}");
        // the middle of the edge x = 2 shared by cells 1 and 2 (ξ is linear along it, the
        // mean of its end values), and the vertex (1, 1) shared by four cells: found in every
        // one of them at the same place, whatever order the cells come in
        let edge =
            [(cells[1].xi[1][0] + cells[1].xi[2][0]) / 2.0, (cells[1].xi[1][1] + cells[1].xi[2][1]) / 2.0];
        for (target, want) in [(edge, [2.0, 0.5]), (cells[0].xi[2], [1.0, 1.0])] {
            let holders = cells.iter().filter(|c| !invert_cell(k, &c.xi, target).is_empty()).count();
            assert!(holders >= 2, "{target:?} in {holders} cells");
            let f = locate_in(k, cells.iter().copied(), target).expect("found");
            let g = locate_in(k, cells.iter().rev().copied(), target).expect("found");
            assert!(close(f.x, want, 1e-12) && close(g.x, want, 1e-12), "{f:?} {g:?} vs {want:?}");
        }
        // left of the image of the boundary x = 0 (ξ_x = −0.245 where ξ_y = 1): outside every
        // cell, as is a point beyond the grid's top
        assert_eq!(locate_in(k, cells.iter().copied(), [-0.3, 1.0]), None);
        assert_eq!(locate_in(k, cells.iter().copied(), [1.0, 2.5]), None);
        assert_eq!(locate_in(k, std::iter::empty(), [1.0, 1.0]), None);
    }

    #[test]
    fn several_solutions_prefer_the_solid_whatever_the_cell_order() {
        // the same ξ in a solid cell and in a background cell far away (a folded background)
        let mut solid = CellValues::default();
        let mut background = CellValues::default();
        for (a, d) in [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]].iter().enumerate() {
            solid.xi[a] = *d;
            solid.x[a] = *d;
            solid.phi[a] = 0.9;
            background.xi[a] = *d;
            background.x[a] = [d[0] - 5.0, d[1]];
            background.phi[a] = 0.1;
        }
        let k = ElementKind::Quad4;
        for cells in [[solid, background], [background, solid]] {
            let f = locate_in(k, cells, [0.25, 0.5]).expect("found");
            assert!(close(f.x, [0.25, 0.5], 1e-14) && (f.phi - 0.9).abs() < 1e-14, "{f:?}");
        }
        // equal φ: the lower x
        background.phi = [0.9; 4];
        for cells in [[solid, background], [background, solid]] {
            let f = locate_in(k, cells, [0.25, 0.5]).expect("found");
            assert!(close(f.x, [-4.75, 0.5], 1e-14), "{f:?}");
        }
    }

    #[test]
    fn inverts_p1() {
        let y = [[0.1, 0.0], [1.0, 0.3], [0.2, 0.9]];
        let r = invert_cell(ElementKind::Tri3, &y, [0.5, 0.4]);
        assert_eq!(r.len(), 1);
        let x = [
            y[0][0] + r[0][0] * (y[1][0] - y[0][0]) + r[0][1] * (y[2][0] - y[0][0]),
            y[0][1] + r[0][0] * (y[1][1] - y[0][1]) + r[0][1] * (y[2][1] - y[0][1]),
        ];
        assert!(close(x, [0.5, 0.4], 1e-14));
        // on the edge from node 1 to node 2
        let r = invert_cell(ElementKind::Tri3, &y, [0.6, 0.6]);
        assert_eq!(r.len(), 1);
        assert!((r[0][0] + r[0][1] - 1.0).abs() < 1e-14, "{r:?}");
        assert!(invert_cell(ElementKind::Tri3, &y, [0.95, 0.85]).is_empty());
    }

    #[test]
    fn prefers_the_larger_phi_then_the_lower_position() {
        let f = |phi, x, y| Found { x: [x, y], phi };
        assert!(f(0.9, 0.5, 0.5).better_than(&f(0.1, 0.0, 0.0)));
        assert!(f(0.5, 0.1, 0.9).better_than(&f(0.5, 0.2, 0.0)));
        assert!(f(0.5, 0.1, 0.2).better_than(&f(0.5, 0.1, 0.3)));
        assert!(!f(0.5, 0.1, 0.2).better_than(&f(0.5, 0.1, 0.2)));
    }
}
