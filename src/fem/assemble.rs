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
    /// Adds the point's pairs, weighed by `w`, to their element blocks (`touched`: the pairs
    /// added to since the call began; a pair's block is zeroed when first touched).
    #[inline]
    fn integrate(
        &self,
        w: f64,
        n: &[f64; 4],
        dn: &[[f64; 2]; 4],
        touched: &mut u64,
        blocks: &mut [[[f64; 4]; 4]],
    ) {
        for ij in self.pairs() {
            if *touched >> ij & 1 == 0 {
                *touched |= 1 << ij;
                blocks[ij] = [[0.0; 4]; 4];
            }
            let (d, f0, f1) = self.pair(ij);
            let k = &mut blocks[ij];
            match (f0, f1) {
                (true, false) => d.add_to::<true, false>(w, n, dn, k),
                (false, true) => d.add_to::<false, true>(w, n, dn, k),
                _ => d.add_to::<true, true>(w, n, dn, k),
            }
        }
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

/// The momentum block of a physics-based preconditioning matrix (README "Solvers and their
/// cost"). Fields transported by the velocity, `ψ_t + (∇ψ) v = …` (φ and ξ), answer a velocity
/// change at a point with `shift δψ ≈ −(∇ψ) δv`, so their couplings into the momentum rows fold
/// into the velocity block:
/// `g_{v_i v_k} += −(1/shift) Σ_m g_{v_i ψ_m} ∂_k ψ_m`
/// (the term in `∂∂ψ δv` of the gradient is left out). That block is the momentum equation's
/// Schur complement `A_vv − A_vψ A_ψψ⁻¹ A_ψv` with `A_ψψ ≈ shift M`: the viscous momentum block
/// plus `1/shift` times the solid's spatial elastic stiffness, which AMG handles.
#[derive(Debug, Clone, PartialEq)]
pub struct Condensation {
    /// The velocity's two components.
    pub velocity: [usize; 2],
    /// The components transported by the velocity.
    pub transported: Vec<usize>,
}

impl Condensation {
    /// Adds to `out` the transported fields' couplings of the momentum rows in `g`, folded into
    /// the velocity block, at a point with gradients `grad` (`grad[m] = ∇u_m`).
    pub fn fold(&self, g: &PointJacobian, out: &mut PointJacobian, grad: &[[f64; 2]], shift: f64) {
        if shift <= 0.0 {
            return;
        }
        let nc = g.nc;
        for &i in &self.velocity {
            for &m in &self.transported {
                let im = i * nc + m;
                let c = [-grad[m][0] / shift, -grad[m][1] / shift];
                if g.nonzero_f0 >> im & 1 == 1 {
                    let (g0, g1) = (g.g0[im], [g.g1[im * 2], g.g1[im * 2 + 1]]);
                    for (k, &vk) in self.velocity.iter().enumerate() {
                        out.add_g0(i, vk, g0 * c[k]);
                        for (l, &g1l) in g1.iter().enumerate() {
                            out.add_g1(i, vk, l, g1l * c[k]);
                        }
                    }
                }
                if g.nonzero_f1 >> im & 1 == 1 {
                    for d in 0..2 {
                        let id = (i * 2 + d) * nc + m;
                        let (g2, g3) = (g.g2[id], [g.g3[id * 2], g.g3[id * 2 + 1]]);
                        for (k, &vk) in self.velocity.iter().enumerate() {
                            out.add_g2(i, d, vk, g2 * c[k]);
                            for (l, &g3l) in g3.iter().enumerate() {
                                out.add_g3(i, d, vk, l, g3l * c[k]);
                            }
                        }
                    }
                }
            }
        }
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
    /// Set: each Jacobian call also adds the condensed preconditioning matrix's element matrix
    /// ([`Condensation`]) to `kp`, which the caller zeroes per cell like its own `ke`. The
    /// assembler's one record of whether its preconditioning matrix is condensed.
    pub condense: Option<Condensation>,
    /// The condensed element matrix, laid out as `ke`.
    pub kp: Vec<f64>,
    /// The folded couplings at a point, their blocks by pair and the pairs they touched.
    folded: PointJacobian,
    folded_blocks: Vec<[[f64; 4]; 4]>,
    folded_touched: u64,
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
            condense: None,
            kp: Vec::new(),
            folded: PointJacobian::new(nc),
            folded_blocks: vec![[[0.0; 4]; 4]; nc * nc],
            folded_touched: 0,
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
    ws.folded_touched = 0;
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
        if let Some(c) = &ws.condense {
            ws.folded.clear();
            c.fold(&ws.g, &mut ws.folded, &ws.grad, shift);
            ws.folded.integrate(w, n, dn, &mut ws.folded_touched, &mut ws.folded_blocks);
        }
        ws.g.integrate(w, n, dn, &mut ws.touched, &mut ws.blocks);
    }
    if let Some(ke) = ke {
        let ndof = nn * nc;
        let add = |ke: &mut [f64], mask: u64, blocks: &[[[f64; 4]; 4]]| {
            for ij in bits(mask) {
                let (i, j, block) = (ij / nc, ij % nc, &blocks[ij]);
                for (a, row) in block.iter().enumerate().take(nn) {
                    let r = (a * nc + i) * ndof + j;
                    for (b, &v) in row.iter().enumerate().take(nn) {
                        ke[r + b * nc] += v;
                    }
                }
            }
        };
        add(ke, ws.touched, &ws.blocks);
        if ws.condense.is_some() {
            add(&mut ws.kp, ws.touched, &ws.blocks);
            add(&mut ws.kp, ws.folded_touched, &ws.folded_blocks);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::{ElementKind, Geometry};
    use nalgebra::DMatrix;

    /// Components: v (0, 1), ξ (2, 3).
    const NC: usize = 4;

    /// A momentum equation linear in ξ: `f0_i = ρ (v_t)_i + b_im ξ_m`, `f1_id = e_idm ξ_m +
    /// C_idml ∂_l ξ_m` (arbitrary coefficients, not symmetric).
    struct Momentum;
    fn c(i: usize, d: usize, m: usize, l: usize) -> f64 {
        1.0 + (i * 8 + d * 4 + m * 2 + l) as f64 * 0.37 - if (i + l).is_multiple_of(2) { 2.1 } else { 0.0 }
    }
    fn b(i: usize, m: usize) -> f64 {
        0.3 * (i as f64) - 0.2 * (m as f64) + 0.1
    }
    fn e(i: usize, d: usize, m: usize) -> f64 {
        0.05 * (1 + i + 2 * d + 3 * m) as f64
    }
    impl Pointwise for Momentum {
        fn residual(&self, p: &Point, f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
            for i in 0..2 {
                f0[i] += 2.0 * p.u_t[i];
                for m in 0..2 {
                    f0[i] += b(i, m) * p.u[2 + m];
                    for d in 0..2 {
                        f1[i][d] += e(i, d, m) * p.u[2 + m];
                        for l in 0..2 {
                            f1[i][d] += c(i, d, m, l) * p.grad[2 + m][l];
                        }
                    }
                }
            }
            Ok(())
        }
        fn jacobian(&self, _p: &Point, shift: f64, g: &mut PointJacobian) -> Result<(), DomainError> {
            for i in 0..2 {
                g.add_g0(i, i, 2.0 * shift);
                for m in 0..2 {
                    g.add_g0(i, 2 + m, b(i, m));
                    for d in 0..2 {
                        g.add_g2(i, d, 2 + m, e(i, d, m));
                        for l in 0..2 {
                            g.add_g3(i, d, 2 + m, l, c(i, d, m, l));
                        }
                    }
                }
            }
            Ok(())
        }
    }

    /// `f0_m = (ξ_t)_m + (∇ξ v)_m` (formulation §5, `R_ξ`).
    struct Transport;
    impl Pointwise for Transport {
        fn residual(&self, p: &Point, f0: &mut [f64], _f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
            for m in 0..2 {
                f0[2 + m] += p.u_t[2 + m] + p.grad[2 + m][0] * p.u[0] + p.grad[2 + m][1] * p.u[1];
            }
            Ok(())
        }
        fn jacobian(&self, p: &Point, shift: f64, g: &mut PointJacobian) -> Result<(), DomainError> {
            for m in 0..2 {
                g.add_g0(2 + m, 2 + m, shift);
                for k in 0..2 {
                    g.add_g0(2 + m, k, p.grad[2 + m][k]);
                    g.add_g1(2 + m, 2 + m, k, p.u[k]);
                }
            }
            Ok(())
        }
    }

    /// The element's Jacobian and its condensed matrix.
    fn element(ue: &[f64], shift: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let kind = ElementKind::Quad4;
        let xe = [[0.0, 0.0], [1.2, 0.1], [1.3, 0.9], [0.1, 0.8]];
        let geo = Geometry::new(kind, &kind.quadrature(), &xe).unwrap();
        let mut ws = Workspace::new(NC);
        ws.condense = Some(Condensation { velocity: [0, 1], transported: vec![2, 3] });
        ws.kp = vec![0.0; 16 * 16];
        let mut ke = vec![0.0; 16 * 16];
        let terms: [&dyn Pointwise; 2] = [&Momentum, &Transport];
        element_residual_jacobian(&geo, &terms, &mut ws, 0.0, ue, &[0.0; 16], shift, None, Some(&mut ke))
            .unwrap();
        (DMatrix::from_row_slice(16, 16, &ke), DMatrix::from_row_slice(16, 16, &ws.kp))
    }

    /// At rest, with an affine ξ, `A_ξξ = shift M` and `A_ξv = M ∇ξ`: the condensed velocity
    /// block is the element's exact Schur complement `A_vv − A_vξ A_ξξ⁻¹ A_ξv`, and every other
    /// block is the Jacobian's.
    #[test]
    fn condensation_is_the_exact_schur_complement_at_rest_with_an_affine_map() {
        let xe = [[0.0, 0.0], [1.2, 0.1], [1.3, 0.9], [0.1, 0.8]];
        let (g, x0) = ([[0.9, -0.25], [0.15, 1.1]], [0.3, -0.2]);
        let mut ue = [0.0; 16];
        for (a, x) in xe.iter().enumerate() {
            for m in 0..2 {
                ue[a * NC + 2 + m] = x0[m] + g[m][0] * x[0] + g[m][1] * x[1];
            }
        }
        let shift = 1.5;
        let (k, s) = element(&ue, shift);
        let idx =
            |comps: &[usize]| (0..4).flat_map(|a| comps.iter().map(move |&i| a * NC + i)).collect::<Vec<_>>();
        let (vi, xi) = (idx(&[0, 1]), idx(&[2, 3]));
        let block = |m: &DMatrix<f64>, r: &[usize], c: &[usize]| {
            DMatrix::from_fn(r.len(), c.len(), |i, j| m[(r[i], c[j])])
        };
        let schur = block(&k, &vi, &vi)
            - block(&k, &vi, &xi) * block(&k, &xi, &xi).try_inverse().unwrap() * block(&k, &xi, &vi);
        let cond = block(&s, &vi, &vi);
        let scale = schur.amax();
        assert!((&cond - &schur).amax() < 1e-12 * scale, "condensed\n{cond}\nSchur\n{schur}");
        // the part folded in is large: the test would see a wrong sign or a missing term
        assert!((&block(&k, &vi, &vi) - &schur).amax() > 1e-3 * scale);
        for (r, c) in [(&vi, &xi), (&xi, &vi), (&xi, &xi)] {
            assert_eq!(block(&k, r, c), block(&s, r, c));
        }
    }
}
