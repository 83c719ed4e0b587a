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

/// Pointwise Jacobian blocks, dense over components (`nc` of them, at most 8).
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
    /// Bit `i*nc + j`: a term added to the pair `(i, j)`'s `g0`/`g1` (the test function's value)
    /// or to its `g2`/`g3` (its gradient). Physics couples few pairs.
    nonzero_f0: u64,
    nonzero_f1: u64,
}

impl PointJacobian {
    pub fn new(nc: usize) -> Self {
        assert!(nc * nc <= 64, "at most 8 components per node");
        PointJacobian {
            nc,
            g0: vec![0.0; nc * nc],
            g1: vec![0.0; nc * nc * 2],
            g2: vec![0.0; nc * nc * 2],
            g3: vec![0.0; nc * nc * 4],
            nonzero_f0: 0,
            nonzero_f1: 0,
        }
    }
    /// The pairs `i*nc + j` some term added to, in increasing order.
    fn pairs(&self) -> impl Iterator<Item = usize> {
        bits(self.nonzero_f0 | self.nonzero_f1)
    }
    /// Zeroes the pairs that were added to (the others are zero already).
    fn clear(&mut self) {
        let nc = self.nc;
        for ij in self.pairs() {
            let (i, j) = (ij / nc, ij % nc);
            self.g0[ij] = 0.0;
            self.g1[ij * 2..ij * 2 + 2].fill(0.0);
            for d in 0..2 {
                let id = (i * 2 + d) * nc + j;
                self.g2[id] = 0.0;
                self.g3[id * 2..id * 2 + 2].fill(0.0);
            }
        }
        self.nonzero_f0 = 0;
        self.nonzero_f1 = 0;
    }
    /// The block of pair `(i, j)` = `ij`, and whether it has `g0`/`g1` and `g2`/`g3` entries.
    fn pair(&self, ij: usize) -> (PairBlock, bool, bool) {
        let (i, j) = (ij / self.nc, ij % self.nc);
        let id = [i * 2 * self.nc + j, (i * 2 + 1) * self.nc + j];
        let block = PairBlock {
            g0: self.g0[ij],
            g1: [self.g1[ij * 2], self.g1[ij * 2 + 1]],
            g2: [self.g2[id[0]], self.g2[id[1]]],
            g3: [[self.g3[id[0] * 2], self.g3[id[0] * 2 + 1]], [self.g3[id[1] * 2], self.g3[id[1] * 2 + 1]]],
        };
        (block, self.nonzero_f0 >> ij & 1 == 1, self.nonzero_f1 >> ij & 1 == 1)
    }
    #[inline]
    pub fn add_g0(&mut self, i: usize, j: usize, v: f64) {
        self.nonzero_f0 |= 1 << (i * self.nc + j);
        self.g0[i * self.nc + j] += v;
    }
    #[inline]
    pub fn add_g1(&mut self, i: usize, j: usize, d: usize, v: f64) {
        self.nonzero_f0 |= 1 << (i * self.nc + j);
        self.g1[(i * self.nc + j) * 2 + d] += v;
    }
    #[inline]
    pub fn add_g2(&mut self, i: usize, d: usize, j: usize, v: f64) {
        self.nonzero_f1 |= 1 << (i * self.nc + j);
        self.g2[(i * 2 + d) * self.nc + j] += v;
    }
    #[inline]
    pub fn add_g3(&mut self, i: usize, d: usize, j: usize, e: usize, v: f64) {
        self.nonzero_f1 |= 1 << (i * self.nc + j);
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
    /// The element matrix by component pair, `blocks[i*nc + j][a][b]`: contiguous 4×4 blocks
    /// that a point adds to without the node-major layout's strided stores.
    blocks: Vec<[[f64; 4]; 4]>,
    /// Bit `i*nc + j`: some point of the current call added to the pair (to copy into the
    /// element matrix).
    touched: u64,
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
            blocks: vec![[[0.0; 4]; 4]; nc * nc],
            touched: 0,
        }
    }

    /// Interpolates values, rates and gradients at point `q` of `geo` into the workspace.
    fn interpolate(&mut self, geo: &Geometry, q: usize, ue: &[f64], ue_t: &[f64]) {
        super::interp::interpolate(&geo.n[q], &geo.dn[q], geo.nodes, ue, &mut self.u, &mut self.grad);
        super::interp::values(&geo.n[q], geo.nodes, ue_t, &mut self.u_t);
    }
}

/// Adds the terms' element residual to `re` (node-major, `a*nc + i`), if given, and their exact
/// element Jacobian to `ke` (row-major, `(a*nc+i) × (b*nc+j)`), if given, integrated with the rule
/// behind `geo`. The Jacobian alone skips the residual terms: SNES has evaluated the residual
/// at the same state already.
#[allow(clippy::too_many_arguments)]
pub fn element_residual_jacobian(
    geo: &Geometry,
    terms: &[&dyn Pointwise],
    ws: &mut Workspace,
    t: f64,
    ue: &[f64],
    ue_t: &[f64],
    shift: f64,
    mut re: Option<&mut [f64]>,
    ke: Option<&mut [f64]>,
) -> Result<(), DomainError> {
    let nc = ws.nc;
    let nn = geo.nodes;
    let jacobian = ke.is_some();
    ws.touched = 0;
    for q in 0..geo.points() {
        ws.interpolate(geo, q, ue, ue_t);
        let w = geo.jxw[q];
        let (n, dn) = (&geo.n[q], &geo.dn[q]);
        let point = Point { t, x: geo.x[q], h: geo.h, u: &ws.u, u_t: &ws.u_t, grad: &ws.grad };
        if let Some(re) = re.as_deref_mut() {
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
        }
        if !jacobian {
            continue;
        }
        ws.g.clear();
        for term in terms {
            term.jacobian(&point, shift, &mut ws.g)?;
        }
        for ij in ws.g.pairs() {
            if ws.touched >> ij & 1 == 0 {
                ws.touched |= 1 << ij;
                ws.blocks[ij] = [[0.0; 4]; 4];
            }
            let (d, f0, f1) = ws.g.pair(ij);
            let k = &mut ws.blocks[ij];
            match (f0, f1) {
                (true, false) => d.add_to::<true, false>(w, n, dn, k),
                (false, true) => d.add_to::<false, true>(w, n, dn, k),
                _ => d.add_to::<true, true>(w, n, dn, k),
            }
        }
    }
    if let Some(ke) = ke {
        let ndof = nn * nc;
        for ij in bits(ws.touched) {
            let (i, j, block) = (ij / nc, ij % nc, &ws.blocks[ij]);
            for (a, row) in block.iter().enumerate().take(nn) {
                let r = (a * nc + i) * ndof + j;
                for (b, &v) in row.iter().enumerate().take(nn) {
                    ke[r + b * nc] += v;
                }
            }
        }
    }
    Ok(())
}

/// The set bits of `mask`, in increasing order.
fn bits(mut mask: u64) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (mask != 0).then(|| {
            let b = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            b
        })
    })
}

/// The pointwise Jacobian of one component pair `(i, j)`: `g0 = ∂f0_i/∂u_j`, `g1[d] =
/// ∂f0_i/∂(∂_d u_j)`, `g2[d] = ∂f1_{i,d}/∂u_j`, `g3[d][e] = ∂f1_{i,d}/∂(∂_e u_j)`.
struct PairBlock {
    g0: f64,
    g1: [f64; 2],
    g2: [f64; 2],
    g3: [[f64; 2]; 2],
}

impl PairBlock {
    /// `K_ab += w (N_a, ∇N_a)ᵀ [g0 g1; g2 g3] (N_b, ∇N_b)` over the 4 (padded) nodes; a padded
    /// node's zero basis adds zeros. `F0`/`F1`: the block has `g0`/`g1` (`g2`/`g3`) entries (the
    /// other half is zero and skipped: most pairs are a mass or an advection).
    #[inline(always)]
    fn add_to<const F0: bool, const F1: bool>(
        &self,
        w: f64,
        n: &[f64; 4],
        dn: &[[f64; 2]; 4],
        k: &mut [[f64; 4]; 4],
    ) {
        let mut c0 = [0.0; 4];
        let mut c1 = [[0.0; 4]; 2];
        for b in 0..4 {
            let (nb, db) = (n[b], dn[b]);
            // the trial function's contribution, then the test function's
            if F0 {
                c0[b] = w * (self.g0 * nb + self.g1[0] * db[0] + self.g1[1] * db[1]);
            }
            if F1 {
                c1[0][b] = w * (self.g2[0] * nb + self.g3[0][0] * db[0] + self.g3[0][1] * db[1]);
                c1[1][b] = w * (self.g2[1] * nb + self.g3[1][0] * db[0] + self.g3[1][1] * db[1]);
            }
        }
        for a in 0..4 {
            let (na, da) = (n[a], dn[a]);
            for b in 0..4 {
                let mut v = 0.0;
                if F0 {
                    v += na * c0[b];
                }
                if F1 {
                    v += da[0] * c1[0][b] + da[1] * c1[1][b];
                }
                k[a][b] += v;
            }
        }
    }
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
        element_residual_jacobian(
            &geo,
            terms,
            &mut ws,
            t,
            ue,
            &rate(ue),
            shift,
            Some(&mut re),
            Some(&mut ke),
        )
        .unwrap();
        let mut worst: f64 = 0.0;
        for col in 0..ndof {
            let h = 1e-6 * (1.0 + ue[col].abs());
            let (mut up, mut um) = (ue.to_vec(), ue.to_vec());
            up[col] += h;
            um[col] -= h;
            let (mut rp, mut rm) = (vec![0.0; ndof], vec![0.0; ndof]);
            element_residual_jacobian(&geo, terms, &mut ws, t, &up, &rate(&up), shift, Some(&mut rp), None)
                .unwrap();
            element_residual_jacobian(&geo, terms, &mut ws, t, &um, &rate(&um), shift, Some(&mut rm), None)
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
