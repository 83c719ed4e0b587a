//! Values and gradients of nodal fields at one point of a cell: `u(x) = Σ_a N_a(x) u_a`,
//! `∇u(x) = Σ_a ∇N_a(x) u_a`, summed over the nodes in order (the one interpolation loop).
use super::{ElementKind, Geometry, Quadrature};
use nalgebra::Matrix2;

/// The interpolated components of a node-major element vector `ue` (`ue[a * nc + i]`).
#[derive(Debug, Clone)]
pub struct Interpolated {
    pub u: Vec<f64>,
    pub grad: Vec<[f64; 2]>,
}

/// Writes `u_i = Σ_a n[a] ue[a nc + i]` and `∇u_i = Σ_a dn[a] ue[a nc + i]` into `u`, `grad`
/// (`nc = u.len()`), over the first `nodes` nodes.
pub fn interpolate(
    n: &[f64],
    dn: &[[f64; 2]],
    nodes: usize,
    ue: &[f64],
    u: &mut [f64],
    grad: &mut [[f64; 2]],
) {
    let nc = u.len();
    u.iter_mut().for_each(|v| *v = 0.0);
    grad.iter_mut().for_each(|v| *v = [0.0; 2]);
    for a in 0..nodes {
        for i in 0..nc {
            u[i] += n[a] * ue[a * nc + i];
            grad[i][0] += dn[a][0] * ue[a * nc + i];
            grad[i][1] += dn[a][1] * ue[a * nc + i];
        }
    }
}

/// Writes only the values `u_i = Σ_a n[a] ue[a nc + i]` (`nc = u.len()`).
pub fn values(n: &[f64], nodes: usize, ue: &[f64], u: &mut [f64]) {
    let nc = u.len();
    u.iter_mut().for_each(|v| *v = 0.0);
    for a in 0..nodes {
        for i in 0..nc {
            u[i] += n[a] * ue[a * nc + i];
        }
    }
}

impl Interpolated {
    /// At quadrature point `q` of `geo`, for `nc` components.
    pub fn at(geo: &Geometry, q: usize, ue: &[f64], nc: usize) -> Interpolated {
        let mut out = Interpolated { u: vec![0.0; nc], grad: vec![[0.0; 2]; nc] };
        interpolate(&geo.n[q], &geo.dn[q], geo.nodes, ue, &mut out.u, &mut out.grad);
        out
    }

    /// At the centre of the cell with vertices `xe` (∇u of Q1/P1 there is the cell's mean
    /// gradient of the bilinear part); `None` for a degenerate cell.
    pub fn at_center(kind: ElementKind, xe: &[[f64; 2]], ue: &[f64], nc: usize) -> Option<Interpolated> {
        let center = match kind {
            ElementKind::Quad4 => [0.0, 0.0],
            ElementKind::Tri3 => [1.0 / 3.0, 1.0 / 3.0],
        };
        let geo = Geometry::new(kind, &Quadrature { points: vec![center], weights: vec![1.0] }, xe)?;
        Some(Interpolated::at(&geo, 0, ue, nc))
    }

    pub fn value(&self, c: usize) -> f64 {
        self.u[c]
    }

    /// The 2×2 gradient of the vector field in components `c, c + 1`: `(i, d) = ∂u_{c+i}/∂x_d`.
    pub fn gradient2(&self, c: usize) -> Matrix2<f64> {
        let g = &self.grad;
        Matrix2::new(g[c][0], g[c][1], g[c + 1][0], g[c + 1][1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_a_linear_field_and_its_gradient() {
        // u₀ = 1 + 2x − 3y, u₁ = −x + 0.5y on a skewed quad and a triangle
        let f = |x: [f64; 2]| [1.0 + 2.0 * x[0] - 3.0 * x[1], -x[0] + 0.5 * x[1]];
        for (kind, xe) in [
            (ElementKind::Quad4, vec![[0.0, 0.0], [1.2, 0.1], [1.0, 0.9], [-0.1, 1.1]]),
            (ElementKind::Tri3, vec![[0.0, 0.0], [1.0, 0.2], [0.3, 0.8]]),
        ] {
            let ue: Vec<f64> = xe.iter().flat_map(|x| f(*x)).collect();
            let geo = Geometry::new(kind, &kind.quadrature(), &xe).unwrap();
            for q in 0..geo.points() {
                let p = Interpolated::at(&geo, q, &ue, 2);
                let exact = f(geo.x[q]);
                assert!((p.value(0) - exact[0]).abs() < 1e-13 && (p.value(1) - exact[1]).abs() < 1e-13);
                let g = p.gradient2(0);
                let want = Matrix2::new(2.0, -3.0, -1.0, 0.5);
                assert!((g - want).abs().max() < 1e-12, "{kind:?}: {g} vs {want}");
            }
            let c = Interpolated::at_center(kind, &xe, &ue, 2).unwrap();
            assert!((c.gradient2(0) - Matrix2::new(2.0, -3.0, -1.0, 0.5)).abs().max() < 1e-12);
        }
    }
}
