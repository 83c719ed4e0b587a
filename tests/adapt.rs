//! The adaptive mesh (`mesh.adapt`, hanging vertices through the plex tree), through the real
//! binary on 1 and 2 ranks: exact reproduction of a linear field through the hanging-vertex
//! constraints and through every transfer, the mesh following a translated and a rotated disc
//! (the interface never in a coarse cell), BDF2's order across adaptations at fixed times, the
//! output (a file per mesh), the assembled Jacobian against finite differences, 1 vs 2 ranks,
//! and refused settings. Runs take 1–10 s each in a release build.
mod common;

use common::*;
use std::sync::OnceLock;

/// tests/cases/adapt_translate.yaml: base cells.
const AT_BASE_CELLS: usize = 12 * 12;

fn adapt_translate(ranks: u32) -> &'static Run {
    static R1: OnceLock<Run> = OnceLock::new();
    static R2: OnceLock<Run> = OnceLock::new();
    let cell = if ranks == 1 { &R1 } else { &R2 };
    cell.get_or_init(|| {
        Run::new(&format!("adapt-translate-n{ranks}"), ranks, &test_case("adapt_translate.yaml"), &[])
    })
    .assert_success()
}

/// tests/cases/jacobian.yaml (every mechanics effect) on a 5 × 5 base adapted 2 levels around
/// the disc: 388 cells, 8 hanging vertices (the uniform 20 × 20 mesh of the same finest cell has
/// 400). `eps` 0.1 keeps the corners coarse. Small: `-snes_test_jacobian` costs one residual per
/// dof per Newton iterate.
const ADAPT_JACOBIAN: [&str; 4] =
    ["--set", "mesh.cells=[5, 5]", "--set", "mesh.adapt={levels: 2, buffer: 2, eps: 0.1}"];

/// The adapted mesh has hanging vertices, more cells than the base and fewer than the uniform
/// mesh of the same finest cell, and is described in summary.json.
#[test]
fn adapted_mesh_has_hanging_vertices() {
    for ranks in [1, 2] {
        let s = adapt_translate(ranks).summary();
        let a = &s["adapt"];
        let cells = a["cells"].as_u64().expect("adapt.cells") as usize;
        assert!(cells > AT_BASE_CELLS && cells < AT_BASE_CELLS * 16, "{ranks} ranks: {cells} cells");
        assert_eq!(s["cells"].as_u64(), Some(cells as u64), "summary cells vs adapt.cells");
        assert!(a["hanging_vertices"].as_u64().unwrap_or(0) > 0, "no hanging vertices: {a}");
        assert_eq!(a["levels"].as_u64(), Some(2));
        let balance = a["max_over_avg_cells"].as_f64().expect("max_over_avg_cells");
        assert!((1.0..1.1).contains(&balance), "{ranks} ranks: max/avg cells {balance}");
        for key in ["build_s", "distribute_s"] {
            assert!(a[key].as_f64().is_some_and(|t| t >= 0.0), "{key}: {a}");
        }
    }
    // the same mesh on 1 and 2 ranks
    let (one, two) = (adapt_translate(1).summary(), adapt_translate(2).summary());
    assert_eq!(one["adapt"]["cells"], two["adapt"]["cells"]);
    assert_eq!(one["adapt"]["hanging_vertices"], two["adapt"]["hanging_vertices"]);
}

/// Q1 + BDF2 reproduce ξ = x − c t exactly, so through the hanging vertices too: the
/// constraints reproduce linear fields exactly (measured 1e-15 on 1 rank, 2e-14 on 2).
#[test]
fn adapted_translation_reproduces_the_linear_map_exactly() {
    for ranks in [1, 2] {
        let d = adapt_translate(ranks).diagnostics();
        assert!(d.rows.len() > 5, "too few steps");
        for (i, e) in d.col("xi_error_max").iter().enumerate() {
            assert!(*e < 1e-9, "{ranks} ranks, row {i}: xi_error_max = {e:e}");
        }
    }
}

/// tests/cases/adapt_translate.yaml: the uniform velocity.
const AT_C: [f64; 2] = [0.3, 0.1];

/// The same with the disc at the inflow wall (x = 0), so the refined band meets the wall and
/// hanging vertices next to it have an anchor with Dirichlet values (which must be in the local
/// vector before the global-to-local scatter applies the constraints): still exact.
#[test]
fn adapted_band_at_the_inflow_wall_stays_exact() {
    let run = Run::new(
        "adapt-translate-wall",
        1,
        &test_case("adapt_translate.yaml"),
        &["--set", "bodies=[{disc: {center: [0.12, 0.45], radius: 0.1}}]", "--set", "output.fields=false"],
    );
    run.assert_success();
    assert!(run.summary()["adapt"]["hanging_vertices"].as_u64().unwrap_or(0) > 0);
    for (i, e) in run.diagnostics().col("xi_error_max").iter().enumerate() {
        assert!(*e < 1e-9, "row {i}: xi_error_max = {e:e}");
    }
}

/// Every field file (one per mesh: the run adapts twice) holds every vertex of its mesh's leaves,
/// hanging ones included, with the constrained values C u: ξ = x − c t at every vertex and output
/// time; and the refinement level as a cell field (0 to 2). fields.xmf lists every frame on its
/// own mesh's file.
#[test]
fn adapted_output_has_exact_hanging_values_and_the_level_field() {
    let run = adapt_translate(2);
    let s = run.summary();
    let files: Vec<String> = s["field_files"]
        .as_array()
        .expect("field_files")
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    assert!(files.len() >= 2, "expected a file per mesh: {files:?}");
    assert_eq!(files[0], "fields.h5");
    let mut all_times = Vec::new();
    let mut cell_counts = Vec::new();
    for name in &files {
        let path = run.out.join(name);
        let f = hdf5::File::open(&path).unwrap_or_else(|e| panic!("open {}: {e}", path.display()));
        let x: Vec<f64> = f.dataset("geometry/vertices").unwrap().read_raw().unwrap();
        let times: Vec<f64> = f.dataset("time").unwrap().read_raw().unwrap();
        let xi: Vec<f64> = f.dataset("vertex_fields/fields_xi").unwrap().read_raw().unwrap();
        let nv = x.len() / 2;
        assert_eq!(xi.len(), times.len() * nv * 2, "{name}");
        for (k, t) in times.iter().enumerate() {
            for v in 0..nv {
                for d in 0..2 {
                    let e = (xi[(k * nv + v) * 2 + d] - (x[2 * v + d] - AT_C[d] * t)).abs();
                    assert!(
                        e < 1e-9,
                        "{name}, t = {t}, vertex {v} at {:?}: ξ error {e:e}",
                        &x[2 * v..2 * v + 2]
                    );
                }
            }
        }
        let cells: Vec<i32> = f.dataset("viz/topology/cells").unwrap().read_raw().unwrap();
        let nc = cells.len() / 4;
        let level: Vec<f64> = f.dataset("cell_fields/cellfields_level").unwrap().read_raw().unwrap();
        assert_eq!(level.len(), times.len() * nc, "{name}");
        assert!(level.iter().all(|l| [0.0, 1.0, 2.0].contains(l)), "{name}: levels outside 0..=2");
        assert!(level.contains(&0.0) && level.contains(&2.0), "{name}: expected base and finest cells");
        all_times.extend(times);
        cell_counts.push(nc);
    }
    let output_times: Vec<f64> =
        s["output_times"].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect();
    assert_eq!(all_times, output_times, "the files' frames are the run's output times");
    let xmf = std::fs::read_to_string(run.out.join("fields.xmf")).expect("fields.xmf");
    assert!(xmf.contains("level"), "no level field in fields.xmf");
    assert_eq!(xmf.matches("<Time Value=").count(), output_times.len(), "one grid per frame");
    for (m, (name, nc)) in files.iter().zip(&cell_counts).enumerate() {
        assert!(
            xmf.contains(&format!(r#"Name="cells{m}" ItemType="Uniform" Format="HDF" NumberType="Int" Precision="4" Dimensions="{nc} 4">{name}:/viz/topology/cells"#)),
            "fields.xmf does not describe {name}'s {nc} cells"
        );
    }
}

/// The mesh follows a translated disc: it re-adapts when the interface nears its band's edge,
/// the interface is never in a cell coarser than the finest (`coarse_interface_cells` = 0 on
/// every step), every transfer keeps ξ = x − c t exact, and summary.json lists the adaptations
/// with their timings and the phase volume before and after each transfer.
#[test]
fn adapted_mesh_follows_a_translated_disc() {
    for ranks in [1, 2] {
        let run = adapt_translate(ranks);
        let d = run.diagnostics();
        let s = run.summary();
        let a = &s["adaptations"];
        let n = a["count"].as_u64().expect("adaptations.count") as usize;
        assert!(n >= 2, "{ranks} ranks: the disc moves 3.5 finest cells per band: {n} adaptations");
        assert_eq!(d.col("adaptations").last().copied(), Some(n as f64));
        for (i, c) in d.col("coarse_interface_cells").iter().enumerate() {
            assert_eq!(*c, 0.0, "{ranks} ranks, row {i}: the interface in {c} coarse cells");
        }
        let list = a["list"].as_array().expect("adaptations.list");
        let mut change = 0.0;
        for r in list {
            assert_eq!(r["reason"], "band edge", "{r}");
            let (before, after) = (r["mass_before"].as_f64().unwrap(), r["mass_after"].as_f64().unwrap());
            // injection where cells coarsen moves φ's volume by ~1e-5 of it here
            assert!(((after - before) / before).abs() < 1e-4, "phase volume {before} -> {after}");
            change += after - before;
            let total = r["total_s"].as_f64().unwrap();
            let parts: f64 = ["mark_s", "build_s", "distribute_s", "transfer_s"]
                .iter()
                .map(|k| r[k].as_f64().unwrap())
                .sum();
            assert!(parts <= total * 1.01 + 1e-6, "timings {r}");
            let balance = r["max_over_avg_cells"].as_f64().unwrap();
            assert!(balance <= 1.05, "{ranks} ranks: max/avg cells {balance} after an adaptation");
        }
        assert!((a["mass_change"].as_f64().unwrap() - change).abs() < 1e-15);
        // the cells column follows the adaptations
        let last = list.last().unwrap();
        assert_eq!(d.col("cells").last().copied(), last["cells"].as_f64());
        assert_eq!(a["final_cells"], last["cells"]);
    }
    let (one, two) = (adapt_translate(1), adapt_translate(2));
    let (s1, s2) = (one.summary(), two.summary());
    let at = |s: &serde_json::Value| -> Vec<(u64, u64)> {
        s["adaptations"]["list"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| (r["step"].as_u64().unwrap(), r["cells"].as_u64().unwrap()))
            .collect()
    };
    assert_eq!(at(&s1), at(&s2), "adaptations differ between 1 and 2 ranks");
    assert_same_columns(
        &one.diagnostics(),
        &two.diagnostics(),
        &["t", "phase_volume", "phi_min", "phi_max", "cells", "dofs", "adaptations"],
        1e-10,
    );
}

/// tests/cases/rotate.yaml on a 12 × 12 base with 2 levels (finest cell 1/48), a quarter turn:
/// the disc moves ~0.22 (10 finest cells) and the mesh follows it.
#[test]
fn adapted_mesh_follows_a_rotated_disc() {
    let run = Run::new(
        "adapt-rotate",
        2,
        &test_case("rotate.yaml"),
        &[
            "--set",
            "mesh.cells=[12, 12]",
            "--set",
            "mesh.adapt={levels: 2, buffer: 3}",
            "--set",
            "time.t_end=0.25",
            "--set",
            "output.fields=false",
        ],
    );
    run.assert_success();
    let d = run.diagnostics();
    let n = run.summary()["adaptations"]["count"].as_u64().unwrap();
    assert!(n >= 2, "{n} adaptations for a quarter turn");
    for (i, c) in d.col("coarse_interface_cells").iter().enumerate() {
        assert_eq!(*c, 0.0, "row {i}: the interface in {c} coarse cells");
    }
    let (v0, v1) = (d.col("phase_volume")[0], *d.col("phase_volume").last().unwrap());
    assert!(((v1 - v0) / v0).abs() < 2e-3, "phase volume {v0} -> {v1}");
}

/// ξ of a rigid rotation is linear in x, so Q1 and every transfer hold it exactly and its error
/// is BDF2's alone. An adaptation transfers BDF2's history (the states of the two steps before)
/// with the state, and the new stepper goes on at second order without a restart: with three
/// adaptations the error is the fixed mesh's to 1e-11 (measured 1.2825e-3, 3.3075e-4, 8.3844e-5
/// at dt = 0.01, 0.005, 0.0025: order 1.96, 1.98). Before the history was carried, each
/// adaptation restarted BDF2 with a BDF1 step, and the error constant was 1.67× the fixed mesh's.
#[test]
fn adaptations_at_fixed_times_keep_bdf2_second_order() {
    let err = |name: &str, dt: f64, adapt: &str| {
        let run = Run::new(
            name,
            1,
            &test_case("rotate.yaml"),
            &[
                "--set",
                "mesh.cells=[12, 12]",
                "--set",
                adapt,
                "--set",
                "time.t_end=0.2",
                "--set",
                &format!("time.dt={dt}"),
                "--set",
                "time.adaptive=false",
                "--set",
                "output.fields=false",
            ],
        );
        run.assert_success();
        let a = &run.summary()["adaptations"];
        let n = a["count"].as_u64().unwrap();
        if n == 0 {
            // sums over no adaptations are 0, not the -0.0 of an empty float sum
            for k in ["total_s", "mass_change"] {
                let v = a[k].as_f64().unwrap();
                assert!(v == 0.0 && v.is_sign_positive(), "{name}: adaptations.{k} = {v:?} without one");
            }
        }
        (*run.diagnostics().col("xi_error_max").last().unwrap(), n)
    };
    let scheduled = "mesh.adapt={levels: 1, buffer: 3, follow: false, interval: 0.05}";
    let fixed = "mesh.adapt={levels: 1, buffer: 3, follow: false}";
    let mut errs = Vec::new();
    for (k, dt) in [0.01, 0.005, 0.0025].iter().enumerate() {
        let (e, n) = err(&format!("adapt-order-{k}"), *dt, scheduled);
        assert_eq!(n, 3, "dt {dt}: adaptations at 0.05, 0.1, 0.15");
        let (e_fixed, n_fixed) = err(&format!("adapt-order-fixed-{k}"), *dt, fixed);
        assert_eq!(n_fixed, 0);
        assert!(close(e, e_fixed, 1e-8, 0.0), "dt {dt}: {e:e} with adaptations, {e_fixed:e} without");
        errs.push(e);
    }
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(order > 1.9, "order {order:.2} across adaptations (errors {errs:?})");
    }
}

/// The Jacobian assembled through the COO pattern (Cᵀ K C at hanging vertices) agrees with
/// finite differences of the residual (assembled through Cᵀ) with every effect on, on 1 and 2
/// ranks, over one time step. Measured 4.7e-7 (2 ranks); forward-difference noise grows as the
/// cells shrink and matches the uniform mesh of the same finest cell (6.0e-7 adapted against
/// 6.2e-7 uniform at 1/24); the bound is tests/solid.rs's.
#[test]
fn adapted_jacobian_matches_finite_differences() {
    for ranks in [1, 2] {
        let mut args = ADAPT_JACOBIAN.to_vec();
        args.extend(["-ts_max_steps", "1", "-snes_test_jacobian"]);
        let run = Run::new(&format!("adapt-jacobian-n{ranks}"), ranks, &test_case("jacobian.yaml"), &args);
        let text = format!("{}{}", run.proc.stdout, run.proc.stderr);
        let errs = jacobian_errors(&text);
        assert!(errs.len() >= 2, "expected a Jacobian test per Newton iterate:\n{}", run.proc.dump());
        let worst = errs.iter().cloned().fold(0.0, f64::max);
        assert!(worst < 1e-6, "{ranks} ranks: ||J - Jfd||/||J|| = {worst:e}");
        let hanging = run.summary()["adapt"]["hanging_vertices"].as_u64().unwrap_or(0);
        assert!(hanging > 0, "the Jacobian case has no hanging vertices");
    }
}

/// An adapted solid case gives the same diagnostics on 1 and 2 ranks to solver tolerance.
#[test]
fn adapted_mechanics_same_on_1_and_2_ranks() {
    let mut args = ADAPT_JACOBIAN.to_vec();
    args.extend(["--set", "time.t_end=0.2"]);
    args.extend(MECH_TIGHT);
    let a = mechanics_same_on_1_and_2("adapt-mech", &test_case("jacobian.yaml"), &args, 1e-8);
    assert!(a.rows.len() >= 4, "too few steps");
}

/// Bad `mesh.adapt` values exit with 2 before any output, with one error line naming the key.
#[test]
fn bad_adapt_settings_exit_2_naming_the_key() {
    let case = test_case("adapt_translate.yaml");
    for (set, key) in [
        ("mesh.adapt.levels=0", "mesh.adapt.levels: 0 is not allowed; must be in 1..=8"),
        ("mesh.adapt.levels=9", "mesh.adapt.levels: 9 is not allowed; must be in 1..=8"),
        ("mesh.adapt.buffer=1", "mesh.adapt.buffer: 1 is not allowed; the band must be at least as wide"),
        ("mesh.adapt.eps=0.7", "mesh.adapt.eps: 0.7 is not allowed; must be in (0, 0.5)"),
        ("mesh.adapt.levels=7", "mesh.adapt.max_cells: the mesh may have up to 2359296 cells"),
        ("mesh.refine=1", "mesh.adapt: is not allowed together with mesh.refine = 1"),
    ] {
        let dir = scratch(&format!("adapt-bad-{}", set.replace(['.', '='], "-")));
        let p = run_direct(&[case.to_str().unwrap(), "--out", "o", "--set", set], &dir);
        assert_eq!(p.code, Some(2), "{set}: {}", p.dump());
        let lines = p.error_lines();
        assert_eq!(lines.len(), 1, "{set}: {}", p.dump());
        assert!(lines[0].contains(key), "{set}: `{}` does not contain `{key}`", lines[0]);
        assert!(!dir.join("o").exists(), "{set}: bad input created the output directory");
    }
}

/// The step adaptor's RMS error norm weighs each dof by the area it stands for on an adapted
/// mesh (formulation §5, "The step adaptor's error norm"), so that an error at the interface
/// sets the same step as on the uniform mesh of the same finest cell. A disc translated through
/// a fixed refined rectangle of a 2 × 1 box (cases/translate_disc.yaml's scene): the accepted
/// steps agree with the uniform 80 × 40 run's within 3 %. Unweighted, the adapted mesh's fewer
/// background dofs (1415 cells against 3200) raised the mean error and cut every step by 14 %.
#[test]
fn adapted_error_norm_steps_as_the_uniform_mesh() {
    let case = repo().join("cases/translate_disc.yaml");
    let wide = ["--set", "domain.upper=[2.0, 1.0]"];
    let uniform =
        Run::new("norm-uniform", 2, &case, &[&wide[..], &["--set", "mesh.cells=[80, 40]"]].concat());
    let tree = [
        "--set",
        "mesh.cells=[20, 10]",
        "--set",
        "mesh.adapt={levels: 2, interface: false, regions: [{lower: [0.0, 0.1], upper: [0.9, 0.95], level: 2}]}",
    ];
    let adapted = Run::new("norm-adapted", 2, &case, &[&wide[..], &tree[..]].concat());
    let (u, a) = (uniform.assert_success().diagnostics(), adapted.assert_success().diagnostics());
    assert!(adapted.summary()["cells"].as_u64().unwrap() < 1500, "{}", adapted.summary());
    // the steps the error controls: after the start-up ramp (3 steps), before t_end clips one
    let mean = |d: &Diagnostics| {
        let dt = d.col("dt");
        assert!(dt.len() > 15, "{} steps", dt.len());
        dt[4..15].iter().sum::<f64>() / 11.0
    };
    let (mu, ma) = (mean(&u), mean(&a));
    assert!((ma / mu - 1.0).abs() < 0.03, "mean step: adapted {ma:.5} s, uniform {mu:.5} s");
    // the same transport: the disc's phase volume at the end
    assert!(close(a.last("phase_volume"), u.last("phase_volume"), 1e-4, 0.0));
}
