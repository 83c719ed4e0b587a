//! Reference elements: Q1 on quadrilaterals (2×2 Gauss) and P1 on triangles (3-point rule).
//!
//! Nodes are numbered counter-clockwise. The mesh layer orders each cell's vertices that way.

/// The element type is a parameter of the discretization, not a property of the code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementKind {
    /// Bilinear quadrilateral, nodes (−1,−1), (1,−1), (1,1), (−1,1).
    Quad4,
    /// Linear triangle, nodes (0,0), (1,0), (0,1).
    Tri3,
}

/// A quadrature rule on the reference element.
#[derive(Debug, Clone)]
pub struct Quadrature {
    pub points: Vec<[f64; 2]>,
    pub weights: Vec<f64>,
}

impl ElementKind {
    pub fn nodes(self) -> usize {
        match self {
            ElementKind::Quad4 => 4,
            ElementKind::Tri3 => 3,
        }
    }

    /// Reference node coordinates.
    pub fn node_coords(self) -> &'static [[f64; 2]] {
        match self {
            ElementKind::Quad4 => &[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]],
            ElementKind::Tri3 => &[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
        }
    }

    /// Shape functions `N_a(ξ)` and their reference gradients `∂N_a/∂ξ`.
    pub fn shape(self, p: [f64; 2], n: &mut [f64], dn: &mut [[f64; 2]]) {
        match self {
            ElementKind::Quad4 => {
                for (a, c) in self.node_coords().iter().enumerate() {
                    let (sx, sy) = (1.0 + c[0] * p[0], 1.0 + c[1] * p[1]);
                    n[a] = 0.25 * sx * sy;
                    dn[a] = [0.25 * c[0] * sy, 0.25 * c[1] * sx];
                }
            }
            ElementKind::Tri3 => {
                n[0] = 1.0 - p[0] - p[1];
                n[1] = p[0];
                n[2] = p[1];
                dn[0] = [-1.0, -1.0];
                dn[1] = [1.0, 0.0];
                dn[2] = [0.0, 1.0];
            }
        }
    }

    /// Inverts the isoparametric map `Σ_a N_a(r) y_a = target` of one cell with nodal values
    /// `y` (vertex positions, or nodal ξ): the reference point `r`, if it lies in the reference
    /// cell (tolerance 1e-8). A bounding-box test skips far cells; Newton from the centroid.
    pub fn invert(self, y: &[[f64; 2]], target: [f64; 2]) -> Option<[f64; 2]> {
        let nn = self.nodes();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for ya in &y[..nn] {
            for k in 0..2 {
                lo[k] = lo[k].min(ya[k]);
                hi[k] = hi[k].max(ya[k]);
            }
        }
        let pad = 1e-9 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
        if (0..2).any(|k| target[k] < lo[k] - pad || target[k] > hi[k] + pad) {
            return None;
        }
        let (mut n, mut dn) = ([0.0; 4], [[0.0; 2]; 4]);
        let mut r = match self {
            ElementKind::Quad4 => [0.0, 0.0],
            ElementKind::Tri3 => [1.0 / 3.0, 1.0 / 3.0],
        };
        let mut converged = false;
        for _ in 0..20 {
            self.shape(r, &mut n, &mut dn);
            let mut res = [-target[0], -target[1]];
            let mut jac = [[0.0; 2]; 2];
            for a in 0..nn {
                for k in 0..2 {
                    res[k] += n[a] * y[a][k];
                    for j in 0..2 {
                        jac[k][j] += dn[a][j] * y[a][k];
                    }
                }
            }
            let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
            if det.abs() < 1e-300 {
                break;
            }
            let dr = [
                (jac[1][1] * res[0] - jac[0][1] * res[1]) / det,
                (-jac[1][0] * res[0] + jac[0][0] * res[1]) / det,
            ];
            r = [r[0] - dr[0], r[1] - dr[1]];
            if dr[0].abs().max(dr[1].abs()) < 1e-13 {
                converged = true;
                break;
            }
        }
        let tol = 1e-8;
        let inside = match self {
            ElementKind::Quad4 => r.iter().all(|v| v.abs() <= 1.0 + tol),
            ElementKind::Tri3 => r[0] >= -tol && r[1] >= -tol && r[0] + r[1] <= 1.0 + tol,
        };
        (converged && inside).then_some(r)
    }

    /// Full rule: exact for the mass matrix of Q1 (2×2 Gauss) / degree 2 on triangles.
    pub fn quadrature(self) -> Quadrature {
        match self {
            ElementKind::Quad4 => {
                let g = 1.0 / 3f64.sqrt();
                Quadrature { points: vec![[-g, -g], [g, -g], [g, g], [-g, g]], weights: vec![1.0; 4] }
            }
            ElementKind::Tri3 => Quadrature {
                points: vec![[1.0 / 6.0, 1.0 / 6.0], [2.0 / 3.0, 1.0 / 6.0], [1.0 / 6.0, 2.0 / 3.0]],
                weights: vec![1.0 / 6.0; 3],
            },
        }
    }

    /// An `n`-point Gauss–Legendre rule per direction: `n × n` points on the square, and on the
    /// triangle the collapsed (Duffy) rule `(u, v) ↦ (u, v(1 − u))` with weight `(1 − u)`. Exact
    /// for degree `2n − 1` per direction (square) and total degree `2n − 2` (triangle). For
    /// integrands that the full rule does not resolve: the diagnostic mass `∫ H(φ) ρ_s det ∇ξ`,
    /// whose `H` turns from 0 to 1 within a fraction of a cell (formulation §8).
    pub fn gauss_quadrature(self, n: usize) -> Quadrature {
        let (g, w) = gauss_legendre(n);
        let mut q = Quadrature { points: Vec::with_capacity(n * n), weights: Vec::with_capacity(n * n) };
        for (gi, wi) in g.iter().zip(&w) {
            for (gj, wj) in g.iter().zip(&w) {
                match self {
                    ElementKind::Quad4 => {
                        q.points.push([*gi, *gj]);
                        q.weights.push(wi * wj);
                    }
                    ElementKind::Tri3 => {
                        // [−1, 1] → [0, 1], then collapse the square onto the triangle
                        let (u, v) = (0.5 * (gi + 1.0), 0.5 * (gj + 1.0));
                        q.points.push([u, v * (1.0 - u)]);
                        q.weights.push(0.25 * wi * wj * (1.0 - u));
                    }
                }
            }
        }
        q
    }

    /// One-point rule (centroid): selective reduced integration of volumetric terms.
    pub fn reduced_quadrature(self) -> Quadrature {
        match self {
            ElementKind::Quad4 => Quadrature { points: vec![[0.0, 0.0]], weights: vec![4.0] },
            ElementKind::Tri3 => Quadrature { points: vec![[1.0 / 3.0, 1.0 / 3.0]], weights: vec![0.5] },
        }
    }
}

/// Shape values and physical gradients at the quadrature points of one cell.
#[derive(Debug, Clone)]
pub struct Geometry {
    pub nodes: usize,
    /// `n[q][a]`
    pub n: Vec<[f64; 4]>,
    /// `dn[q][a]` = ∇ₓ N_a at point q
    pub dn: Vec<[[f64; 2]; 4]>,
    /// physical position of point q
    pub x: Vec<[f64; 2]>,
    /// weight × |det ∂x/∂ξ|
    pub jxw: Vec<f64>,
    /// Cell size √area (√(2·area) on triangles: the leg of a right triangle).
    pub h: f64,
}

impl Geometry {
    /// Isoparametric map of the cell with vertex coordinates `xe` (counter-clockwise).
    /// Returns `None` for a degenerate or inverted cell.
    pub fn new(kind: ElementKind, quad: &Quadrature, xe: &[[f64; 2]]) -> Option<Geometry> {
        let nn = kind.nodes();
        let mut g = Geometry {
            nodes: nn,
            n: Vec::with_capacity(quad.points.len()),
            dn: Vec::with_capacity(quad.points.len()),
            x: Vec::with_capacity(quad.points.len()),
            jxw: Vec::with_capacity(quad.points.len()),
            h: 0.0,
        };
        let mut n = [0.0; 4];
        let mut dr = [[0.0; 2]; 4];
        for (p, w) in quad.points.iter().zip(&quad.weights) {
            kind.shape(*p, &mut n, &mut dr);
            let mut jac = [[0.0; 2]; 2]; // ∂x_i/∂ξ_j
            let mut x = [0.0; 2];
            for a in 0..nn {
                for i in 0..2 {
                    x[i] += n[a] * xe[a][i];
                    for j in 0..2 {
                        jac[i][j] += xe[a][i] * dr[a][j];
                    }
                }
            }
            let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
            #[allow(clippy::neg_cmp_op_on_partial_ord)] // reason: NaN must fail this test too
            if !(det > 0.0) {
                return None;
            }
            let inv = [[jac[1][1] / det, -jac[0][1] / det], [-jac[1][0] / det, jac[0][0] / det]];
            let mut dn = [[0.0; 2]; 4];
            for a in 0..nn {
                // ∇ₓN = J⁻ᵀ ∇_ξ N
                dn[a] = [
                    dr[a][0] * inv[0][0] + dr[a][1] * inv[1][0],
                    dr[a][0] * inv[0][1] + dr[a][1] * inv[1][1],
                ];
            }
            g.n.push(n);
            g.dn.push(dn);
            g.x.push(x);
            g.jxw.push(w * det);
        }
        let area = polygon_area(xe);
        g.h = match kind {
            ElementKind::Quad4 => area.sqrt(),
            ElementKind::Tri3 => (2.0 * area).sqrt(),
        };
        Some(g)
    }

    pub fn points(&self) -> usize {
        self.jxw.len()
    }
}

/// The `n`-point Gauss–Legendre nodes and weights on [−1, 1] (`n` ≥ 1): Newton on the Legendre
/// polynomial from Chebyshev's guesses, to round-off.
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut x, mut w) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            // P_n(z) (p1) and P_{n−1}(z) (p0) by the three-term recurrence, then P_n'(z)
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = p1;
            dp = n as f64 * (z * pn - p0) / (z * z - 1.0);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() < 1e-15 {
                break;
            }
        }
        x[i] = -z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// Shoelace area of a counter-clockwise polygon.
pub fn polygon_area(xe: &[[f64; 2]]) -> f64 {
    let m = xe.len();
    0.5 * (0..m).map(|i| xe[i][0] * xe[(i + 1) % m][1] - xe[(i + 1) % m][0] * xe[i][1]).sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(kind: ElementKind) -> Vec<[f64; 2]> {
        match kind {
            // a skewed convex quad
            ElementKind::Quad4 => vec![[0.1, 0.0], [1.2, 0.2], [1.0, 1.1], [0.0, 0.9]],
            ElementKind::Tri3 => vec![[0.1, 0.0], [1.2, 0.2], [0.3, 1.1]],
        }
    }

    #[test]
    fn gauss_legendre_is_exact_to_degree_2n_minus_1() {
        for n in 1..=8 {
            let (x, w) = gauss_legendre(n);
            for d in 0..2 * n {
                let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(d as i32)).sum();
                let exact = if d % 2 == 1 { 0.0 } else { 2.0 / (d as f64 + 1.0) };
                assert!((q - exact).abs() < 1e-14, "n = {n}, degree {d}: {q} against {exact}");
            }
            // and not beyond: x^(2n) is integrated inexactly
            let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(2 * n as i32)).sum();
            assert!((q - 2.0 / (2 * n + 1) as f64).abs() > 1e-6, "n = {n}");
        }
        assert!((gauss_legendre(2).0[1] - 1.0 / 3f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn gauss_rules_integrate_monomials_on_both_cells() {
        // ∫ x^a y^b over the reference square [−1,1]² and triangle (0,0),(1,0),(0,1)
        let fact = |k: u32| (1..=k).map(f64::from).product::<f64>();
        let integrate = |q: &Quadrature, a: u32, b: u32| -> f64 {
            q.points.iter().zip(&q.weights).map(|(p, w)| w * p[0].powi(a as i32) * p[1].powi(b as i32)).sum()
        };
        let m = |k: u32| if k % 2 == 1 { 0.0 } else { 2.0 / (k as f64 + 1.0) };
        for n in [2, 3, 6] {
            let sq = ElementKind::Quad4.gauss_quadrature(n);
            let tri = ElementKind::Tri3.gauss_quadrature(n);
            for a in 0..(2 * n as u32) {
                for b in 0..(2 * n as u32) {
                    let q = integrate(&sq, a, b);
                    assert!((q - m(a) * m(b)).abs() < 1e-13, "square n = {n}: x^{a} y^{b}");
                    if a + b <= 2 * n as u32 - 2 {
                        let (q, exact) = (integrate(&tri, a, b), fact(a) * fact(b) / fact(a + b + 2));
                        assert!(
                            (q - exact).abs() < 1e-14,
                            "triangle n = {n}: x^{a} y^{b}: {q} against {exact}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn partition_of_unity_and_kronecker() {
        for kind in [ElementKind::Quad4, ElementKind::Tri3] {
            let (mut n, mut dn) = ([0.0; 4], [[0.0; 2]; 4]);
            for (a, c) in kind.node_coords().iter().enumerate() {
                kind.shape(*c, &mut n, &mut dn);
                for b in 0..kind.nodes() {
                    assert_eq!(n[b], if a == b { 1.0 } else { 0.0 });
                }
            }
            kind.shape([0.13, 0.21], &mut n, &mut dn);
            let s: f64 = n[..kind.nodes()].iter().sum();
            let ds: [f64; 2] = [0, 1].map(|i| dn[..kind.nodes()].iter().map(|d| d[i]).sum());
            assert!((s - 1.0).abs() < 1e-15 && ds[0].abs() < 1e-15 && ds[1].abs() < 1e-15);
        }
    }

    #[test]
    fn shape_gradients_match_finite_differences() {
        for kind in [ElementKind::Quad4, ElementKind::Tri3] {
            let p = [0.2, 0.3];
            let (mut n, mut dn) = ([0.0; 4], [[0.0; 2]; 4]);
            let (mut np, mut nm, mut tmp) = ([0.0; 4], [0.0; 4], [[0.0; 2]; 4]);
            kind.shape(p, &mut n, &mut dn);
            let h = 1e-6;
            for j in 0..2 {
                let (mut pp, mut pm) = (p, p);
                pp[j] += h;
                pm[j] -= h;
                kind.shape(pp, &mut np, &mut tmp);
                kind.shape(pm, &mut nm, &mut tmp);
                for a in 0..kind.nodes() {
                    assert!(((np[a] - nm[a]) / (2.0 * h) - dn[a][j]).abs() < 1e-9);
                }
            }
        }
    }

    #[test]
    fn quadrature_integrates_area_and_polynomials() {
        for kind in [ElementKind::Quad4, ElementKind::Tri3] {
            let xe = cell(kind);
            let geo = Geometry::new(kind, &kind.quadrature(), &xe).unwrap();
            let area: f64 = geo.jxw.iter().sum();
            let exact = polygon_area(&xe);
            assert!((area - exact).abs() < 1e-14, "{kind:?}: {area} vs {exact}");
            let red = Geometry::new(kind, &kind.reduced_quadrature(), &xe).unwrap();
            // the one-point rule is exact for area only on affine cells; here check linear x
            let xint: f64 = geo.x.iter().zip(&geo.jxw).map(|(x, w)| x[0] * w).sum();
            let xint_red: f64 = red.x.iter().zip(&red.jxw).map(|(x, w)| x[0] * w).sum();
            if kind == ElementKind::Tri3 {
                assert!((xint - xint_red).abs() < 1e-14);
            }
            // Gauss 2×2 on the reference square integrates ξ²η² exactly (= 4/9)
            if kind == ElementKind::Quad4 {
                let q = kind.quadrature();
                let s: f64 =
                    q.points.iter().zip(&q.weights).map(|(p, w)| w * p[0].powi(2) * p[1].powi(2)).sum();
                assert!((s - 4.0 / 9.0).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn physical_gradients_reproduce_linear_fields() {
        for kind in [ElementKind::Quad4, ElementKind::Tri3] {
            let xe = cell(kind);
            let geo = Geometry::new(kind, &kind.quadrature(), &xe).unwrap();
            let f = |x: [f64; 2]| 0.3 + 1.7 * x[0] - 0.4 * x[1];
            for q in 0..geo.points() {
                let g: [f64; 2] = [0, 1].map(|i| (0..kind.nodes()).map(|a| f(xe[a]) * geo.dn[q][a][i]).sum());
                assert!((g[0] - 1.7).abs() < 1e-13 && (g[1] + 0.4).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn invert_recovers_reference_points() {
        // a skewed quad and a triangle: map known reference points forward, then back
        let quad = [[0.0, 0.0], [2.0, 0.2], [2.3, 1.5], [-0.2, 1.1]];
        let tri = [[0.1, 0.0], [1.0, 0.3], [0.2, 0.9]];
        for (kind, y, r0) in
            [(ElementKind::Quad4, &quad[..], [0.3, -0.6]), (ElementKind::Tri3, &tri[..], [0.2, 0.5])]
        {
            let (mut n, mut dn) = ([0.0; 4], [[0.0; 2]; 4]);
            kind.shape(r0, &mut n, &mut dn);
            let x = (0..kind.nodes()).fold([0.0, 0.0], |x, a| [x[0] + n[a] * y[a][0], x[1] + n[a] * y[a][1]]);
            let r = kind.invert(y, x).expect("inside");
            assert!(
                (r[0] - r0[0]).abs() < 1e-12 && (r[1] - r0[1]).abs() < 1e-12,
                "{kind:?}: {r:?} vs {r0:?}"
            );
            assert_eq!(kind.invert(y, [5.0, 5.0]), None, "{kind:?}: far outside");
        }
        // inside the bounding box but outside the triangle
        assert_eq!(ElementKind::Tri3.invert(&tri, [0.95, 0.85]), None);
    }

    #[test]
    fn inverted_cell_is_rejected() {
        let mut xe = cell(ElementKind::Quad4);
        xe.reverse();
        assert!(Geometry::new(ElementKind::Quad4, &ElementKind::Quad4.quadrature(), &xe).is_none());
    }
}
