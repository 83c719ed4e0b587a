//! Owning wrappers (one reference each, destroyed in `Drop`) and RAII array views.
use super::{check, cstr, ffi, Result};
use std::ops::{Deref, DerefMut};
use std::ptr;

macro_rules! owned {
    ($(#[$m:meta])* $name:ident, $raw:ty, $destroy:path) => {
        $(#[$m])*
        pub struct $name {
            raw: $raw,
        }
        impl $name {
            /// Takes ownership of one reference to `raw`.
            ///
            /// # Safety
            /// `raw` must be a valid object whose reference the caller gives up.
            pub unsafe fn from_raw(raw: $raw) -> Self {
                Self { raw }
            }
            pub fn as_raw(&self) -> $raw {
                self.raw
            }
            /// A second owning handle to the same object (PetscObjectReference).
            pub fn share(&self) -> Result<Self> {
                // SAFETY: raw is valid while self lives.
                unsafe { check(ffi::PetscObjectReference(self.raw as ffi::PetscObject))? };
                Ok(Self { raw: self.raw })
            }
        }
        impl Drop for $name {
            fn drop(&mut self) {
                if !self.raw.is_null() {
                    // SAFETY: we own one reference; errors on destroy cannot be reported here.
                    unsafe {
                        $destroy(&mut self.raw);
                    }
                }
            }
        }
    };
}

owned!(
    /// A PETSc `Vec`.
    Vector, ffi::Vec, ffi::VecDestroy
);
owned!(
    /// A PETSc `Mat`.
    Matrix, ffi::Mat, ffi::MatDestroy
);
owned!(
    /// A PETSc `IS` (index set).
    IndexSet, ffi::IS, ffi::ISDestroy
);
owned!(
    /// A PETSc `DM` (here always a DMPlex).
    Dm, ffi::DM, ffi::DMDestroy
);
owned!(
    /// A `PetscSection` (dof layout over mesh points).
    Section, ffi::PetscSection, ffi::PetscSectionDestroy
);
owned!(
    /// A `PetscViewer`.
    Viewer, ffi::PetscViewer, ffi::PetscViewerDestroy
);
owned!(
    /// A `TS` time stepper.
    Ts, ffi::TS, ffi::TSDestroy
);

/// Sets the PETSc object name (used by viewers as the dataset name).
pub fn set_name(obj: ffi::PetscObject, name: &str) -> Result<()> {
    let n = cstr(name);
    // SAFETY: PETSc copies the name.
    unsafe { check(ffi::PetscObjectSetName(obj, n.as_ptr())) }
}

impl Vector {
    pub fn duplicate(&self) -> Result<Vector> {
        let mut v = ptr::null_mut();
        unsafe {
            check(ffi::VecDuplicate(self.raw, &mut v))?;
            Ok(Vector::from_raw(v))
        }
    }
    pub fn local_size(&self) -> Result<usize> {
        let mut n = 0;
        unsafe { check(ffi::VecGetLocalSize(self.raw, &mut n))? };
        Ok(n as usize)
    }
    pub fn global_size(&self) -> Result<usize> {
        let mut n = 0;
        unsafe { check(ffi::VecGetSize(self.raw, &mut n))? };
        Ok(n as usize)
    }
    pub fn set_all(&mut self, a: f64) -> Result<()> {
        unsafe { check(ffi::VecSet(self.raw, a)) }
    }
    pub fn set_name(&self, name: &str) -> Result<()> {
        set_name(self.raw as ffi::PetscObject, name)
    }
    pub fn read(&self) -> Result<ArrayRead<'_>> {
        ArrayRead::new(self.raw)
    }
    pub fn write(&mut self) -> Result<ArrayWrite<'_>> {
        ArrayWrite::new(self.raw)
    }
}

/// A borrowed `Vec` handed to a callback by PETSc (no ownership, no destroy).
#[derive(Clone, Copy)]
pub struct VecRef(pub ffi::Vec);

impl VecRef {
    pub fn read(&self) -> Result<ArrayRead<'_>> {
        ArrayRead::new(self.0)
    }
    pub fn write(&mut self) -> Result<ArrayWrite<'_>> {
        ArrayWrite::new(self.0)
    }
    pub fn set_all(&mut self, a: f64) -> Result<()> {
        unsafe { check(ffi::VecSet(self.0, a)) }
    }
}

/// `VecGetArrayRead` … `VecRestoreArrayRead`.
pub struct ArrayRead<'a> {
    vec: ffi::Vec,
    data: &'a [f64],
}

impl<'a> ArrayRead<'a> {
    fn new(vec: ffi::Vec) -> Result<Self> {
        let mut n = 0;
        let mut p: *const f64 = ptr::null();
        unsafe {
            check(ffi::VecGetLocalSize(vec, &mut n))?;
            check(ffi::VecGetArrayRead(vec, &mut p))?;
            let data = if n == 0 { &[][..] } else { std::slice::from_raw_parts(p, n as usize) };
            Ok(Self { vec, data })
        }
    }
}

impl Deref for ArrayRead<'_> {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        self.data
    }
}

impl Drop for ArrayRead<'_> {
    fn drop(&mut self) {
        let mut p = self.data.as_ptr();
        unsafe {
            ffi::VecRestoreArrayRead(self.vec, &mut p);
        }
    }
}

/// `VecGetArray` … `VecRestoreArray`.
pub struct ArrayWrite<'a> {
    vec: ffi::Vec,
    data: &'a mut [f64],
}

impl<'a> ArrayWrite<'a> {
    fn new(vec: ffi::Vec) -> Result<Self> {
        let mut n = 0;
        let mut p: *mut f64 = ptr::null_mut();
        unsafe {
            check(ffi::VecGetLocalSize(vec, &mut n))?;
            check(ffi::VecGetArray(vec, &mut p))?;
            let data = if n == 0 { &mut [][..] } else { std::slice::from_raw_parts_mut(p, n as usize) };
            Ok(Self { vec, data })
        }
    }
}

impl Deref for ArrayWrite<'_> {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        self.data
    }
}

impl DerefMut for ArrayWrite<'_> {
    fn deref_mut(&mut self) -> &mut [f64] {
        self.data
    }
}

impl Drop for ArrayWrite<'_> {
    fn drop(&mut self) {
        let mut p = self.data.as_mut_ptr();
        unsafe {
            ffi::VecRestoreArray(self.vec, &mut p);
        }
    }
}

/// A borrowed `Mat` handed to a callback.
#[derive(Clone, Copy)]
pub struct MatRef(pub ffi::Mat);

impl MatRef {
    pub fn zero(&self) -> Result<()> {
        unsafe { check(ffi::MatZeroEntries(self.0)) }
    }
    /// Adds a dense row-major block; negative indices (constrained dofs) are ignored by PETSc.
    pub fn add_block(&self, rows: &[i32], cols: &[i32], vals: &[f64]) -> Result<()> {
        debug_assert_eq!(vals.len(), rows.len() * cols.len());
        unsafe {
            check(ffi::MatSetValues(
                self.0,
                rows.len() as i32,
                rows.as_ptr(),
                cols.len() as i32,
                cols.as_ptr(),
                vals.as_ptr(),
                ffi::ADD_VALUES,
            ))
        }
    }
    pub fn assemble(&self) -> Result<()> {
        unsafe {
            check(ffi::MatAssemblyBegin(self.0, ffi::MAT_FINAL_ASSEMBLY))?;
            check(ffi::MatAssemblyEnd(self.0, ffi::MAT_FINAL_ASSEMBLY))
        }
    }
}

/// Borrowed `PetscSection` queries (local or global layouts).
#[derive(Clone, Copy)]
pub struct SectionRef(pub ffi::PetscSection);

impl SectionRef {
    pub fn dof(&self, p: i32) -> Result<i32> {
        let mut d = 0;
        unsafe { check(ffi::PetscSectionGetDof(self.0, p, &mut d))? };
        Ok(d)
    }
    pub fn offset(&self, p: i32) -> Result<i32> {
        let mut o = 0;
        unsafe { check(ffi::PetscSectionGetOffset(self.0, p, &mut o))? };
        Ok(o)
    }
    pub fn field_offset(&self, p: i32, f: i32) -> Result<i32> {
        let mut o = 0;
        unsafe { check(ffi::PetscSectionGetFieldOffset(self.0, p, f, &mut o))? };
        Ok(o)
    }
    pub fn constraint_indices(&self, p: i32) -> Result<Vec<i32>> {
        let mut n = 0;
        let mut idx: *const i32 = ptr::null();
        unsafe {
            check(ffi::PetscSectionGetConstraintDof(self.0, p, &mut n))?;
            if n == 0 {
                return Ok(Vec::new());
            }
            check(ffi::PetscSectionGetConstraintIndices(self.0, p, &mut idx))?;
            Ok(std::slice::from_raw_parts(idx, n as usize).to_vec())
        }
    }
}

impl Section {
    pub fn as_ref(&self) -> SectionRef {
        SectionRef(self.raw)
    }
}

impl Viewer {
    /// `PetscViewerHDF5Open` in write mode.
    pub fn hdf5_create(comm: ffi::MPI_Comm, path: &std::path::Path) -> Result<Viewer> {
        let p = cstr(&path.to_string_lossy());
        let mut v = ptr::null_mut();
        unsafe {
            check(ffi::PetscViewerHDF5Open(comm, p.as_ptr(), ffi::FILE_MODE_WRITE, &mut v))?;
            Ok(Viewer::from_raw(v))
        }
    }
    pub fn push_format(&self, fmt: ffi::PetscViewerFormat) -> Result<()> {
        unsafe { check(ffi::PetscViewerPushFormat(self.raw, fmt)) }
    }
    pub fn flush(&self) -> Result<()> {
        unsafe { check(ffi::PetscViewerFlush(self.raw)) }
    }
}
