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
    /// max over steps of (E(t) − E(0) − W(t)) / max_{τ≤t} W(τ): energy created, relative to the
    /// energy put in so far.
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
        assert!(d.col(c).iter().all(|v| v.is_finite()), "[{}] column {c} has a non-finite value", r.out.display());
    }
    let (e, w) = (d.col("total_energy"), d.col("external_work"));
    let mut w_max: f64 = 0.0;
    let mut excess: f64 = 0.0;
    for k in 0..e.len() {
        w_max = w_max.max(w[k].abs());
        if w_max > 0.0 {
            excess = excess.max((e[k] - e[0] - w[k]) / w_max);
        }
    }
    Measured {
        phi: (min(&d.col("phi_min")), max(&d.col("phi_max"))),
        j: (min(&d.col("J_min")), max(&d.col("J_max"))),
        j_dev: max(&d.col("J_dev_max")),
        mass_drift: max(&d.col("mass_drift")),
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
    if !(m.j.0 > 0.0) || max(&r.diagnostics().col("folded")) > 0.0 {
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
