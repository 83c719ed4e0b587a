//! TS with an IFunction, an exact IJacobian and a monitor, all implemented in Rust.
//!
//! Callbacks never unwind across FFI: a panic or a Rust error becomes a PETSc error code, and a
//! domain error (state outside the model, e.g. `det ∇ξ ≤ 0`) is reported to SNES so that TS
//! rejects the step and retries it smaller.
use super::{check, ffi, raise, Dm, MatRef, Matrix, Result, Ts, VecRef, Vector};
use std::cell::RefCell;
use std::marker::PhantomData;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

/// How a callback failed.
#[derive(Debug, Clone)]
pub enum CallbackError {
    /// The state is outside the model's domain: reject the step, retry smaller.
    Domain(String),
    /// Anything else: abort the solve with this message.
    Fatal(String),
}

impl From<super::PetscError> for CallbackError {
    fn from(e: super::PetscError) -> Self {
        CallbackError::Fatal(e.to_string())
    }
}

/// `F(t, U, U_t) = 0` with its Jacobian `∂F/∂U + shift ∂F/∂U_t`.
pub trait Implicit {
    fn ifunction(
        &mut self,
        t: f64,
        u: VecRef<'_>,
        u_t: VecRef<'_>,
        f: VecRef<'_>,
    ) -> std::result::Result<(), CallbackError>;
    fn ijacobian(
        &mut self,
        t: f64,
        u: VecRef<'_>,
        u_t: VecRef<'_>,
        shift: f64,
        a: MatRef<'_>,
        p: MatRef<'_>,
    ) -> std::result::Result<(), CallbackError>;
    /// The step from `t` was cut below `dt_min` after failed attempts: the solve stops here.
    fn below_dt_min(&mut self, _t: f64, _dt: f64, _dt_min: f64) {}
    /// After each accepted step, before its monitor: `true` ends the solve after this step
    /// (`CONVERGED_USER`), e.g. to change the mesh.
    fn post_step(&mut self, _t: f64, _u: VecRef<'_>) -> std::result::Result<bool, CallbackError> {
        Ok(false)
    }
    /// The step of a fixed-step run (`None`: the adaptor chooses). After a failed Newton solve
    /// has cut the step, each accepted step doubles it again, up to this.
    fn fixed_step(&self) -> Option<f64> {
        None
    }
    /// The largest next step of an adaptive run, set after the last accepted step (`None`: the
    /// adaptor's choice stands).
    fn step_cap(&self) -> Option<f64> {
        None
    }
    /// After each accepted step (and once at the start with `step = 0`).
    fn monitor(
        &mut self,
        ts: TsRef<'_>,
        step: i32,
        t: f64,
        u: VecRef<'_>,
    ) -> std::result::Result<(), CallbackError>;
}

/// A configured TS together with the Rust problem it calls back into.
pub struct Stepper<P: Implicit> {
    // Dropped first: PETSc must not call back after the contexts are gone.
    ts: Ts,
    ctx: Box<RefCell<P>>,
    refresh: Option<Box<PcRefresh>>,
    newton: Option<Box<super::newton::NewtonControl>>,
}

/// A lagged preconditioner (`-snes_lag_preconditioner` > 1) is rebuilt for a linear solve when
/// the solve before it needed more than this many iterations (a GMRES cycle) or failed: the
/// old factorisation then costs more to apply than a new one to make.
pub const PC_REFRESH_ITS: i32 = 30;

/// ... or when the time step changed by more than this fraction since the factorisation: the
/// Jacobian's `shift ∂F/∂u̇` part (BDF2: shift ∝ 1/dt) no longer matches it. Measured on the
/// ball at 192² (lag 4): as TSAdapt grew the step, the lagged LU of a smaller step took up to
/// 1910 GMRES iterations per step.
pub const PC_REFRESH_DT_CHANGE: f64 = 0.25;

/// The KSP hooks' state: the TS (for its step) and what the last solves did.
struct PcRefresh {
    ts: ffi::TS,
    /// The step at the last factorisation (0 before the first).
    dt_built: std::cell::Cell<f64>,
    /// The last solve's iterations, and whether it failed.
    last_its: std::cell::Cell<i32>,
    last_failed: std::cell::Cell<bool>,
    count: std::cell::Cell<u64>,
}

/// Before every linear solve (before KSPSetUp builds the preconditioner): where SNES's lag
/// would reuse the old factorisation, rebuild it instead when [`PC_REFRESH_ITS`] or
/// [`PC_REFRESH_DT_CHANGE`] says it no longer fits.
unsafe extern "C" fn pc_refresh_pre(
    ksp: ffi::KSP,
    _b: ffi::Vec,
    _x: ffi::Vec,
    ctx: *mut std::ffi::c_void,
) -> ffi::PetscErrorCode {
    // SAFETY: ctx is the Stepper's boxed PcRefresh, which outlives the TS and so its KSP; the
    // TS is live while its KSP solves; PETSc writes plain values.
    unsafe {
        let r = &*(ctx as *const PcRefresh);
        let (mut reuse, mut dt) = (ffi::PETSC_FALSE, 0.0);
        if ffi::KSPGetReusePreconditioner(ksp, &mut reuse) != 0 || ffi::TSGetTimeStep(r.ts, &mut dt) != 0 {
            return raise(ffi::PETSC_ERR_LIB as i32, "KSP pre-solve: cannot read the reuse flag or the step");
        }
        let built = r.dt_built.get();
        let stale = built <= 0.0
            || (dt / built - 1.0).abs() > PC_REFRESH_DT_CHANGE
            || r.last_its.get() > PC_REFRESH_ITS
            || r.last_failed.get();
        if reuse != ffi::PETSC_FALSE && stale {
            if ffi::KSPSetReusePreconditioner(ksp, ffi::PETSC_FALSE) != 0 {
                return raise(ffi::PETSC_ERR_LIB as i32, "KSP pre-solve: KSPSetReusePreconditioner failed");
            }
            r.count.set(r.count.get() + 1);
            reuse = ffi::PETSC_FALSE;
        }
        if reuse == ffi::PETSC_FALSE {
            r.dt_built.set(dt);
        }
    }
    0
}

/// After every linear solve: what it took.
unsafe extern "C" fn pc_refresh_post(
    ksp: ffi::KSP,
    _b: ffi::Vec,
    _x: ffi::Vec,
    ctx: *mut std::ffi::c_void,
) -> ffi::PetscErrorCode {
    // SAFETY: as in pc_refresh_pre.
    unsafe {
        let r = &*(ctx as *const PcRefresh);
        let (mut its, mut reason) = (0, 0);
        if ffi::KSPGetIterationNumber(ksp, &mut its) != 0 || ffi::KSPGetConvergedReason(ksp, &mut reason) != 0
        {
            return raise(ffi::PETSC_ERR_LIB as i32, "KSP post-solve: cannot read the iterations");
        }
        r.last_its.set(its);
        r.last_failed.set(reason < 0);
    }
    0
}

/// Runs `f` on the problem behind `ctx`, turning errors and panics into PETSc error codes.
///
/// # Safety
/// `ctx` must be the `RefCell<P>` context a [`Stepper<P>`] registered, and `ts` its live TS.
unsafe fn guard<P: Implicit>(
    ctx: *mut std::ffi::c_void,
    ts: ffi::TS,
    jac: bool,
    f: impl FnOnce(&mut P) -> std::result::Result<(), CallbackError>,
) -> ffi::PetscErrorCode {
    // SAFETY: ctx is the boxed RefCell<P> of the Stepper that registered this callback; the box
    // outlives the TS (it is dropped after it), so the reference is valid for this call.
    let cell = unsafe { &*(ctx as *const RefCell<P>) };
    let out = catch_unwind(AssertUnwindSafe(|| match cell.try_borrow_mut() {
        Ok(mut p) => f(&mut p),
        Err(_) => Err(CallbackError::Fatal("re-entrant call into the Rust problem".into())),
    }));
    match out {
        Ok(Ok(())) => 0,
        Ok(Err(CallbackError::Domain(_))) => {
            let mut snes = ptr::null_mut();
            // SAFETY: ts is the live TS calling back; the SNES is borrowed from it.
            unsafe {
                if ffi::TSGetSNES(ts, &mut snes) != 0 {
                    return raise(ffi::PETSC_ERR_LIB as i32, "TSGetSNES failed in callback");
                }
                if jac {
                    ffi::SNESSetJacobianDomainError(snes)
                } else {
                    ffi::SNESSetFunctionDomainError(snes)
                }
            }
        }
        Ok(Err(CallbackError::Fatal(msg))) => raise(ffi::PETSC_ERR_USER as i32, &msg),
        Err(panic) => raise(
            ffi::PETSC_ERR_USER as i32,
            &format!("panic in Rust callback: {}", super::panic_message(panic.as_ref())),
        ),
    }
}

/// `Some((t, dt, dt_min))` when the step being attempted from `t` is shorter than TSAdapt's
/// `dt_min` and is not the final step cut short to land on `t_end`. PETSc halves the step after
/// every failed Newton solve with no floor of its own, so without this check a run that cannot
/// continue would retry forever with ever smaller steps.
fn below_floor(ts: TsRef<'_>) -> Result<Option<(f64, f64, f64)>> {
    let ts = ts.raw;
    let (mut t, mut dt, mut t_end) = (0.0, 0.0, 0.0);
    // SAFETY: ts is live for the view's lifetime; PETSc writes plain numbers.
    let dt_min = unsafe {
        check(ffi::TSGetTime(ts, &mut t))?;
        check(ffi::TSGetTimeStep(ts, &mut dt))?;
        check(ffi::TSGetMaxTime(ts, &mut t_end))?;
        step_limits(ts)?.0
    };
    let last = t + dt >= t_end * (1.0 - 1e-12);
    Ok((dt < dt_min * (1.0 - 1e-12) && !last).then_some((t, dt, dt_min)))
}

/// TSAdapt's `(dt_min, dt_max)` of `ts`.
///
/// # Safety
/// `ts` must be a live TS.
unsafe fn step_limits(ts: ffi::TS) -> Result<(f64, f64)> {
    let (mut dt_min, mut dt_max, mut adapt) = (0.0, 0.0, ptr::null_mut());
    // SAFETY: the TSAdapt is borrowed from the live ts; PETSc writes plain numbers.
    unsafe {
        check(ffi::TSGetAdapt(ts, &mut adapt))?;
        check(ffi::TSAdaptGetStepLimits(adapt, &mut dt_min, &mut dt_max))?;
    }
    Ok((dt_min, dt_max))
}

unsafe extern "C" fn ifunction_tramp<P: Implicit>(
    ts: ffi::TS,
    t: f64,
    u: ffi::Vec,
    u_t: ffi::Vec,
    f: ffi::Vec,
    ctx: *mut std::ffi::c_void,
) -> ffi::PetscErrorCode {
    let body = |p: &mut P| {
        // SAFETY: ts and the vectors are live during this callback, which the views do not
        // outlive.
        let (ts_ref, u, u_t, f) =
            unsafe { (TsRef::new(ts), VecRef::new(u), VecRef::new(u_t), VecRef::new(f)) };
        if let Some((t0, dt, dt_min)) = below_floor(ts_ref)? {
            // The same on every rank (TS state is collective): stop, and fail this solve fast.
            // SAFETY: ts is the live TS calling back.
            unsafe { check(ffi::TSSetConvergedReason(ts, ffi::TS_DIVERGED_STEP_REJECTED))? };
            p.below_dt_min(t0, dt, dt_min);
            return Err(CallbackError::Domain(format!("time step {dt:.3e} below dt_min {dt_min:.3e}")));
        }
        p.ifunction(t, u, u_t, f)
    };
    // SAFETY: PETSc calls this with the context and the live TS a Stepper<P> registered; the
    // vectors are live for the duration of the call, which the views do not outlive.
    unsafe { guard::<P>(ctx, ts, false, body) }
}

unsafe extern "C" fn ijacobian_tramp<P: Implicit>(
    ts: ffi::TS,
    t: f64,
    u: ffi::Vec,
    u_t: ffi::Vec,
    shift: f64,
    a: ffi::Mat,
    pm: ffi::Mat,
    ctx: *mut std::ffi::c_void,
) -> ffi::PetscErrorCode {
    // SAFETY: as in `ifunction_tramp`; the matrices are live for the call too.
    unsafe {
        guard::<P>(ctx, ts, true, |p| {
            p.ijacobian(t, VecRef::new(u), VecRef::new(u_t), shift, MatRef::new(a), MatRef::new(pm))
        })
    }
}

unsafe extern "C" fn monitor_tramp<P: Implicit>(
    ts: ffi::TS,
    step: i32,
    t: f64,
    u: ffi::Vec,
    ctx: *mut std::ffi::c_void,
) -> ffi::PetscErrorCode {
    // SAFETY: as in `ifunction_tramp`.
    unsafe { guard::<P>(ctx, ts, false, |p| p.monitor(TsRef::new(ts), step, t, VecRef::new(u))) }
}

unsafe extern "C" fn post_step_tramp<P: Implicit>(ts: ffi::TS) -> ffi::PetscErrorCode {
    let mut ctx: *mut std::ffi::c_void = ptr::null_mut();
    let (mut t, mut u) = (0.0, ptr::null_mut());
    // SAFETY: ts is the live TS calling back; its application context is the Stepper's boxed
    // RefCell<P> (set with the other callbacks); the solution is borrowed from the TS.
    unsafe {
        let ierr = ffi::TSGetApplicationContext(ts, &mut ctx as *mut *mut std::ffi::c_void as *mut _);
        if ierr != 0 || ctx.is_null() {
            return raise(ffi::PETSC_ERR_LIB as i32, "TSGetApplicationContext failed in post-step");
        }
        if ffi::TSGetTime(ts, &mut t) != 0 || ffi::TSGetSolution(ts, &mut u) != 0 {
            return raise(ffi::PETSC_ERR_LIB as i32, "TSGetTime/TSGetSolution failed in post-step");
        }
        let (mut stop, mut fixed, mut cap) = (false, None, None);
        let ierr = guard::<P>(ctx, ts, false, |p| {
            stop = p.post_step(t, VecRef::new(u))?;
            fixed = p.fixed_step();
            cap = p.step_cap();
            Ok(())
        });
        if ierr != 0 {
            return ierr;
        }
        if let (None, Some(cap)) = (fixed, cap) {
            // TSAdapt has chosen the next step already: hold it to the cap, but not below dt_min
            // (a step there is the floor's, which reports a failed solve)
            let mut dt = 0.0;
            let limits = step_limits(ts);
            let (Ok((dt_min, _)), 0) = (limits, ffi::TSGetTimeStep(ts, &mut dt)) else {
                return raise(
                    ffi::PETSC_ERR_LIB as i32,
                    "TSGetTimeStep/TSAdaptGetStepLimits failed in post-step",
                );
            };
            let cap = cap.max(dt_min);
            if dt > cap && ffi::TSSetTimeStep(ts, cap) != 0 {
                return raise(ffi::PETSC_ERR_LIB as i32, "TSSetTimeStep failed in post-step");
            }
        }
        if let Some(dt0) = fixed {
            // a cut step grows back (x2 per accepted step) to the fixed step, still landing on
            // the final time (TSAdapt has clipped dt to it already)
            let (mut dt, mut t_max) = (0.0, 0.0);
            if ffi::TSGetTimeStep(ts, &mut dt) != 0 || ffi::TSGetMaxTime(ts, &mut t_max) != 0 {
                return raise(ffi::PETSC_ERR_LIB as i32, "TSGetTimeStep/TSGetMaxTime failed in post-step");
            }
            let grown = (2.0 * dt).min(dt0).min(t_max - t);
            if dt < dt0 && grown > dt && ffi::TSSetTimeStep(ts, grown) != 0 {
                return raise(ffi::PETSC_ERR_LIB as i32, "TSSetTimeStep failed in post-step");
            }
        }
        if !stop {
            return 0;
        }
        let mut reason = 0;
        if ffi::TSGetConvergedReason(ts, &mut reason) != 0 {
            return raise(ffi::PETSC_ERR_LIB as i32, "TSGetConvergedReason failed in post-step");
        }
        // a step that ended the solve for its own reason (t_end, a failure) keeps it
        if reason == ffi::TS_CONVERGED_ITERATING {
            return ffi::TSSetConvergedReason(ts, ffi::TS_CONVERGED_USER);
        }
        0
    }
}

/// Time-stepping settings applied before `TSSetFromOptions` (so the command line wins).
#[derive(Debug, Clone)]
pub struct StepSettings {
    pub t_end: f64,
    pub dt: f64,
    pub adaptive: bool,
    pub dt_min: f64,
    pub dt_max: Option<f64>,
    pub rtol: f64,
    pub atol: f64,
    pub max_steps: i32,
    /// Rebuild a lagged preconditioner early when it no longer fits ([`PC_REFRESH_ITS`],
    /// [`PC_REFRESH_DT_CHANGE`]).
    pub refresh_preconditioner: bool,
    /// Newton on a Jacobian kept across steps, converged in the step adaptor's error norm
    /// ([`super::newton`]): for a direct solver, whose factorisation is then reused.
    pub reuse_jacobian: bool,
    /// With `reuse_jacobian`: a kept Jacobian is rebuilt when going on with it would cost more
    /// than a new one ([`super::newton::rebuild_pays`]), not after a fixed count.
    pub rebuild_by_cost: bool,
}

/// BDF2 on a nonlinear implicit problem.
///
/// # Safety
/// `t` is a live TS.
unsafe fn set_method(t: ffi::TS) -> Result<()> {
    check(ffi::TSSetProblemType(t, ffi::TS_NONLINEAR))?;
    check(ffi::TSSetType(t, c"bdf".as_ptr()))?;
    check(ffi::TSBDFSetOrder(t, 2))
}

/// The run's time span, step, tolerances and step adaptor, then the PETSc options database
/// (which overrides them): everything [`Stepper::new`] and [`probe_options`] share.
///
/// # Safety
/// `t` is a live TS.
unsafe fn set_steps_and_options(t: ffi::TS, s: &StepSettings) -> Result<()> {
    check(ffi::TSSetTime(t, 0.0))?;
    check(ffi::TSSetTimeStep(t, s.dt))?;
    check(ffi::TSSetMaxTime(t, s.t_end))?;
    check(ffi::TSSetMaxSteps(t, s.max_steps))?;
    check(ffi::TSSetExactFinalTime(t, ffi::TS_EXACTFINALTIME_MATCHSTEP))?;
    // A failed Newton solve rejects the step (TSAdapt shrinks dt); give up only below dt_min.
    check(ffi::TSSetMaxSNESFailures(t, -1))?;
    check(ffi::TSSetMaxStepRejections(t, -1))?;
    // A failed run is reported through its converged reason, not as a PETSc error.
    check(ffi::TSSetErrorIfStepFails(t, 0))?;
    check(ffi::TSSetTolerances(t, s.atol, ptr::null_mut(), s.rtol, ptr::null_mut()))?;
    let mut adapt = ptr::null_mut();
    check(ffi::TSGetAdapt(t, &mut adapt))?;
    let kind = if s.adaptive { c"basic" } else { c"none" };
    check(ffi::TSAdaptSetType(adapt, kind.as_ptr()))?;
    check(ffi::TSAdaptSetStepLimits(adapt, s.dt_min, s.dt_max.unwrap_or(s.t_end)))?;
    check(ffi::TSSetFromOptions(t))
}

/// Lets a TS with the run's settings, and its SNES, KSP, PC and step adaptor, read the options
/// database, without a mesh or a problem: a value PETSc refuses there (a wrong type, an unknown
/// solver type) is the same error the run would meet when it creates its stepper. Used by
/// `check`; options that only a mesh, a matrix or a solve reads are not tried.
pub fn probe_options(s: &StepSettings) -> Result<()> {
    let comm = super::comm::comm_self();
    let mut raw = ptr::null_mut();
    // SAFETY: comm is live; the new TS's one reference is owned by `ts`, which destroys it.
    unsafe {
        check(ffi::TSCreate(comm.raw(), &mut raw))?;
        let ts = Ts::from_raw(raw);
        set_method(ts.as_raw())?;
        set_steps_and_options(ts.as_raw(), s)
    }
}

/// Why TSSolve stopped.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub converged: bool,
    /// The solve ended because [`Implicit::post_step`] asked it to (`CONVERGED_USER`).
    pub stopped_after_step: bool,
    pub reason: String,
    pub steps: i32,
    pub rejected: i32,
    pub snes_failures: i32,
    pub time: f64,
}

impl<P: Implicit> Stepper<P> {
    /// TSBDF order 2 with TSADAPTBASIC by default; any implicit TS via `-ts_type`. The
    /// preconditioner is built from `pmat` if given, else from the Jacobian `jac`.
    pub fn new(dm: &Dm, jac: &Matrix, pmat: Option<&Matrix>, problem: P, s: &StepSettings) -> Result<Self> {
        let comm = dm.comm()?;
        let mut raw = ptr::null_mut();
        // SAFETY: comm is live; the new TS's one reference is owned by `ts` at once.
        let ts = unsafe {
            check(ffi::TSCreate(comm.raw(), &mut raw))?;
            Ts::from_raw(raw)
        };
        let ctx = Box::new(RefCell::new(problem));
        let cp = &*ctx as *const RefCell<P> as *mut std::ffi::c_void;
        let t = ts.as_raw();
        // SAFETY: t, dm and jac are live; cp points to the boxed context, which the Stepper keeps
        // (at a fixed address) until after the TS is destroyed, so PETSc never calls back with a
        // dangling context; the trampolines match the callback signatures for P.
        unsafe {
            check(ffi::TSSetDM(t, dm.as_raw()))?;
            set_method(t)?;
            check(ffi::TSSetIFunction(t, ptr::null_mut(), Some(ifunction_tramp::<P>), cp))?;
            let p = pmat.unwrap_or(jac).as_raw();
            check(ffi::TSSetIJacobian(t, jac.as_raw(), p, Some(ijacobian_tramp::<P>), cp))?;
            check(ffi::TSMonitorSet(t, Some(monitor_tramp::<P>), cp, None))?;
            check(ffi::TSSetApplicationContext(t, cp))?;
            check(ffi::TSSetPostStep(t, Some(post_step_tramp::<P>)))?;
            set_steps_and_options(t, s)?;
        }
        let refresh = if s.refresh_preconditioner { Self::refresh_lagged_preconditioner(t)? } else { None };
        // SAFETY: t is live; the box is kept by the Stepper, which destroys the TS first.
        let newton = if s.reuse_jacobian {
            Some(unsafe { super::newton::NewtonControl::install(t, s.rebuild_by_cost)? })
        } else {
            None
        };
        Ok(Stepper { ts, ctx, refresh, newton })
    }

    /// With a lagged preconditioner, installs [`pc_refresh_pre`] and [`pc_refresh_post`]
    /// around every linear solve.
    fn refresh_lagged_preconditioner(t: ffi::TS) -> Result<Option<Box<PcRefresh>>> {
        let (mut snes, mut ksp, mut lag) = (ptr::null_mut(), ptr::null_mut(), 0);
        // SAFETY: t is a live TS; its SNES and KSP are borrowed (no reference taken); the boxed
        // state is kept by the Stepper, which destroys the TS (and so the KSP) first.
        unsafe {
            check(ffi::TSGetSNES(t, &mut snes))?;
            check(ffi::SNESGetLagPreconditioner(snes, &mut lag))?;
            if lag <= 1 {
                return Ok(None);
            }
            check(ffi::SNESGetKSP(snes, &mut ksp))?;
            let r = Box::new(PcRefresh {
                ts: t,
                dt_built: std::cell::Cell::new(0.0),
                last_its: std::cell::Cell::new(0),
                last_failed: std::cell::Cell::new(false),
                count: std::cell::Cell::new(0),
            });
            let cp = &*r as *const PcRefresh as *mut std::ffi::c_void;
            check(ffi::KSPSetPreSolve(ksp, Some(pc_refresh_pre), cp))?;
            check(ffi::KSPSetPostSolve(ksp, Some(pc_refresh_post), cp))?;
            Ok(Some(r))
        }
    }

    /// How many times a lagged preconditioner was rebuilt early ([`PC_REFRESH_ITS`],
    /// [`PC_REFRESH_DT_CHANGE`]).
    pub fn preconditioner_refreshes(&self) -> u64 {
        self.refresh.as_ref().map_or(0, |r| r.count.get())
    }

    /// Jacobians built by [`super::newton`] (`None`: every Newton iteration builds one).
    pub fn jacobian_builds(&self) -> Option<u64> {
        self.newton.as_ref().map(|n| n.builds())
    }

    /// [`super::newton`]'s rebuilds per reason (empty when every Newton iteration builds one).
    pub fn jacobian_builds_by_reason(&self) -> Vec<(&'static str, u64)> {
        self.newton.as_ref().map(|n| n.builds_by_reason()).unwrap_or_default()
    }

    /// [`super::newton`]'s cost of the last Jacobian build, in Newton iterations on a kept one.
    pub fn jacobian_build_cost(&self) -> Option<f64> {
        self.newton.as_ref().and_then(|n| n.build_cost())
    }

    /// A borrowed view of the TS (iteration counts, dense output).
    pub fn ts(&self) -> TsRef<'_> {
        // SAFETY: the view borrows self, which owns the TS.
        unsafe { TsRef::new(self.ts.as_raw()) }
    }

    pub fn problem(&self) -> std::cell::Ref<'_, P> {
        self.ctx.borrow()
    }

    /// Mutable access to the problem, outside TSSolve only (callbacks borrow it too).
    pub fn problem_mut(&self) -> std::cell::RefMut<'_, P> {
        self.ctx.borrow_mut()
    }

    /// Integrates `u` from its current time to `t_end`. A PETSc error (including a fatal callback
    /// error) is returned; a diverged solve is reported in the [`Outcome`].
    pub fn solve(&self, u: &mut Vector) -> Result<Outcome> {
        let t = self.ts.as_raw();
        // SAFETY: the TS and u are live; callbacks reach the context through RefCell borrows.
        unsafe {
            check(ffi::TSSolve(t, u.as_raw()))?;
        }
        self.outcome()
    }

    pub fn outcome(&self) -> Result<Outcome> {
        let t = self.ts.as_raw();
        let (mut reason, mut steps, mut rej, mut fails, mut time) = (0, 0, 0, 0, 0.0);
        // SAFETY: the TS is live; PETSc writes plain numbers.
        unsafe {
            check(ffi::TSGetConvergedReason(t, &mut reason))?;
            check(ffi::TSGetStepNumber(t, &mut steps))?;
            check(ffi::TSGetStepRejections(t, &mut rej))?;
            check(ffi::TSGetSNESFailures(t, &mut fails))?;
            check(ffi::TSGetTime(t, &mut time))?;
        }
        let name = match reason {
            ffi::TS_CONVERGED_TIME => "CONVERGED_TIME",
            ffi::TS_CONVERGED_ITS => "CONVERGED_ITS (max_steps reached)",
            ffi::TS_CONVERGED_USER => "CONVERGED_USER",
            ffi::TS_DIVERGED_NONLINEAR_SOLVE => "DIVERGED_NONLINEAR_SOLVE",
            ffi::TS_DIVERGED_STEP_REJECTED => "DIVERGED_STEP_REJECTED",
            ffi::TS_CONVERGED_ITERATING => "ITERATING",
            _ => "OTHER",
        }
        .to_string();
        Ok(Outcome {
            converged: reason > 0,
            stopped_after_step: reason == ffi::TS_CONVERGED_USER,
            reason: name,
            steps,
            rejected: rej,
            snes_failures: fails,
            time,
        })
    }
}

/// A borrowed `TS`: the one calling back into a monitor, or a [`Stepper`]'s.
#[derive(Clone, Copy)]
pub struct TsRef<'a> {
    raw: ffi::TS,
    _borrow: PhantomData<&'a ()>,
}

impl TsRef<'_> {
    /// A view of `raw`.
    ///
    /// # Safety
    /// `raw` must be a live TS for the view's lifetime (a callback's argument, or the TS of a
    /// borrowed Stepper).
    unsafe fn new(raw: ffi::TS) -> Self {
        TsRef { raw, _borrow: PhantomData }
    }

    /// Cumulative nonlinear and linear iteration counts.
    pub fn iteration_counts(&self) -> Result<(i32, i32)> {
        let (mut n, mut l) = (0, 0);
        // SAFETY: the TS is live for the view's lifetime; PETSc writes two ints.
        unsafe {
            check(ffi::TSGetSNESIterations(self.raw, &mut n))?;
            check(ffi::TSGetKSPIterations(self.raw, &mut l))?;
        }
        Ok((n, l))
    }

    /// The step adaptor's weighted local error estimate of the step just accepted, per dof, into
    /// `out` (the solution's layout): `|e_i| / (atol_i + rtol_i max(|u_i|, |u_i + e_i|))`, whose
    /// norm the adaptor held to 1. False (and `out` untouched) before the first step, or when the
    /// TS is not an adaptive BDF whose private layout checks out.
    pub fn weighted_local_error(&self, out: &mut Vector) -> Result<bool> {
        // SAFETY: the TS is live for the view's lifetime, and a view is handed to a monitor,
        // right after an accepted step.
        unsafe { super::bdf::weighted_local_error(self.raw, out) }
    }

    /// `TSInterpolate`: the solution at `t` inside the last step (dense output).
    pub fn interpolate(&self, t: f64, out: &mut Vector) -> Result<()> {
        // SAFETY: the TS and out are live; PETSc checks out's layout.
        unsafe { check(ffi::TSInterpolate(self.raw, t, out.as_raw())) }
    }
}

/// Segments of a run: a stepper stops at an intermediate time and hands its problem back, and a
/// new one (on a new mesh) continues from that time and step number.
impl<P: Implicit> Stepper<P> {
    /// The final time of the next [`Stepper::solve`].
    pub fn set_max_time(&mut self, t: f64) -> Result<()> {
        // SAFETY: a live TS owned by self.
        unsafe { check(ffi::TSSetMaxTime(self.ts.as_raw(), t)) }
    }

    /// Per-dof tolerances of the step adaptor's error norm (`TSSetTolerances` with vectors):
    /// each unknown is weighed on its own scale; `rtol` a vector, or the scalar `rtol_all`.
    pub fn set_tolerances(&mut self, atol: &Vector, rtol: Option<&Vector>, rtol_all: f64) -> Result<()> {
        let vrtol = rtol.map_or(ptr::null_mut(), |v| v.as_raw());
        // SAFETY: a live TS and live vectors; PETSc takes its own references to them.
        unsafe { check(ffi::TSSetTolerances(self.ts.as_raw(), 0.0, atol.as_raw(), rtol_all, vrtol)) }
    }

    /// Continue from time `t` at step number `step` (the last accepted step of the previous
    /// stepper) with the step `dt` the previous stepper would have taken next; BDF starts again
    /// with one first-order step.
    pub fn restart_at(&mut self, t: f64, step: i32, dt: f64) -> Result<()> {
        // SAFETY: a live TS owned by self; plain setters.
        unsafe {
            check(ffi::TSSetTime(self.ts.as_raw(), t))?;
            check(ffi::TSSetStepNumber(self.ts.as_raw(), step))?;
            check(ffi::TSSetTimeStep(self.ts.as_raw(), dt))
        }
    }

    /// Copies of BDF's history after the last accepted step (the two states before the
    /// current one); `None` when it cannot be read (`super::bdf`).
    pub fn history(&self) -> Result<Option<super::bdf::History>> {
        // SAFETY: a live TS owned by self, outside TSSolve (&self: no solve is running).
        unsafe { super::bdf::history(self.ts.as_raw()) }
    }

    /// Gives this stepper, at its time on the state `u`, the history `h` carried over from the
    /// previous mesh: its first step is then BDF2 and needs no restart. Returns whether it took
    /// it (otherwise the first step restarts BDF2 as usual).
    pub fn continue_with(&mut self, u: &Vector, h: &super::bdf::History) -> Result<bool> {
        // SAFETY: a live TS owned by self, outside TSSolve; u and h are live vectors.
        unsafe { super::bdf::continue_with(self.ts.as_raw(), u, h) }
    }

    /// `TSRestartStep`: the next step starts the method afresh (BDF2: one first-order half
    /// step, then second order), as a new stepper would; a checkpoint is taken where the run
    /// does this, so that a restart from it repeats the run.
    pub fn restart_order(&mut self) -> Result<()> {
        // SAFETY: a live TS owned by self; a flag setter.
        unsafe { check(ffi::TSRestartStep(self.ts.as_raw())) }
    }

    /// The step the TS would take next.
    pub fn time_step(&self) -> Result<f64> {
        let mut dt = 0.0;
        // SAFETY: a live TS owned by self; PETSc writes one number.
        unsafe { check(ffi::TSGetTimeStep(self.ts.as_raw(), &mut dt))? };
        Ok(dt)
    }

    /// Destroys the TS (so that PETSc calls back no more) and returns the problem.
    pub fn into_problem(self) -> Result<P> {
        let Stepper { ts, ctx, refresh, newton } = self;
        drop(ts);
        drop(refresh);
        drop(newton);
        Ok(ctx.into_inner())
    }
}
