//! Material points through the real binary (src/points.rs): found wherever ξ(x) = X has a
//! solution in the mesh, whatever φ is there, and reported as not found (empty `<name>_x`,
//! `<name>_y`, `<name>_found` = 0) where it has none, never as a previous position.
mod common;
use common::*;

/// Points on the surface of the stretched bar (tests/cases/bar.yaml, 35 × 10 cells, 0.2 s),
/// 1e-9 m inside it (the case check wants a signed distance < 0): on the pulled end face, at
/// its top corner, and on the top and bottom faces away from the drive. Every one is found on
/// every step and its x grows strictly on every step (the bar is pulled to the right, the
/// clamp holds its left end) once the drive's pressure wave has reached it (a few ms: before,
/// the points at x = 0.7 m rest to within 3e-8 m), and the faces come closer (the bar thins). 2 ranks (the first
/// 0.05 s) report the same positions as 1. The search before issue 13 looked only in cells of
/// mean φ ≥ ½ and repeated the last position otherwise: `end_x` stood still on 77 of the 94
/// steps, the other three points on all of them.
#[test]
fn surface_points_of_a_stretched_bar_move_on_every_step() {
    // the pressure wave from the drive's support (x ≥ 0.74 m) reaches x = 0.7 m after 1.3 ms
    // (0.04 m at c_p = 31.6 m/s); until then a point there rests but for the discrete wave's
    // precursor (measured: back by 3e-8 m at t = 1.7 ms, then forward from 2.8 ms on)
    const WAVE_ARRIVED: f64 = 5e-3;
    let points =
        "points=[{name: end, at: [0.999999999, 0.2]}, {name: corner, at: [0.999999999, 0.249999999]}, \
                  {name: top, at: [0.7, 0.249999999]}, {name: bottom, at: [0.7, 0.150000001]}]";
    let mut diags = Vec::new();
    for (ranks, t_end) in [(1, "time.t_end=0.2"), (2, "time.t_end=0.05")] {
        let args = ["--set", t_end, "--set", "mesh.cells=[35, 10]", "--set", points];
        let run = Run::new(&format!("points-bar-{ranks}"), ranks, &test_case("bar.yaml"), &args);
        run.assert_success();
        let d = run.diagnostics();
        assert!(d.rows.len() > 20, "{ranks} ranks: only {} rows", d.rows.len());
        let t = d.col("t");
        for p in ["end", "corner", "top", "bottom"] {
            assert!(d.col(&format!("{p}_found")).iter().all(|f| *f == 1.0), "{ranks} ranks: {p} lost");
            let x = d.col(&format!("{p}_x"));
            for i in 1..x.len() {
                // nothing moves a point before the drive's pressure wave reaches it (the drive's
                // support ends 2ℓ = 0.16 m before its region: at x = 0.74 m; c_p = 31.6 m/s)
                if t[i - 1] < WAVE_ARRIVED {
                    assert!(x[i] >= x[i - 1] - 1e-6, "{ranks} ranks: {p}_x moved back at t = {}", t[i]);
                    continue;
                }
                assert!(
                    x[i] > x[i - 1],
                    "{ranks} ranks: {p}_x did not grow from t = {} to {}: {} then {}",
                    t[i - 1],
                    t[i],
                    x[i - 1],
                    x[i]
                );
            }
        }
        let end = d.last("end_x");
        let thickness = d.last("top_y") - d.last("bottom_y");
        eprintln!(
            "[points-bar-{ranks}] {} steps: end_x {:.6} -> {end:.6}, thickness 0.1 -> {thickness:.6}",
            d.rows.len() - 1,
            d.first("end_x")
        );
        if ranks == 1 {
            // the drive pulls the end at 0.2 m/s: 0.04 m in 0.2 s, less its start-up
            assert!(end > 1.03 && end < 1.045, "end_x {end}");
            assert!(thickness < 0.1 - 5e-4, "not thinner: {thickness}");
        }
        diags.push(d);
    }
    let (one, two) = (&diags[0], &diags[1]);
    let (t1, t2) = (one.col("t"), two.col("t"));
    let mut compared = 0;
    for i in 0..t2.len().min(t1.len()) {
        if !close(t1[i], t2[i], 1e-9, 0.0) {
            break; // round-off chose another step from here on
        }
        for c in ["end_x", "end_y", "corner_x", "corner_y", "top_x", "top_y", "bottom_x", "bottom_y"] {
            let (a, b) = (one.col(c)[i], two.col(c)[i]);
            assert!(close(a, b, 1e-9, 1e-12), "{c} at t = {}: {a} (1 rank) vs {b} (2 ranks)", t1[i]);
        }
        compared += 1;
    }
    assert!(compared >= 20, "1 and 2 ranks took the same steps only for {compared} rows");
}

/// The exact x of the material point X of the `affine` manufactured solution (src/mms,
/// scripts/mms_generate.py) at `t`, on the unit box with the amplitudes of
/// tests/cases/mms_time.yaml: ξ(x) = x − u(x) is affine, so ξ(x) = X is a 2 × 2 system.
fn affine_position(x: [f64; 2], t: f64) -> [f64; 2] {
    let (a, w) = (0.1, 2.0 * std::f64::consts::PI);
    let (s, c, s2) = ((w * t).sin(), (w * t).cos(), (2.0 * w * t).sin());
    // ξ̃ = M x̃ with x̃ = x − ½
    let m = [[1.0 - a * s, -a * (1.0 - c) / 2.0], [a * s / 2.0, 1.0 - a * s2 / 2.0]];
    let r = [x[0] - 0.5, x[1] - 0.5];
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    [0.5 + (m[1][1] * r[0] - m[0][1] * r[1]) / det, 0.5 + (m[0][0] * r[1] - m[1][0] * r[0]) / det]
}

/// A point whose material leaves the mesh is not found, and found again when it comes back.
/// The `affine` manufactured solution (tests/cases/mms_time.yaml, every field Q1-exact, φ ≥ ½
/// everywhere) stretches the box's material out through its right wall and back: the material
/// point X = (0.965, 0.5) is outside the box (x > 1) from t ≈ 0.12 s to 0.38 s. There its
/// `_x`/`_y` fields are empty and `_found` is 0 (the old search repeated x = 0.99388 of
/// t = 0.1 s); elsewhere it and the centre's point are found at the exact positions. A
/// study quantity of the lost point's column skips the empty rows (`max`) or names the row it
/// needs (`@T`).
#[test]
fn a_point_whose_material_leaves_the_box_is_not_found() {
    let args = [
        "--set",
        "bodies=[{rectangle: {lower: [-0.1, -0.1], upper: [1.1, 1.1]}}]",
        "--set",
        "points=[{name: edge, at: [0.965, 0.5]}, {name: mid, at: [0.3, 0.8]}]",
        "--set",
        "time.dt=0.025",
    ];
    let run = Run::new("points-lost", 1, &test_case("mms_time.yaml"), &args);
    run.assert_success();
    // 2 ranks lose and find it on the same rows, at the same places
    let two = Run::new("points-lost-2", 2, &test_case("mms_time.yaml"), &args);
    two.assert_success();
    assert_same_columns(&run.diagnostics(), &two.diagnostics(), &["t", "edge_found", "mid_x", "mid_y"], 1e-9);
    let (e1, e2) = (run.diagnostics().col("edge_x"), two.diagnostics().col("edge_x"));
    for (a, b) in e1.iter().zip(&e2) {
        assert!(
            (a.is_nan() && b.is_nan()) || close(*a, *b, 1e-9, 1e-12),
            "edge_x: {a} (1 rank) vs {b} (2 ranks)"
        );
    }
    let text = std::fs::read_to_string(run.out.join("diagnostics.csv")).unwrap();
    assert!(!text.to_lowercase().contains("nan"), "NaN in diagnostics.csv:\n{text}");
    let d = run.diagnostics();
    for c in ["edge_x", "edge_y", "edge_found", "mid_x", "mid_y", "mid_found"] {
        assert!(d.finite_or_not_found(c), "column {c}: a missing value where no point is lost");
    }
    let summary = run.summary();
    assert_eq!(summary["final"]["edge_found"], 1.0, "{summary}");
    let t = d.col("t");
    let (mut lost, mut found) = (0, 0);
    for (name, at) in [("edge", [0.965, 0.5]), ("mid", [0.3, 0.8])] {
        let (x, y, f) =
            (d.col(&format!("{name}_x")), d.col(&format!("{name}_y")), d.col(&format!("{name}_found")));
        for i in 0..t.len() {
            let exact = affine_position(at, t[i]);
            let inside = exact.iter().all(|v| (0.0..=1.0).contains(v));
            let margin = exact.iter().map(|v| v.min(1.0 - v).abs()).fold(f64::INFINITY, f64::min);
            let row =
                format!("{name} at t = {}: exact {exact:?}, got ({}, {}), found {}", t[i], x[i], y[i], f[i]);
            if margin < 2e-3 {
                continue; // within the solution's error of the wall: either is right
            }
            if inside {
                assert_eq!(f[i], 1.0, "{row}");
                assert!(close(x[i], exact[0], 0.0, 1e-3) && close(y[i], exact[1], 0.0, 1e-3), "{row}");
                found += 1;
            } else {
                assert_eq!(f[i], 0.0, "{row}");
                assert!(x[i].is_nan() && y[i].is_nan(), "a stale position: {row}");
                lost += 1;
            }
        }
    }
    eprintln!("[points-lost] {lost} rows not found, {found} found");
    assert!(lost >= 8, "the edge point was not found outside on only {lost} rows");
    assert!(found >= 2 * t.len() - 10 - lost, "{found} rows found");
    // a study of the same run: `max` skips the empty rows, `@0.25` needs the missing row
    let dir = run.out.parent().unwrap().join("study");
    std::fs::create_dir_all(&dir).unwrap();
    let study = run_direct(
        &[
            "study",
            "--case",
            test_case("mms_time.yaml").to_str().unwrap(),
            "--ladder",
            "dt=0.05,0.025",
            "--set",
            args[1],
            "--set",
            args[3],
            "--quantity",
            "edge_x:max",
            "--quantity",
            "edge_x@0.25",
            "--out",
            dir.to_str().unwrap(),
        ],
        &dir,
    );
    let csv = std::fs::read_to_string(dir.join("study.csv"))
        .unwrap_or_else(|e| panic!("no study.csv ({e}):\n{}", study.dump()));
    let max = d.col("edge_x").into_iter().filter(|x| !x.is_nan()).fold(f64::NEG_INFINITY, f64::max);
    eprintln!("[points-lost] study.csv:\n{csv}\nmax of the found rows {max}");
    // the run of dt = 0.025 is the one above
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv.lines().find(|l| l.starts_with("dt,1,")).expect("run 1").split(',').collect();
    let field = |name: &str| row[head.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name}"))];
    let study_max: f64 = field("edge_x_max").parse().unwrap();
    assert!(close(study_max, max, 1e-9, 0.0), "{study_max} vs {max}");
    assert_eq!(field("edge_x_at0.25"), "", "{csv}");
    assert_eq!(field("reason"), "quantity: no value of `edge_x` at t = 0.25 (row 10)", "{csv}");
}
