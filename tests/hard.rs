//! Hard scenes (issue 5): each beyond the paper's comfort zone, at test size on 2 ranks. Every
//! scene must complete with φ within [−0.05, 1.05], J > 0 and `J_dev_max` within a stated bound
//! in the solid, the solid mass drift within a stated bound, the total energy never more than 1 %
//! above the energy put in by drives and gravity, and no NaN anywhere. The negative controls run
//! a scene with a stabilization switched off and show a bound violated, so the suite can fail.
mod common;
use common::*;

/// The bounds a hard scene is held to (measured values in each test's comment).
struct Bounds {
    /// Largest allowed `J_dev_max = max |J − 1|` over the solid (H > ½), at any step.
    j_dev: f64,
    /// Largest allowed `mass_drift`, at any step.
    mass_drift: f64,
}

/// What a run measured against the bounds.
#[derive(Debug)]
struct Measured {
    phi: (f64, f64),
    j: (f64, f64),
    j_dev: f64,
    mass_drift: f64,
    /// 1 if the map was folded in the solid at any step.
    folded: f64,
    /// max over steps of (E(t) − E(0) − W(t)) / max_τ |W(τ)|: energy created, relative to the
    /// largest energy put in during the run (early steps, where W is still tiny, would otherwise
    /// compare round-off with round-off).
    energy_excess: f64,
    t_final: f64,
}

fn max(v: &[f64]) -> f64 {
    v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
}
fn min(v: &[f64]) -> f64 {
    v.iter().cloned().fold(f64::INFINITY, f64::min)
}

fn measure(r: &Run) -> Measured {
    let d = r.diagnostics();
    for c in &d.header {
        assert!(d.finite_or_not_found(c), "[{}] column {c} has a non-finite value", r.out.display());
    }
    // The two bounded columns against an independent recomputation from `mass`, `J_min` and
    // `J_max`: a diagnostic that reported 0 would pass every bound.
    let (mass, drift) = (d.col("mass"), d.col("mass_drift"));
    let (j_min, j_max, j_dev) = (d.col("J_min"), d.col("J_max"), d.col("J_dev_max"));
    for k in 0..mass.len() {
        let expect = (mass[k] - mass[0]).abs() / mass[0];
        assert!(
            (drift[k] - expect).abs() <= 1e-9 * expect + 1e-12,
            "[{}] row {k}: mass_drift {} but |mass - mass_0| / mass_0 = {expect}",
            r.out.display(),
            drift[k]
        );
        let expect = (1.0 - j_min[k]).max(j_max[k] - 1.0);
        assert!(
            (j_dev[k] - expect).abs() <= 1e-9 * expect + 1e-12,
            "[{}] row {k}: J_dev_max {} but max(1 - J_min, J_max - 1) = {expect}",
            r.out.display(),
            j_dev[k]
        );
    }
    let (e, w) = (d.col("total_energy"), d.col("external_work"));
    let w_max = w.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(w_max > 0.0, "[{}] no energy was put in", r.out.display());
    let excess = (0..e.len()).map(|k| (e[k] - e[0] - w[k]) / w_max).fold(f64::NEG_INFINITY, f64::max);
    Measured {
        phi: (min(&d.col("phi_min")), max(&d.col("phi_max"))),
        j: (min(&d.col("J_min")), max(&d.col("J_max"))),
        j_dev: max(&d.col("J_dev_max")),
        mass_drift: max(&d.col("mass_drift")),
        folded: max(&d.col("folded")),
        energy_excess: excess,
        t_final: d.last("t"),
    }
}

/// The checks every hard scene must pass, as a list of violations (empty: all passed).
fn violations(r: &Run, m: &Measured, b: &Bounds) -> Vec<String> {
    let mut v = Vec::new();
    let s = r.summary();
    if r.proc.code != Some(0) || s["complete"] != true {
        v.push(format!("did not complete: {}", s["reason"]));
    }
    if m.phi.0 < -0.05 || m.phi.1 > 1.05 {
        v.push(format!("phi left [-0.05, 1.05]: {:?}", m.phi));
    }
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // reason: a NaN J must fail this check too
    if !(m.j.0 > 0.0) || m.folded > 0.0 {
        v.push(format!("J not > 0 in the solid: J_min {}", m.j.0));
    }
    if m.j_dev > b.j_dev {
        v.push(format!("J_dev_max {:.3e} > {:.1e}", m.j_dev, b.j_dev));
    }
    if m.mass_drift > b.mass_drift {
        v.push(format!("mass drift {:.3e} > {:.1e}", m.mass_drift, b.mass_drift));
    }
    if m.energy_excess > 0.01 {
        v.push(format!("energy exceeds the work put in by {:.2} %", 100.0 * m.energy_excess));
    }
    v
}

/// Runs a hard scene on 2 ranks and returns its measurements and violations.
fn hard(name: &str, case: &str, extra: &[&str], b: &Bounds) -> (Measured, Vec<String>) {
    let r = Run::new(name, 2, &test_case(case), extra);
    let m = measure(&r);
    let v = violations(&r, &m, b);
    eprintln!("[{name}] {m:?} violations: {v:?}");
    (m, v)
}

fn assert_stable(name: &str, case: &str, b: &Bounds) -> Measured {
    let (m, v) = hard(name, case, &[], b);
    assert!(v.is_empty(), "[{name}] {v:?}\n{m:?}");
    m
}

/// The stretch-and-release disc pulled ten times faster than the paper (1 m/s). Measured (2
/// ranks): φ ∈ [0, 0.998], J ∈ [0.9945, 1.031], mass drift 1.5e-3, energy excess 0.12 %.
/// The fast stretch's bounds, shared with its negative control.
const FAST_STRETCH: Bounds = Bounds { j_dev: 0.05, mass_drift: 0.01 };

#[test]
fn fast_stretch() {
    assert_stable("hard-fast", "hard_fast_stretch.yaml", &FAST_STRETCH);
}

/// Negative control of the background viscosity, which stabilizes the interface layer sheared
/// by the background flow: the same fast stretch with μ_b = 1e-3 Pa·s instead of 1 Pa·s and no
/// interface viscosity folds the map at the interface (measured at t = 0.048 s) and cannot
/// complete. The default interface viscosity (2e-3 √(ρ_s G) h = 0.198 Pa·s here, formulation
/// §4.3) takes over that role: with μ_b = 1e-3 Pa·s it completes within the fast stretch's bounds
/// (measured, 2 ranks: mass drift 7.4e-4, J ∈ [0.9966, 1.030], energy excess 0.45 %).
#[test]
fn fast_stretch_without_background_viscosity_fails() {
    let b = FAST_STRETCH;
    let r = Run::new(
        "hard-fast-mu",
        2,
        &test_case("hard_fast_stretch.yaml"),
        &["--set", "background.viscosity=1e-3", "--set", "background.interface_viscosity=0"],
    );
    let m = measure(&r);
    let v = violations(&r, &m, &b);
    assert!(
        v.iter().any(|s| s.starts_with("did not complete")),
        "μ_b = 1e-3 without μ_i should break the fast stretch: {m:?} {v:?}"
    );
    assert!(r.summary()["reason"].as_str().unwrap().contains("det ∇ξ"), "{}", r.summary()["reason"]);

    let r = Run::new(
        "hard-fast-mu-i",
        2,
        &test_case("hard_fast_stretch.yaml"),
        &["--set", "background.viscosity=1e-3"],
    );
    let m = measure(&r);
    let v = violations(&r, &m, &b);
    assert!(v.is_empty(), "the default interface viscosity should carry the fast stretch: {m:?} {v:?}");
}

/// A bar pulled from both ends to λ ≥ 2.5 (measured 2.55 at t = 1.35 s, 1 rank: φ ∈ [−0.025,
/// 1.012], J_dev_max 3.4 %, mass drift 3.0 %, energy excess 0.6 %). The drift bound is 4 %: at
/// λ = 2.5 the interface across the bar is compressed to about 0.6 cells (it is carried with the
/// material, λ₂ ≈ 1/λ), and the drift grows to 3 % by λ = 2.1 and then stays there.
const BIG_STRETCH: Bounds = Bounds { j_dev: 0.05, mass_drift: 0.04 };

#[test]
fn big_stretch() {
    let m = assert_stable("hard-big", "hard_big_stretch.yaml", &BIG_STRETCH);
    assert!(m.t_final >= 1.35 - 1e-9);
}

/// Negative control of the background viscosity at large stretch: with μ_b = 1 Pa·s instead of 30
/// the map folds in the interface tail at the neck's shoulders (λ = 2.44 at t = 1.24 s) and the run
/// cannot complete. Other measurements, kept for the record: at 120×36 and μ_b = 1 it folds at
/// λ = 2.62; SUPG with μ_b = 30 completes to λ = 2.83 but φ reaches 1.14; Allen–Cahn
/// relaxation (ε = w) dissolves the thin bar (drift 52 %).
#[test]
fn big_stretch_without_enough_background_viscosity_fails() {
    let (m, v) =
        hard("hard-big-mu1", "hard_big_stretch.yaml", &["--set", "background.viscosity=1.0"], &BIG_STRETCH);
    assert!(
        v.iter().any(|s| s.starts_with("did not complete")),
        "μ_b = 1 should break the big stretch: {m:?} {v:?}"
    );
}

/// The test-size ball dropped from twice the height (gap 0.3 m below it, impact at 2.4 m/s),
/// with wall contact (tests/cases/hard_ball_high.yaml). Measured (32², 2 ranks): φ ∈ [−0.018,
/// 0.962], J ∈ [0.9961, 1.0009], J_dev_max 0.39 %, mass drift 0.13 %, energy never above the
/// work of gravity (the background's viscosity takes 2.6 % of it before impact); the centre
/// falls from 0.450 to 0.241 m and comes back to 0.440 m.
const BALL_HIGH: Bounds = Bounds { j_dev: 0.01, mass_drift: 0.005 };

/// The centre's lowest point, and how far it rises after it as a fraction of the fall.
fn rebound(r: &Run) -> (f64, f64) {
    let y = r.diagnostics().col("center_y");
    let k = (0..y.len()).fold(0, |k, i| if y[i] < y[k] { i } else { k });
    (y[k], (max(&y[k..]) - y[k]) / (y[0] - y[k]))
}

/// Runs the high ball (2 ranks) with `extra`, checks it within [`BALL_HIGH`] and that it bounces
/// back more than 80 % of its fall, and returns the centre's lowest point.
fn high_ball_bounces(name: &str, extra: &[&str]) -> f64 {
    let r = Run::new(name, 2, &test_case("hard_ball_high.yaml"), extra);
    let m = measure(&r);
    let v = violations(&r, &m, &BALL_HIGH);
    eprintln!("[{name}] {m:?} violations: {v:?}");
    assert!(v.is_empty(), "[{name}] {v:?}\n{m:?}");
    let (lowest, back) = rebound(&r);
    assert!(back > 0.8, "[{name}] the ball did not bounce: it rose back {:.0} % of its fall", 100.0 * back);
    lowest
}

#[test]
fn ball_from_twice_the_height() {
    let lowest = high_ball_bounces("hard-ball", &[]);
    // it hits the wall's range (centre below R + d_c = 0.275 m) and bounces back up
    assert!(lowest < 0.26, "the ball never reached the wall: lowest centre {lowest}");
    assert!((lowest - 0.2415).abs() < 2e-3, "lowest centre {lowest}, measured 0.24147 m");
}

/// The same drop on the step adaptor's defaults before 2026-12-25: every velocity on
/// `time.atol` and no interface Courant limit. The defaults since (the velocity's error weighed
/// by density, but on `time.atol` within the walls' contact range, where the squeezed film's flow
/// sets the step at impact; the limit 0.1) give its lowest centre in fewer steps. Measured
/// (1 rank): 544 steps, mass drift 0.132 %, lowest centre 0.24150 m, against 393 steps, 0.136 %,
/// 0.24147 m; weighed by density everywhere and without the limit (before 2026-12-24): 60
/// steps, drift 2.4 %.
#[test]
fn ball_from_twice_the_height_on_the_old_error_norm() {
    let old = ["--set", "time.velocity_error_by_density=false", "--set", "time.interface_courant=null"];
    let lowest = high_ball_bounces("hard-ball-old-norm", &old);
    assert!((lowest - 0.2415).abs() < 2e-3, "lowest centre {lowest}, on the new defaults 0.2415 m");
}

/// The negative control: without contact the ball presses its interface into the last cell
/// above the wall, whose crushed map (J ≈ 0.25) creates energy as φ moves into it. Measured
/// (2 ranks, to t = 0.5 s): energy excess 151 %, mass drift 3.6 %, φ ≥ −0.10. The excess passes
/// 1 % at t = 0.204 s, in the first contact, so the control stops at 0.25 s.
#[test]
fn ball_from_twice_the_height_without_contact_fails() {
    let (m, v) = hard(
        "hard-ball-nocontact",
        "hard_ball_high.yaml",
        &["--set", "contact=null", "--set", "time.t_end=0.25"],
        &BALL_HIGH,
    );
    assert!(
        v.iter().any(|s| s.starts_with("energy exceeds")),
        "without contact the high ball should create energy: {m:?} {v:?}"
    );
}

/// κ/G = 1e4: J stays within 0.5 % of 1 in the solid.
#[test]
fn nearly_incompressible() {
    assert_stable(
        "hard-incompressible",
        "hard_incompressible.yaml",
        &Bounds { j_dev: 0.005, mass_drift: 0.01 },
    );
}

/// The clamped beam with 3 cells through its thickness.
#[test]
fn thin_beam() {
    assert_stable("hard-thin-beam", "hard_thin_beam.yaml", &Bounds { j_dev: 0.02, mass_drift: 0.01 });
}

/// About ten periods of the released disc on a coarse mesh.
#[test]
fn long_run() {
    assert_stable("hard-long", "hard_long.yaml", &Bounds { j_dev: 0.02, mass_drift: 0.01 });
}

/// The paper's Allen–Cahn relaxation with its unresolved ε = 1e-4 m (h = 0.031 m). With L = 1
/// the double well acts on a 1 s time scale, so over this scene it barely sharpens the
/// interface: measured φ ∈ [0, 0.999] with or without SUPG, mass drift 5e-3, excess 0.4 %.
#[test]
fn unresolved_epsilon() {
    assert_stable("hard-epsilon", "hard_epsilon.yaml", &Bounds { j_dev: 0.02, mass_drift: 0.02 });
}
