//! Newton on a reused Jacobian, as DAE codes do it (IDA; Brenan, Campbell & Petzold §5.2): the
//! Jacobian and its LU are kept from step to step and rebuilt only when they no longer fit, and
//! Newton stops when its correction is small *in the step adaptor's own error norm*, not when
//! the residual has fallen by a fixed factor. Installed by [`super::ts::Stepper`] when the run
//! uses rmt-petsc's default direct solver (README "Solvers and their cost").
//!
//! With `δ_m` the weighted maximum norm (`TSErrorWeightedNorm`, the TS's per-dof `atol`/`rtol`) of
//! the m-th correction since the Jacobian was built and `R = (δ_m/δ_1)^{1/(m−1)}` its observed
//! rate, Newton has converged when `R/(1 − R) δ_m ≤` [`NEWTON_EPS`] (m ≥ 2): the estimated
//! distance to the solution is a third of the error the step adaptor allows. The Jacobian is
//! rebuilt
//! - at the first solve, after a solve that failed (a diverged Newton, a failed linear solve, a
//!   state outside the model's domain), and for the next [`REUSE_BACKOFF`] (doubling) solves
//!   after one failed on a kept Jacobian;
//! - when the BDF shift (`α/dt`, which the Jacobian holds as `shift ∂F/∂u̇`) has changed by
//!   more than [`SHIFT_CHANGE`] since it was built;
//! - when its corrections shrink slower than [`RATE_MAX`], not within [`MAX_ITS`], or, in the
//!   last solve, slower than [`RATE_REBUILD`].
//!
//! Corrections that grow on a kept Jacobian fail the solve, and TS retries the step from its
//! start at the same size (on a new Jacobian); a solve that stays slow over [`MAX_BUILDS`] new
//! Jacobians fails, and TS retries the step smaller.
use super::{check, ffi, Result, Vector};
use std::cell::Cell;
use std::ptr;

/// Newton's correction, estimated to the solution, must be below this fraction of the step
/// adaptor's tolerance (IDA's `epcon`).
pub const NEWTON_EPS: f64 = 0.33;

/// A correction this small (in the error norm, times [`NEWTON_EPS`]) is converged at once.
const FIRST_EPS: f64 = 1e-4;

/// Corrections that shrink slower than this per iteration call for a new Jacobian.
pub const RATE_MAX: f64 = 0.9;

/// A solve that converged on a kept Jacobian at a slower rate than this rebuilds it for the
/// next: the rate grows from step to step as the state leaves the Jacobian behind (the falling
/// ball at 91²: 0.002, 0.01, 0.08, 0.4, then a failure), and a failure costs more than a build.
pub const RATE_REBUILD: f64 = 0.2;

/// Corrections on one Jacobian before it is rebuilt.
pub const MAX_ITS: u32 = 4;

/// After a kept Jacobian failed a solve, this many solves start on a new one (doubled for each
/// such failure in a row, up to [`REUSE_BACKOFF_MAX`]): where the Jacobian changes faster than
/// the steps (an interface crossing the stress gate's threshold), a kept one fails most steps,
/// and each failure costs the iterations spent on it.
pub const REUSE_BACKOFF: u32 = 2;
pub const REUSE_BACKOFF_MAX: u32 = 64;

/// Jacobians built in one solve before a slow one fails it (TS then retries the step smaller):
/// where the state moves far in one step, a new Jacobian at the current iterate is a full Newton
/// step.
pub const MAX_BUILDS: u32 = 4;

/// Relative change of the BDF shift since the Jacobian was built that rebuilds it (IDA: 0.25).
pub const SHIFT_CHANGE: f64 = 0.25;

/// The convergence test's state: the TS (for its error norm and shift), a work vector, and what
/// the Jacobian and the corrections since it did.
pub struct NewtonControl {
    ts: ffi::TS,
    work: std::cell::OnceCell<Vector>,
    /// The shift of the current solve and of the Jacobian in use (0: none built yet).
    shift_solve: Cell<f64>,
    shift_built: Cell<f64>,
    /// A rebuild was requested (`SNESSetLagJacobian(−2)`) and has not happened yet.
    requested: Cell<bool>,
    /// The Jacobian in use was built during this solve.
    fresh: Cell<bool>,
    /// Corrections on the Jacobian in use, and the first one's norm.
    m: Cell<u32>,
    first: Cell<f64>,
    /// The last solve ended in convergence (else the next one rebuilds).
    converged: Cell<bool>,
    builds: Cell<u64>,
    /// Jacobians built in this solve.
    solve_builds: Cell<u32>,
    /// The last solve converged slower than [`RATE_REBUILD`].
    slow: Cell<bool>,
    /// Solves that start on a new Jacobian before a kept one is tried again, and how many the
    /// next failure of a kept one imposes ([`REUSE_BACKOFF`], doubled per failure in a row).
    blocked: Cell<u32>,
    backoff: Cell<u32>,
    /// TSAdapt's step factor after a failed solve, as configured: a solve that diverges on a
    /// kept Jacobian is retried at the same step on a new one; any other failure cuts the step.
    scale_failed: f64,
}

impl NewtonControl {
    /// Installs the test on the SNES of the live TS `ts`, with the first Jacobian to be built.
    ///
    /// # Safety
    /// `ts` must be a live TS, and the returned box must outlive it.
    pub unsafe fn install(ts: ffi::TS) -> Result<Box<NewtonControl>> {
        let c = Box::new(NewtonControl {
            ts,
            work: std::cell::OnceCell::new(),
            shift_solve: Cell::new(0.0),
            shift_built: Cell::new(0.0),
            requested: Cell::new(true),
            fresh: Cell::new(false),
            m: Cell::new(0),
            first: Cell::new(0.0),
            converged: Cell::new(true),
            builds: Cell::new(0),
            solve_builds: Cell::new(0),
            slow: Cell::new(false),
            blocked: Cell::new(0),
            backoff: Cell::new(REUSE_BACKOFF),
            scale_failed: {
                let (mut adapt, mut scale) = (ptr::null_mut(), 0.0);
                check(ffi::TSGetAdapt(ts, &mut adapt))?;
                check(ffi::TSAdaptGetScaleSolveFailed(adapt, &mut scale))?;
                scale
            },
        });
        let mut snes = ptr::null_mut();
        check(ffi::TSGetSNES(ts, &mut snes))?;
        check(ffi::SNESSetLagJacobian(snes, -2))?;
        let cp = &*c as *const NewtonControl as *mut std::ffi::c_void;
        check(ffi::SNESSetConvergenceTest(snes, Some(converged_test), cp, None))?;
        Ok(c)
    }

    /// Jacobians built so far.
    pub fn builds(&self) -> u64 {
        self.builds.get()
    }

    /// The shift TSBDF solves with now (its private `shift`), else `1/dt`.
    unsafe fn shift(&self) -> Result<f64> {
        if let Some(s) = super::bdf::shift(self.ts)? {
            return Ok(s);
        }
        let mut dt = 0.0;
        check(ffi::TSGetTimeStep(self.ts, &mut dt))?;
        Ok(1.0 / dt)
    }

    /// TSAdapt's factor on the step after this solve, if it fails.
    unsafe fn set_scale_failed(&self, scale: f64) -> Result<()> {
        let mut adapt = ptr::null_mut();
        check(ffi::TSGetAdapt(self.ts, &mut adapt))?;
        check(ffi::TSAdaptSetScaleSolveFailed(adapt, scale))
    }

    unsafe fn request(&self, snes: ffi::SNES) -> Result<()> {
        if !self.requested.get() {
            check(ffi::SNESSetLagJacobian(snes, -2))?;
            self.requested.set(true);
        }
        Ok(())
    }

    /// The weighted maximum norm of the last correction `y`: `TSErrorWeightedNorm(x, x + y)`.
    /// Not the RMS: over all dofs it hides a correction at a few interface nodes (the necking
    /// bar, `cases/bar_necking.yaml`, folded at t = 1.03 s with the RMS and completes with the
    /// maximum).
    unsafe fn correction_norm(&self, snes: ffi::SNES) -> Result<f64> {
        let (mut x, mut y) = (ptr::null_mut(), ptr::null_mut());
        check(ffi::SNESGetSolution(snes, &mut x))?;
        check(ffi::SNESGetSolutionUpdate(snes, &mut y))?;
        if self.work.get().is_none() {
            let mut w = ptr::null_mut();
            check(ffi::VecDuplicate(x, &mut w))?;
            let _ = self.work.set(Vector::from_raw(w));
        }
        let w = self.work.get().expect("set above").as_raw();
        check(ffi::VecWAXPY(w, 1.0, y, x))?;
        let (mut n, mut na, mut nr) = (0.0, 0.0, 0.0);
        check(ffi::TSErrorWeightedNormInfinity(self.ts, x, w, &mut n, &mut na, &mut nr))?;
        Ok(n)
    }

    /// One call of the convergence test: iteration `it` of the solve, function norm `fnorm`.
    unsafe fn test(&self, snes: ffi::SNES, it: i32, fnorm: f64) -> Result<ffi::SNESConvergedReason> {
        if !fnorm.is_finite() {
            self.converged.set(false);
            return Ok(ffi::SNES_DIVERGED_FNORM_NAN);
        }
        if it == 0 {
            let shift = self.shift()?;
            self.shift_solve.set(shift);
            let built = self.shift_built.get();
            let failed = !self.converged.get();
            if failed && !self.fresh.get() {
                // the kept Jacobian failed: new ones for a while
                self.blocked.set(self.backoff.get());
                self.backoff.set((2 * self.backoff.get()).min(REUSE_BACKOFF_MAX));
            }
            let blocked = self.blocked.get() > 0;
            self.blocked.set(self.blocked.get().saturating_sub(1));
            if failed
                || blocked
                || self.slow.get()
                || built <= 0.0
                || (shift / built - 1.0).abs() > SHIFT_CHANGE
            {
                self.request(snes)?;
            }
            self.set_scale_failed(self.scale_failed)?;
            self.converged.set(false);
            self.fresh.set(false);
            self.solve_builds.set(0);
            self.m.set(0);
            return Ok(if fnorm == 0.0 {
                ffi::SNES_CONVERGED_FNORM_ABS
            } else {
                ffi::SNES_CONVERGED_ITERATING
            });
        }
        let mut lag = 0;
        check(ffi::SNESGetLagJacobian(snes, &mut lag))?;
        if self.requested.get() && lag == -1 {
            // SNESComputeJacobian built it for the correction just made
            self.requested.set(false);
            self.fresh.set(true);
            self.shift_built.set(self.shift_solve.get());
            self.builds.set(self.builds.get() + 1);
            self.solve_builds.set(self.solve_builds.get() + 1);
            self.m.set(0);
        }
        let m = self.m.get() + 1;
        self.m.set(m);
        let d = self.correction_norm(snes)?;
        if !d.is_finite() {
            return Ok(ffi::SNES_DIVERGED_FNORM_NAN);
        }
        if m == 1 {
            // the rate of an earlier solve does not vouch for this one: a second correction
            // measures it, unless the first is negligible
            self.first.set(d);
            return Ok(if d <= FIRST_EPS * NEWTON_EPS {
                self.done(0.0)
            } else {
                ffi::SNES_CONVERGED_ITERATING
            });
        }
        let rate = (d / self.first.get()).powf(1.0 / (m - 1) as f64);
        if rate > RATE_MAX {
            if self.fresh.get() && self.solve_builds.get() >= MAX_BUILDS {
                return Ok(ffi::SNES_DIVERGED_DTOL);
            }
            if !self.fresh.get() && rate > 1.0 {
                // diverging on a kept Jacobian: retry the step from its start, at the same
                // step, on a new one (the next solve's first call restores the factor)
                self.set_scale_failed(1.0)?;
                return Ok(ffi::SNES_DIVERGED_DTOL);
            }
            self.request(snes)?;
            return Ok(ffi::SNES_CONVERGED_ITERATING);
        }
        if rate / (1.0 - rate) * d <= NEWTON_EPS {
            return Ok(self.done(rate));
        }
        if m >= MAX_ITS {
            self.request(snes)?;
        }
        Ok(ffi::SNES_CONVERGED_ITERATING)
    }

    /// Converged, at the observed `rate` (0 after a single negligible correction).
    fn done(&self, rate: f64) -> ffi::SNESConvergedReason {
        self.converged.set(true);
        if !self.fresh.get() {
            self.backoff.set(REUSE_BACKOFF);
        }
        self.slow.set(rate > RATE_REBUILD);
        ffi::SNES_CONVERGED_SNORM_RELATIVE
    }
}

/// `SNESSetConvergenceTest`'s callback: [`NewtonControl::test`], with PETSc's maximum
/// iterations still in force.
unsafe extern "C" fn converged_test(
    snes: ffi::SNES,
    it: ffi::PetscInt,
    _xnorm: ffi::PetscReal,
    _snorm: ffi::PetscReal,
    fnorm: ffi::PetscReal,
    reason: *mut ffi::SNESConvergedReason,
    ctx: *mut std::ffi::c_void,
) -> ffi::PetscErrorCode {
    // SAFETY: ctx is the Stepper's boxed NewtonControl, which outlives the TS and its SNES;
    // snes is live; PETSc writes plain values.
    unsafe {
        let c = &*(ctx as *const NewtonControl);
        let verdict = || -> Result<ffi::SNESConvergedReason> {
            let r = c.test(snes, it, fnorm)?;
            let (mut max_it, null) = (0, ptr::null_mut());
            check(ffi::SNESGetTolerances(snes, null, null, null, &mut max_it, ptr::null_mut()))?;
            Ok(if r == ffi::SNES_CONVERGED_ITERATING && it >= max_it { ffi::SNES_DIVERGED_MAX_IT } else { r })
        };
        match verdict() {
            Ok(r) => {
                *reason = r;
                0
            }
            Err(e) => super::raise(ffi::PETSC_ERR_LIB as i32, &format!("Newton's convergence test: {e}")),
        }
    }
}
