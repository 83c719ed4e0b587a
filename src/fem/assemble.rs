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
    /// φ at the point, where the model has a phase field (the Eulerian solid).
    pub phi: Option<f64>,
}

impl std::fmt::Display for DomainError {
    /// The message and the point; with φ below ½ it says the point is in the interface's light
    /// half, where the stress gate reads a map the background may have compressed (formulation
    /// §4.3): the failure is the interface's, not the solid's, and it names the remedies that
    /// have helped where measured, and that none is general.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} at x = ({:.6e}, {:.6e})", self.message, self.x[0], self.x[1])?;
        match self.phi {
            Some(phi) if phi < 0.5 => write!(
                f,
                ", where φ = {phi:.3}: in the interface's light half, whose map the background \
                 may have compressed (formulation §4.3). What has helped where it was measured: \
                 a larger background.interface_viscosity carries that half with the solid (the \
                 sagging beams), `stabilization: supg` smooths its map (a whipped cantilever at \
                 4 cells through its thickness, not at 8), a slower motion (the same cantilever \
                 pulled at 1 m/s, not 2). \
                 No cure is general yet (docs/accuracy.md, \"The stiff beam: what sets its step\"; \
                 `rmt-petsc check` prints the viscosities)"
            ),
            Some(phi) => write!(f, ", where φ = {phi:.3}"),
            None => Ok(()),
        }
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

/// Pointwise Jacobian blocks, one [`PairBlock`] per component pair (`nc` components, at most 8).
pub struct PointJacobian {
    pub nc: usize,
    /// `blocks[i*nc + j]`: `∂f0_i/∂u_j + shift ∂f0_i/∂(u_t)_j`, `∂f0_i/∂(∂_d u_j)`,
    /// `∂f1_{i,d}/∂u_j`, `∂f1_{i,d}/∂(∂_e u_j)`.
    blocks: Vec<PairBlock>,
    /// Bit `i*nc + j`: a term added to the pair `(i, j)`'s `g0`/`g1` (the test function's value)
    /// or to its `g2`/`g3` (its gradient). Physics couples few pairs.
    nonzero_f0: u64,
    nonzero_f1: u64,
}

impl PointJacobian {
    pub fn new(nc: usize) -> Self {
        assert!(nc * nc <= 64, "at most 8 components per node");
        PointJacobian { nc, blocks: vec![PairBlock::ZERO; nc * nc], nonzero_f0: 0, nonzero_f1: 0 }
    }
    /// The pairs `i*nc + j` some term added to, in increasing order.
    fn pairs(&self) -> impl Iterator<Item = usize> {
        bits(self.nonzero_f0 | self.nonzero_f1)
    }
    /// Zeroes the pairs that were added to (the others are zero already).
    fn clear(&mut self) {
        for ij in self.pairs() {
            self.blocks[ij] = PairBlock::ZERO;
        }
        self.nonzero_f0 = 0;
        self.nonzero_f1 = 0;
    }
    /// Pair `(i, j)`'s block (zero where no term added to it).
    pub fn block(&self, i: usize, j: usize) -> &PairBlock {
        &self.blocks[i * self.nc + j]
    }
    /// Adds the point's pairs, weighed by `w`, to their element blocks (`touched`: the pairs
    /// added to since the element began; untouched element blocks are zero). The same
    /// arithmetic in the same order on every CPU; on one with AVX2 it runs four nodes wide.
    #[inline]
    fn integrate(
        &self,
        w: f64,
        n: &[f64; 4],
        dn: &[[f64; 2]; 4],
        touched: &mut u64,
        blocks: &mut [[[f64; 4]; 4]],
    ) {
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, the only feature the function is compiled for
            return unsafe { self.integrate_avx2(w, n, dn, touched, blocks) };
        }
        self.integrate_portable(w, n, dn, touched, blocks)
    }

    /// [`PointJacobian::integrate`] compiled for AVX2 (no FMA: the rounding stays the portable
    /// code's, so results do not depend on the machine).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn integrate_avx2(
        &self,
        w: f64,
        n: &[f64; 4],
        dn: &[[f64; 2]; 4],
        touched: &mut u64,
        blocks: &mut [[[f64; 4]; 4]],
    ) {
        self.integrate_portable(w, n, dn, touched, blocks)
    }

    #[inline(always)]
    fn integrate_portable(
        &self,
        w: f64,
        n: &[f64; 4],
        dn: &[[f64; 2]; 4],
        touched: &mut u64,
        blocks: &mut [[[f64; 4]; 4]],
    ) {
        *touched |= self.nonzero_f0 | self.nonzero_f1;
        for ij in self.pairs() {
            let (d, k) = (&self.blocks[ij], &mut blocks[ij]);
            match (self.nonzero_f0 >> ij & 1 == 1, self.nonzero_f1 >> ij & 1 == 1) {
                (true, false) => d.add_to::<true, false>(w, n, dn, k),
                (false, true) => d.add_to::<false, true>(w, n, dn, k),
                _ => d.add_to::<true, true>(w, n, dn, k),
            }
        }
    }
    // A pair is marked only by a value that is not exactly 0 (a NaN marks it): adding 0 leaves
    // its zero block as it is, and an unmarked pair is not integrated. Where a field is absent
    // (the drive's region, the gated stress) terms add many exact zeros.
    #[inline]
    pub fn add_g0(&mut self, i: usize, j: usize, v: f64) {
        let ij = i * self.nc + j;
        self.nonzero_f0 |= ((v != 0.0) as u64) << ij;
        self.blocks[ij].g0 += v;
    }
    #[inline]
    pub fn add_g1(&mut self, i: usize, j: usize, d: usize, v: f64) {
        let ij = i * self.nc + j;
        self.nonzero_f0 |= ((v != 0.0) as u64) << ij;
        self.blocks[ij].g1[d] += v;
    }
    #[inline]
    pub fn add_g2(&mut self, i: usize, d: usize, j: usize, v: f64) {
        let ij = i * self.nc + j;
        self.nonzero_f1 |= ((v != 0.0) as u64) << ij;
        self.blocks[ij].g2[d] += v;
    }
    #[inline]
    pub fn add_g3(&mut self, i: usize, d: usize, j: usize, e: usize, v: f64) {
        let ij = i * self.nc + j;
        self.nonzero_f1 |= ((v != 0.0) as u64) << ij;
        self.blocks[ij].g3[d][e] += v;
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
                let b = g.block(i, m);
                if g.nonzero_f0 >> im & 1 == 1 {
                    for (k, &vk) in self.velocity.iter().enumerate() {
                        out.add_g0(i, vk, b.g0 * c[k]);
                        for (l, &g1l) in b.g1.iter().enumerate() {
                            out.add_g1(i, vk, l, g1l * c[k]);
                        }
                    }
                }
                if g.nonzero_f1 >> im & 1 == 1 {
                    for d in 0..2 {
                        for (k, &vk) in self.velocity.iter().enumerate() {
                            out.add_g2(i, d, vk, b.g2[d] * c[k]);
                            for (l, &g3l) in b.g3[d].iter().enumerate() {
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
    /// The component pairs `(i, j)` (bit `i*nc + j`, see [`pairs`]) that [`Pointwise::jacobian`]
    /// may add to, for nodes of `nc` components. The matrix holds the pairs some term declares
    /// (a transported field's row does not couple to the other fields' values: a quarter of
    /// the solid's 25 pairs), so a term must declare every pair it adds to. Default: all.
    fn couplings(&self, nc: usize) -> u64 {
        all_pairs(nc)
    }
}

/// Every pair of `nc` components.
pub fn all_pairs(nc: usize) -> u64 {
    if nc * nc == 64 {
        u64::MAX
    } else {
        (1u64 << (nc * nc)) - 1
    }
}

/// The pairs of rows `rows` with every column.
pub fn row_pairs(nc: usize, rows: &[usize]) -> u64 {
    rows.iter().fold(0, |m, &i| m | ((1u64 << nc) - 1) << (i * nc))
}

/// The pairs `rows × cols` as a [`Pointwise::couplings`] mask (bit `i*nc + j`).
pub fn pairs(nc: usize, rows: &[usize], cols: &[usize]) -> u64 {
    let mut m = 0;
    for &i in rows {
        for &j in cols {
            m |= 1u64 << (i * nc + j);
        }
    }
    m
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
    /// that a point adds to without the node-major layout's strided stores. Zero between
    /// elements: [`Workspace::take_element_matrix`] and [`Workspace::add_element_matrix`] zero what
    /// they read.
    blocks: Vec<[[f64; 4]; 4]>,
    /// Bit `i*nc + j`: some point of the current element added to the pair.
    touched: u64,
    /// The pairs the matrix holds ([`Pointwise::couplings`]); all until set.
    pattern: u64,
    /// Per row component `i`, the flat offsets in `blocks` of its pattern pairs `(i, j)`, in
    /// increasing `j`, and how many there are.
    row_offsets: [[usize; 8]; 8],
    row_len: [usize; 8],
    /// Set: the Jacobian calls also accumulate the condensed preconditioning matrix's element
    /// matrix ([`Condensation`]), which [`Workspace::take_element_matrix`] writes too. The
    /// assembler's one record of whether its preconditioning matrix is condensed.
    pub condense: Option<Condensation>,
    /// The folded couplings at a point, their blocks by pair and the pairs they touched.
    folded: PointJacobian,
    folded_blocks: Vec<[[f64; 4]; 4]>,
    folded_touched: u64,
    /// [`element_order`] for the `nodes` of the last element matrix taken.
    order_key: usize,
    order: Vec<u32>,
}

impl Workspace {
    pub fn new(nc: usize) -> Self {
        let mut ws = Workspace {
            nc,
            u: vec![0.0; nc],
            u_t: vec![0.0; nc],
            grad: vec![[0.0; 2]; nc],
            f0: vec![0.0; nc],
            f1: vec![[0.0; 2]; nc],
            g: PointJacobian::new(nc),
            blocks: vec![[[0.0; 4]; 4]; nc * nc],
            touched: 0,
            pattern: 0,
            row_offsets: [[0; 8]; 8],
            row_len: [0; 8],
            condense: None,
            folded: PointJacobian::new(nc),
            folded_blocks: vec![[[0.0; 4]; 4]; nc * nc],
            folded_touched: 0,
            order_key: 0,
            order: Vec::new(),
        };
        ws.set_pattern(all_pairs(nc));
        ws
    }

    /// Interpolates values, rates and gradients at point `q` of `geo` into the workspace.
    fn interpolate(&mut self, geo: &Geometry, q: usize, ue: &[f64], ue_t: &[f64]) {
        super::interp::interpolate(&geo.n[q], &geo.dn[q], geo.nodes, ue, &mut self.u, &mut self.grad);
        super::interp::values(&geo.n[q], geo.nodes, ue_t, &mut self.u_t);
    }

    /// Sets the component pairs the matrix holds: the union of the terms'
    /// [`Pointwise::couplings`], and the velocity block if the matrix is condensed.
    pub fn set_pattern(&mut self, pairs: u64) {
        self.pattern = pairs;
        let nc = self.nc;
        for i in 0..nc {
            self.row_len[i] = 0;
            for j in bits(row_mask(pairs, nc, i)) {
                self.row_offsets[i][self.row_len[i]] = (i * nc + j) * 16;
                self.row_len[i] += 1;
            }
        }
    }

    /// The component pairs the matrix holds.
    pub fn pattern(&self) -> u64 {
        self.pattern
    }

    /// The pair a term added to outside the pattern (a term whose [`Pointwise::couplings`] is
    /// wrong), named; the element matrix is then discarded.
    fn check_pattern(&mut self) -> Result<(), String> {
        let stray = (self.touched | self.folded_touched) & !self.pattern;
        if stray == 0 {
            return Ok(());
        }
        let ij = stray.trailing_zeros() as usize;
        self.discard_element_matrix();
        Err(format!(
            "a term adds to the Jacobian's component pair ({}, {}), which no term declares",
            ij / self.nc,
            ij % self.nc
        ))
    }

    /// Writes the element matrix accumulated since the last call into `ke`, and the condensed
    /// one, if [`Workspace::condense`] is set, into `kp`, row-major `(a*nc+i) × (b*nc+j)` over
    /// `nodes` nodes, every entry overwritten; then zeroes them for the next element. Returns
    /// the number of entries written, or names the pair a term added to outside the pattern.
    pub fn take_element_matrix(
        &mut self,
        nodes: usize,
        ke: &mut [f64],
        kp: Option<&mut [f64]>,
    ) -> Result<usize, String> {
        self.check_pattern()?;
        if self.order_key != nodes {
            self.order_key = nodes;
            self.order = element_order(self.nc, nodes);
        }
        let order = &self.order;
        let write = |out: &mut [f64], blocks: &[[[f64; 4]; 4]], extra: Option<&[[[f64; 4]; 4]]>| {
            let flat = blocks.as_flattened().as_flattened();
            let out = &mut out[..order.len()];
            match extra {
                None => out.iter_mut().zip(order).for_each(|(o, &k)| *o = flat[k as usize]),
                Some(e) => {
                    let e = e.as_flattened().as_flattened();
                    out.iter_mut().zip(order).for_each(|(o, &k)| *o = flat[k as usize] + e[k as usize])
                }
            }
            order.len()
        };
        let written = write(ke, &self.blocks, None);
        if let Some(kp) = kp {
            write(kp, &self.blocks, Some(&self.folded_blocks));
        }
        self.discard_element_matrix();
        Ok(written)
    }

    /// Adds the element matrix accumulated since the last call to `values`, and the condensed
    /// one, if [`Workspace::condense`] is set, to `values_p`; then zeroes them. Only the
    /// pattern's pairs are added: for nodes `a`, `b` and row component `i`, the pairs `(i, j)`
    /// in increasing `j` go to the consecutive entries from `runs[(a*nc + i)*nodes + b]` (in a
    /// CSR-ordered matrix, a row's columns of one node, whose components are numbered
    /// consecutively). One pass from the blocks to the matrix's entries, with one index per
    /// run instead of one per entry. A run flagged [`FIRST_TOUCH`] overwrites its entries
    /// instead (the first contribution to them in the loop over the cells: the matrix is not
    /// zeroed first). Names a pair added to outside the pattern, as
    /// [`Workspace::take_element_matrix`] does.
    pub fn add_element_matrix(
        &mut self,
        nodes: usize,
        runs: &[u32],
        values: &mut [f64],
        values_p: Option<&mut [f64]>,
    ) -> Result<(), String> {
        self.check_pattern()?;
        let nc = self.nc;
        let runs = &runs[..nodes * nc * nodes];
        let (offsets, len) = (&self.row_offsets, &self.row_len);
        let add = |out: &mut [f64], blocks: &[[[f64; 4]; 4]], extra: Option<&[[[f64; 4]; 4]]>| {
            let flat = blocks.as_flattened().as_flattened();
            let extra = extra.map(|e| e.as_flattened().as_flattened());
            for a in 0..nodes {
                for i in 0..nc {
                    let offsets = &offsets[i][..len[i]];
                    for b in 0..nodes {
                        let run = runs[(a * nc + i) * nodes + b];
                        let s = (run & !FIRST_TOUCH) as usize;
                        let out = &mut out[s..s + offsets.len()];
                        let ab = a * 4 + b;
                        let entries = out.iter_mut().zip(offsets);
                        match (extra, run & FIRST_TOUCH != 0) {
                            (None, false) => entries.for_each(|(o, &k)| *o += flat[k + ab]),
                            (None, true) => entries.for_each(|(o, &k)| *o = flat[k + ab]),
                            (Some(e), false) => entries.for_each(|(o, &k)| *o += flat[k + ab] + e[k + ab]),
                            (Some(e), true) => entries.for_each(|(o, &k)| *o = flat[k + ab] + e[k + ab]),
                        }
                    }
                }
            }
        };
        add(values, &self.blocks, None);
        if let Some(vp) = values_p {
            add(vp, &self.blocks, Some(&self.folded_blocks));
        }
        self.discard_element_matrix();
        Ok(())
    }

    /// Zeroes the element matrix accumulated since it was last taken or added
    /// (after a domain error, whose element is not written).
    pub fn discard_element_matrix(&mut self) {
        for ij in bits(self.touched) {
            self.blocks[ij] = [[0.0; 4]; 4];
        }
        for ij in bits(self.folded_touched) {
            self.folded_blocks[ij] = [[0.0; 4]; 4];
        }
        self.touched = 0;
        self.folded_touched = 0;
    }
}

/// Adds the terms' element residual to `re` (node-major, `a*nc + i`), if given, and, with
/// `jacobian`, their exact element Jacobian to the workspace's element matrix (read with
/// [`Workspace::take_element_matrix`] or [`Workspace::add_element_matrix`]), integrated with the rule behind `geo`: the full and the
/// reduced rule's terms add up in one element matrix. The Jacobian alone skips the residual
/// terms: SNES has evaluated the residual at the same state already. A domain error discards
/// the element matrix.
#[allow(clippy::too_many_arguments)]
pub fn element_accumulate(
    geo: &Geometry,
    terms: &[&dyn Pointwise],
    ws: &mut Workspace,
    t: f64,
    ue: &[f64],
    ue_t: &[f64],
    shift: f64,
    mut re: Option<&mut [f64]>,
    jacobian: bool,
) -> Result<(), DomainError> {
    let nc = ws.nc;
    let nn = geo.nodes;
    let point = |ws: &mut Workspace, q: usize, re: Option<&mut [f64]>| -> Result<(), DomainError> {
        ws.interpolate(geo, q, ue, ue_t);
        let w = geo.jxw[q];
        let (n, dn) = (&geo.n[q], &geo.dn[q]);
        let point = Point { t, x: geo.x[q], h: geo.h, u: &ws.u, u_t: &ws.u_t, grad: &ws.grad };
        if let Some(re) = re {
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
            return Ok(());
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
        Ok(())
    };
    for q in 0..geo.points() {
        if let Err(e) = point(ws, q, re.as_deref_mut()) {
            ws.discard_element_matrix();
            return Err(e);
        }
    }
    Ok(())
}

/// Where each entry of an element matrix comes from: entry `k` of the row-major `(a*nc+i) ×
/// (b*nc+j)` matrix over `nodes` nodes is entry `order[k]` of the flattened blocks
/// `[i*nc + j][a][b]`.
fn element_order(nc: usize, nodes: usize) -> Vec<u32> {
    let mut order = Vec::new();
    for a in 0..nodes {
        for i in 0..nc {
            for b in 0..nodes {
                for j in 0..nc {
                    order.push(((i * nc + j) * 16 + a * 4 + b) as u32);
                }
            }
        }
    }
    order
}

/// A flag on a run of [`Workspace::add_element_matrix`] (or an entry's slot in the assembler):
/// the first contribution to its entries, which overwrites them.
pub const FIRST_TOUCH: u32 = 1 << 31;

/// The columns `j` of row component `i` in `pattern` (bit `j`), for nodes of `nc` components.
pub fn row_mask(pattern: u64, nc: usize, i: usize) -> u64 {
    pattern >> (i * nc) & ((1u64 << nc) - 1)
}

/// The lengths of a plain cell's [`Workspace::add_element_matrix`] runs, in their order
/// `(a*nc + i)*nodes + b`: row component `i`'s pattern columns.
pub fn run_lengths(nc: usize, nodes: usize, pattern: u64) -> Vec<usize> {
    let mut lens = Vec::with_capacity(nodes * nc * nodes);
    for _a in 0..nodes {
        for i in 0..nc {
            let len = row_mask(pattern, nc, i).count_ones() as usize;
            lens.extend(std::iter::repeat_n(len, nodes));
        }
    }
    lens
}

/// The [`Workspace::add_element_matrix`] runs of the element matrix itself, compressed to
/// `pattern`'s pairs row by row (the order in which a plain cell's entries enter the matrix's
/// pattern): run `(a*nc + i)*nodes + b` starts where row `(a, i)`'s entries of node `b` begin.
pub fn compressed_runs(nc: usize, nodes: usize, pattern: u64) -> Vec<u32> {
    let mut at = 0;
    run_lengths(nc, nodes, pattern)
        .into_iter()
        .map(|len| {
            at += len as u32;
            at - len as u32
        })
        .collect()
}

/// The set bits of `mask`, in increasing order.
pub fn bits(mut mask: u64) -> impl Iterator<Item = usize> {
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
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairBlock {
    pub g0: f64,
    pub g1: [f64; 2],
    pub g2: [f64; 2],
    pub g3: [[f64; 2]; 2],
}

impl PairBlock {
    const ZERO: PairBlock = PairBlock { g0: 0.0, g1: [0.0; 2], g2: [0.0; 2], g3: [[0.0; 2]; 2] };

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
    #[allow(clippy::too_many_arguments)] // reason: a test helper mirroring element_accumulate's inputs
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
        // only the declared pairs: a term adding to another one fails here
        ws.set_pattern(terms.iter().fold(0, |m, t| m | t.couplings(nc)));
        let rate = |u: &[f64]| u.iter().zip(u_old).map(|(a, b)| (a - b) * shift).collect::<Vec<_>>();
        let mut re = vec![0.0; ndof];
        let mut ke = vec![0.0; ndof * ndof];
        element_accumulate(&geo, terms, &mut ws, t, ue, &rate(ue), shift, Some(&mut re), true).unwrap();
        ws.take_element_matrix(kind.nodes(), &mut ke, None).unwrap_or_else(|e| panic!("{e}"));
        let mut worst: f64 = 0.0;
        for col in 0..ndof {
            let h = 1e-6 * (1.0 + ue[col].abs());
            let (mut up, mut um) = (ue.to_vec(), ue.to_vec());
            up[col] += h;
            um[col] -= h;
            let (mut rp, mut rm) = (vec![0.0; ndof], vec![0.0; ndof]);
            element_accumulate(&geo, terms, &mut ws, t, &up, &rate(&up), shift, Some(&mut rp), false)
                .unwrap();
            element_accumulate(&geo, terms, &mut ws, t, &um, &rate(&um), shift, Some(&mut rm), false)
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

    /// A fold in the interface's light half says so (and points to its cure); one in the solid
    /// or in a model without φ gives only the place.
    #[test]
    fn a_domain_error_says_where_in_the_interface_it_is() {
        let at = |phi| DomainError { message: "folded".into(), x: [0.5, 0.25], phi };
        let light = at(Some(0.2)).to_string();
        assert!(light.starts_with("folded at x = (5.000000e-1, 2.500000e-1), where φ = 0.200"), "{light}");
        assert!(light.contains("light half") && light.contains("background.interface_viscosity"), "{light}");
        assert!(light.contains("stabilization: supg") && light.contains("No cure is general"), "{light}");
        let solid = at(Some(0.9)).to_string();
        assert!(solid.ends_with("where φ = 0.900") && !solid.contains("light half"), "{solid}");
        assert_eq!(at(None).to_string(), "folded at x = (5.000000e-1, 2.500000e-1)");
    }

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
        let (mut ke, mut kp) = (vec![0.0; 16 * 16], vec![0.0; 16 * 16]);
        let terms: [&dyn Pointwise; 2] = [&Momentum, &Transport];
        element_accumulate(&geo, &terms, &mut ws, 0.0, ue, &[0.0; 16], shift, None, true).unwrap();
        ws.take_element_matrix(4, &mut ke, Some(&mut kp)).unwrap();
        (DMatrix::from_row_slice(16, 16, &ke), DMatrix::from_row_slice(16, 16, &kp))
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

    /// The transport's declared couplings: its rows hold ξ_m and v only.
    struct DeclaredTransport;
    impl Pointwise for DeclaredTransport {
        fn residual(&self, p: &Point, f0: &mut [f64], f1: &mut [[f64; 2]]) -> Result<(), DomainError> {
            Transport.residual(p, f0, f1)
        }
        fn jacobian(&self, p: &Point, shift: f64, g: &mut PointJacobian) -> Result<(), DomainError> {
            Transport.jacobian(p, shift, g)
        }
        fn couplings(&self, nc: usize) -> u64 {
            pairs(nc, &[2], &[2, 0, 1]) | pairs(nc, &[3], &[3, 0, 1])
        }
    }

    /// The element matrix added through runs is the dense one's pattern entries, row by row,
    /// added to what is there; a term that adds outside the pattern is named, not dropped.
    #[test]
    fn the_element_matrix_holds_the_declared_pairs_and_refuses_others() {
        let kind = ElementKind::Quad4;
        let xe = [[0.0, 0.0], [1.2, 0.1], [1.3, 0.9], [0.1, 0.8]];
        let geo = Geometry::new(kind, &kind.quadrature(), &xe).unwrap();
        let ue: Vec<f64> = (0..16).map(|k| 0.1 * k as f64 - 0.4 * (k % 3) as f64).collect();
        let terms: [&dyn Pointwise; 2] = [&Momentum, &DeclaredTransport];
        let pattern = row_pairs(NC, &[0, 1]) | DeclaredTransport.couplings(NC);
        assert_eq!(pattern.count_ones(), 8 + 6, "the ξ rows leave out (ξ_0, ξ_1) and (ξ_1, ξ_0)");
        let mut ws = Workspace::new(NC);
        ws.set_pattern(pattern);
        let mut dense = vec![0.0; 16 * 16];
        element_accumulate(&geo, &terms, &mut ws, 0.0, &ue, &[0.0; 16], 2.0, None, true).unwrap();
        assert_eq!(ws.take_element_matrix(4, &mut dense, None), Ok(256));
        // added twice onto ones through the compressed element's runs
        let runs = compressed_runs(NC, 4, pattern);
        let mut packed = vec![1.0; 16 * 14];
        for _ in 0..2 {
            element_accumulate(&geo, &terms, &mut ws, 0.0, &ue, &[0.0; 16], 2.0, None, true).unwrap();
            ws.add_element_matrix(4, &runs, &mut packed, None).unwrap();
        }
        let expected: Vec<f64> = (0..256)
            .filter(|rs| pattern >> ((rs / 16 % NC) * NC + rs % 16 % NC) & 1 == 1)
            .map(|rs| 1.0 + dense[rs] + dense[rs])
            .collect();
        assert_eq!(packed, expected);
        // the left-out pairs are zero in the dense matrix: nothing was dropped
        assert!(
            (0..256).all(|rs| pattern >> ((rs / 16 % NC) * NC + rs % 16 % NC) & 1 == 1 || dense[rs] == 0.0)
        );
        // the undeclared transport adds to (ξ, ξ) and (ξ, v) only, but the pattern left out
        // the ξ rows' v columns: refused, and the workspace is clean for the next element
        ws.set_pattern(row_pairs(NC, &[0, 1]) | pairs(NC, &[2], &[2]) | pairs(NC, &[3], &[3]));
        let terms: [&dyn Pointwise; 2] = [&Momentum, &Transport];
        element_accumulate(&geo, &terms, &mut ws, 0.0, &ue, &[0.0; 16], 2.0, None, true).unwrap();
        let err = ws.add_element_matrix(4, &runs, &mut packed, None).unwrap_err();
        assert!(err.contains("(2, 0)"), "{err}");
        ws.set_pattern(pattern);
        let mut again = vec![0.0; 16 * 16];
        element_accumulate(
            &geo,
            &[&Momentum, &DeclaredTransport],
            &mut ws,
            0.0,
            &ue,
            &[0.0; 16],
            2.0,
            None,
            true,
        )
        .unwrap();
        ws.take_element_matrix(4, &mut again, None).unwrap();
        assert_eq!(again, dense);
    }
}
