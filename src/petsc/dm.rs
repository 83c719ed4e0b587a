//! DMPlex: creation, distribution, refinement, vectors and the RAII closure view.
use super::Section;
use super::{
    check, ffi, readable, writable, Comm, Dm, IndexSet, Matrix, Result, SectionRef, VecRef, Vector, Viewer,
};
use std::ptr;

/// `DMGetLocalVector` … `DMRestoreLocalVector`.
pub struct LocalVector<'a> {
    dm: &'a Dm,
    vec: ffi::Vec,
}

impl LocalVector<'_> {
    pub fn as_ref(&self) -> VecRef<'_> {
        // SAFETY: the view borrows self; the vector is lent by the DM until self is dropped.
        unsafe { VecRef::new(self.vec) }
    }
}

impl Drop for LocalVector<'_> {
    fn drop(&mut self) {
        // SAFETY: gives the vector obtained from DMGetLocalVector back to the same (borrowed,
        // hence live) DM; no view of it outlives `self`.
        unsafe {
            ffi::DMRestoreLocalVector(self.dm.as_raw(), &mut self.vec);
        }
    }
}

/// `DMPlexGetTransitiveClosure` … `DMPlexRestoreTransitiveClosure` (pairs of point, orientation).
pub struct Closure<'a> {
    dm: &'a Dm,
    point: i32,
    n: i32,
    pts: *mut i32,
}

impl Closure<'_> {
    pub fn points(&self) -> impl Iterator<Item = i32> + '_ {
        // SAFETY: PETSc's closure array holds `n` (point, orientation) pairs until the restore in
        // Drop, and the iterator borrows self.
        let s = unsafe { std::slice::from_raw_parts(self.pts, 2 * self.n as usize) };
        s.chunks(2).map(|c| c[0])
    }
}

impl Drop for Closure<'_> {
    fn drop(&mut self) {
        // SAFETY: gives the array back to the (borrowed, live) DM it came from, with the same
        // point and orientation flag.
        unsafe {
            ffi::DMPlexRestoreTransitiveClosure(
                self.dm.as_raw(),
                self.point,
                ffi::PETSC_TRUE,
                &mut self.n,
                &mut self.pts,
            );
        }
    }
}

impl Dm {
    /// `DMPlexCreateBoxMesh` of quadrilaterals (serial on rank 0 until distributed).
    pub fn plex_box_quads(comm: Comm, cells: [i32; 2], lower: [f64; 2], upper: [f64; 2]) -> Result<Dm> {
        let mut dm = ptr::null_mut();
        // SAFETY: comm is live; the arrays hold `dim` = 2 entries each; NULL periodicity means
        // none; the new DM's one reference is owned by the returned wrapper.
        unsafe {
            check(ffi::DMPlexCreateBoxMesh(
                comm.raw(),
                2,
                ffi::PETSC_FALSE,
                cells.as_ptr(),
                lower.as_ptr(),
                upper.as_ptr(),
                ptr::null(),
                ffi::PETSC_TRUE,
                &mut dm,
            ))?;
            Ok(Dm::from_raw(dm))
        }
    }

    /// `DMPlexCreateFromCellListPetsc`: rank 0 passes the whole mesh, the others nothing.
    pub fn plex_from_cells(comm: Comm, corners: i32, cells: &[i32], coords: &[f64]) -> Result<Dm> {
        let mut dm = ptr::null_mut();
        let ncells = (cells.len() / corners as usize) as i32;
        let nverts = (coords.len() / 2) as i32;
        // SAFETY: PETSc reads ncells * corners <= cells.len() vertex numbers and 2 * nverts <=
        // coords.len() coordinates; the new DM is owned by the returned wrapper.
        unsafe {
            check(ffi::DMPlexCreateFromCellListPetsc(
                comm.raw(),
                2,
                ncells,
                nverts,
                corners,
                ffi::PETSC_TRUE,
                cells.as_ptr(),
                2,
                coords.as_ptr(),
                &mut dm,
            ))?;
            Ok(Dm::from_raw(dm))
        }
    }

    /// `DMPlexDistribute` with no overlap; the partitioner can be chosen with
    /// `-petscpartitioner_type`.
    pub fn distribute(self) -> Result<Dm> {
        let mut part = ptr::null_mut();
        let mut dist = ptr::null_mut();
        // SAFETY: self is live; the partitioner is borrowed from it; a distributed DM, if any, is
        // new and owned by the returned wrapper (self is then dropped).
        unsafe {
            check(ffi::DMPlexGetPartitioner(self.as_raw(), &mut part))?;
            check(ffi::PetscPartitionerSetFromOptions(part))?;
            check(ffi::DMPlexDistribute(self.as_raw(), 0, ptr::null_mut(), &mut dist))?;
            if dist.is_null() {
                return Ok(self); // one rank: nothing to distribute
            }
            Ok(Dm::from_raw(dist))
        }
    }

    /// One level of uniform refinement (`DMRefine`).
    pub fn refine(&self) -> Result<Dm> {
        let mut fine = ptr::null_mut();
        // SAFETY: self is live; the refined DM is new and owned by the returned wrapper.
        unsafe {
            check(ffi::DMRefine(self.as_raw(), self.comm()?.raw(), &mut fine))?;
            Ok(Dm::from_raw(fine))
        }
    }

    /// `DMClone`: a new DM sharing this one's topology and coordinates, with its own section.
    pub fn shallow_clone(&self) -> Result<Dm> {
        let mut raw = ptr::null_mut();
        // SAFETY: self is live; the clone is new and owned by the returned wrapper.
        unsafe {
            check(ffi::DMClone(self.as_raw(), &mut raw))?;
            Ok(Dm::from_raw(raw))
        }
    }

    pub fn comm(&self) -> Result<Comm> {
        // SAFETY: self is a live DM (a PETSc object).
        unsafe { super::comm_of(self.as_raw() as ffi::PetscObject) }
    }

    pub fn set_name(&self, name: &str) -> Result<()> {
        // SAFETY: self is a live DM (a PETSc object).
        unsafe { super::set_name(self.as_raw() as ffi::PetscObject, name) }
    }

    /// Points of height `h` (0 = cells) as a half-open range.
    pub fn height_stratum(&self, h: i32) -> Result<(i32, i32)> {
        let (mut s, mut e) = (0, 0);
        // SAFETY: self is live; PETSc writes two PetscInts.
        unsafe { check(ffi::DMPlexGetHeightStratum(self.as_raw(), h, &mut s, &mut e))? };
        Ok((s, e))
    }

    /// Points of depth `d` (0 = vertices).
    pub fn depth_stratum(&self, d: i32) -> Result<(i32, i32)> {
        let (mut s, mut e) = (0, 0);
        // SAFETY: self is live; PETSc writes two PetscInts.
        unsafe { check(ffi::DMPlexGetDepthStratum(self.as_raw(), d, &mut s, &mut e))? };
        Ok((s, e))
    }

    pub fn chart(&self) -> Result<(i32, i32)> {
        let (mut s, mut e) = (0, 0);
        // SAFETY: self is live; PETSc writes two PetscInts.
        unsafe { check(ffi::DMPlexGetChart(self.as_raw(), &mut s, &mut e))? };
        Ok((s, e))
    }

    pub fn closure(&self, p: i32) -> Result<Closure<'_>> {
        let mut n = 0;
        let mut pts = ptr::null_mut();
        // SAFETY: self is live; PETSc lends an array of 2n ints until the restore in Closure's
        // Drop (Closure borrows self).
        unsafe {
            check(ffi::DMPlexGetTransitiveClosure(self.as_raw(), p, ffi::PETSC_TRUE, &mut n, &mut pts))?
        };
        Ok(Closure { dm: self, point: p, n, pts })
    }

    /// Local (ghosted) vertex coordinates: coordinate section and a copy of the array.
    pub fn local_coordinates(&self) -> Result<(SectionRef<'_>, Vec<f64>)> {
        let mut sec = ptr::null_mut();
        let mut v = ptr::null_mut();
        // SAFETY: self is live; both objects are borrowed from it (no reference taken) and live
        // as long as self is not changed, which the returned view's borrow of self ensures.
        unsafe {
            check(ffi::DMGetCoordinateSection(self.as_raw(), &mut sec))?;
            check(ffi::DMGetCoordinatesLocal(self.as_raw(), &mut v))?;
            let data = VecRef::new(v).read()?.to_vec();
            Ok((SectionRef::new(sec), data))
        }
    }

    pub fn set_local_section(&self, s: &Section) -> Result<()> {
        // SAFETY: both live; the DM takes its own reference to the section.
        unsafe { check(ffi::DMSetLocalSection(self.as_raw(), s.as_raw())) }
    }

    pub fn local_section(&self) -> Result<SectionRef<'_>> {
        let mut s = ptr::null_mut();
        // SAFETY: self is live; the section is borrowed from it for the view's lifetime.
        unsafe {
            check(ffi::DMGetLocalSection(self.as_raw(), &mut s))?;
            Ok(SectionRef::new(s))
        }
    }

    pub fn global_section(&self) -> Result<SectionRef<'_>> {
        let mut s = ptr::null_mut();
        // SAFETY: self is live; the section is borrowed from it for the view's lifetime.
        unsafe {
            check(ffi::DMGetGlobalSection(self.as_raw(), &mut s))?;
            Ok(SectionRef::new(s))
        }
    }

    pub fn create_global_vector(&self) -> Result<Vector> {
        let mut v = ptr::null_mut();
        // SAFETY: self is live; the new vector is owned by the returned wrapper.
        unsafe {
            check(ffi::DMCreateGlobalVector(self.as_raw(), &mut v))?;
            Ok(Vector::from_raw(v))
        }
    }

    pub fn get_local_vector(&self) -> Result<LocalVector<'_>> {
        let mut v = ptr::null_mut();
        // SAFETY: self is live; the vector is lent until DMRestoreLocalVector in LocalVector's
        // Drop (LocalVector borrows self).
        unsafe { check(ffi::DMGetLocalVector(self.as_raw(), &mut v))? };
        Ok(LocalVector { dm: self, vec: v })
    }

    pub fn global_to_local(&self, g: VecRef<'_>, l: VecRef<'_>) -> Result<()> {
        readable(g.as_raw())?;
        writable(l.as_raw())?;
        // SAFETY: the DM and both vectors are live (borrowed), with no conflicting array view
        // out (checked above); PETSc checks their layouts.
        unsafe {
            check(ffi::DMGlobalToLocalBegin(self.as_raw(), g.as_raw(), ffi::INSERT_VALUES, l.as_raw()))?;
            check(ffi::DMGlobalToLocalEnd(self.as_raw(), g.as_raw(), ffi::INSERT_VALUES, l.as_raw()))
        }
    }

    /// Copies owned local values into the global vector (`INSERT_VALUES`).
    pub fn local_to_global_insert(&self, l: VecRef<'_>, g: VecRef<'_>) -> Result<()> {
        readable(l.as_raw())?;
        writable(g.as_raw())?;
        // SAFETY: as in `global_to_local`.
        unsafe {
            check(ffi::DMLocalToGlobalBegin(self.as_raw(), l.as_raw(), ffi::INSERT_VALUES, g.as_raw()))?;
            check(ffi::DMLocalToGlobalEnd(self.as_raw(), l.as_raw(), ffi::INSERT_VALUES, g.as_raw()))
        }
    }

    /// Sums local contributions into the global vector (`ADD_VALUES`).
    pub fn local_to_global_add(&self, l: VecRef<'_>, g: VecRef<'_>) -> Result<()> {
        readable(l.as_raw())?;
        writable(g.as_raw())?;
        // SAFETY: as in `global_to_local`.
        unsafe {
            check(ffi::DMLocalToGlobalBegin(self.as_raw(), l.as_raw(), ffi::ADD_VALUES, g.as_raw()))?;
            check(ffi::DMLocalToGlobalEnd(self.as_raw(), l.as_raw(), ffi::ADD_VALUES, g.as_raw()))
        }
    }

    /// Preallocated matrix for the DM's section (FEM adjacency: closure of the star).
    pub fn create_matrix(&self) -> Result<Matrix> {
        let mut m = ptr::null_mut();
        // SAFETY: self is live; the new matrix is owned by the returned wrapper.
        unsafe {
            check(ffi::DMCreateMatrix(self.as_raw(), &mut m))?;
            Ok(Matrix::from_raw(m))
        }
    }

    /// `DMSetOutputSequenceNumber`: the step number and time the next `VecView` records.
    pub fn set_output_sequence_number(&self, step: i32, t: f64) -> Result<()> {
        // SAFETY: self is live.
        unsafe { check(ffi::DMSetOutputSequenceNumber(self.as_raw(), step, t)) }
    }

    /// `DMView` into `viewer` (collective).
    pub fn view_in(&self, viewer: &Viewer) -> Result<()> {
        // SAFETY: both objects are live for the duration of the call.
        unsafe { check(ffi::DMView(self.as_raw(), viewer.as_raw())) }
    }
}

impl IndexSet {
    pub fn general(comm: Comm, idx: &[i32]) -> Result<IndexSet> {
        let mut is = ptr::null_mut();
        // SAFETY: PETSc copies idx.len() indices from the live slice; the new IS is owned by the
        // returned wrapper.
        unsafe {
            check(ffi::ISCreateGeneral(
                comm.raw(),
                idx.len() as i32,
                idx.as_ptr(),
                ffi::PETSC_COPY_VALUES,
                &mut is,
            ))?;
            Ok(IndexSet::from_raw(is))
        }
    }
}
