//! Pointwise physics → element residual and exact element Jacobian.
//!
//! A term supplies, at each quadrature point, `f0` (coefficient of the test function) and `f1`
//! (coefficient of its gradient) and their exact derivatives, as in PETSc's PetscDS:
//! `R_{a,i} = Σ_q w_q [N_a f0_i + ∂_d N_a f1_{i,d}]`, and the Jacobian blocks
//! `g0 = ∂f0/∂u (+ shift ∂f0/∂u_t)`, `g1 = ∂f0/∂∇u`, `g2 = ∂f1/∂u`, `g3 = ∂f1/∂∇u`.
use super::basis::Geometry;

/// A pointwise failure: the state is outside the model's domain (e.g. `det ∇ξ ≤ 0`).
/// TS answers it by retrying a smaller step.
#[derive(Debug, Clone, PartialEq)]
pub struct DomainError {
    pub message: String,
    pub x: [f64; 2],
}

impl std::fmt::Display for DomainError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} at x = ({:.6e}, {:.6e})", self.message, self.x[0], self.x[1])
    }
}

/// Field values at one quadrature point. Components are the node's dofs in section order.
pub struct Point<'a> {
    pub t: f64,
    pub x: [f64; 2],
    /// Size of the cell the point lies in (√area), for mesh-tied coefficients.
    pub h: f64,
    pub u: &'a [f64],
    pub u_t: &'a [f64],
    /// `grad[i] = ∇u_i`
    pub grad: &'a [[f64; 2]],
}

/// Pointwise Jacobian blocks, dense over components (`nc` of them).
pub struct PointJacobian {
    pub nc: usize,
    /// `g0[i*nc + j] = ∂f0_i/∂u_j + shift ∂f0_i/∂(u_t)_j`
    pub g0: Vec<f64>,
    /// `g1[(i*nc + j)*2 + d] = ∂f0_i/∂(∂_d u_j)`
    pub g1: Vec<f64>,
    /// `g2[(i*2 + d)*nc + j] = ∂f1_{i,d}/∂u_j`
    pub g2: Vec<f64>,
    /// `g3[((i*2 + d)*nc + j)*2 + e] = ∂f1_{i,d}/∂(∂_e u_j)`
    pub g3: Vec<f64>,
}

impl PointJacobian {
    pub fn new(nc: usize) -> Self {
        PointJacobian {
            nc,
            g0: vec![0.0; nc * nc],
            g1: vec![0.0; nc * nc * 2],
            g2: vec![0.0; nc * nc * 2],
            g3: vec![0.0; nc * nc * 4],
        }
    }
    fn clear(&mut self) {
        for g in [&mut self.g0, &mut self.g1, &mut self.g2, &mut self.g3] {
            g.iter_mut().for_each(|v| *v = 0.0);
        }
    }
    #[inline]
    pub fn add_g0(&mut self, i: usize, j: usize, v: f64) {
        self.g0[i * self.nc + j] += v;
    }
    #[inline]
    pub fn add_g1(&mut self, i: usize, j: usize, d: usize, v: f64) {
        self.g1[(i * self.nc + j) * 2 + d] += v;
    }
    #[inline]
    pub fn add_g2(&mut self, i: usize, d: usize, j: usize, v: f64) {
        self.g2[(i * 2 + d) * self.nc + j] += v;
    }
    #[inline]
    pub fn add_g3(&mut self, i: usize, d: usize, j: usize, e: usize, v: f64) {
        self.g3[((i * 2 + d) * self.nc + j) * 2 + e] += v;
    }
}

/// One term of a residual, evaluated pointwise. Terms add up; a scene assembles only the terms
/// it asks for.
pub trait Pointwise {
    /// Adds this term's `f0[i]` and `f1[i][d]` at a point.
    fn residual(&self, p: &Point, f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError>;
    /// Adds this term's exact derivatives at a point (`shift` = ∂u_t/∂u of the time integrator).
    fn jacobian(&self, p: &Point, shift: f64, g: &mut PointJacobian) -> Result<(), DomainError>;
}

/// Reusable scratch for the element loop (no allocation per cell).
pub struct Workspace {
    nc: usize,
    u: Vec<f64>,
    u_t: Vec<f64>,
    grad: Vec<[f64; 2]>,
    f0: Vec<f64>,
    f1: Vec<[f64; 2]>,
    g: PointJacobian,
    /// Component pairs `i*nc + j` with a nonzero block at the current point.
    pairs: Vec<usize>,
}

impl Workspace {
    pub fn new(nc: usize) -> Self {
        Workspace {
            nc,
            u: vec![0.0; nc],
            u_t: vec![0.0; nc],
            grad: vec![[0.0; 2]; nc],
            f0: vec![0.0; nc],
            f1: vec![[0.0; 2]; nc],
            g: PointJacobian::new(nc),
            pairs: Vec::with_capacity(nc * nc),
        }
    }

    /// Interpolates values, rates and gradients at point `q` of `geo` into the workspace.
    fn interpolate(&mut self, geo: &Geometry, q: usize, ue: &[f64], ue_t: &[f64]) {
        super::interp::interpolate(&geo.n[q], &geo.dn[q], geo.nodes, ue, &mut self.u, &mut self.grad);
        super::interp::values(&geo.n[q], geo.nodes, ue_t, &mut self.u_t);
    }
}

/// Adds the terms' element residual `re` (node-major, `a*nc + i`) and, if asked, the exact element
/// Jacobian `ke` (row-major, `(a*nc+i) × (b*nc+j)`) integrated with the rule behind `geo`.
#[allow(clippy::too_many_arguments)]
pub fn element_residual_jacobian(
    geo: &Geometry,
    terms: &[&dyn Pointwise],
    ws: &mut Workspace,
    t: f64,
    ue: &[f64],
    ue_t: &[f64],
    shift: f64,
    re: &mut [f64],
    mut ke: Option<&mut [f64]>,
) -> Result<(), DomainError> {
    let nc = ws.nc;
    let nn = geo.nodes;
    let ndof = nn * nc;
    for q in 0..geo.points() {
        ws.interpolate(geo, q, ue, ue_t);
        let w = geo.jxw[q];
        let (n, dn) = (&geo.n[q], &geo.dn[q]);
        let point = Point { t, x: geo.x[q], h: geo.h, u: &ws.u, u_t: &ws.u_t, grad: &ws.grad };
        ws.f0.iter_mut().for_each(|v| *v = 0.0);
        ws.f1.iter_mut().for_each(|v| *v = [0.0; 2]);
        for term in terms {
            term.residual(&point, &mut ws.f0, &mut ws.f1)?;
        }
        for a in 0..nn {
            for i in 0..nc {
                re[a * nc + i] += w * (n[a] * ws.f0[i] + dn[a][0] * ws.f1[i][0] + dn[a][1] * ws.f1[i][1]);
            }
        }
        let Some(ke) = ke.as_deref_mut() else { continue };
        ws.g.clear();
        for term in terms {
            term.jacobian(&point, shift, &mut ws.g)?;
        }
        let g = &ws.g;
        // Physics couples few component pairs: visit only those (the blocks are dense in nodes).
        ws.pairs.clear();
        for ij in 0..nc * nc {
            let (i, j) = (ij / nc, ij % nc);
            let any = g.g0[ij] != 0.0
                || g.g1[ij * 2] != 0.0
                || g.g1[ij * 2 + 1] != 0.0
                || (0..2).any(|d| {
                    let id = (i * 2 + d) * nc + j;
                    g.g2[id] != 0.0 || g.g3[id * 2] != 0.0 || g.g3[id * 2 + 1] != 0.0
                });
            if any {
                ws.pairs.push(ij);
            }
        }
        for &ij in &ws.pairs {
            let (i, j) = (ij / nc, ij % nc);
            let (g0, g1) = (g.g0[ij], [g.g1[ij * 2], g.g1[ij * 2 + 1]]);
            let id = [i * 2 * nc + j, (i * 2 + 1) * nc + j];
            let g2 = [g.g2[id[0]], g.g2[id[1]]];
            let g3 = [[g.g3[id[0] * 2], g.g3[id[0] * 2 + 1]], [g.g3[id[1] * 2], g.g3[id[1] * 2 + 1]]];
            for b in 0..nn {
                // the trial function's contribution, then the test function's
                let (nb, db) = (n[b], dn[b]);
                let c0 = w * (g0 * nb + g1[0] * db[0] + g1[1] * db[1]);
                let c1 = [
                    w * (g2[0] * nb + g3[0][0] * db[0] + g3[0][1] * db[1]),
                    w * (g2[1] * nb + g3[1][0] * db[0] + g3[1][1] * db[1]),
                ];
                for a in 0..nn {
                    ke[(a * nc + i) * ndof + b * nc + j] += n[a] * c0 + dn[a][0] * c1[0] + dn[a][1] * c1[1];
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod testing {
    //! Finite-difference check of an element Jacobian, shared by every physics' tests.
    use super::*;
    use crate::fem::{ElementKind, Geometry};

    /// Largest |K − K_fd| / max(1, |K|) over the element, with `ue_t = (ue − u_old) · shift`.
    #[allow(clippy::too_many_arguments)] // reason: a test helper mirroring element_residual_jacobian's inputs
    pub fn max_jacobian_error(
        kind: ElementKind,
        xe: &[[f64; 2]],
        terms: &[&dyn Pointwise],
        nc: usize,
        ue: &[f64],
        u_old: &[f64],
        shift: f64,
        t: f64,
    ) -> f64 {
        let geo = Geometry::new(kind, &kind.quadrature(), xe).unwrap();
        let ndof = kind.nodes() * nc;
        let mut ws = Workspace::new(nc);
        let rate = |u: &[f64]| u.iter().zip(u_old).map(|(a, b)| (a - b) * shift).collect::<Vec<_>>();
        let mut re = vec![0.0; ndof];
        let mut ke = vec![0.0; ndof * ndof];
        element_residual_jacobian(&geo, terms, &mut ws, t, ue, &rate(ue), shift, &mut re, Some(&mut ke))
            .unwrap();
        let mut worst: f64 = 0.0;
        for col in 0..ndof {
            let h = 1e-6 * (1.0 + ue[col].abs());
            let (mut up, mut um) = (ue.to_vec(), ue.to_vec());
            up[col] += h;
            um[col] -= h;
            let (mut rp, mut rm) = (vec![0.0; ndof], vec![0.0; ndof]);
            element_residual_jacobian(&geo, terms, &mut ws, t, &up, &rate(&up), shift, &mut rp, None)
                .unwrap();
            element_residual_jacobian(&geo, terms, &mut ws, t, &um, &rate(&um), shift, &mut rm, None)
                .unwrap();
            for row in 0..ndof {
                let fd = (rp[row] - rm[row]) / (2.0 * h);
                let k = ke[row * ndof + col];
                worst = worst.max((k - fd).abs() / k.abs().max(1.0));
            }
        }
        worst
    }
}
