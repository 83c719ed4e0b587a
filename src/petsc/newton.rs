//! Newton on a reused Jacobian, as DAE codes do it (IDA; Brenan, Campbell & Petzold §5.2): the
//! Jacobian and its LU are kept from step to step and rebuilt only when they no longer fit, and
//! Newton stops when its correction is small *in the step adaptor's own error norm*, not when
//! the residual has fallen by a fixed factor. Installed by [`super::ts::Stepper`] when the run
//! uses rmt-petsc's default direct solver (README "Solvers and their cost").
//!
//! With `δ_m` the weighted maximum norm (`TSErrorWeightedNorm`, the TS's per-dof `atol`/`rtol`) of
//! the m-th correction since the Jacobian was built and `R = (δ_m/δ_1)^{1/(m−1)}` its observed
//! rate (with `solver.rebuild_by_cost`, the larger of `R` and the last contraction), Newton has
//! converged when `R/(1 − R) δ_m ≤` [`NEWTON_EPS`] (m ≥ 2): the estimated distance to the
//! solution is a third of the error the step adaptor allows. The Jacobian is rebuilt
//! - at the first solve, after a solve that failed (a diverged Newton, a failed linear solve, a
//!   state outside the model's domain), and for the next [`REUSE_BACKOFF`] (doubling) solves
//!   after one failed on a kept Jacobian;
//! - when the BDF shift (`α/dt`, which the Jacobian holds as `shift ∂F/∂u̇`) has changed by
//!   more than [`SHIFT_CHANGE`] since it was built;
//! - when its corrections shrink slower than [`RATE_MAX`], or, in the last solve, slower than
//!   [`RATE_REBUILD`];
//! - after [`MAX_ITS`] corrections on it, or, with `solver.rebuild_by_cost`, when going on with it
//!   would cost more than a new one ([`rebuild_pays`]): with `q` the last correction's
//!   contraction, `n = log(ε(1 − q)/(q δ_m)) / log q` more corrections reach the test, against
//!   [`FRESH_ITS`] on a new Jacobian plus the build's own cost in corrections, estimated from
//!   MUMPS's factorisation ([`build_cost`]; without it, after [`MAX_ITS`]).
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

/// Corrections on one Jacobian before it is rebuilt, when the cost of a build is not known.
pub const MAX_ITS: u32 = 4;

/// Corrections on one Jacobian in one solve after which it is rebuilt whatever the cost says.
pub const MAX_ITS_KEPT: u32 = 20;

/// Corrections a new Jacobian takes to converge (the bar and the ball: 2–3).
pub const FRESH_ITS: f64 = 2.0;

/// The cost model of [`build_cost`], in triangular solves (measured with `-log_view` on the
/// bar of `tests/cases/bar.yaml` at 128×64 and 256×128, 1 rank, OpenBLAS): MUMPS's
/// factorisation runs at 13–15× the flop rate of its solves (dense fronts against a pass over
/// the factors), a Jacobian assembly costs 1.8 solves and a residual 0.5.
pub const FACTOR_RATE_PER_SOLVE_RATE: f64 = 14.0;
pub const JACOBIAN_IN_SOLVES: f64 = 1.8;
pub const RESIDUAL_IN_SOLVES: f64 = 0.5;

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

/// Why a Jacobian was rebuilt (`summary.json` `jacobian_builds_by_reason`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rebuild {
    /// The run's first solve.
    First,
    /// The last solve failed (or a kept Jacobian failed one lately: [`REUSE_BACKOFF`]).
    Failed,
    /// The last solve converged slower than [`RATE_REBUILD`].
    Slow,
    /// The BDF shift changed by more than [`SHIFT_CHANGE`].
    Shift,
    /// The corrections shrank slower than [`RATE_MAX`].
    Stalled,
    /// [`MAX_ITS`] corrections on it (the build's cost not weighed).
    Count,
    /// Going on would cost more than a new one ([`rebuild_pays`]).
    Cost,
}

impl Rebuild {
    pub const ALL: [Rebuild; 7] = [
        Rebuild::First,
        Rebuild::Failed,
        Rebuild::Slow,
        Rebuild::Shift,
        Rebuild::Stalled,
        Rebuild::Count,
        Rebuild::Cost,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Rebuild::First => "first",
            Rebuild::Failed => "failed",
            Rebuild::Slow => "slow",
            Rebuild::Shift => "shift",
            Rebuild::Stalled => "stalled",
            Rebuild::Count => "count",
            Rebuild::Cost => "cost",
        }
    }
}

/// The convergence test's state: the TS (for its error norm and shift), a work vector, and what
/// the Jacobian and the corrections since it did.
pub struct NewtonControl {
    ts: ffi::TS,
    /// Rebuild by [`rebuild_pays`] (`solver.rebuild_by_cost`), else after [`MAX_ITS`].
    by_cost: bool,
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
    /// The last correction's norm on the Jacobian in use.
    last: Cell<f64>,
    /// A build and factorisation in corrections' work ([`build_cost`]; 0: not known).
    cost: Cell<f64>,
    /// The last solve ended in convergence (else the next one rebuilds).
    converged: Cell<bool>,
    builds: Cell<u64>,
    /// Rebuilds requested, per [`Rebuild`] (in [`Rebuild::ALL`]'s order).
    reasons: [Cell<u64>; Rebuild::ALL.len()],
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
    pub unsafe fn install(ts: ffi::TS, by_cost: bool) -> Result<Box<NewtonControl>> {
        let scale_failed = {
            let (mut adapt, mut scale) = (ptr::null_mut(), 0.0);
            check(ffi::TSGetAdapt(ts, &mut adapt))?;
            check(ffi::TSAdaptGetScaleSolveFailed(adapt, &mut scale))?;
            scale
        };
        let c = Box::new(NewtonControl::new(ts, by_cost, scale_failed));
        let mut snes = ptr::null_mut();
        check(ffi::TSGetSNES(ts, &mut snes))?;
        check(ffi::SNESSetLagJacobian(snes, -2))?;
        let cp = &*c as *const NewtonControl as *mut std::ffi::c_void;
        check(ffi::SNESSetConvergenceTest(snes, Some(converged_test), cp, None))?;
        Ok(c)
    }

    /// The state before the first solve, which builds the first Jacobian (`ts` is only stored).
    fn new(ts: ffi::TS, by_cost: bool, scale_failed: f64) -> NewtonControl {
        let c = NewtonControl {
            ts,
            by_cost,
            work: std::cell::OnceCell::new(),
            shift_solve: Cell::new(0.0),
            shift_built: Cell::new(0.0),
            requested: Cell::new(true),
            fresh: Cell::new(false),
            m: Cell::new(0),
            first: Cell::new(0.0),
            last: Cell::new(0.0),
            cost: Cell::new(0.0),
            converged: Cell::new(true),
            builds: Cell::new(0),
            reasons: Default::default(),
            solve_builds: Cell::new(0),
            slow: Cell::new(false),
            blocked: Cell::new(0),
            backoff: Cell::new(REUSE_BACKOFF),
            scale_failed,
        };
        c.reasons[Rebuild::First as usize].set(1); // requested by install
        c
    }

    /// Jacobians built so far.
    pub fn builds(&self) -> u64 {
        self.builds.get()
    }

    /// The last build's cost in corrections' work ([`build_cost`]), if it is known.
    pub fn build_cost(&self) -> Option<f64> {
        Some(self.cost.get()).filter(|c| *c > 0.0)
    }

    /// The rebuilds requested so far, per reason.
    pub fn builds_by_reason(&self) -> Vec<(&'static str, u64)> {
        Rebuild::ALL.iter().zip(&self.reasons).map(|(r, n)| (r.name(), n.get())).collect()
    }

    /// One call of the convergence test: iteration `it` of the solve, function norm `fnorm`,
    /// with the solver objects behind `s`.
    fn test(&self, s: &impl Solver, it: i32, fnorm: f64) -> Result<ffi::SNESConvergedReason> {
        if !fnorm.is_finite() {
            self.converged.set(false);
            return Ok(ffi::SNES_DIVERGED_FNORM_NAN);
        }
        if it == 0 {
            // the last solve may have failed after SNES built the Jacobian it was asked for and
            // before this test saw the build (its line search left the domain at the first
            // correction, or the linear solve failed): account for it now, or the request stays
            // "pending", the next is never made, and every retry runs on that Jacobian, whatever
            // its shift (bar_clamped, 2026-12-24: cut to dt_min on a Jacobian 10⁴ shifts old)
            self.note_build(s, false)?;
            let shift = s.shift()?;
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
            let why = if built <= 0.0 {
                Some(Rebuild::First)
            } else if failed || blocked {
                Some(Rebuild::Failed)
            } else if self.slow.get() {
                Some(Rebuild::Slow)
            } else if (shift / built - 1.0).abs() > SHIFT_CHANGE {
                Some(Rebuild::Shift)
            } else {
                None
            };
            if let Some(why) = why {
                self.request(s, why)?;
            }
            s.set_scale_failed(self.scale_failed)?;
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
        self.note_build(s, true)?;
        let m = self.m.get() + 1;
        self.m.set(m);
        let d = s.correction_norm()?;
        if !d.is_finite() {
            return Ok(ffi::SNES_DIVERGED_FNORM_NAN);
        }
        if m == 1 {
            // the rate of an earlier solve does not vouch for this one: a second correction
            // measures it, unless the first is negligible
            self.first.set(d);
            self.last.set(d);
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
                s.set_scale_failed(1.0)?;
                return Ok(ffi::SNES_DIVERGED_DTOL);
            }
            self.request(s, Rebuild::Stalled)?;
            return Ok(ffi::SNES_CONVERGED_ITERATING);
        }
        // the slower of the mean rate and the last contraction: over a long chord on one
        // Jacobian the mean hides a contraction that has slowed (IDA's mean spans at most 4)
        let q = d / self.last.replace(d);
        let r = if self.by_cost { rate.max(q) } else { rate };
        if r < 1.0 && r / (1.0 - r) * d <= NEWTON_EPS {
            return Ok(self.done(r));
        }
        let cost = if self.by_cost { self.cost.get() } else { 0.0 };
        if rebuild_pays(m, q, d, cost) {
            self.request(s, if cost > 0.0 { Rebuild::Cost } else { Rebuild::Count })?;
        }
        Ok(ffi::SNES_CONVERGED_ITERATING)
    }

    /// Asks for a new Jacobian at the next iteration, for `why` (once until it is built).
    fn request(&self, s: &impl Solver, why: Rebuild) -> Result<()> {
        if !self.requested.get() {
            let n = &self.reasons[why as usize];
            n.set(n.get() + 1);
            s.rebuild()?;
            self.requested.set(true);
        }
        Ok(())
    }

    /// Records a requested Jacobian that SNES has built (`SNESSetLagJacobian(−2)` turns into −1
    /// when `SNESComputeJacobian` builds it), at the shift of the solve that built it. `solving`:
    /// in that solve, for the correction just made (its factorisation's cost is then read);
    /// else at the start of the next solve, after the one that built it failed.
    fn note_build(&self, s: &impl Solver, solving: bool) -> Result<()> {
        if !(self.requested.get() && s.lag()? == -1) {
            return Ok(());
        }
        self.requested.set(false);
        self.fresh.set(true);
        self.shift_built.set(self.shift_solve.get());
        self.builds.set(self.builds.get() + 1);
        self.solve_builds.set(self.solve_builds.get() + 1);
        self.m.set(0);
        // a failed solve's factorisation may not exist; it is rebuilt anyway (the solve failed)
        self.cost.set(if solving { s.build_cost()?.unwrap_or(0.0) } else { 0.0 });
        Ok(())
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

/// What the convergence test reads from PETSc's solver objects and asks of them (a fake in the
/// unit tests).
trait Solver {
    /// SNES's Jacobian lag: −2 builds the Jacobian at the next iteration and turns into −1,
    /// which keeps it.
    fn lag(&self) -> Result<i32>;
    /// Sets the lag to −2.
    fn rebuild(&self) -> Result<()>;
    /// The BDF shift of this solve (`α/dt`).
    fn shift(&self) -> Result<f64>;
    /// The weighted maximum norm of the last correction.
    fn correction_norm(&self) -> Result<f64>;
    /// The Jacobian just built and factored, in corrections' work ([`build_cost`]).
    fn build_cost(&self) -> Result<Option<f64>>;
    /// TSAdapt's factor on the step, should this solve fail.
    fn set_scale_failed(&self, scale: f64) -> Result<()>;
}

/// The live SNES under the control's TS.
struct Petsc<'a> {
    control: &'a NewtonControl,
    snes: ffi::SNES,
}

// SAFETY (every method): `snes` is the live SNES of the live TS `control.ts`, for the duration
// of the convergence test that made this value.
impl Solver for Petsc<'_> {
    fn lag(&self) -> Result<i32> {
        let mut lag = 0;
        check(unsafe { ffi::SNESGetLagJacobian(self.snes, &mut lag) })?;
        Ok(lag)
    }

    fn rebuild(&self) -> Result<()> {
        check(unsafe { ffi::SNESSetLagJacobian(self.snes, -2) })
    }

    /// The shift TSBDF solves with now (its private `shift`), else `1/dt`.
    fn shift(&self) -> Result<f64> {
        let ts = self.control.ts;
        if let Some(s) = unsafe { super::bdf::shift(ts)? } {
            return Ok(s);
        }
        let mut dt = 0.0;
        check(unsafe { ffi::TSGetTimeStep(ts, &mut dt) })?;
        Ok(1.0 / dt)
    }

    /// `TSErrorWeightedNorm(x, x + y)` of the last correction `y`. Not the RMS: over all dofs it
    /// hides a correction at a few interface nodes (the necking bar, `cases/bar_necking.yaml`,
    /// folded at t = 1.03 s with the RMS and completes with the maximum).
    fn correction_norm(&self) -> Result<f64> {
        let c = self.control;
        unsafe {
            let (mut x, mut y) = (ptr::null_mut(), ptr::null_mut());
            check(ffi::SNESGetSolution(self.snes, &mut x))?;
            check(ffi::SNESGetSolutionUpdate(self.snes, &mut y))?;
            if c.work.get().is_none() {
                let mut w = ptr::null_mut();
                check(ffi::VecDuplicate(x, &mut w))?;
                let _ = c.work.set(Vector::from_raw(w));
            }
            let w = c.work.get().expect("set above").as_raw();
            check(ffi::VecWAXPY(w, 1.0, y, x))?;
            let (mut n, mut na, mut nr) = (0.0, 0.0, 0.0);
            check(ffi::TSErrorWeightedNormInfinity(c.ts, x, w, &mut n, &mut na, &mut nr))?;
            Ok(n)
        }
    }

    fn build_cost(&self) -> Result<Option<f64>> {
        unsafe { build_cost(self.snes) }
    }

    fn set_scale_failed(&self, scale: f64) -> Result<()> {
        let mut adapt = ptr::null_mut();
        check(unsafe { ffi::TSGetAdapt(self.control.ts, &mut adapt) })?;
        check(unsafe { ffi::TSAdaptSetScaleSolveFailed(adapt, scale) })
    }
}

/// Whether the `m`-th correction `d` on the Jacobian in use, which contracted the one before by
/// `q`, calls for a new Jacobian: `n = log(ε(1 − q)/(q d)) / log q` more corrections at `q`
/// reach the test `q/(1 − q) δ ≤ ε` ([`NEWTON_EPS`]), against [`FRESH_ITS`] on a new one plus
/// `cost`, the build's work in corrections. `cost` 0 (not known): after [`MAX_ITS`].
pub fn rebuild_pays(m: u32, q: f64, d: f64, cost: f64) -> bool {
    if cost <= 0.0 {
        return m >= MAX_ITS;
    }
    if m >= MAX_ITS_KEPT || q.is_nan() || q >= 1.0 {
        return true;
    }
    if q <= 0.0 {
        return false;
    }
    let n = (NEWTON_EPS * (1.0 - q) / (q * d)).ln() / q.ln();
    n > FRESH_ITS + cost
}

/// A build and factorisation of the Jacobian in the work of a correction on a kept one (a
/// triangular solve and a residual), from the factorisation MUMPS has just made: its flops
/// (`RINFOG(3)`) over those of a solve, twice the entries in the factors (`INFOG(29)`), at
/// [`FACTOR_RATE_PER_SOLVE_RATE`], plus an assembly, over a solve and a residual. Both counts
/// are global, so every rank decides alike, and they depend on the matrix alone, so a run
/// repeats itself. `None` for any other factorisation.
///
/// # Safety
/// `snes` must be a live SNES whose preconditioner has just been set up.
unsafe fn build_cost(snes: ffi::SNES) -> Result<Option<f64>> {
    let (mut ksp, mut pc) = (ptr::null_mut(), ptr::null_mut());
    check(ffi::SNESGetKSP(snes, &mut ksp))?;
    check(ffi::KSPGetPC(ksp, &mut pc))?;
    let mut ty: ffi::PCType = ptr::null();
    check(ffi::PCGetType(pc, &mut ty))?;
    if ty.is_null() || !matches!(std::ffi::CStr::from_ptr(ty).to_bytes(), b"lu" | b"cholesky") {
        return Ok(None);
    }
    let mut solver: ffi::MatSolverType = ptr::null();
    check(ffi::PCFactorGetMatSolverType(pc, &mut solver))?;
    if solver.is_null() || std::ffi::CStr::from_ptr(solver).to_bytes() != b"mumps" {
        return Ok(None);
    }
    let mut f = ptr::null_mut();
    check(ffi::PCFactorGetMatrix(pc, &mut f))?;
    let (mut flops, mut entries) = (0.0, 0);
    check(ffi::MatMumpsGetRinfog(f, 3, &mut flops))?;
    check(ffi::MatMumpsGetInfog(f, 29, &mut entries))?;
    // a negative count is in millions
    let entries = if entries < 0 { -(entries as f64) * 1e6 } else { entries as f64 };
    if !(flops > 0.0 && entries > 0.0) {
        return Ok(None);
    }
    let factor = flops / (2.0 * entries) / FACTOR_RATE_PER_SOLVE_RATE;
    Ok(Some((factor + JACOBIAN_IN_SOLVES) / (1.0 + RESIDUAL_IN_SOLVES)))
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
            let r = c.test(&Petsc { control: c, snes }, it, fnorm)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// SNES as the test sees it: the lag's semantics, the shift and the corrections' norms.
    struct FakeSnes {
        lag: Cell<i32>,
        built: Cell<u32>,
        shift: Cell<f64>,
        d: Cell<f64>,
        scale: Cell<f64>,
    }

    impl FakeSnes {
        fn new() -> FakeSnes {
            // install() asks for the first Jacobian
            let s = FakeSnes {
                lag: Cell::new(-2),
                built: Cell::new(0),
                shift: Cell::new(100.0),
                d: Cell::new(0.0),
                scale: Cell::new(0.25),
            };
            s.set_scale_failed(0.25).unwrap();
            s
        }
        /// SNESComputeJacobian at the start of an iteration: builds only when the lag is −2.
        fn jacobian(&self) {
            if self.lag.get() == -2 {
                self.lag.set(-1);
                self.built.set(self.built.get() + 1);
            }
        }
        /// One Newton iteration that reaches the convergence test with correction `d`.
        fn iterate(&self, c: &NewtonControl, it: i32, d: f64) -> ffi::SNESConvergedReason {
            self.jacobian();
            self.d.set(d);
            c.test(self, it, 1.0).unwrap()
        }
    }

    impl Solver for FakeSnes {
        fn lag(&self) -> Result<i32> {
            Ok(self.lag.get())
        }
        fn rebuild(&self) -> Result<()> {
            self.lag.set(-2);
            Ok(())
        }
        fn shift(&self) -> Result<f64> {
            Ok(self.shift.get())
        }
        fn correction_norm(&self) -> Result<f64> {
            Ok(self.d.get())
        }
        fn build_cost(&self) -> Result<Option<f64>> {
            Ok(None)
        }
        fn set_scale_failed(&self, scale: f64) -> Result<()> {
            self.scale.set(scale);
            Ok(())
        }
    }

    fn control() -> NewtonControl {
        NewtonControl::new(ptr::null_mut(), false, 0.25)
    }

    #[test]
    fn a_solve_that_fails_after_its_jacobian_was_built_is_retried_on_a_new_one() {
        let (c, s) = (control(), FakeSnes::new());
        // the first solve builds a Jacobian at shift 100, then its line search leaves the
        // domain at the first correction: the test is not called again
        assert_eq!(c.test(&s, 0, 1.0).unwrap(), ffi::SNES_CONVERGED_ITERATING);
        s.jacobian();
        assert_eq!(s.built.get(), 1);
        // the retry, 4x smaller: it must ask for a new Jacobian (before the fix the request
        // was taken as still pending, the lag stayed −1 and every retry ran on this one)
        s.shift.set(400.0);
        assert_eq!(c.test(&s, 0, 1.0).unwrap(), ffi::SNES_CONVERGED_ITERATING);
        assert_eq!(s.lag.get(), -2, "the retry must build a new Jacobian");
        assert_eq!(s.scale.get(), 0.25, "a failure on a new Jacobian cuts the step");
        assert_eq!(s.iterate(&c, 1, 1.0), ffi::SNES_CONVERGED_ITERATING);
        assert_eq!(s.iterate(&c, 2, 1e-3), ffi::SNES_CONVERGED_SNORM_RELATIVE);
        assert_eq!((s.built.get(), c.builds()), (2, 2), "every build is counted");
        assert_eq!(c.shift_built.get(), 400.0);
        let failed = c.builds_by_reason().into_iter().find(|(n, _)| *n == "failed").unwrap().1;
        assert_eq!(failed, 1);
        // the next solve at the same shift keeps it
        assert_eq!(c.test(&s, 0, 1.0).unwrap(), ffi::SNES_CONVERGED_ITERATING);
        assert_eq!(s.lag.get(), -1);
    }

    #[test]
    fn a_solve_that_fails_before_building_builds_once_in_the_next() {
        let (c, s) = (control(), FakeSnes::new());
        // the first residual leaves the domain: no Jacobian, no further call
        assert_eq!(c.test(&s, 0, f64::NAN).unwrap(), ffi::SNES_DIVERGED_FNORM_NAN);
        assert_eq!(c.test(&s, 0, 1.0).unwrap(), ffi::SNES_CONVERGED_ITERATING);
        assert_eq!(s.lag.get(), -2);
        assert_eq!(s.iterate(&c, 1, 1.0), ffi::SNES_CONVERGED_ITERATING);
        assert_eq!(s.iterate(&c, 2, 1e-3), ffi::SNES_CONVERGED_SNORM_RELATIVE);
        assert_eq!((s.built.get(), c.builds()), (1, 1));
    }

    #[test]
    fn a_kept_jacobian_whose_corrections_grow_retries_the_step_at_its_size_on_a_new_one() {
        let (c, s) = (control(), FakeSnes::new());
        assert_eq!(c.test(&s, 0, 1.0).unwrap(), ffi::SNES_CONVERGED_ITERATING);
        assert_eq!(s.iterate(&c, 1, 1.0), ffi::SNES_CONVERGED_ITERATING);
        assert_eq!(s.iterate(&c, 2, 1e-3), ffi::SNES_CONVERGED_SNORM_RELATIVE);
        // the next step keeps it, and its corrections grow
        assert_eq!(c.test(&s, 0, 1.0).unwrap(), ffi::SNES_CONVERGED_ITERATING);
        assert_eq!(s.lag.get(), -1);
        assert_eq!(s.iterate(&c, 1, 1.0), ffi::SNES_CONVERGED_ITERATING);
        assert_eq!(s.iterate(&c, 2, 2.0), ffi::SNES_DIVERGED_DTOL);
        assert_eq!(s.scale.get(), 1.0, "retried at the same step");
        // the retry builds a new one and restores the factor for its own failure
        assert_eq!(c.test(&s, 0, 1.0).unwrap(), ffi::SNES_CONVERGED_ITERATING);
        assert_eq!((s.lag.get(), s.scale.get()), (-2, 0.25));
        assert_eq!(s.iterate(&c, 1, 1.0), ffi::SNES_CONVERGED_ITERATING);
        assert_eq!(s.iterate(&c, 2, 1e-3), ffi::SNES_CONVERGED_SNORM_RELATIVE);
        assert_eq!((s.built.get(), c.builds()), (2, 2));
    }

    #[test]
    fn a_kept_jacobian_is_rebuilt_when_its_corrections_cost_more_than_a_new_one() {
        // cost unknown: the fixed count
        assert!(!rebuild_pays(MAX_ITS - 1, 0.5, 100.0, 0.0));
        assert!(rebuild_pays(MAX_ITS, 0.01, 1e-3, 0.0));
        // corrections that stopped shrinking, or too many on one Jacobian
        assert!(rebuild_pays(2, 1.0, 1.0, 50.0));
        assert!(rebuild_pays(2, f64::NAN, 1.0, 50.0));
        assert!(rebuild_pays(MAX_ITS_KEPT, 0.1, 1.0, 50.0));
        // q = 0.5 from d = 100: log(0.33 · 0.5 / 50) / log 0.5 = 8.2 more corrections
        let n = (NEWTON_EPS * 0.5 / 50.0).ln() / 0.5f64.ln();
        assert!((n - 8.24).abs() < 0.01, "{n}");
        assert!(rebuild_pays(5, 0.5, 100.0, n - FRESH_ITS - 0.1));
        assert!(!rebuild_pays(5, 0.5, 100.0, n - FRESH_ITS + 0.1));
        // a fast contraction keeps even a cheap Jacobian; a costlier build keeps it longer
        assert!(!rebuild_pays(2, 0.05, 10.0, 1.0));
        assert!(rebuild_pays(3, 0.7, 10.0, 5.0) && !rebuild_pays(3, 0.7, 10.0, 20.0));
    }
}
