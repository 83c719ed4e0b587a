//! The total-Lagrangian reference solver (`solver.method: lagrangian`, src/lagrangian/) through
//! the real binary: its assembled Jacobian, and the agreement of the Eulerian material points
//! with the Lagrangian ones on the stretched bar and the clamped beam, which must improve under
//! refinement.
mod common;
use common::*;

/// `||J − J_fd||_F / ||J||_F` values printed by `-snes_test_jacobian`.
fn jacobian_errors(out: &str) -> Vec<f64> {
    out.lines()
        .filter_map(|l| l.split("||J - Jfd||_F/||J||_F = ").nth(1))
        .filter_map(|r| r.split(',').next()?.trim().parse::<f64>().ok())
        .collect()
}

const LAG: &[&str] = &["--set", "solver.method=lagrangian"];

fn args<'a>(base: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
    base.iter().chain(extra).copied().collect()
}

/// `-snes_test_jacobian` on the assembled Lagrangian problem (stress with SRI, drive, clamps;
/// and gravity with full integration), at every Newton iterate of two steps, on 1 and 2 ranks.
#[test]
fn lagrangian_jacobian_matches_finite_differences() {
    for (ranks, case, extra) in [
        (1, "bar.yaml", vec![]),
        (2, "bar.yaml", vec![]),
        (2, "beam.yaml", vec!["--set", "solver.volumetric=full", "--set", "mesh.cells=[50,15]"]),
    ] {
        let name = format!("lag-jacobian-{ranks}-{case}");
        let a = args(LAG, &extra);
        let a = args(&a, &["-ts_max_steps", "2", "-snes_test_jacobian"]);
        let run = Run::new(&name, ranks, &test_case(case), &a);
        let text = format!("{}{}", run.proc.stdout, run.proc.stderr);
        let errs = jacobian_errors(&text);
        assert!(errs.len() >= 2, "expected a Jacobian test per Newton iterate:\n{}", run.proc.dump());
        let worst = errs.iter().cloned().fold(0.0, f64::max);
        // measured ≤ 4.7e-7 (bar) and 3.2e-7 (beam, full integration): the noise of PETSc's
        // forward differences; the element Jacobians pass central differences at 1e-7 in the
        // unit tests (src/model/lagrangian.rs)
        assert!(worst < 1e-6, "{name}: ||J - Jfd||/||J|| = {worst:e}");
    }
}

/// Largest distance between the Eulerian and the Lagrangian positions of the material points
/// `names` over the Eulerian run's steps (the Lagrangian series interpolated linearly in time),
/// and the largest displacement of those points (the scale of the answer).
fn gap(e: &Diagnostics, l: &Diagnostics, names: &[&str], x0: &[[f64; 2]]) -> (f64, f64) {
    let (te, tl) = (e.col("t"), l.col("t"));
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for (p, name) in names.iter().enumerate() {
        let (ex, ey) = (e.col(&format!("{name}_x")), e.col(&format!("{name}_y")));
        let (lx, ly) = (l.col(&format!("{name}_x")), l.col(&format!("{name}_y")));
        for (i, &t) in te.iter().enumerate() {
            let k = tl.partition_point(|&s| s < t).clamp(1, tl.len() - 1);
            let w = ((t - tl[k - 1]) / (tl[k] - tl[k - 1])).clamp(0.0, 1.0);
            let at = |c: &[f64]| c[k - 1] + w * (c[k] - c[k - 1]);
            worst = worst.max((ex[i] - at(&lx)).hypot(ey[i] - at(&ly)));
            scale = scale.max((ex[i] - x0[p][0]).hypot(ey[i] - x0[p][1]));
        }
    }
    (worst, scale)
}

/// Runs `case` with both methods at `cells` on 2 ranks; returns (gap, scale) of the points and
/// the Lagrangian diagnostics.
fn compare(
    tag: &str,
    case: &str,
    cells: &str,
    extra: &[&str],
    names: &[&str],
    x0: &[[f64; 2]],
) -> (f64, f64, Diagnostics) {
    let set = format!("mesh.cells={cells}");
    let base = args(&["--set", &set], extra);
    let eul = Run::new(&format!("{tag}-eulerian-{cells}"), 2, &test_case(case), &base);
    let lag = Run::new(&format!("{tag}-lagrangian-{cells}"), 2, &test_case(case), &args(&base, LAG));
    eul.assert_success();
    lag.assert_success();
    assert_eq!(lag.summary()["complete"], true);
    let (e, l) = (eul.diagnostics(), lag.diagnostics());
    // the Lagrangian run's own bookkeeping: the work of gravity and drives is in the kinetic
    // and elastic energy up to BDF2's dissipation (measured ≤ 0.4 %); mass is exact
    let (en, w) = (l.last("kinetic_energy") + l.last("elastic_energy"), l.last("external_work"));
    assert!((en - w).abs() < 0.02 * w.abs().max(1e-12), "{tag} {cells}: Lagrangian energy {en} vs work {w}");
    assert!(l.col("mass_drift").iter().all(|m| *m < 1e-12));
    let (g, s) = gap(&e, &l, names, x0);
    eprintln!(
        "[{tag} {cells}] Eulerian–Lagrangian gap {g:.3e} m, largest displacement {s:.3e} m, ratio {:.4}",
        g / s
    );
    (g, s, l)
}

/// The stretched, clamped bar of tests/cases/bar.yaml up to t = 0.2 s (λ₁ ≈ 1.04): the Eulerian
/// material points follow the Lagrangian ones, and closer on the finer mesh.
/// Measured: gap 8.30e-5 m = 0.30 % of the largest displacement (2.76e-2 m) at 30×8 cells
/// (h = 0.04), 4.32e-5 m = 0.15 % at 60×16 (h = 0.02): first order in h, as the diffuse
/// interface. Eulerian runs 49 s and 177 s, Lagrangian 5 s and 10 s (2 ranks, loaded machine).
#[test]
fn bar_eulerian_points_converge_to_lagrangian() {
    let names = ["a", "b", "top", "bottom"];
    let x0 = [[0.3, 0.2], [0.6, 0.2], [0.45, 0.225], [0.45, 0.175]];
    // A smaller box than bar.yaml's, to keep the Eulerian runs small, but with 4 coarse cells
    // between the bar and the walls it does not reach: with 1.5 cells (a box [0, 1.1] × [0.1,
    // 0.3]) the no-slip walls catch the diffuse interface and hold the Eulerian bar (measured
    // gap 40 % of the displacement at h = 0.04).
    let extra = ["--set", "time.t_end=0.2", "--set", "domain={lower: [0.0, 0.05], upper: [1.2, 0.35]}"];
    let (g1, s1, _) = compare("bar", "bar.yaml", "[30,8]", &extra, &names, &x0);
    let (g2, s2, _) = compare("bar", "bar.yaml", "[60,16]", &extra, &names, &x0);
    assert!(s1 > 0.02 && s2 > 0.02, "the bar was not stretched: {s1}, {s2}");
    assert!(g2 < 0.8 * g1, "the gap does not shrink under refinement: {g1:e} → {g2:e}");
    assert!(g2 < 0.05 * s2, "fine-mesh gap {g2:e} m above 5 % of the displacement {s2:e} m");
}

/// δ of formulation §9 (Euler–Bernoulli + Timoshenko, plane strain) for tests/cases/beam.yaml:
/// L = 1, t = 0.12, G = 2e6, κ = 2e8, ρ = 1000, g = 9.81.
fn beam_delta() -> f64 {
    let (g, k, t) = (2.0e6f64, 2.0e8f64, 0.12f64);
    let e = 9.0 * k * g / (3.0 * k + g);
    let nu = (3.0 * k - 2.0 * g) / (2.0 * (3.0 * k + g));
    let q = 1000.0 * 9.81 * t;
    q / (384.0 * e / (1.0 - nu * nu) * t.powi(3) / 12.0) + q / (8.0 * 5.0 / 6.0 * g * t)
}

/// The clamped beam of tests/cases/beam.yaml sagging under gravity, up to t = 0.03 s (the
/// mid-span at about 0.6 of its first maximum, 2δ at t ≈ 0.05 s): the Eulerian mid-span follows
/// the Lagrangian one, and closer on the finer mesh.
/// Measured: gap 1.14e-4 m = 2.9 % of the deflection (3.85e-3 m) at 40×12 cells (4.8 through the
/// thickness), 2.52e-5 m = 0.60 % at 80×24 (9.6). To the first maximum (t = 0.056) at 40×12 the
/// gap is 7.6e-4 m = 12.5 % (the coarse Eulerian beam is too stiff: first maximum 0.92 × 2δ at
/// 50×15). The fine Eulerian run takes small steps (dt ≈ 5e-5 s): about 300 s on 2 ranks on
/// the loaded development machine (the coarse one 60–250 s), the Lagrangian runs 5–10 s.
#[test]
fn beam_eulerian_points_converge_to_lagrangian() {
    let names = ["mid"];
    let x0 = [[0.5, 0.15]];
    let extra = ["--set", "time.t_end=0.03"];
    let (g1, s1, _) = compare("beam", "beam.yaml", "[40,12]", &extra, &names, &x0);
    let (g2, s2, _) = compare("beam", "beam.yaml", "[80,24]", &extra, &names, &x0);
    assert!(s1 > 3e-3 && s2 > 3e-3, "the beam did not sag: {s1}, {s2}");
    assert!(g2 < 0.5 * g1, "the gap does not shrink under refinement: {g1:e} → {g2:e}");
    assert!(g2 < 0.02 * s2, "fine-mesh gap {g2:e} m above 2 % of the deflection {s2:e} m");
}

/// The Lagrangian beam (no diffuse interface) reaches 2δ (formulation §9) within 5 % at its
/// first maximum. Measured 0.971 × 2δ at 50×15 (50×6 Lagrangian cells), 0.974 at 100×30
/// (100×12); 5–25 s.
#[test]
fn lagrangian_beam_first_maximum_is_twice_the_static_deflection() {
    let run = Run::new("lag-beam", 2, &test_case("beam.yaml"), &args(LAG, &["--set", "mesh.cells=[50,15]"]));
    run.assert_success();
    let l = run.diagnostics();
    let peak = l.col("mid_y").iter().map(|v| 0.15 - v).fold(f64::NEG_INFINITY, f64::max);
    let ratio = peak / (2.0 * beam_delta());
    eprintln!("[lagrangian beam] first maximum {peak:.4e} m = {ratio:.4} × 2δ");
    assert!((ratio - 1.0).abs() < 0.05, "first maximum / 2δ = {ratio}");
    let (en, w) = (l.last("kinetic_energy") + l.last("elastic_energy"), l.last("external_work"));
    assert!((en - w).abs() < 0.01 * w, "energy {en} vs work of gravity {w}");
}

/// The Lagrangian run gives the same diagnostics on 1 and 2 ranks to solver tolerance.
#[test]
fn lagrangian_same_on_1_and_2_ranks() {
    let a = args(LAG, &["--set", "time.t_end=0.3", "-snes_rtol", "1e-12", "-snes_atol", "1e-13"]);
    let one = Run::new("lag-1", 1, &test_case("bar.yaml"), &a);
    let two = Run::new("lag-2", 2, &test_case("bar.yaml"), &a);
    one.assert_success();
    two.assert_success();
    let (p, q) = (one.diagnostics(), two.diagnostics());
    for col in [
        "t",
        "a_x",
        "b_x",
        "top_y",
        "bottom_y",
        "J_min",
        "J_max",
        "kinetic_energy",
        "elastic_energy",
        "external_work",
    ] {
        let (x, y) = (p.col(col), q.col(col));
        assert_eq!(x.len(), y.len(), "{col}: step counts differ");
        for (i, (a, b)) in x.iter().zip(&y).enumerate() {
            assert!(close(*a, *b, 1e-7, 1e-10), "{col} at row {i}: {a} (1 rank) vs {b} (2 ranks)");
        }
    }
}

/// Bad or unsupported input is a clear error (exit 2, one `error:` line naming the key), and
/// the Lagrangian run's default output directory differs from the Eulerian one.
#[test]
fn unsupported_scenes_are_rejected_and_output_dirs_differ() {
    let dir = scratch("lag-errors");
    let ball = repo().join("cases").join("ball_bounce.yaml");
    let p = run_direct(
        &[
            ball.to_str().unwrap(),
            "--set",
            "solver.method=lagrangian",
            "--out",
            dir.join("out").to_str().unwrap(),
        ],
        &dir,
    );
    assert_eq!(p.code, Some(2), "{}", p.dump());
    let e = p.error_lines().join("\n");
    assert!(e.contains("solver.method") && e.contains("contact") && e.contains("ball"), "{e}");
    assert!(!dir.join("out").join("summary.json").exists());
    let bad =
        run_direct(&[test_case("beam.yaml").to_str().unwrap(), "--set", "solver.method=lagrange"], &dir);
    assert_eq!(bad.code, Some(2));
    assert!(bad.error_lines().join("\n").contains("allowed: eulerian, lagrangian"), "{}", bad.dump());
    let check = |extra: &[&str]| {
        let mut a = vec!["check".to_string(), test_case("beam.yaml").to_str().unwrap().to_string()];
        a.extend(extra.iter().map(|s| s.to_string()));
        let a: Vec<&str> = a.iter().map(|s| s.as_str()).collect();
        run_direct(&a, &dir).stdout
    };
    assert!(check(LAG).contains("dir: out/beam-lagrangian"));
    assert!(check(&[]).contains("dir: out/beam\n"));
}

/// A free disc (O-grid mesh, no clamps) pulled by two drives: runs, and the drives stretch it.
#[test]
fn lagrangian_disc_is_stretched_by_its_drives() {
    let run = Run::new("lag-disc", 2, &test_case("disc.yaml"), &args(LAG, &["--set", "time.t_end=0.05"]));
    run.assert_success();
    let d = run.diagnostics();
    let width: Vec<f64> = d.col("right_x").iter().zip(d.col("left_x")).map(|(r, l)| r - l).collect();
    assert!(
        width[width.len() - 1] > width[0] * 1.005,
        "not stretched: {:?}",
        (width[0], width[width.len() - 1])
    );
    assert!(run.summary()["body"]["shape"] == "disc");
}

/// Both methods run through the one harness, so a PETSc option no solver object reads (a typo)
/// and an option value PETSc refuses are bad input for the Lagrangian method as for the
/// Eulerian one: exit 2, one `error:` line naming the option and that it came from the command
/// line (not a case-file entry with a similar value), nothing written. (Before the
/// harness was shared, the Lagrangian run ignored the typo and exited 1 on the bad value.)
#[test]
fn lagrangian_refuses_bad_petsc_options_like_eulerian() {
    let case = test_case("beam.yaml");
    let case = case.to_str().unwrap();
    for method in ["eulerian", "lagrangian"] {
        let set = format!("solver.method={method}");
        for (extra, wants) in [
            (&["-snes_rtoll", "1e-3"][..], &["-snes_rtoll 1e-3", "no solver object"][..]),
            (
                &["-snes_type", "newtonlx"][..],
                &["-snes_type newtonlx on the command line", "PETSc refused it"][..],
            ),
            // "integer value" contains the case's `pc_type: lu`, which must not be blamed
            (&["-snes_max_it", "abc"][..], &["-snes_max_it abc on the command line", "PETSc refused it"][..]),
        ] {
            let dir = scratch(&format!("bad-petsc-{method}-{}", extra[0].trim_start_matches('-')));
            let mut a = vec![case, "--set", &set, "--out", "o"];
            a.extend_from_slice(extra);
            let p = run_direct(&a, &dir);
            assert_eq!(p.code, Some(2), "{method} {extra:?}: {}", p.dump());
            let lines = p.error_lines();
            assert_eq!(lines.len(), 1, "{method} {extra:?}: one error line: {}", p.dump());
            for w in wants {
                assert!(lines[0].contains(w), "{method} {extra:?}: error line lacks `{w}`: {}", lines[0]);
            }
            assert!(
                !lines[0].contains("in the case file"),
                "{method} {extra:?}: blames the case file: {}",
                lines[0]
            );
            assert!(!dir.join("o").exists(), "{method} {extra:?}: bad input created the output dir");
        }
    }
}
