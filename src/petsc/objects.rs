//! Owning wrappers (one reference each, destroyed in `Drop`), borrowed views with lifetimes
//! ([`VecRef`], [`MatRef`], [`SectionRef`]) and RAII array views.
//!
//! No raw handle leaves this module tree: `as_raw` is private to `crate::petsc`, and the views are
//! constructed only here, from an owner they borrow or from a handle PETSc passes to a callback.
use super::{check, cstr, ffi, Comm, Result};
use std::marker::PhantomData;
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
            #[allow(dead_code)] // reason: not every wrapped type needs its handle passed on
            pub(in crate::petsc) fn as_raw(&self) -> $raw {
                self.raw
            }
            /// A second owning handle to the same object (PetscObjectReference).
            pub fn share(&self) -> Result<Self> {
                // SAFETY: raw is a valid object while self lives; the new reference is owned by
                // the returned wrapper.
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
///
/// # Safety
/// `obj` must be a live PETSc object.
pub(in crate::petsc) unsafe fn set_name(obj: ffi::PetscObject, name: &str) -> Result<()> {
    let n = cstr(name);
    // SAFETY: obj is live (the caller's contract); PETSc copies the NUL-terminated name.
    unsafe { check(ffi::PetscObjectSetName(obj, n.as_ptr())) }
}

impl Vector {
    pub fn duplicate(&self) -> Result<Vector> {
        let mut v = ptr::null_mut();
        // SAFETY: self.raw is live; VecDuplicate creates a new vector whose one reference the
        // returned wrapper owns.
        unsafe {
            check(ffi::VecDuplicate(self.raw, &mut v))?;
            Ok(Vector::from_raw(v))
        }
    }
    /// `VecCopy(other, self)`: the same layout, `other`'s values.
    pub fn copy_from(&mut self, other: &Vector) -> Result<()> {
        // SAFETY: both vectors are live; PETSc checks that their layouts agree.
        unsafe { check(ffi::VecCopy(other.raw, self.raw)) }
    }
    pub fn local_size(&self) -> Result<usize> {
        let mut n = 0;
        // SAFETY: self.raw is live; PETSc writes one PetscInt.
        unsafe { check(ffi::VecGetLocalSize(self.raw, &mut n))? };
        Ok(n as usize)
    }
    pub fn global_size(&self) -> Result<usize> {
        let mut n = 0;
        // SAFETY: self.raw is live; PETSc writes one PetscInt.
        unsafe { check(ffi::VecGetSize(self.raw, &mut n))? };
        Ok(n as usize)
    }
    pub fn set_all(&mut self, a: f64) -> Result<()> {
        self.vec_ref().set_all(a)
    }
    pub fn set_name(&self, name: &str) -> Result<()> {
        // SAFETY: self.raw is a live Vec (a PETSc object).
        unsafe { set_name(self.raw as ffi::PetscObject, name) }
    }
    pub fn read(&self) -> Result<ArrayRead<'_>> {
        // SAFETY: the array view borrows self, whose vector is live for that long.
        unsafe { ArrayRead::new(self.raw) }
    }
    pub fn write(&mut self) -> Result<ArrayWrite<'_>> {
        // SAFETY: the array view borrows self mutably, whose vector is live for that long.
        unsafe { ArrayWrite::new(self.raw) }
    }
    /// A borrowed view of this vector (for APIs that also take PETSc's callback arguments).
    pub fn vec_ref(&self) -> VecRef<'_> {
        // SAFETY: the view borrows self, which owns the vector.
        unsafe { VecRef::new(self.raw) }
    }
    /// `VecView` into `viewer` (collective).
    pub fn view_in(&self, viewer: &Viewer) -> Result<()> {
        // SAFETY: both objects are live for the duration of the call.
        unsafe { check(ffi::VecView(self.raw, viewer.raw)) }
    }
}

/// A borrowed `Vec`: one handed to a callback by PETSc, or a view of an owner that outlives `'a`
/// (no ownership, no destroy).
#[derive(Clone, Copy)]
pub struct VecRef<'a> {
    raw: ffi::Vec,
    _borrow: PhantomData<&'a ()>,
}

impl VecRef<'_> {
    /// A view of `raw`.
    ///
    /// # Safety
    /// `raw` must be a live `Vec` for the view's lifetime (the caller borrows its owner, or is
    /// inside the PETSc callback that passed `raw`).
    pub(in crate::petsc) unsafe fn new(raw: ffi::Vec) -> Self {
        VecRef { raw, _borrow: PhantomData }
    }
    pub(in crate::petsc) fn as_raw(&self) -> ffi::Vec {
        self.raw
    }
    pub fn read(&self) -> Result<ArrayRead<'_>> {
        // SAFETY: the array view borrows self, whose vector is live for that long.
        unsafe { ArrayRead::new(self.raw) }
    }
    pub fn write(&mut self) -> Result<ArrayWrite<'_>> {
        // SAFETY: the array view borrows self mutably, whose vector is live for that long.
        unsafe { ArrayWrite::new(self.raw) }
    }
    pub fn set_all(&mut self, a: f64) -> Result<()> {
        writable(self.raw)?;
        // SAFETY: the view's vector is live for its lifetime, with no array view out.
        unsafe { check(ffi::VecSet(self.raw, a)) }
    }
}

/// Array views checked out per vector, so that copies of one [`VecRef`] never hand out a
/// mutable slice that aliases another view of the same array (PETSc itself does not check this
/// in an optimised build). `> 0`: that many readers; `-1`: one writer.
mod checkout {
    use super::ffi;
    use std::cell::RefCell;
    use std::collections::HashMap;

    thread_local! {
        static VIEWS: RefCell<HashMap<usize, i32>> = RefCell::new(HashMap::new());
    }

    fn state<T>(vec: *mut T) -> i32 {
        VIEWS.with(|v| v.borrow().get(&(vec as usize)).copied().unwrap_or(0))
    }

    fn set<T>(vec: *mut T, s: i32) {
        VIEWS.with(|v| {
            let mut v = v.borrow_mut();
            if s == 0 {
                v.remove(&(vec as usize));
            } else {
                v.insert(vec as usize, s);
            }
        })
    }

    fn busy(what: &str) -> super::super::PetscError {
        super::super::PetscError {
            code: ffi::PETSC_ERR_ARG_WRONGSTATE as i32,
            message: format!("the vector's or matrix's array is checked out {what}"),
        }
    }

    /// Before PETSc or a view reads `vec`: no writer may be out.
    pub(in crate::petsc) fn readable<T>(vec: *mut T) -> super::Result<()> {
        if state(vec) < 0 {
            return Err(busy("for writing"));
        }
        Ok(())
    }

    /// Before PETSc or a view writes `vec`: no view at all may be out.
    pub(in crate::petsc) fn writable<T>(vec: *mut T) -> super::Result<()> {
        match state(vec) {
            0 => Ok(()),
            s if s < 0 => Err(busy("for writing")),
            _ => Err(busy("for reading")),
        }
    }

    pub(super) fn begin<T>(vec: *mut T, write: bool) {
        set(vec, if write { -1 } else { state(vec) + 1 });
    }

    pub(super) fn end<T>(vec: *mut T, write: bool) {
        set(vec, if write { 0 } else { state(vec) - 1 });
    }
}
pub(in crate::petsc) use checkout::{readable, writable};

/// `VecGetArrayRead` … `VecRestoreArrayRead`.
pub struct ArrayRead<'a> {
    vec: ffi::Vec,
    data: &'a [f64],
}

impl ArrayRead<'_> {
    /// # Safety
    /// `vec` must be a live `Vec` for the view's lifetime.
    unsafe fn new(vec: ffi::Vec) -> Result<Self> {
        let mut n = 0;
        let mut p: *const f64 = ptr::null();
        // SAFETY: vec is live (borrowed by the caller for the view's lifetime); PETSc hands out
        // its local array of `n` doubles until VecRestoreArrayRead in Drop.
        readable(vec)?;
        unsafe {
            check(ffi::VecGetLocalSize(vec, &mut n))?;
            check(ffi::VecGetArrayRead(vec, &mut p))?;
            let data = if n == 0 { &[][..] } else { std::slice::from_raw_parts(p, n as usize) };
            checkout::begin(vec, false);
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
        // SAFETY: gives back the array obtained in `new` (the pointer PETSc returned, or a
        // dangling one for an empty vector, which PETSc only compares).
        unsafe {
            ffi::VecRestoreArrayRead(self.vec, &mut p);
        }
        checkout::end(self.vec, false);
    }
}

/// `VecGetArray` … `VecRestoreArray`.
pub struct ArrayWrite<'a> {
    vec: ffi::Vec,
    data: &'a mut [f64],
}

impl ArrayWrite<'_> {
    /// # Safety
    /// `vec` must be a live `Vec` for the view's lifetime (other views are checked for here).
    unsafe fn new(vec: ffi::Vec) -> Result<Self> {
        let mut n = 0;
        let mut p: *mut f64 = ptr::null_mut();
        // SAFETY: vec is live (borrowed mutably by the caller for the view's lifetime); PETSc
        // hands out its local array of `n` doubles until VecRestoreArray in Drop.
        writable(vec)?;
        unsafe {
            check(ffi::VecGetLocalSize(vec, &mut n))?;
            check(ffi::VecGetArray(vec, &mut p))?;
            let data = if n == 0 { &mut [][..] } else { std::slice::from_raw_parts_mut(p, n as usize) };
            checkout::begin(vec, true);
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
        // SAFETY: gives back the array obtained in `new`.
        unsafe {
            ffi::VecRestoreArray(self.vec, &mut p);
        }
        checkout::end(self.vec, true);
    }
}

/// A borrowed `Mat` handed to a callback (or a view of an owned [`Matrix`]).
#[derive(Clone, Copy)]
pub struct MatRef<'a> {
    raw: ffi::Mat,
    _borrow: PhantomData<&'a ()>,
}

/// Two views are equal when they are the same matrix.
impl PartialEq for MatRef<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.raw == other.raw
    }
}

impl Matrix {
    pub fn mat_ref(&self) -> MatRef<'_> {
        // SAFETY: the view borrows self, which owns the matrix.
        unsafe { MatRef::new(self.raw) }
    }
}

impl MatRef<'_> {
    /// A view of `raw`.
    ///
    /// # Safety
    /// `raw` must be a live `Mat` for the view's lifetime (as in [`VecRef::new`]).
    pub(in crate::petsc) unsafe fn new(raw: ffi::Mat) -> Self {
        MatRef { raw, _borrow: PhantomData }
    }
    /// PETSc's id of the matrix object, unique in the process and never reused (unlike its
    /// address once it is destroyed).
    pub fn id(&self) -> Result<i64> {
        let mut id = 0;
        // SAFETY: the matrix is live; PETSc writes one id.
        unsafe { check(ffi::PetscObjectGetId(self.raw as ffi::PetscObject, &mut id))? };
        Ok(id)
    }
    /// `MatSetPreallocationCOO`: the nonzero pattern is the set of `(rows[k], cols[k])` (global
    /// indices, repeats allowed and summed by [`Self::set_values_coo`]); the previous pattern
    /// and values are discarded. Collective.
    pub fn set_preallocation_coo(&self, mut rows: Vec<i32>, mut cols: Vec<i32>) -> Result<()> {
        assert_eq!(rows.len(), cols.len(), "set_preallocation_coo: rows and columns differ in length");
        // SAFETY: the matrix is live; PETSc reads (and may reorder) rows.len() indices from each
        // of the two owned vectors, which live until the call returns.
        unsafe {
            check(ffi::MatSetPreallocationCOO(
                self.raw,
                rows.len() as ffi::PetscCount,
                rows.as_mut_ptr(),
                cols.as_mut_ptr(),
            ))
        }
    }
    /// `MatSetValuesCOO(INSERT_VALUES)`: the matrix becomes the sum of `vals[k]` at the pattern's
    /// `(rows[k], cols[k])`, assembled. Collective.
    pub fn set_values_coo(&self, vals: &[f64]) -> Result<()> {
        // SAFETY: the matrix is live; PETSc reads as many values as the pattern has entries,
        // which the caller's pattern matches (`Assembler` builds both in one loop order).
        unsafe { check(ffi::MatSetValuesCOO(self.raw, vals.as_ptr(), ffi::INSERT_VALUES)) }
    }
    pub fn assemble(&self) -> Result<()> {
        // SAFETY: the view's matrix is live for its lifetime.
        unsafe {
            check(ffi::MatAssemblyBegin(self.raw, ffi::MAT_FINAL_ASSEMBLY))?;
            check(ffi::MatAssemblyEnd(self.raw, ffi::MAT_FINAL_ASSEMBLY))
        }
    }
    /// `MatGetNonzeroState`: changes whenever the matrix's nonzero structure does.
    pub fn nonzero_state(&self) -> Result<i64> {
        let mut state = 0;
        // SAFETY: the matrix is live; PETSc writes one state.
        unsafe { check(ffi::MatGetNonzeroState(self.raw, &mut state))? };
        Ok(state)
    }
    /// The compressed rows of a sequential AIJ matrix (`MatGetRowIJ`): its `k`-th stored entry
    /// is at (`rows[k]`, `cols[k]`), or `None` for any other matrix type.
    pub fn seq_aij_entries(&self) -> Result<Option<(Vec<i32>, Vec<i32>)>> {
        self.seq_aij_row_ij(|starts, cols| {
            let rows = (0..starts.len() - 1)
                .flat_map(|r| std::iter::repeat_n(r as i32, (starts[r + 1] - starts[r]) as usize))
                .collect();
            (rows, cols.to_vec())
        })
    }
    /// `f(row starts, columns)` of a SeqAIJ matrix's compressed rows, or `None` for any other
    /// matrix type.
    fn seq_aij_row_ij<R>(&self, f: impl FnOnce(&[i32], &[i32]) -> R) -> Result<Option<R>> {
        let mut seqaij = ffi::PETSC_FALSE;
        // SAFETY: the matrix is live; PETSc compares its type name with a literal.
        unsafe {
            check(ffi::PetscObjectTypeCompare(self.raw as ffi::PetscObject, c"seqaij".as_ptr(), &mut seqaij))?
        };
        if seqaij != ffi::PETSC_TRUE {
            return Ok(None);
        }
        let (mut n, mut done) = (0, ffi::PETSC_FALSE);
        let (mut ia, mut ja): (*const i32, *const i32) = (ptr::null(), ptr::null());
        let (shift, sym, inode) = (0, ffi::PETSC_FALSE, ffi::PETSC_FALSE);
        // SAFETY: for SeqAIJ, MatGetRowIJ (0-based, not symmetrized, not inode-compressed) hands
        // out its own row starts (n + 1 of them) and columns (ia[n]) until MatRestoreRowIJ.
        unsafe {
            check(ffi::MatGetRowIJ(self.raw, shift, sym, inode, &mut n, &mut ia, &mut ja, &mut done))?;
            if done != ffi::PETSC_TRUE {
                return Ok(None);
            }
            let starts = std::slice::from_raw_parts(ia, n as usize + 1);
            let nz = starts[n as usize] as usize;
            let cols = if nz == 0 { &[][..] } else { std::slice::from_raw_parts(ja, nz) };
            let out = f(starts, cols);
            check(ffi::MatRestoreRowIJ(self.raw, shift, sym, inode, &mut n, &mut ia, &mut ja, &mut done))?;
            Ok(Some(out))
        }
    }
    /// The stored values of a sequential AIJ matrix, in [`Self::seq_aij_entries`]' order, to
    /// write (`MatSeqAIJGetArrayWrite` … `MatSeqAIJRestoreArrayWrite`, which marks the matrix
    /// changed), or `None` for any other matrix type. The caller assembles the matrix after.
    pub fn seq_aij_values(&self) -> Result<Option<MatValuesWrite<'_>>> {
        let Some(entries) = self.seq_aij_stored()? else { return Ok(None) };
        writable(self.raw)?;
        let mut p: *mut f64 = ptr::null_mut();
        // SAFETY: the matrix is live and SeqAIJ with `entries` stored values; PETSc hands out
        // its value array until the restore in Drop, and no other view of it is out (checked).
        unsafe {
            check(ffi::MatSeqAIJGetArrayWrite(self.raw, &mut p))?;
            let data = if entries == 0 { &mut [][..] } else { std::slice::from_raw_parts_mut(p, entries) };
            checkout::begin(self.raw, true);
            Ok(Some(MatValuesWrite { mat: self.raw, data }))
        }
    }
    /// The number of stored entries of a SeqAIJ matrix, or `None` for any other type.
    fn seq_aij_stored(&self) -> Result<Option<usize>> {
        self.seq_aij_row_ij(|starts, _| starts[starts.len() - 1] as usize)
    }
}

/// `MatSeqAIJGetArrayWrite` … `MatSeqAIJRestoreArrayWrite`.
pub struct MatValuesWrite<'a> {
    mat: ffi::Mat,
    data: &'a mut [f64],
}

impl Deref for MatValuesWrite<'_> {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        self.data
    }
}

impl DerefMut for MatValuesWrite<'_> {
    fn deref_mut(&mut self) -> &mut [f64] {
        self.data
    }
}

impl Drop for MatValuesWrite<'_> {
    fn drop(&mut self) {
        let mut p = self.data.as_mut_ptr();
        // SAFETY: gives back the array obtained in `seq_aij_values`.
        unsafe {
            ffi::MatSeqAIJRestoreArrayWrite(self.mat, &mut p);
        }
        checkout::end(self.mat, true);
    }
}

/// Borrowed `PetscSection` queries (local or global layouts).
#[derive(Clone, Copy)]
pub struct SectionRef<'a> {
    raw: ffi::PetscSection,
    _borrow: PhantomData<&'a ()>,
}

impl SectionRef<'_> {
    /// A view of `raw`.
    ///
    /// # Safety
    /// `raw` must be a live `PetscSection` for the view's lifetime (as in [`VecRef::new`]).
    pub(in crate::petsc) unsafe fn new(raw: ffi::PetscSection) -> Self {
        SectionRef { raw, _borrow: PhantomData }
    }
    pub fn dof(&self, p: i32) -> Result<i32> {
        let mut d = 0;
        // SAFETY: the section is live for the view's lifetime; PETSc writes one PetscInt.
        unsafe { check(ffi::PetscSectionGetDof(self.raw, p, &mut d))? };
        Ok(d)
    }
    pub fn offset(&self, p: i32) -> Result<i32> {
        let mut o = 0;
        // SAFETY: as in `dof`.
        unsafe { check(ffi::PetscSectionGetOffset(self.raw, p, &mut o))? };
        Ok(o)
    }
    pub(in crate::petsc) fn as_raw(&self) -> ffi::PetscSection {
        self.raw
    }
    pub fn field_offset(&self, p: i32, f: i32) -> Result<i32> {
        let mut o = 0;
        // SAFETY: as in `dof`.
        unsafe { check(ffi::PetscSectionGetFieldOffset(self.raw, p, f, &mut o))? };
        Ok(o)
    }
    pub fn constraint_indices(&self, p: i32) -> Result<Vec<i32>> {
        let mut n = 0;
        let mut idx: *const i32 = ptr::null();
        // SAFETY: the section is live; PETSc's constraint array of point p holds `n` indices
        // (its constraint dof count) and stays valid while the section is unchanged; it is
        // copied out at once.
        unsafe {
            check(ffi::PetscSectionGetConstraintDof(self.raw, p, &mut n))?;
            if n == 0 {
                return Ok(Vec::new());
            }
            check(ffi::PetscSectionGetConstraintIndices(self.raw, p, &mut idx))?;
            Ok(std::slice::from_raw_parts(idx, n as usize).to_vec())
        }
    }
    fn field_constraint_dof(&self, p: i32, f: i32) -> Result<i32> {
        let mut n = 0;
        // SAFETY: as in `dof`.
        unsafe { check(ffi::PetscSectionGetFieldConstraintDof(self.raw, p, f, &mut n))? };
        Ok(n)
    }
    fn constraint_dof(&self, p: i32) -> Result<i32> {
        let mut n = 0;
        // SAFETY: as in `dof`.
        unsafe { check(ffi::PetscSectionGetConstraintDof(self.raw, p, &mut n))? };
        Ok(n)
    }
}

impl Section {
    pub fn as_ref(&self) -> SectionRef<'_> {
        // SAFETY: the view borrows self, which owns the section.
        unsafe { SectionRef::new(self.raw) }
    }

    /// Starts a section on `comm` with one named field per `(name, components)`
    /// (`PetscSectionCreate`, `SetNumFields`, `SetFieldComponents`, `SetFieldName`).
    pub fn builder(comm: Comm, fields: &[(&str, usize)]) -> Result<SectionBuilder> {
        let mut s = ptr::null_mut();
        // SAFETY: comm is a live communicator; the new section's one reference is owned by the
        // wrapper at once (destroyed in Drop on every error path below).
        let section = unsafe {
            check(ffi::PetscSectionCreate(comm.raw(), &mut s))?;
            Section::from_raw(s)
        };
        // SAFETY: the section is live and not set up; field numbers are below the count just set;
        // PETSc copies the names.
        unsafe {
            check(ffi::PetscSectionSetNumFields(s, fields.len() as i32))?;
            for (i, (name, components)) in fields.iter().enumerate() {
                check(ffi::PetscSectionSetFieldComponents(s, i as i32, *components as i32))?;
                check(ffi::PetscSectionSetFieldName(s, i as i32, cstr(name).as_ptr()))?;
            }
        }
        Ok(SectionBuilder { section })
    }

    /// `PetscSectionSetConstraintIndices` after set-up: `idx` must hold exactly the constraint dof
    /// count of `p` (an error otherwise).
    pub fn set_constraint_indices(&mut self, p: i32, idx: &[i32]) -> Result<()> {
        let n = self.as_ref().constraint_dof(p)?;
        length_matches(n, idx.len(), "PetscSectionSetConstraintIndices")?;
        // SAFETY: the section is live and owned; PETSc copies `n` = idx.len() indices.
        unsafe { check(ffi::PetscSectionSetConstraintIndices(self.raw, p, idx.as_ptr())) }
    }

    /// `PetscSectionSetFieldConstraintIndices` after set-up: `idx` must hold exactly the
    /// constraint dof count of field `f` at `p`.
    pub fn set_field_constraint_indices(&mut self, p: i32, f: i32, idx: &[i32]) -> Result<()> {
        let n = self.as_ref().field_constraint_dof(p, f)?;
        length_matches(n, idx.len(), "PetscSectionSetFieldConstraintIndices")?;
        // SAFETY: the section is live and owned; PETSc copies `n` = idx.len() indices.
        unsafe { check(ffi::PetscSectionSetFieldConstraintIndices(self.raw, p, f, idx.as_ptr())) }
    }
}

fn length_matches(expected: i32, got: usize, call: &str) -> Result<()> {
    if expected as usize == got && expected >= 0 {
        return Ok(());
    }
    Err(super::PetscError {
        code: ffi::PETSC_ERR_ARG_SIZ as i32,
        message: format!("{call}: {got} indices for {expected} constrained dofs"),
    })
}

/// A `PetscSection` being laid out: chart, dofs and constraint counts, then [`Self::set_up`].
/// Dropping it unfinished destroys the section.
pub struct SectionBuilder {
    section: Section,
}

impl SectionBuilder {
    fn raw(&self) -> ffi::PetscSection {
        self.section.raw
    }
    /// `PetscSectionSetChart`: points `[start, end)`.
    pub fn chart(&mut self, start: i32, end: i32) -> Result<()> {
        // SAFETY: the section is live, owned and not set up yet.
        unsafe { check(ffi::PetscSectionSetChart(self.raw(), start, end)) }
    }
    /// `PetscSectionSetDof`.
    pub fn dof(&mut self, p: i32, dof: usize) -> Result<()> {
        // SAFETY: as in `chart`; PETSc checks p against the chart.
        unsafe { check(ffi::PetscSectionSetDof(self.raw(), p, dof as i32)) }
    }
    /// `PetscSectionSetFieldDof`.
    pub fn field_dof(&mut self, p: i32, f: usize, dof: usize) -> Result<()> {
        // SAFETY: as in `chart`; PETSc checks p and f.
        unsafe { check(ffi::PetscSectionSetFieldDof(self.raw(), p, f as i32, dof as i32)) }
    }
    /// `PetscSectionSetConstraintDof`.
    pub fn constraint_dof(&mut self, p: i32, n: usize) -> Result<()> {
        // SAFETY: as in `chart`.
        unsafe { check(ffi::PetscSectionSetConstraintDof(self.raw(), p, n as i32)) }
    }
    /// `PetscSectionSetFieldConstraintDof`.
    pub fn field_constraint_dof(&mut self, p: i32, f: usize, n: usize) -> Result<()> {
        // SAFETY: as in `chart`.
        unsafe { check(ffi::PetscSectionSetFieldConstraintDof(self.raw(), p, f as i32, n as i32)) }
    }
    /// `PetscSectionSetUp`: the finished layout (constraint indices may still be set on it).
    pub fn set_up(self) -> Result<Section> {
        // SAFETY: the section is live and owned.
        unsafe { check(ffi::PetscSectionSetUp(self.raw()))? };
        Ok(self.section)
    }
}

impl Viewer {
    /// `PetscViewerHDF5Open` in write mode.
    pub fn hdf5_create(comm: Comm, path: &std::path::Path) -> Result<Viewer> {
        let p = cstr(&path.to_string_lossy());
        let mut v = ptr::null_mut();
        // SAFETY: comm is live, p a NUL-terminated path; the viewer's one reference is owned by
        // the returned wrapper.
        unsafe {
            check(ffi::PetscViewerHDF5Open(comm.raw(), p.as_ptr(), ffi::FILE_MODE_WRITE, &mut v))?;
            Ok(Viewer::from_raw(v))
        }
    }
    pub fn push_format(&self, fmt: ffi::PetscViewerFormat) -> Result<()> {
        // SAFETY: the viewer is live; PETSc checks the format value.
        unsafe { check(ffi::PetscViewerPushFormat(self.raw, fmt)) }
    }
    pub fn flush(&self) -> Result<()> {
        // SAFETY: the viewer is live.
        unsafe { check(ffi::PetscViewerFlush(self.raw)) }
    }
}
