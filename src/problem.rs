//! The discrete problem `F(t, U, U_t) = 0`: the element loop over a distributed DMPlex,
//! Dirichlet values on constrained dofs, and the TS callbacks.
use crate::fem::assemble::{element_residual_jacobian, DomainError, Workspace};
use crate::fem::{Geometry, Pointwise};
use crate::mesh::{Discretization, Mesh};
use crate::petsc::{self, ts::CallbackError, Dm, MatRef, VecRef};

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

pub struct Assembler {
    pub mesh: Mesh,
    pub disc: Discretization,
    full: Vec<Box<dyn Pointwise>>,
    reduced: Vec<Box<dyn Pointwise>>,
    boundary: Box<dyn Boundary>,
    geo_full: Vec<Geometry>,
    geo_reduced: Vec<Geometry>,
    ws: Workspace,
    /// On a mesh with a tree: for each element dof (`cell * ndof + a * nc + i`), its index in
    /// PETSc's closure order; empty otherwise.
    closure_perm: Vec<usize>,
    ke_closure: Vec<f64>,
    /// Per local cell: a vertex of it is hanging, so its element matrix goes through
    /// `DMPlexMatSetClosure` (C applied); every other cell's through its global rows (C is the
    /// identity on its dofs), which is several times cheaper.
    constrained_cell: Vec<bool>,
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
        let ws = Workspace::new(disc.per_node());
        let (nn, nc) = (kind.nodes(), disc.per_node());
        let mut closure_perm = Vec::new();
        if mesh.has_tree() {
            let comps = &disc.layout.components;
            for c in 0..mesh.local_cells() {
                for a in 0..nn {
                    let k = mesh.closure_position[c * nn + a] as usize;
                    for (f, &ncomp) in comps.iter().enumerate() {
                        let off = disc.layout.offset(f);
                        for q in 0..ncomp {
                            // node-major (ours) → field-major, closure vertex order (PETSc's)
                            closure_perm.push(nn * off + k * ncomp + q);
                        }
                    }
                }
            }
            debug_assert_eq!(closure_perm.len(), mesh.local_cells() * nn * nc);
        }
        let ke_closure = vec![0.0; if mesh.has_tree() { (nn * nc).pow(2) } else { 0 }];
        let constrained_cell =
            (0..mesh.local_cells()).map(|c| mesh.cell(c).iter().any(|&v| mesh.hanging[v])).collect();
        Ok(Assembler {
            mesh,
            disc,
            full,
            reduced,
            boundary,
            geo_full,
            geo_reduced,
            ws,
            closure_perm,
            ke_closure,
            constrained_cell,
            last_domain_error: None,
        })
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

    fn gather(&self, c: usize, src: &[f64], out: &mut [f64]) {
        let nc = self.disc.per_node();
        for (a, &v) in self.mesh.cell(c).iter().enumerate() {
            let o = self.disc.vertex_offset[v];
            out[a * nc..(a + 1) * nc].copy_from_slice(&src[o..o + nc]);
        }
    }

    /// Element loop. Adds residuals into `f_local` and, with `jac`, the Jacobian into `jac`.
    /// Returns whether a cell of this rank left the model's domain.
    fn assemble(
        &mut self,
        t: f64,
        u: &[f64],
        u_t: &[f64],
        shift: f64,
        mut f_local: Option<&mut [f64]>,
        jac: Option<MatRef<'_>>,
    ) -> Result<bool, CallbackError> {
        let nn = self.mesh.kind.nodes();
        let nc = self.disc.per_node();
        let ndof = nn * nc;
        let (mut ue, mut ue_t) = (vec![0.0; ndof], vec![0.0; ndof]);
        let mut re = vec![0.0; ndof];
        let mut ke = vec![0.0; if jac.is_some() { ndof * ndof } else { 0 }];
        let full: Vec<&dyn Pointwise> = self.full.iter().map(|b| b.as_ref()).collect();
        let reduced: Vec<&dyn Pointwise> = self.reduced.iter().map(|b| b.as_ref()).collect();
        for c in 0..self.mesh.local_cells() {
            self.gather(c, u, &mut ue);
            self.gather(c, u_t, &mut ue_t);
            re.iter_mut().for_each(|v| *v = 0.0);
            ke.iter_mut().for_each(|v| *v = 0.0);
            let mut k = jac.is_some().then_some(&mut ke[..]);
            let mut res = element_residual_jacobian(
                &self.geo_full[c],
                &full,
                &mut self.ws,
                t,
                &ue,
                &ue_t,
                shift,
                &mut re,
                k.as_deref_mut(),
            );
            if res.is_ok() && !reduced.is_empty() {
                res = element_residual_jacobian(
                    &self.geo_reduced[c],
                    &reduced,
                    &mut self.ws,
                    t,
                    &ue,
                    &ue_t,
                    shift,
                    &mut re,
                    k,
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
            if let Some(m) = jac {
                if self.constrained_cell[c] {
                    // PETSc's closure order (field by field, vertices in closure order) so that
                    // DMPlexMatSetClosure applies the hanging-vertex constraints: Cᵀ K C.
                    let perm = &self.closure_perm[c * ndof..(c + 1) * ndof];
                    for (i, &pi) in perm.iter().enumerate() {
                        for (j, &pj) in perm.iter().enumerate() {
                            self.ke_closure[pi * ndof + pj] = ke[i * ndof + j];
                        }
                    }
                    m.add_closure(&self.mesh.dm, self.mesh.c_start + c as i32, &self.ke_closure)?;
                } else {
                    let rows = &self.disc.global_rows[c * ndof..(c + 1) * ndof];
                    m.add_block(rows, rows, &ke)?;
                }
            }
        }
        Ok(false)
    }

    /// A domain error on any rank is one on every rank. Raised on one rank only, it would leave
    /// the others waiting in the next collective call (the scatter or the matrix assembly),
    /// and SNES would take different branches on different ranks.
    fn collective(&mut self, local: bool) -> Result<(), CallbackError> {
        let comm = self.mesh.dm.comm()?;
        if !crate::comm::any(&*comm.mpi(), local) {
            return Ok(());
        }
        if !local {
            self.last_domain_error = None;
        }
        let msg = match &self.last_domain_error {
            Some(e) => e.to_string(),
            None => "the state left the model's domain on another rank".to_string(),
        };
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

    /// `∂F/∂U + shift ∂F/∂U_t` into `p` (and `a` if it is a different matrix).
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
        p.zero()?;
        let bad;
        {
            let (ua, uta) = (ul.as_ref(), utl.as_ref());
            let (ua, uta) = (ua.read()?, uta.read()?);
            bad = self.assemble(t, &ua, &uta, shift, None, Some(p))?;
        }
        p.assemble()?;
        if a != p {
            a.assemble()?;
        }
        self.collective(bad)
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
