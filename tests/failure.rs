//! Failure handling (issue 5): a run that cannot continue retries smaller steps down to
//! `time.dt_min`, then stops with the reason (time, step, which check, where), keeps the last
//! good state and diagnostics, marks `summary.json` incomplete and exits non-zero.
mod common;
use common::*;

/// The last accepted time in `fields.xmf` (the `<Time Value="…"/>` of the last grid).
fn last_xdmf_time(out: &std::path::Path) -> f64 {
    let x = std::fs::read_to_string(out.join("fields.xmf")).expect("fields.xmf");
    let i = x.rfind("<Time Value=\"").expect("a time in fields.xmf") + "<Time Value=\"".len();
    x[i..].split('"').next().unwrap().parse().expect("a number")
}

/// Checks what every failed run must leave behind and returns the reason.
fn assert_failed_cleanly(r: &Run) -> String {
    assert_eq!(r.proc.code, Some(1), "a run that cannot continue exits 1:\n{}", r.proc.dump());
    let s = r.summary();
    assert_eq!(s["complete"], false, "{s}");
    let reason = s["reason"].as_str().unwrap().to_string();
    assert!(reason.contains("DIVERGED_STEP_REJECTED") && reason.contains("below time.dt_min"), "{reason}");
    let err = r.proc.error_lines();
    assert!(
        err.iter().any(|l| l.contains("run incomplete") && l.contains("below time.dt_min")),
        "{}",
        r.proc.dump()
    );
    // the last good state: diagnostics up to it, its time in summary.json
    let d = r.diagnostics();
    let t_last = d.last("t");
    let good = &s["last_good_state"];
    // (the CSV has 13 significant digits)
    assert!(close(good["t"].as_f64().unwrap(), t_last, 1e-11, 1e-300), "{s}");
    assert_eq!(good["diagnostics_step"].as_f64().unwrap(), d.last("step"));
    assert!(close(s["t_final"].as_f64().unwrap(), t_last, 1e-11, 1e-300));
    let steps = d.col("step");
    assert!(steps.windows(2).all(|w| w[1] == w[0] + 1.0), "one row per accepted step: {steps:?}");
    assert!(t_last < s["case"]["time"]["t_end"].as_f64().unwrap());
    for c in &d.header {
        assert!(d.finite_or_not_found(c), "column {c} has a non-finite value");
    }
    reason
}

/// A solid torn apart by two drives: its map folds inside the solid, so every retry is a domain
/// error. The reason names the check (`det ∇ξ`) and where it failed; the last good state is the
/// last frame of fields.xmf.
#[test]
fn persistent_domain_error_stops_at_dt_min() {
    let r = Run::new("failure-domain", 2, &test_case("tear.yaml"), &[]);
    let reason = assert_failed_cleanly(&r);
    assert!(
        reason.contains("left the model's domain")
            && reason.contains("det ∇ξ")
            && reason.contains("at x = (")
            && reason.contains("where φ = "),
        "{reason}"
    );
    assert!(reason.contains("was cut to dt = ") && reason.contains("(step "), "{reason}");
    let s = r.summary();
    assert_eq!(s["last_good_state"]["written_to_fields"], true);
    let t_last = r.diagnostics().last("t");
    assert!(
        (last_xdmf_time(&r.out) - t_last).abs() <= 1e-9 * t_last,
        "fields.xmf must end at the last good state {t_last}"
    );
    // measured: it folds at t = 0.2168 s; the disc is sheared by 6 m/s across its width
    assert!(t_last > 0.1 && t_last < 0.29, "t_last = {t_last}");
}

/// A fold met only on the rank that does not write the summary is still the run's reason. The
/// tear is driven in the disc's upper half only, and PETSc's `simple` partitioner gives rank 1
/// the upper half of the cells; until 2026-12-25 rank 0, which met no fold, reported "Newton
/// did not converge".
#[test]
fn a_fold_on_another_rank_is_the_reason() {
    let r = Run::new(
        "failure-domain-rank-1",
        2,
        &test_case("tear.yaml"),
        &[
            "--set",
            "drives.0.region={lower: [0.2, 0.55], upper: [0.5, 0.8]}",
            "--set",
            "drives.1.region={lower: [0.5, 0.55], upper: [0.8, 0.8]}",
            "--set",
            "output.fields=false",
            "-petscpartitioner_type",
            "simple",
        ],
    );
    let reason = assert_failed_cleanly(&r);
    assert!(
        reason.contains("left the model's domain")
            && reason.contains("det ∇ξ")
            && reason.contains("where φ = "),
        "{reason}"
    );
    // the fold is in the upper half, on rank 1 (measured at (0.326, 0.763))
    let y: f64 = reason
        .split("at x = (")
        .nth(1)
        .and_then(|s| s.split([',', ')']).nth(1))
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    assert!(y > 0.5, "the fold at y = {y}: {reason}");
}

/// Newton that can never converge (one iteration allowed, unreachable tolerance): the step is
/// halved until it would go below dt_min, then the run stops at t = 0 with the reason.
#[test]
fn newton_failure_stops_at_dt_min() {
    let r = Run::new(
        "failure-newton",
        1,
        &test_case("disc.yaml"),
        &[
            "--set",
            "time.dt_min=1e-4",
            "-snes_max_it",
            "1",
            "-snes_rtol",
            "1e-14",
            "-snes_atol",
            "1e-300",
            "-snes_stol",
            "0",
        ],
    );
    let reason = assert_failed_cleanly(&r);
    assert!(reason.contains("Newton did not converge"), "{reason}");
    assert!(reason.contains("time.dt_min = 1.000e-4"), "{reason}");
    // no step was ever accepted: only the initial row
    assert_eq!(r.diagnostics().col("t"), vec![0.0]);
}

/// A panic on one rank of two (injected with `RMT_PETSC_TEST_PANIC_AT=1:3`, rank 1 at step 3)
/// ends both at once with exit 1 and one line that names the rank and the panic: unwinding on
/// that rank alone would wait for ever in a collective call (closing the parallel HDF5 file)
/// while the other waits in its next step. On one rank the panic is an error that summary.json
/// records, with exit 1.
#[test]
fn a_panic_on_one_rank_stops_every_rank() {
    let case = test_case("translate.yaml");
    let dir = scratch("panic");
    let out = dir.join("out");
    let (c, o) = (case.to_str().unwrap(), out.to_str().unwrap());
    let mpi = |ranks: u32, at: &str| {
        run_mpi_env(ranks, &[c, "--out", o, "-q"], &[("RMT_PETSC_TEST_PANIC_AT", at)], &dir)
    };
    let p = mpi(2, "1:3");
    assert!(!timed_out(&p, timeout_s()), "the ranks hung after a panic on one of them:\n{}", p.dump());
    assert_eq!(p.code, Some(1), "{}", p.dump());
    assert!(
        p.error_lines().iter().any(|l| l.starts_with(
            "error: internal error (panic) on rank 1 of 2: RMT_PETSC_TEST_PANIC_AT asked rank 1 to panic at step 3"
        )),
        "{}",
        p.dump()
    );
    std::fs::remove_dir_all(&out).unwrap();
    let p = mpi(1, "0:3");
    assert_eq!(p.code, Some(1), "{}", p.dump());
    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["complete"], false);
    let reason = s["reason"].as_str().unwrap();
    assert!(
        reason.contains("panic in Rust callback: RMT_PETSC_TEST_PANIC_AT asked rank 0 to panic at step 3"),
        "{reason}"
    );
    let d = Diagnostics::read(&out.join("diagnostics.csv"));
    assert_eq!(d.last("step"), 2.0, "rows up to the step before the panic");
}
