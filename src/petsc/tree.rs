//! DMPlex with a tree of non-conforming points (hanging vertices): creation from a DAG, the
//! parent relation (`DMPlexSetTree`), anchors and the constraint matrix (the Jacobian's Cᵀ K C
//! is applied by the assembler's COO pattern, `src/problem.rs`). See
//! `../shared/docs/amr-petsc318.md` for what this PETSc build was shown to do with these.
use super::{check, ffi, Comm, Dm, Result};
use std::ptr;

/// The anchors of the constrained points (`DMPlexGetAnchors`), copied out: `(point, anchors)`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Anchors {
    pub points: Vec<(i32, Vec<i32>)>,
}

impl Dm {
    /// `DMPlexCreate` + `DMSetDimension(2)` + `DMPlexCreateFromDAG` (depth 2: vertices, edges,
    /// cells). Rank 0 passes the whole mesh; the other ranks pass empty arrays and
    /// `num_points = [0, 0, 0]`.
    pub fn plex_from_dag(
        comm: Comm,
        num_points: [i32; 3],
        cone_sizes: &[i32],
        cones: &[i32],
        orientations: &[i32],
        vertex_coords: &[f64],
    ) -> Result<Dm> {
        let total: i32 = num_points.iter().sum();
        let cone_total: i32 = cone_sizes.iter().sum();
        let consistent = cone_sizes.len() == total as usize
            && cones.len() == cone_total as usize
            && orientations.len() == cones.len()
            && vertex_coords.len() == 2 * num_points[0] as usize;
        if !consistent {
            return Err(super::PetscError {
                code: ffi::PETSC_ERR_ARG_SIZ as i32,
                message: "plex_from_dag: array sizes do not match num_points".into(),
            });
        }
        let mut raw = ptr::null_mut();
        // SAFETY: comm is live; the new DM is owned by the wrapper at once (destroyed on error).
        // PETSc reads `total` cone sizes, their sum of cones and orientations, and 2 × vertices
        // coordinates: the lengths checked above.
        unsafe {
            check(ffi::DMPlexCreate(comm.raw(), &mut raw))?;
            let dm = Dm::from_raw(raw);
            check(ffi::DMSetDimension(dm.as_raw(), 2))?;
            check(ffi::DMPlexCreateFromDAG(
                dm.as_raw(),
                2,
                num_points.as_ptr(),
                cone_sizes.as_ptr(),
                cones.as_ptr(),
                orientations.as_ptr(),
                vertex_coords.as_ptr(),
            ))?;
            Ok(dm)
        }
    }

    /// `DMPlexSetTree` without a reference tree: `children` (ascending) have `parents` and
    /// `child_ids`, one each. PETSc derives the anchors (the closure of each child's parent).
    pub fn set_tree(&self, children: &[i32], parents: &[i32], child_ids: &[i32]) -> Result<()> {
        assert!(
            parents.len() == children.len() && child_ids.len() == children.len(),
            "set_tree: one parent and child id per child"
        );
        assert!(children.windows(2).all(|w| w[0] < w[1]), "set_tree: children must ascend");
        let (p0, p1) = self.chart()?;
        let comm = self.comm()?;
        let mut sec = ptr::null_mut();
        // SAFETY: the DM is live; the section is created here, given one dof per child (so its
        // offsets follow `children`, the order of `parents` and `child_ids`), and destroyed after
        // DMPlexSetTree took its own reference; PETSc copies both arrays (plextree.c), so the
        // const-to-mut casts are never written through.
        unsafe {
            check(ffi::PetscSectionCreate(comm.raw(), &mut sec))?;
            let section = super::Section::from_raw(sec);
            check(ffi::PetscSectionSetChart(sec, p0, p1))?;
            for &c in children {
                check(ffi::PetscSectionSetDof(sec, c, 1))?;
            }
            check(ffi::PetscSectionSetUp(sec))?;
            check(ffi::DMPlexSetTree(
                self.as_raw(),
                section.as_raw(),
                parents.as_ptr() as *mut i32,
                child_ids.as_ptr() as *mut i32,
            ))
        }
    }

    /// The local points owned by another rank (the leaves of the point SF), ascending.
    pub fn ghost_points(&self) -> Result<Vec<i32>> {
        let mut sf = ptr::null_mut();
        let (mut nroots, mut nleaves) = (0, 0);
        let mut leaves: *const i32 = ptr::null();
        let mut remote: *const ffi::PetscSFNode = ptr::null();
        // SAFETY: the DM is live; the SF is borrowed from it; PetscSFGetGraph lends its arrays
        // (`nleaves` entries, or NULL leaves meaning 0..nleaves), copied at once.
        unsafe {
            check(ffi::DMGetPointSF(self.as_raw(), &mut sf))?;
            check(ffi::PetscSFGetGraph(sf, &mut nroots, &mut nleaves, &mut leaves, &mut remote))?;
            if nroots < 0 || nleaves <= 0 {
                return Ok(vec![]);
            }
            let mut out: Vec<i32> = if leaves.is_null() {
                (0..nleaves).collect()
            } else {
                std::slice::from_raw_parts(leaves, nleaves as usize).to_vec()
            };
            out.sort_unstable();
            Ok(out)
        }
    }

    /// `DMSetLocalSection` on a DM with a tree, with its constraint matrix C created and, with
    /// `mean`, filled by [`Dm::fill_mean_constraints`] (returns the constrained points). Without
    /// `mean` C stays zero: only for a DM that is never scattered global-to-local (the scatter
    /// would set the constrained points to 0; PETSc's HDF5 `VecView` does scatter).
    ///
    /// `DMSetLocalSection` gives the DM one placeholder field per section field, and with DM
    /// fields `DMGetDefaultConstraints` tries to compute C from PetscFE discretizations and
    /// fails ("PetscDS discretization id … not recognized"). So C is created with the fields
    /// cleared (`DMClearFields`: C only preallocated from the anchors), then the section is set
    /// again, which restores the fields and keeps C.
    pub fn set_local_section_on_tree(&self, s: &super::Section, mean: bool) -> Result<usize> {
        self.set_local_section(s)?;
        self.create_constraints_keeping_fields(mean)
    }

    /// The coordinate DM's constraint matrix, filled with means (a hanging vertex's
    /// coordinates are the mean of its parent edge's ends). Without it, `DMGetCoordinates`
    /// (e.g. inside `DMView`) fails on a DM with a tree: its local-to-global scatter asks the
    /// coordinate DM, which has fields, for its constraints (the failure described at
    /// [`Dm::set_local_section_on_tree`]).
    pub fn prepare_coordinate_constraints(&self) -> Result<()> {
        let mut cdm = ptr::null_mut();
        // SAFETY: the DM is live; the coordinate DM is borrowed from it, and the wrapper takes
        // its own reference (released in its Drop).
        let cdm = unsafe {
            check(ffi::DMGetCoordinateDM(self.as_raw(), &mut cdm))?;
            check(ffi::PetscObjectReference(cdm as ffi::PetscObject))?;
            Dm::from_raw(cdm)
        };
        cdm.create_constraints_keeping_fields(true)?;
        Ok(())
    }

    /// Creates (and with `mean` fills) C with the DM's fields cleared, then sets the DM's own
    /// local section again to restore them.
    fn create_constraints_keeping_fields(&self, mean: bool) -> Result<usize> {
        let mut sec = ptr::null_mut();
        // SAFETY: the DM is live; its local section is kept alive by the wrapper's own reference
        // while the DM's fields are cleared and the section set again.
        let section = unsafe {
            check(ffi::DMGetLocalSection(self.as_raw(), &mut sec))?;
            check(ffi::PetscObjectReference(sec as ffi::PetscObject))?;
            super::Section::from_raw(sec)
        };
        // SAFETY: the DM is live.
        unsafe { check(ffi::DMClearFields(self.as_raw()))? };
        let n = if mean {
            self.fill_mean_constraints()?
        } else {
            let mut cmat = ptr::null_mut();
            // SAFETY: the DM is live; only creates C (borrowed from the DM, not kept).
            unsafe {
                check(ffi::DMGetDefaultConstraints(
                    self.as_raw(),
                    ptr::null_mut(),
                    &mut cmat,
                    ptr::null_mut(),
                ))?
            };
            0
        };
        self.set_local_section(&section)?;
        Ok(n)
    }

    /// `DMPlexSetAdjacencyUseAnchors`: the matrix preallocation couples a constrained point's
    /// neighbours to its anchors (needed before `DMCreateMatrix` on a mesh with a tree).
    pub fn set_adjacency_use_anchors(&self, on: bool) -> Result<()> {
        let flag = if on { ffi::PETSC_TRUE } else { ffi::PETSC_FALSE };
        // SAFETY: the DM is live.
        unsafe { check(ffi::DMPlexSetAdjacencyUseAnchors(self.as_raw(), flag)) }
    }

    /// The constrained points and their anchors (empty without a tree or anchors).
    pub fn anchors(&self) -> Result<Anchors> {
        let (mut sec, mut is) = (ptr::null_mut(), ptr::null_mut());
        // SAFETY: the DM is live; the anchor section and IS are borrowed from it (no reference
        // taken) and only read during this call; the IS indices are restored before returning.
        unsafe {
            check(ffi::DMPlexGetAnchors(self.as_raw(), &mut sec, &mut is))?;
            if sec.is_null() || is.is_null() {
                return Ok(Anchors::default());
            }
            let (mut a0, mut a1) = (0, 0);
            check(ffi::PetscSectionGetChart(sec, &mut a0, &mut a1))?;
            let mut n = 0;
            check(ffi::ISGetLocalSize(is, &mut n))?;
            let mut idx: *const i32 = ptr::null();
            check(ffi::ISGetIndices(is, &mut idx))?;
            let all = if n > 0 { std::slice::from_raw_parts(idx, n as usize).to_vec() } else { vec![] };
            check(ffi::ISRestoreIndices(is, &mut idx))?;
            let mut points = Vec::new();
            for p in a0..a1 {
                let (mut d, mut o) = (0, 0);
                check(ffi::PetscSectionGetDof(sec, p, &mut d))?;
                if d > 0 {
                    check(ffi::PetscSectionGetOffset(sec, p, &mut o))?;
                    points.push((p, all[o as usize..(o + d) as usize].to_vec()));
                }
            }
            Ok(Anchors { points })
        }
    }

    /// Fills the default constraint matrix C (`DMGetDefaultConstraints`, created by PETSc from
    /// the anchors and the local section, which must be set) so that each constrained point's
    /// dofs are the mean of the same field and component of its anchors that carry dofs: ½–½
    /// for a hanging vertex on its parent edge. Returns the number of constrained points.
    /// `DMGlobalToLocal` then applies C, `DMLocalToGlobal(ADD)` Cᵀ.
    pub fn fill_mean_constraints(&self) -> Result<usize> {
        let anchors = self.anchors()?;
        if anchors.points.is_empty() {
            return Ok(0);
        }
        let local = self.local_section()?;
        let lsec = local.as_raw();
        let (mut csec, mut cmat) = (ptr::null_mut(), ptr::null_mut());
        // SAFETY: the DM is live; the constraint section and matrix are borrowed from it (no
        // reference taken), and the local section view borrows the DM; MatSetValues reads one
        // index and one value from locals.
        unsafe {
            check(ffi::DMGetDefaultConstraints(self.as_raw(), &mut csec, &mut cmat, ptr::null_mut()))?;
            if cmat.is_null() || csec.is_null() {
                return Err(super::PetscError {
                    code: ffi::PETSC_ERR_ARG_WRONGSTATE as i32,
                    message: "the DM has anchors but no default constraint matrix".into(),
                });
            }
            let mut nf = 0;
            check(ffi::PetscSectionGetNumFields(lsec, &mut nf))?;
            // a coordinate section's chart holds only the vertices: ask only inside the charts
            let (mut l0, mut l1, mut c0, mut c1) = (0, 0, 0, 0);
            check(ffi::PetscSectionGetChart(lsec, &mut l0, &mut l1))?;
            check(ffi::PetscSectionGetChart(csec, &mut c0, &mut c1))?;
            for (p, anchor_points) in &anchors.points {
                if !(c0..c1).contains(p) {
                    continue;
                }
                let mut carrying = Vec::new();
                for &a in anchor_points.iter().filter(|a| (l0..l1).contains(*a)) {
                    let mut d = 0;
                    check(ffi::PetscSectionGetDof(lsec, a, &mut d))?;
                    if d > 0 {
                        carrying.push(a);
                    }
                }
                if carrying.is_empty() {
                    continue;
                }
                let w = 1.0 / carrying.len() as f64;
                for f in 0..nf {
                    let (mut fdof, mut roff) = (0, 0);
                    check(ffi::PetscSectionGetFieldDof(csec, *p, f, &mut fdof))?;
                    check(ffi::PetscSectionGetFieldOffset(csec, *p, f, &mut roff))?;
                    for &a in &carrying {
                        let mut aoff = 0;
                        check(ffi::PetscSectionGetFieldOffset(lsec, a, f, &mut aoff))?;
                        for q in 0..fdof {
                            let (r, c) = (roff + q, aoff + q);
                            check(ffi::MatSetValues(cmat, 1, &r, 1, &c, &w, ffi::INSERT_VALUES))?;
                        }
                    }
                }
            }
            check(ffi::MatAssemblyBegin(cmat, ffi::MAT_FINAL_ASSEMBLY))?;
            check(ffi::MatAssemblyEnd(cmat, ffi::MAT_FINAL_ASSEMBLY))?;
        }
        Ok(anchors.points.len())
    }
}
