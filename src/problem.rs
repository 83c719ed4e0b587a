//! The discrete problem `F(t, U, U_t) = 0`: the element loop over a distributed DMPlex,
//! Dirichlet values on constrained dofs, and the TS callbacks.
use crate::fem::assemble::{
    bits, element_accumulate, pairs, row_mask, run_lengths, Condensation, DomainError, Workspace, FIRST_TOUCH,
};
use crate::fem::{Geometry, Pointwise};
use crate::mesh::{Discretization, Mesh};
use crate::petsc::{self, ts::CallbackError, Dm, MatRef, VecRef, Vector};

/// Prescribed values of the constrained (Dirichlet) dofs: value and rate at `(x, t)`.
pub trait Boundary {
    fn value(&self, x: [f64; 2], t: f64, comp: usize) -> f64;
    fn rate(&self, x: [f64; 2], t: f64, comp: usize) -> f64;
}

/// A residual term and the quadrature it is integrated with.
pub enum Term {
    /// Full rule (2×2 Gauss on quads).
    Full(Box<dyn Pointwise>),
    /// One-point rule (selective reduced integration).
    Reduced(Box<dyn Pointwise>),
}

/// Largest element: 4 nodes × the most components per node.
const MAX_ELEMENT_DOFS: usize = 32;

pub struct Assembler {
    pub mesh: Mesh,
    pub disc: Discretization,
    full: Vec<Box<dyn Pointwise>>,
    reduced: Vec<Box<dyn Pointwise>>,
    boundary: Box<dyn Boundary>,
    geo_full: Vec<Geometry>,
    geo_reduced: Vec<Geometry>,
    ws: Workspace,
    /// The PETSc ids of the matrices the COO pattern is set on (the Jacobian's and, with a
    /// condensed preconditioning matrix, that one's).
    coo_matrices: Vec<i64>,
    /// Those of them that are SeqAIJ with the pattern's entries as their stored entries, in
    /// order, with their nonzero state then: while it is unchanged, `assemble` sums into their
    /// value arrays directly, with no `MatSetValuesCOO`.
    direct_matrices: Vec<(i64, i64)>,
    /// The matrix's local entries, one per distinct `(row, col)` of the element matrices, in
    /// the pattern's (sorted) order: `assemble` sums the element matrices into them itself, so
    /// that PETSc's `MatSetValuesCOO` reads each once, in order, instead of gathering 2–3 times
    /// as many element entries through a permutation (the larger part of its cost).
    coo_values: Vec<f64>,
    /// The condensed preconditioning matrix's entries, likewise (with a [`Condensation`]).
    coo_values_p: Vec<f64>,
    /// Per element-matrix entry of the cells that are not plain, in the order of
    /// `for_each_entry` over those cells: its index in `coo_values`.
    coo_slot: Vec<u32>,
    /// Per plain cell, in cell order: its element matrix's runs into `coo_values`
    /// ([`Workspace::add_element_matrix`]; `nodes × nc × nodes` each).
    coo_runs: Vec<u32>,
    /// The slots and runs that are the first contribution to their entries in the loop over
    /// the cells carry [`FIRST_TOUCH`] and overwrite them, so the matrix is not zeroed before
    /// the loop. Off (and the matrix zeroed) if some run's entries are first touched by
    /// different cells.
    first_touch: bool,
    /// The distinct `(row, col)` of the pattern, sorted (kept to set it on a second matrix).
    coo_pattern: Option<(Vec<i32>, Vec<i32>)>,
    /// Per local cell: no hanging vertex and no Dirichlet dof, so that its pattern entries are
    /// its element matrix as it is, row by row, each row's columns of a node consecutive in
    /// the sorted pattern (checked when the pattern is built: a cell where they are not is
    /// assembled entry by entry).
    plain_cell: Vec<bool>,
    /// The last domain error seen (for the failure report).
    pub last_domain_error: Option<DomainError>,
}

impl Assembler {
    pub fn new(
        mesh: Mesh,
        disc: Discretization,
        terms: Vec<Term>,
        boundary: Box<dyn Boundary>,
    ) -> Result<Self, String> {
        let (mut full, mut reduced) = (Vec::new(), Vec::new());
        for t in terms {
            match t {
                Term::Full(p) => full.push(p),
                Term::Reduced(p) => reduced.push(p),
            }
        }
        let kind = mesh.kind;
        let (qf, qr) = (kind.quadrature(), kind.reduced_quadrature());
        let mut xe = vec![[0.0; 2]; kind.nodes()];
        let (mut geo_full, mut geo_reduced) = (Vec::new(), Vec::new());
        for c in 0..mesh.local_cells() {
            mesh.cell_coords(c, &mut xe);
            let bad = || format!("cell {c} is degenerate or inverted: vertices {xe:?}");
            geo_full.push(Geometry::new(kind, &qf, &xe).ok_or_else(bad)?);
            geo_reduced.push(Geometry::new(kind, &qr, &xe).ok_or_else(bad)?);
        }
        if kind.nodes() * disc.per_node() > MAX_ELEMENT_DOFS {
            return Err(format!("an element has more than {MAX_ELEMENT_DOFS} dofs"));
        }
        let ndof = kind.nodes() * disc.per_node();
        let plain_cell = (0..mesh.local_cells())
            .map(|c| {
                mesh.cell(c).iter().all(|&v| mesh.anchors[v].is_empty())
                    && disc.global_rows[c * ndof..(c + 1) * ndof].iter().all(|&r| r >= 0)
            })
            .collect();
        let mut ws = Workspace::new(disc.per_node());
        ws.set_pattern(full.iter().chain(&reduced).fold(0, |m, t| m | t.couplings(disc.per_node())));
        Ok(Assembler {
            mesh,
            disc,
            full,
            reduced,
            boundary,
            geo_full,
            geo_reduced,
            ws,
            coo_matrices: Vec::new(),
            direct_matrices: Vec::new(),
            coo_values: Vec::new(),
            coo_values_p: Vec::new(),
            coo_slot: Vec::new(),
            coo_runs: Vec::new(),
            first_touch: false,
            coo_pattern: None,
            plain_cell,
            last_domain_error: None,
        })
    }

    /// Sets (or with `None` removes) the physics-based preconditioning matrix of
    /// [`Condensation`]: the Jacobian then goes into the operator, which must be a different
    /// matrix, and the condensed matrix into the preconditioning one.
    pub fn set_condensation(&mut self, c: Option<Condensation>) {
        if let Some(c) = &c {
            // the folded couplings land in the velocity block
            let nc = self.disc.per_node();
            self.ws.set_pattern(self.ws.pattern() | pairs(nc, &c.velocity, &c.velocity));
        }
        self.ws.condense = c;
        // the matrices' pattern follows the pairs: set anew on the next Jacobian
        (self.coo_pattern, self.coo_slot, self.coo_runs) = (None, Vec::new(), Vec::new());
        self.coo_matrices.clear();
        self.direct_matrices.clear();
    }

    /// The condensation set, taken out (to carry it onto the assembler of a new mesh).
    pub fn take_condensation(&mut self) -> Option<Condensation> {
        self.ws.condense.take()
    }

    pub fn dm(&self) -> &Dm {
        &self.mesh.dm
    }

    /// Sets the Dirichlet dofs of a local vector to the boundary values (`rate = false`) or their
    /// time derivatives (`rate = true`), then scatters the global vector into the others. The
    /// values go in first because the scatter applies the hanging-vertex constraints, which read
    /// them where an anchor is on the boundary (the scatter does not touch Dirichlet dofs).
    pub fn to_local(&self, global: VecRef<'_>, local: VecRef<'_>, t: f64, rate: bool) -> petsc::Result<()> {
        {
            let mut l = local;
            let mut a = l.write()?;
            for &(off, v, comp) in &self.disc.constrained {
                let x = self.mesh.coords[v];
                a[off] = if rate { self.boundary.rate(x, t, comp) } else { self.boundary.value(x, t, comp) };
            }
        }
        self.mesh.dm.global_to_local(global, local)
    }

    /// Visits local cell `c`'s element-matrix entries in the COO pattern's order:
    /// `f(r, s, row, col, w)` adds `w · K[r][s]` at global `(row, col)`. A hanging vertex's dofs
    /// are the mean of its anchors' (formulation §7), so its rows and columns spread over them
    /// with weight ½ each: Cᵀ K C without forming C. Dirichlet rows and columns are dropped.
    fn for_each_entry(&self, c: usize, mut f: impl FnMut(usize, usize, i32, i32, f64)) {
        let nc = self.disc.per_node();
        let ndof = self.mesh.kind.nodes() * nc;
        let mut exp = [[(0i32, 0.0f64); 2]; MAX_ELEMENT_DOFS];
        let mut count = [0usize; MAX_ELEMENT_DOFS];
        for (a, &v) in self.mesh.cell(c).iter().enumerate() {
            let anchors = &self.mesh.anchors[v];
            for i in 0..nc {
                let r = a * nc + i;
                if anchors.is_empty() {
                    let row = self.disc.global_rows[c * ndof + r];
                    if row >= 0 {
                        exp[r][0] = (row, 1.0);
                        count[r] = 1;
                    }
                } else {
                    let w = 1.0 / anchors.len() as f64;
                    for &u in anchors {
                        let row = self.disc.vertex_rows[u * nc + i];
                        if row >= 0 {
                            exp[r][count[r]] = (row, w);
                            count[r] += 1;
                        }
                    }
                }
            }
        }
        let (pattern, nn) = (self.ws.pattern(), ndof / nc);
        for r in 0..ndof {
            let cols = row_mask(pattern, nc, r % nc);
            for &(row, wr) in &exp[r][..count[r]] {
                for b in 0..nn {
                    for s in bits(cols).map(|j| b * nc + j) {
                        for &(col, ws) in &exp[s][..count[s]] {
                            f(r, s, row, col, wr * ws);
                        }
                    }
                }
            }
        }
    }

    /// Sets the Jacobian's COO pattern on `p`: the distinct `(row, col)` of every local cell's
    /// entries (`for_each_entry`), with each entry's slot among them.
    fn set_pattern(&mut self, p: MatRef<'_>) -> Result<(), CallbackError> {
        if self.coo_pattern.is_none() {
            let mut keys = Vec::new();
            let mut ends = Vec::with_capacity(self.mesh.local_cells());
            for c in 0..self.mesh.local_cells() {
                self.for_each_entry(c, |_, _, row, col, _| {
                    // both are non-negative: Dirichlet rows and columns are dropped
                    keys.push(((row as u64) << 32 | col as u64, keys.len() as u32));
                });
                ends.push(keys.len());
            }
            if keys.len() > u32::MAX as usize {
                return Err(CallbackError::Fatal(format!(
                    "this rank's Jacobian has {} element entries, more than 2^32",
                    keys.len()
                )));
            }
            keys.sort_unstable();
            let mut slot = vec![0u32; keys.len()];
            let (mut rows, mut cols) = (Vec::new(), Vec::new());
            let mut last = u64::MAX;
            for &(key, k) in &keys {
                if key != last {
                    rows.push((key >> 32) as i32);
                    cols.push(key as u32 as i32);
                    last = key;
                }
                slot[k as usize] = (rows.len() - 1) as u32;
            }
            // a plain cell's entries go in by runs, the others entry by entry
            let (nn, nc) = (self.mesh.kind.nodes(), self.disc.per_node());
            let lens = run_lengths(nc, nn, self.ws.pattern());
            let (mut general, mut runs) = (Vec::new(), Vec::new());
            let mut start = 0;
            for (c, &end) in ends.iter().enumerate() {
                let entries = &slot[start..end];
                match self.plain_cell[c].then(|| cell_runs(entries, &lens)).flatten() {
                    Some(r) => runs.extend(r),
                    None => {
                        self.plain_cell[c] = false;
                        general.extend_from_slice(entries);
                    }
                }
                start = end;
            }
            self.first_touch =
                flag_first_touches(&mut general, &mut runs, &self.plain_cell, &ends, &lens, rows.len());
            (self.coo_slot, self.coo_runs) = (general, runs);
            self.coo_pattern = Some((rows, cols));
        }
        let (rows, cols) = self.coo_pattern.clone().expect("set above");
        p.set_preallocation_coo(rows, cols)?;
        self.coo_matrices.push(p.id()?);
        // on one rank, PETSc's AIJ stores the distinct entries sorted by row and column, which is
        // the pattern's order: checked, not assumed
        if p.seq_aij_entries()?.as_ref() == self.coo_pattern.as_ref() {
            self.direct_matrices.push((p.id()?, p.nonzero_state()?));
        }
        Ok(())
    }

    fn gather(&self, c: usize, src: &[f64], out: &mut [f64]) {
        let nc = self.disc.per_node();
        for (a, &v) in self.mesh.cell(c).iter().enumerate() {
            let o = self.disc.vertex_offset[v];
            out[a * nc..(a + 1) * nc].copy_from_slice(&src[o..o + nc]);
        }
    }

    /// Element loop. Adds residuals into `f_local` and, with `matrix`, the element matrices'
    /// entries into its first slice (in the pattern's order; zeroed by the caller unless
    /// `first_touch`, when each entry's first contribution overwrites it), and with
    /// `ws.condense` those of the condensed matrix into its second.
    /// Returns whether a cell of this rank left the model's domain.
    fn assemble(
        &mut self,
        t: f64,
        u: &[f64],
        u_t: &[f64],
        shift: f64,
        mut f_local: Option<&mut [f64]>,
        matrix: Option<(&mut [f64], &mut [f64])>,
    ) -> Result<bool, CallbackError> {
        let jacobian = matrix.is_some();
        let (values, values_p) = matrix.unwrap_or_default();
        let nn = self.mesh.kind.nodes();
        let nc = self.disc.per_node();
        let ndof = nn * nc;
        let (mut ue, mut ue_t) = (vec![0.0; ndof], vec![0.0; ndof]);
        let mut re = vec![0.0; ndof];
        let condensed = jacobian && self.ws.condense.is_some();
        let mut ke = vec![0.0; if jacobian { ndof * ndof } else { 0 }];
        let mut kp = vec![0.0; if condensed { ndof * ndof } else { 0 }];
        let run_len = run_len(nn, nc);
        let mut run = 0; // the next plain cell's runs
        let mut next = 0; // the next COO entry
        let full: Vec<&dyn Pointwise> = self.full.iter().map(|b| b.as_ref()).collect();
        let reduced: Vec<&dyn Pointwise> = self.reduced.iter().map(|b| b.as_ref()).collect();
        for c in 0..self.mesh.local_cells() {
            self.gather(c, u, &mut ue);
            self.gather(c, u_t, &mut ue_t);
            re.iter_mut().for_each(|v| *v = 0.0);
            let mut r = f_local.is_some().then_some(&mut re[..]);
            let mut res = element_accumulate(
                &self.geo_full[c],
                &full,
                &mut self.ws,
                t,
                &ue,
                &ue_t,
                shift,
                r.as_deref_mut(),
                jacobian,
            );
            if res.is_ok() && !reduced.is_empty() {
                res = element_accumulate(
                    &self.geo_reduced[c],
                    &reduced,
                    &mut self.ws,
                    t,
                    &ue,
                    &ue_t,
                    shift,
                    r,
                    jacobian,
                );
            }
            if let Err(e) = res {
                // Stop the loop but not the collective calls that follow (see `collective`).
                self.last_domain_error = Some(e);
                return Ok(true);
            }
            if let Some(f) = f_local.as_deref_mut() {
                for (a, &v) in self.mesh.cell(c).iter().enumerate() {
                    let o = self.disc.vertex_offset[v];
                    for i in 0..nc {
                        f[o + i] += re[a * nc + i];
                    }
                }
            }
            if !jacobian {
                continue;
            }
            if self.plain_cell[c] {
                self.ws
                    .add_element_matrix(
                        nn,
                        &self.coo_runs[run..run + run_len],
                        values,
                        condensed.then_some(&mut values_p[..]),
                    )
                    .map_err(CallbackError::Fatal)?;
                run += run_len;
            } else {
                self.ws
                    .take_element_matrix(nn, &mut ke, condensed.then_some(&mut kp[..]))
                    .map_err(CallbackError::Fatal)?;
                self.for_each_entry(c, |r, s, _, _, w| {
                    let k = (self.coo_slot[next] & !FIRST_TOUCH) as usize;
                    if self.coo_slot[next] & FIRST_TOUCH != 0 {
                        values[k] = w * ke[r * ndof + s];
                        if condensed {
                            values_p[k] = w * kp[r * ndof + s];
                        }
                    } else {
                        values[k] += w * ke[r * ndof + s];
                        if condensed {
                            values_p[k] += w * kp[r * ndof + s];
                        }
                    }
                    next += 1;
                });
            }
        }
        if jacobian && (next != self.coo_slot.len() || run != self.coo_runs.len()) {
            return Err(CallbackError::Fatal(format!(
                "the Jacobian has {next} entries and {run} runs, its pattern {} and {}",
                self.coo_slot.len(),
                self.coo_runs.len()
            )));
        }
        Ok(false)
    }

    /// A domain error on any rank is one on every rank. Raised on one rank only, it would leave
    /// the others waiting in the next collective call (the scatter or the matrix assembly),
    /// and SNES would take different branches on different ranks. Every rank takes the error of
    /// the lowest rank that met one (one all-reduce when none did), so that the run's reason,
    /// written by rank 0, names the fold and its place wherever it was. `local` is true only
    /// where [`Self::assemble`] set `last_domain_error`.
    fn collective(&mut self, local: bool) -> Result<(), CallbackError> {
        let comm = self.mesh.dm.comm()?;
        // the point and, where the model has one, φ: [x, y(, φ)]
        let mine = self
            .last_domain_error
            .as_ref()
            .filter(|_| local)
            .map(|e| (e.x.iter().copied().chain(e.phi).collect::<Vec<f64>>(), e.message.as_str()));
        let Some((at, message)) =
            crate::comm::from_lowest(&*comm.mpi(), mine.as_ref().map(|(at, m)| (&at[..], *m)))
        else {
            return Ok(());
        };
        let e = DomainError { message, x: [at[0], at[1]], phi: at.get(2).copied() };
        let msg = e.to_string();
        self.last_domain_error = Some(e);
        Err(CallbackError::Domain(msg))
    }

    /// `F(t, U, U_t)` into the global vector `f`.
    pub fn residual(
        &mut self,
        t: f64,
        u: VecRef<'_>,
        u_t: VecRef<'_>,
        f: VecRef<'_>,
    ) -> Result<(), CallbackError> {
        let dm = self.mesh.dm.share()?;
        let (ul, utl, fl) = (dm.get_local_vector()?, dm.get_local_vector()?, dm.get_local_vector()?);
        self.to_local(u, ul.as_ref(), t, false)?;
        self.to_local(u_t, utl.as_ref(), t, true)?;
        let mut flr = fl.as_ref();
        flr.set_all(0.0)?;
        let bad;
        {
            let (ua, uta) = (ul.as_ref(), utl.as_ref());
            let (ua, uta) = (ua.read()?, uta.read()?);
            let mut fa = flr.write()?;
            bad = self.assemble(t, &ua, &uta, 0.0, Some(&mut fa), None)?;
        }
        let mut fg = f;
        fg.set_all(0.0)?;
        dm.local_to_global_add(fl.as_ref(), f)?;
        self.collective(bad)
    }

    /// `∂F/∂U + shift ∂F/∂U_t` into `p` (and `a` if it is a different matrix); with a
    /// [`Condensation`], the Jacobian into `a` and the physics-based preconditioning matrix
    /// into `p`.
    pub fn jacobian(
        &mut self,
        t: f64,
        u: VecRef<'_>,
        u_t: VecRef<'_>,
        shift: f64,
        a: MatRef<'_>,
        p: MatRef<'_>,
    ) -> Result<(), CallbackError> {
        let dm = self.mesh.dm.share()?;
        let (ul, utl) = (dm.get_local_vector()?, dm.get_local_vector()?);
        self.to_local(u, ul.as_ref(), t, false)?;
        self.to_local(u_t, utl.as_ref(), t, true)?;
        let condensed = self.ws.condense.is_some() && a != p;
        let jac = if condensed { a } else { p };
        for m in if condensed { vec![a, p] } else { vec![p] } {
            if !self.coo_matrices.contains(&m.id()?) {
                self.set_pattern(m)?;
            }
        }
        let (ua, uta) = (ul.as_ref(), utl.as_ref());
        let (ua, uta) = (ua.read()?, uta.read()?);
        let direct = |m: MatRef<'_>| -> petsc::Result<bool> {
            Ok(self.direct_matrices.contains(&(m.id()?, m.nonzero_state()?)))
        };
        // a cell that left the domain stops the loop: the values are incomplete, yet the calls
        // below are collective (the Jacobian is discarded anyway)
        let bad = if direct(jac)? && (!condensed || direct(p)?) {
            let mut va = seq_aij_values(&jac)?;
            let mut vp = if condensed { Some(seq_aij_values(&p)?) } else { None };
            if !self.first_touch {
                va.fill(0.0);
                vp.iter_mut().for_each(|v| v.fill(0.0));
            }
            let bad = self.assemble(
                t,
                &ua,
                &uta,
                shift,
                None,
                Some((&mut va, vp.as_deref_mut().unwrap_or(&mut []))),
            )?;
            drop((va, vp));
            jac.assemble()?;
            if condensed {
                p.assemble()?;
            }
            bad
        } else {
            let distinct = self.coo_pattern.as_ref().map_or(0, |(rows, _)| rows.len());
            let (mut va, mut vp) =
                (std::mem::take(&mut self.coo_values), std::mem::take(&mut self.coo_values_p));
            if !self.first_touch {
                va.clear();
                vp.clear();
            }
            va.resize(distinct, 0.0);
            vp.resize(if condensed { distinct } else { 0 }, 0.0);
            let bad = self.assemble(t, &ua, &uta, shift, None, Some((&mut va, &mut vp)));
            (self.coo_values, self.coo_values_p) = (va, vp);
            let bad = bad?;
            jac.set_values_coo(&self.coo_values)?;
            if condensed {
                p.set_values_coo(&self.coo_values_p)?;
            }
            bad
        };
        if !condensed && a != p {
            a.assemble()?;
        }
        self.collective(bad)
    }

    /// Global vectors from per-vertex values: `values[v * width + s * nc ..][..nc]` are state
    /// `s`'s dofs at local vertex `v` (`width = nc × states`); a non-finite value (a vertex
    /// that has none, such as a hanging one, which its anchors give) becomes 0.
    pub fn globals_from_vertex_values(&self, values: &[f64], states: usize) -> petsc::Result<Vec<Vector>> {
        let nc = self.disc.per_node();
        let width = nc * states;
        let dm = &self.mesh.dm;
        let local = dm.get_local_vector()?;
        let mut out = Vec::with_capacity(states);
        for s in 0..states {
            {
                let mut l = local.as_ref();
                let mut a = l.write()?;
                for v in 0..self.mesh.coords.len() {
                    let (o, m) = (self.disc.vertex_offset[v], v * width + s * nc);
                    for c in 0..nc {
                        let x = values[m + c];
                        a[o + c] = if x.is_finite() { x } else { 0.0 };
                    }
                }
            }
            let g = dm.create_global_vector()?;
            dm.local_to_global_insert(local.as_ref(), g.vec_ref())?;
            out.push(g);
        }
        Ok(out)
    }

    /// Per dof of the local layout, `time.field_atol[f] / time.atol` for the field `f` it
    /// belongs to, 1 for a field not named (formulation §5, per-field tolerances).
    pub fn field_tolerance_scale(
        &self,
        atol: f64,
        field_atol: &std::collections::BTreeMap<String, f64>,
    ) -> petsc::Result<Vec<f64>> {
        let local = self.mesh.dm.get_local_vector()?;
        let n = local.as_ref().read()?.len();
        let mut s = vec![1.0; n];
        let layout = &self.disc.layout;
        for (f, name) in layout.names.iter().enumerate() {
            let Some(&a) = field_atol.get(*name) else { continue };
            let off = layout.offset(f);
            for &o in &self.disc.vertex_offset {
                s[o + off..o + off + layout.components[f]].fill(a / atol);
            }
        }
        Ok(s)
    }

    /// Per-dof scales, in the local layout, that turn the step adaptor's RMS error norm into a
    /// mean over the domain on a mesh of mixed cell sizes (formulation §5): `s_i = √(m̄ / m_i)`
    /// with `m_i = ∫ N_i dx` (the lumped mass of dof i, hanging vertices' shares given to their
    /// anchors) and `m̄` its mean over the global dofs. Dof i's tolerances times `s_i` give
    /// `E² = Σ m_i (e_i / tol_i)² / Σ m_i`: a dof of a coarse cell counts for the area it stands
    /// for, and the norm of an error at the interface is that of the uniform finest mesh.
    pub fn error_norm_scale(&self) -> petsc::Result<Vec<f64>> {
        let dm = &self.mesh.dm;
        let nn = self.mesh.kind.nodes();
        let nc = self.disc.per_node();
        let local = dm.get_local_vector()?;
        {
            let mut l = local.as_ref();
            l.set_all(0.0)?;
            let mut m = l.write()?;
            for c in 0..self.mesh.local_cells() {
                let area: f64 = self.geo_full[c].jxw.iter().sum();
                for &v in self.mesh.cell(c) {
                    let o = self.disc.vertex_offset[v];
                    m[o..o + nc].iter_mut().for_each(|x| *x += area / nn as f64);
                }
            }
        }
        let mut g = dm.create_global_vector()?;
        g.set_all(0.0)?;
        dm.local_to_global_add(local.as_ref(), g.vec_ref())?;
        let comm = dm.comm()?;
        let total = crate::comm::sum(&*comm.mpi(), g.read()?.iter().sum::<f64>());
        let mean = total / g.global_size()?.max(1) as f64;
        dm.global_to_local(g.vec_ref(), local.as_ref())?;
        let lr = local.as_ref();
        let m = lr.read()?;
        // constrained dofs (Dirichlet) are not in the norm: any positive value will do
        Ok(m.iter().map(|&mi| if mi > 0.0 { (mean / mi).sqrt() } else { 1.0 }).collect())
    }

    /// Calls `f(x, u, grad_u, jxw)` at every full-rule quadrature point of the local cells
    /// (each cell belongs to exactly one rank: sums over ranks are integrals over Ω).
    pub fn for_each_point(&self, u: &[f64], f: impl FnMut([f64; 2], &[f64], &[[f64; 2]], f64)) {
        self.for_each_point_of(false, u, f)
    }

    /// [`Self::for_each_point`] with the full (`reduced = false`) or the one-point rule.
    pub fn for_each_point_of(
        &self,
        reduced: bool,
        u: &[f64],
        mut f: impl FnMut([f64; 2], &[f64], &[[f64; 2]], f64),
    ) {
        let nn = self.mesh.kind.nodes();
        let nc = self.disc.per_node();
        let mut ue = vec![0.0; nn * nc];
        let (mut uq, mut gq) = (vec![0.0; nc], vec![[0.0; 2]; nc]);
        for c in 0..self.mesh.local_cells() {
            self.gather(c, u, &mut ue);
            let geo = if reduced { &self.geo_reduced[c] } else { &self.geo_full[c] };
            for q in 0..geo.points() {
                crate::fem::interp::interpolate(&geo.n[q], &geo.dn[q], nn, &ue, &mut uq, &mut gq);
                f(geo.x[q], &uq, &gq, geo.jxw[q]);
            }
        }
    }
}

impl Assembler {
    /// The correction of a finer rule over the full one: in the local cells where
    /// `resolve(cell values)` holds, calls `f(x, u, grad_u, w)` at the points of the `n × n`
    /// Gauss rule ([`crate::fem::basis::ElementKind::gauss_quadrature`]) with their weights `w = jxw`, and at the
    /// full rule's points with `w = −jxw`. Added to a sum over [`Self::for_each_point`], it gives
    /// the finer rule's integral in those cells, for integrands that vary within a cell more than
    /// the full rule resolves (the diagnostic mass, formulation §8), at the cost of those cells
    /// only.
    pub fn for_each_point_refined(
        &self,
        u: &[f64],
        n: usize,
        resolve: impl Fn(&[f64]) -> bool,
        mut f: impl FnMut([f64; 2], &[f64], &[[f64; 2]], f64),
    ) {
        let kind = self.mesh.kind;
        let nn = kind.nodes();
        let nc = self.disc.per_node();
        let fine = kind.gauss_quadrature(n);
        let mut ue = vec![0.0; nn * nc];
        let mut xe = vec![[0.0; 2]; nn];
        let (mut uq, mut gq) = (vec![0.0; nc], vec![[0.0; 2]; nc]);
        for c in 0..self.mesh.local_cells() {
            self.gather(c, u, &mut ue);
            if !resolve(&ue) {
                continue;
            }
            self.mesh.cell_coords(c, &mut xe);
            // the cell passed Geometry::new with the full rule at set-up: it is not degenerate
            let Some(geo) = Geometry::new(kind, &fine, &xe) else { continue };
            for (g, sign) in [(&geo, 1.0), (&self.geo_full[c], -1.0)] {
                for q in 0..g.points() {
                    crate::fem::interp::interpolate(&g.n[q], &g.dn[q], nn, &ue, &mut uq, &mut gq);
                    f(g.x[q], &uq, &gq, sign * g.jxw[q]);
                }
            }
        }
    }

    /// The nodal values of local cell `c` from the local vector `a`, node-major.
    pub fn cell_values(&self, c: usize, a: &[f64]) -> Vec<f64> {
        let mut ue = vec![0.0; self.mesh.kind.nodes() * self.disc.per_node()];
        self.gather(c, a, &mut ue);
        ue
    }

    /// Values and gradients of every component at the centre of local cell `c`.
    pub fn at_center(&self, c: usize, a: &[f64]) -> Option<crate::fem::Interpolated> {
        let mut xe = [[0.0; 2]; 4];
        let nn = self.mesh.kind.nodes();
        self.mesh.cell_coords(c, &mut xe[..nn]);
        crate::fem::Interpolated::at_center(
            self.mesh.kind,
            &xe[..nn],
            &self.cell_values(c, a),
            self.disc.per_node(),
        )
    }
}

/// The number of runs of a plain cell ([`Workspace::add_element_matrix`]).
fn run_len(nodes: usize, nc: usize) -> usize {
    nodes * nc * nodes
}

/// Flags with [`FIRST_TOUCH`] the general cells' slots and the plain cells' runs that are the
/// first contribution to their entries, in the assembly's order (cells in order; a plain cell's
/// runs, or a general cell's slots, in order), and says whether that is consistent: every
/// entry of a run first touched by the run, or none. `ends[c]`: the end of cell `c`'s element
/// entries; `lens` a plain cell's run lengths ([`run_lengths`]); `distinct` the pattern's
/// size. Leaves no flag when it is not consistent.
fn flag_first_touches(
    general: &mut [u32],
    runs: &mut [u32],
    plain: &[bool],
    ends: &[usize],
    lens: &[usize],
    distinct: usize,
) -> bool {
    if distinct >= FIRST_TOUCH as usize {
        return false;
    }
    let mut seen = vec![false; distinct];
    let (mut g, mut r) = (0, 0);
    let mut start = 0;
    let mut consistent = true;
    for (c, &end) in ends.iter().enumerate() {
        if plain[c] {
            for (q, &n) in lens.iter().enumerate() {
                let s = runs[r + q] as usize;
                if n == 0 {
                    continue;
                }
                let first = !seen[s];
                consistent &= seen[s..s + n].iter().all(|&t| t != first);
                seen[s..s + n].iter_mut().for_each(|t| *t = true);
                if first {
                    runs[r + q] |= FIRST_TOUCH;
                }
            }
            r += lens.len();
        } else {
            for k in &mut general[g..g + (end - start)] {
                if !std::mem::replace(&mut seen[*k as usize], true) {
                    *k |= FIRST_TOUCH;
                }
            }
            g += end - start;
        }
        start = end;
    }
    if !consistent {
        general.iter_mut().chain(runs.iter_mut()).for_each(|k| *k &= !FIRST_TOUCH);
    }
    consistent
}

/// A matrix checked to be SeqAIJ when its pattern was set: its value array.
fn seq_aij_values<'m>(m: &'m MatRef<'_>) -> Result<petsc::MatValuesWrite<'m>, CallbackError> {
    m.seq_aij_values()?
        .ok_or_else(|| CallbackError::Fatal("the Jacobian is no longer a SeqAIJ matrix".into()))
}

/// The [`Workspace::add_element_matrix`] runs of a plain cell whose element entries, in
/// `for_each_entry`'s order (row `(a, i)`, then node `b`, then the pattern's components `j`),
/// have the slots `entries`; `lens` the runs' lengths ([`run_lengths`]). `None` where a run's
/// slots are not consecutive.
fn cell_runs(entries: &[u32], lens: &[usize]) -> Option<Vec<u32>> {
    let mut runs = Vec::with_capacity(lens.len());
    let mut at = 0;
    for &len in lens {
        let run = entries.get(at..at + len)?;
        let first = run.first().copied().unwrap_or(0);
        if run.iter().enumerate().any(|(t, &k)| k != first + t as u32) {
            return None;
        }
        runs.push(first);
        at += len;
    }
    (at == entries.len()).then_some(runs)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two 1-node "cells" of 2 components, all 4 pairs: one run per row component, of 2 slots.
    #[test]
    fn a_plain_cells_runs_are_its_consecutive_slots_and_the_first_touch_of_each_is_flagged() {
        let lens = run_lengths(2, 1, 0b1111);
        assert_eq!(lens, vec![2, 2]);
        assert_eq!(cell_runs(&[4, 5, 0, 1], &lens), Some(vec![4, 0]));
        assert_eq!(cell_runs(&[4, 6, 0, 1], &lens), None, "slots 4, 6 are not one run");
        assert_eq!(cell_runs(&[4, 5, 0], &lens), None, "too few entries");
        // cell 0 plain (runs at 0 and 2), cell 1 general (slots 2, 3, 4, 5), cell 2 plain again
        let mut runs = vec![0, 2, 0, 4];
        let mut general = vec![2, 3, 4, 5];
        let plain = [true, false, true];
        let ends = [4, 8, 12];
        assert!(flag_first_touches(&mut general, &mut runs, &plain, &ends, &lens, 6));
        let f = FIRST_TOUCH;
        assert_eq!(runs, vec![f, 2 | f, 0, 4]);
        assert_eq!(general, vec![2, 3, 4 | f, 5 | f]);
        // a run of slots 5 (touched by cell 1) and 6 (not yet): no flag anywhere
        let mut runs = vec![0, 2, 0, 5];
        let mut general = vec![2, 3, 4, 5];
        assert!(!flag_first_touches(&mut general, &mut runs, &plain, &ends, &lens, 7));
        assert!(runs.iter().chain(&general).all(|k| k & FIRST_TOUCH == 0));
    }
}
