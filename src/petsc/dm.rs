//! DMPlex: creation, distribution, refinement, vectors and the RAII closure view.
use super::{check, ffi, Dm, IndexSet, Matrix, Result, Section, SectionRef, Vector};
use std::ptr;

/// `DMGetLocalVector` … `DMRestoreLocalVector`.
pub struct LocalVector<'a> {
    dm: &'a Dm,
    vec: ffi::Vec,
}

impl LocalVector<'_> {
    pub fn raw(&self) -> ffi::Vec {
        self.vec
    }
    pub fn as_ref(&self) -> super::VecRef {
        super::VecRef(self.vec)
    }
}

impl Drop for LocalVector<'_> {
    fn drop(&mut self) {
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
        let s = unsafe { std::slice::from_raw_parts(self.pts, 2 * self.n as usize) };
        s.chunks(2).map(|c| c[0])
    }
}

impl Drop for Closure<'_> {
    fn drop(&mut self) {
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
    pub fn plex_box_quads(
        comm: ffi::MPI_Comm,
        cells: [i32; 2],
        lower: [f64; 2],
        upper: [f64; 2],
    ) -> Result<Dm> {
        let mut dm = ptr::null_mut();
        unsafe {
            check(ffi::DMPlexCreateBoxMesh(
                comm,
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
    pub fn plex_from_cells(comm: ffi::MPI_Comm, corners: i32, cells: &[i32], coords: &[f64]) -> Result<Dm> {
        let mut dm = ptr::null_mut();
        let ncells = (cells.len() / corners as usize) as i32;
        let nverts = (coords.len() / 2) as i32;
        unsafe {
            check(ffi::DMPlexCreateFromCellListPetsc(
                comm,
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
        unsafe {
            check(ffi::DMRefine(
                self.as_raw(),
                super::comm_of(self.as_raw() as ffi::PetscObject)?,
                &mut fine,
            ))?;
            Ok(Dm::from_raw(fine))
        }
    }

    pub fn comm(&self) -> Result<ffi::MPI_Comm> {
        super::comm_of(self.as_raw() as ffi::PetscObject)
    }

    pub fn set_name(&self, name: &str) -> Result<()> {
        super::set_name(self.as_raw() as ffi::PetscObject, name)
    }

    /// Points of height `h` (0 = cells) as a half-open range.
    pub fn height_stratum(&self, h: i32) -> Result<(i32, i32)> {
        let (mut s, mut e) = (0, 0);
        unsafe { check(ffi::DMPlexGetHeightStratum(self.as_raw(), h, &mut s, &mut e))? };
        Ok((s, e))
    }

    /// Points of depth `d` (0 = vertices).
    pub fn depth_stratum(&self, d: i32) -> Result<(i32, i32)> {
        let (mut s, mut e) = (0, 0);
        unsafe { check(ffi::DMPlexGetDepthStratum(self.as_raw(), d, &mut s, &mut e))? };
        Ok((s, e))
    }

    pub fn chart(&self) -> Result<(i32, i32)> {
        let (mut s, mut e) = (0, 0);
        unsafe { check(ffi::DMPlexGetChart(self.as_raw(), &mut s, &mut e))? };
        Ok((s, e))
    }

    pub fn closure(&self, p: i32) -> Result<Closure<'_>> {
        let mut n = 0;
        let mut pts = ptr::null_mut();
        unsafe {
            check(ffi::DMPlexGetTransitiveClosure(self.as_raw(), p, ffi::PETSC_TRUE, &mut n, &mut pts))?
        };
        Ok(Closure { dm: self, point: p, n, pts })
    }

    /// Local (ghosted) vertex coordinates: coordinate section and a copy of the array.
    pub fn local_coordinates(&self) -> Result<(SectionRef, Vec<f64>)> {
        let mut sec = ptr::null_mut();
        let mut v = ptr::null_mut();
        unsafe {
            check(ffi::DMGetCoordinateSection(self.as_raw(), &mut sec))?;
            check(ffi::DMGetCoordinatesLocal(self.as_raw(), &mut v))?;
        }
        let data = super::VecRef(v).read()?.to_vec();
        Ok((SectionRef(sec), data))
    }

    pub fn set_local_section(&self, s: &Section) -> Result<()> {
        unsafe { check(ffi::DMSetLocalSection(self.as_raw(), s.as_raw())) }
    }

    pub fn local_section(&self) -> Result<SectionRef> {
        let mut s = ptr::null_mut();
        unsafe { check(ffi::DMGetLocalSection(self.as_raw(), &mut s))? };
        Ok(SectionRef(s))
    }

    pub fn global_section(&self) -> Result<SectionRef> {
        let mut s = ptr::null_mut();
        unsafe { check(ffi::DMGetGlobalSection(self.as_raw(), &mut s))? };
        Ok(SectionRef(s))
    }

    pub fn create_global_vector(&self) -> Result<Vector> {
        let mut v = ptr::null_mut();
        unsafe {
            check(ffi::DMCreateGlobalVector(self.as_raw(), &mut v))?;
            Ok(Vector::from_raw(v))
        }
    }

    pub fn get_local_vector(&self) -> Result<LocalVector<'_>> {
        let mut v = ptr::null_mut();
        unsafe { check(ffi::DMGetLocalVector(self.as_raw(), &mut v))? };
        Ok(LocalVector { dm: self, vec: v })
    }

    pub fn global_to_local(&self, g: ffi::Vec, l: ffi::Vec) -> Result<()> {
        unsafe {
            check(ffi::DMGlobalToLocalBegin(self.as_raw(), g, ffi::INSERT_VALUES, l))?;
            check(ffi::DMGlobalToLocalEnd(self.as_raw(), g, ffi::INSERT_VALUES, l))
        }
    }

    /// Copies owned local values into the global vector (`INSERT_VALUES`).
    pub fn local_to_global_insert(&self, l: ffi::Vec, g: ffi::Vec) -> Result<()> {
        unsafe {
            check(ffi::DMLocalToGlobalBegin(self.as_raw(), l, ffi::INSERT_VALUES, g))?;
            check(ffi::DMLocalToGlobalEnd(self.as_raw(), l, ffi::INSERT_VALUES, g))
        }
    }

    /// Sums local contributions into the global vector (`ADD_VALUES`).
    pub fn local_to_global_add(&self, l: ffi::Vec, g: ffi::Vec) -> Result<()> {
        unsafe {
            check(ffi::DMLocalToGlobalBegin(self.as_raw(), l, ffi::ADD_VALUES, g))?;
            check(ffi::DMLocalToGlobalEnd(self.as_raw(), l, ffi::ADD_VALUES, g))
        }
    }

    /// Preallocated matrix for the DM's section (FEM adjacency: closure of the star).
    pub fn create_matrix(&self) -> Result<Matrix> {
        let mut m = ptr::null_mut();
        unsafe {
            check(ffi::DMCreateMatrix(self.as_raw(), &mut m))?;
            Ok(Matrix::from_raw(m))
        }
    }
}

impl Section {
    pub fn create(comm: ffi::MPI_Comm) -> Result<Section> {
        let mut s = ptr::null_mut();
        unsafe {
            check(ffi::PetscSectionCreate(comm, &mut s))?;
            Ok(Section::from_raw(s))
        }
    }
}

impl IndexSet {
    pub fn general(comm: ffi::MPI_Comm, idx: &[i32]) -> Result<IndexSet> {
        let mut is = ptr::null_mut();
        unsafe {
            check(ffi::ISCreateGeneral(
                comm,
                idx.len() as i32,
                idx.as_ptr(),
                ffi::PETSC_COPY_VALUES,
                &mut is,
            ))?;
            Ok(IndexSet::from_raw(is))
        }
    }
}
