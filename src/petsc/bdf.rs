//! TSBDF's history (the solutions of the last two steps), read from one TS and given to the TS
//! that continues on a new mesh, so that BDF2 goes on at second order instead of restarting
//! with a first-order half step. PETSc 3.18 has no API for this (`TSSetResize` came in 3.21):
//! the TS object's layout comes from PETSc's private header (`petsc_sys::private`), and
//! TSBDF's data is [`TsBdf`], a mirror of `TS_BDF` in `src/ts/impls/bdf/bdf.c` at v3.18.5.
//! Both are checked against the public API before every use ([`bdf_data`]); on any mismatch
//! the history is not touched and the caller restarts the integrator as PETSc would.
use super::{check, ffi, Result, Vector};
use std::ffi::CStr;
use std::ptr;

/// `TS_BDF` of PETSc 3.18.5 (`src/ts/impls/bdf/bdf.c`): `work[i]` holds the solution at
/// `time[i]`; during a step `work[0]` is the new solution, `work[1..=n]` the history.
#[repr(C)]
struct TsBdf {
    k: ffi::PetscInt,
    n: ffi::PetscInt,
    time: [ffi::PetscReal; 8],
    work: [ffi::Vec; 8],
    tvwork: [ffi::Vec; 8],
    shift: ffi::PetscReal,
    vec_dot: ffi::Vec,
    vec_wrk: ffi::Vec,
    vec_lte: ffi::Vec,
    transientvar: ffi::PetscBool,
    order: ffi::PetscInt,
    status: std::os::raw::c_int, // TSStepStatus, a C enum
}

/// The states at the two accepted steps before the current one, newest first, with their times.
pub struct History {
    pub times: [f64; 2],
    pub states: [Vector; 2],
}

/// The private TS object of `ts`.
fn private(ts: ffi::TS) -> *mut ffi::private::_p_TS {
    ts as *mut ffi::private::_p_TS
}

/// `ts`'s TSBDF data once it is set up, if the private layouts agree with what the public API
/// says of this TS: its type is `bdf`, the mirrored order is `TSBDFGetOrder`'s, the private
/// time is `TSGetTime`'s, the restart flag is a boolean, and every work vector has the
/// solution's local size.
///
/// # Safety
/// `ts` must be a live TS.
unsafe fn bdf_data(ts: ffi::TS) -> Result<Option<*mut TsBdf>> {
    let mut ty: ffi::TSType = ptr::null();
    check(ffi::TSGetType(ts, &mut ty))?;
    if ty.is_null() || CStr::from_ptr(ty).to_bytes() != b"bdf" {
        return Ok(None);
    }
    let p = private(ts);
    let data = (*p).data as *mut TsBdf;
    if data.is_null() {
        return Ok(None);
    }
    let (mut order, mut t) = (0, 0.0);
    check(ffi::TSBDFGetOrder(ts, &mut order))?;
    check(ffi::TSGetTime(ts, &mut t))?;
    let restart = (*p).steprestart;
    if (*data).order != order || (*p).ptime != t || restart > 1 || (*data).transientvar != 0 {
        return Ok(None);
    }
    let mut sol = ptr::null_mut();
    check(ffi::TSGetSolution(ts, &mut sol))?;
    if sol.is_null() {
        return Ok(None);
    }
    let mut n = 0;
    check(ffi::VecGetLocalSize(sol, &mut n))?;
    for &w in (*data).work.iter().chain([(*data).vec_dot, (*data).vec_wrk, (*data).vec_lte].iter()) {
        if w.is_null() {
            return Ok(None);
        }
        let mut m = 0;
        check(ffi::VecGetLocalSize(w, &mut m))?;
        if m != n {
            return Ok(None);
        }
    }
    Ok(Some(data))
}

/// Copies of the history of `ts` after an accepted step: `work[1]` at `time[1]` and `work[2]`
/// at `time[2]` (the states at the two steps before the current one). `None` if the layouts
/// do not check out, there is no such history yet, or the next step restarts BDF.
///
/// # Safety
/// `ts` must be a live TS, outside TSSolve.
pub(super) unsafe fn history(ts: ffi::TS) -> Result<Option<History>> {
    let Some(b) = bdf_data(ts)? else { return Ok(None) };
    let b = &*b;
    let t = (*private(ts)).ptime;
    if (*private(ts)).steprestart != 0 {
        return Ok(None); // the next step restarts: there is no history to go on with
    }
    // distinct times before t (after a restart, time[2] is the half step's, after time[1])
    if b.n < 2 || b.time[1] == b.time[2] || b.time[1] >= t || b.time[2] >= t {
        return Ok(None);
    }
    let copy = |v: ffi::Vec| -> Result<Vector> {
        let mut c = ptr::null_mut();
        check(ffi::VecDuplicate(v, &mut c))?;
        let c = Vector::from_raw(c);
        check(ffi::VecCopy(v, c.as_raw()))?;
        Ok(c)
    };
    Ok(Some(History { times: [b.time[1], b.time[2]], states: [copy(b.work[1])?, copy(b.work[2])?] }))
}

/// Sets up `ts` on the solution `u` (at the TS's time) and gives it the history `h` (on the
/// same mesh as `u`), so that its next step is BDF2 with the full error estimate, as if it had
/// taken the steps before. Returns whether it did (false: the layouts do not check out, or the
/// history does not fit; the TS then restarts as usual).
///
/// # Safety
/// `ts` must be a live TS, outside TSSolve; `u` and `h` live vectors.
pub(super) unsafe fn continue_with(ts: ffi::TS, u: &Vector, h: &History) -> Result<bool> {
    check(ffi::TSSetSolution(ts, u.as_raw()))?;
    check(ffi::TSSetUp(ts))?;
    let Some(b) = bdf_data(ts)? else { return Ok(false) };
    let t = (*private(ts)).ptime;
    if h.times[0] == h.times[1] || h.times[0] >= t || h.times[1] >= t {
        return Ok(false);
    }
    for s in &h.states {
        if s.local_size()? != u.local_size()? {
            return Ok(false);
        }
    }
    let b = &mut *b;
    check(ffi::VecCopy(h.states[0].as_raw(), b.work[1]))?;
    check(ffi::VecCopy(h.states[1].as_raw(), b.work[2]))?;
    b.time[1] = h.times[0];
    b.time[2] = h.times[1];
    // TSStep_BDF raises k to the order and advances: work[1] = u, the history behind it, n = 3
    b.n = 2;
    b.k = b.order;
    (*private(ts)).steprestart = ffi::PETSC_FALSE as _;
    Ok(true)
}

/// The weighted local error estimate of the step TSBDF has just accepted, per dof, into `out`
/// (the solution's layout): `|e_i| / (atol_i + rtol_i max(|u_i|, |u_i + e_i|))`, the terms whose
/// norm the step adaptor held to 1 (`TSErrorWeightedNorm`). `e = vec_lte − work[0]`: TSBDF's
/// `TSEvaluateWLTE` leaves `work[0] + e` in `vec_lte`, with `e` from `TSBDF_VecLTE` (the
/// difference of the order-k and order-(k+1) derivative formulas, scaled to the solution).
/// Returns false (and leaves `out`) when the layouts do not check out or the TS has no error
/// estimate yet (its first step).
///
/// # Safety
/// `ts` must be a live TS with an adaptive step, right after it accepted a step (a monitor).
pub(super) unsafe fn weighted_local_error(ts: ffi::TS, out: &mut Vector) -> Result<bool> {
    let Some(b) = bdf_data(ts)? else { return Ok(false) };
    let b = &*b;
    let mut n = 0;
    check(ffi::VecGetLocalSize(b.work[0], &mut n))?;
    if b.k < 1 || b.n < 2 || (*private(ts)).steps < 1 || out.local_size()? != n as usize {
        return Ok(false);
    }
    let (mut atol, mut vatol, mut rtol, mut vrtol) = (0.0, ptr::null_mut(), 0.0, ptr::null_mut());
    check(ffi::TSGetTolerances(ts, &mut atol, &mut vatol, &mut rtol, &mut vrtol))?;
    // borrowed views: the TS holds every one of these vectors while its monitor runs
    let view = |v: ffi::Vec| (!v.is_null()).then(|| super::VecRef::new(v));
    let (u, y) = (super::VecRef::new(b.work[0]), super::VecRef::new(b.vec_lte));
    let (va, vr) = (view(vatol), view(vrtol));
    let (u, y) = (u.read()?, y.read()?);
    let va = va.as_ref().map(|v| v.read()).transpose()?;
    let vr = vr.as_ref().map(|v| v.read()).transpose()?;
    let mut o = out.write()?;
    for (i, e) in o.iter_mut().enumerate() {
        let a = va.as_ref().map_or(atol, |v| v[i]);
        let r = vr.as_ref().map_or(rtol, |v| v[i]);
        let tol = a + r * u[i].abs().max(y[i].abs());
        *e = if tol > 0.0 { (y[i] - u[i]).abs() / tol } else { 0.0 };
    }
    Ok(true)
}

/// The shift `α/dt` of the step TSBDF is solving (`∂u̇/∂u` of its formula, which the Jacobian
/// holds), or `None` when the layouts do not check out.
///
/// # Safety
/// `ts` must be a live TS, inside a step's nonlinear solve.
pub(super) unsafe fn shift(ts: ffi::TS) -> Result<Option<f64>> {
    Ok(bdf_data(ts)?.map(|b| (*b).shift).filter(|s| s.is_finite() && *s > 0.0))
}
