//! Convergence of the full coupled system to manufactured solutions (formulation §9
//! "Convergence"; issue 4), on the real binary.
//!
//! The observed orders (log₂ of the error ratio of the two finest runs) are compared with the
//! stored reference values in `tests/reference/convergence.json` within its `tolerance`; the
//! references themselves must lie within the same tolerance of the theory (Q1: 2 in L2, 1 in
//! H1; BDF2: 2), and the finest errors must match the stored ones within `error_rtol`. A first-
//! order time integrator must fail the same comparison.
mod common;
use common::*;
use serde_json::Value;

const FIELDS: [&str; 3] = ["phi", "v", "xi"];

fn reference() -> Value {
    read_json(&repo().join("tests").join("reference").join("convergence.json"))
}

/// Each run's summary.json (runs `{name}-{i}`, each asserted to succeed and complete).
fn summaries(name: &str, ranks: u32, case: &str, runs: &[Vec<String>]) -> Vec<Value> {
    runs.iter()
        .enumerate()
        .map(|(i, extra)| {
            let args: Vec<&str> = extra.iter().map(String::as_str).collect();
            let run = Run::new(&format!("{name}-{i}"), ranks, &test_case(case), &args);
            run.assert_success();
            let s = run.summary();
            assert_eq!(s["complete"], true, "{name}-{i}: {}", run.proc.dump());
            s
        })
        .collect()
}

/// The `mms` object of each run's summary.json.
fn errors(name: &str, ranks: u32, case: &str, runs: &[Vec<String>]) -> Vec<Value> {
    summaries(name, ranks, case, runs).into_iter().map(|s| s["mms"].clone()).collect()
}

/// Observed orders per field and norm: log₂(e_{k}/e_{k+1}) for each pair of consecutive runs
/// (each halves h or dt).
fn orders(errs: &[Value], fields: &[&str]) -> Vec<(String, &'static str, Vec<f64>, f64)> {
    let mut out = Vec::new();
    for f in fields {
        for n in ["l2", "h1"] {
            let e: Vec<f64> = errs
                .iter()
                .map(|m| m[f][n].as_f64().unwrap_or_else(|| panic!("no mms.{f}.{n} in {m}")))
                .collect();
            let o: Vec<f64> = e.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
            out.push((f.to_string(), n, o, *e.last().unwrap()));
        }
    }
    out
}

/// The comparison with the stored reference `study`: every observed order (finest pair) within
/// `tolerance` of the reference, and every finest error within `error_rtol` of the stored one.
/// Returns the failures (empty: the comparison passes).
fn compare(study: &str, observed: &[(String, &'static str, Vec<f64>, f64)]) -> Vec<String> {
    let r = reference();
    let tol = r["tolerance"].as_f64().unwrap();
    let rtol = r["error_rtol"].as_f64().unwrap();
    let mut fails = Vec::new();
    for (f, n, o, e) in observed {
        let want = r[study][f.as_str()][*n]["order"]
            .as_f64()
            .unwrap_or_else(|| panic!("no {study}.{f}.{n}.order in the reference"));
        let want_e = r[study][f.as_str()][*n]["error"].as_f64().unwrap();
        let got = *o.last().unwrap();
        eprintln!("[{study}] {f:4} {n}: orders {o:.3?} (reference {want}), finest error {e:.4e} (reference {want_e:.4e})");
        if (got - want).abs() > tol {
            fails.push(format!("{f} {n}: order {got:.3}, reference {want} ± {tol}"));
        }
        if ((e - want_e) / want_e).abs() > rtol {
            fails.push(format!("{f} {n}: error {e:.4e}, reference {want_e:.4e} ± {:.0} %", 100.0 * rtol));
        }
    }
    fails
}

/// The stored reference orders of `study` agree with the theory within the tolerance.
fn reference_matches_theory(study: &str, fields: &[&str], l2: f64, h1: f64) {
    let r = reference();
    let tol = r["tolerance"].as_f64().unwrap();
    for f in fields {
        for (n, theory) in [("l2", l2), ("h1", h1)] {
            let o = r[study][f][n]["order"].as_f64().unwrap();
            assert!(
                (o - theory).abs() <= tol,
                "reference {study}.{f}.{n} = {o} is not the theoretical order {theory} ± {tol}"
            );
        }
    }
}

/// The `bump` family on 8², 16², 32² cells with dt ∝ h (0.02, 0.01, 0.005): BDF2's O(dt²)
/// is then O(h²), which leaves the L2 order 2 and lies below the O(h) H1 error.
fn space_runs(extra: &[&str]) -> Vec<Vec<String>> {
    [(8, 0.02), (16, 0.01), (32, 0.005)]
        .iter()
        .map(|(n, dt)| {
            let mut a = vec![
                "--set".to_string(),
                format!("mesh.cells=[{n},{n}]"),
                "--set".to_string(),
                format!("time.dt={dt}"),
            ];
            a.extend(extra.iter().map(|s| s.to_string()));
            a
        })
        .collect()
}

/// Q1 in space: order 2 in L2 and 1 in H1 for φ, v and ξ (pointwise mixture density).
#[test]
fn space_convergence_pointwise_density() {
    let errs = errors("mms-space-pointwise", 1, "mms_space.yaml", &space_runs(&[]));
    reference_matches_theory("space_pointwise", &FIELDS, 2.0, 1.0);
    let fails = compare("space_pointwise", &orders(&errs, &FIELDS));
    assert!(
        fails.is_empty(),
        "space convergence (pointwise density) off the reference:\n{}",
        fails.join("\n")
    );
}

/// The same with ρ as a field (paper Eq. 22): ρ converges at the same orders.
#[test]
fn space_convergence_density_field() {
    let fields = ["phi", "v", "xi", "rho"];
    let errs =
        errors("mms-space-field", 1, "mms_space.yaml", &space_runs(&["--set", "solver.density=field"]));
    reference_matches_theory("space_field", &fields, 2.0, 1.0);
    let fails = compare("space_field", &orders(&errs, &fields));
    assert!(fails.is_empty(), "space convergence (density field) off the reference:\n{}", fails.join("\n"));
}

/// Base grids of the fixed-tree ladder (tests/cases/mms_tree.yaml, dt ∝ h as in [`space_runs`]).
const TREE_BASE: [u32; 3] = [8, 16, 32];

/// Q1 on a fixed non-conforming quadtree (issue 12): the `bump` family of the space study on
/// the base grids 8², 16², 32², each with the same two rectangles refined once (hanging vertices
/// on x- and y-edges, constrained to the mean of their parent edge's ends), and the mesh never
/// re-adapted. Order 2 in L2 and 1 in H1 for φ, v and ξ, as on the uniform ladder; the 16²
/// rung on 2 ranks gives the same errors. MUMPS: PETSc's own LU orders the adapted graph badly
/// (README), and it is the solver of the 2-rank run as well.
#[test]
fn space_convergence_fixed_tree() {
    let mumps = ["-pc_factor_mat_solver_type", "mumps"];
    let runs = space_runs(&mumps);
    assert_eq!(runs.len(), TREE_BASE.len());
    let sums = summaries("mms-space-tree", 1, "mms_tree.yaml", &runs);
    for ((s, run), n) in sums.iter().zip(&runs).zip(TREE_BASE) {
        assert!(run.contains(&format!("mesh.cells=[{n},{n}]")), "{run:?} is not the {n}² rung");
        // the same refinement on every rung: 18 of each 64 base cells (8² units) are split in
        // four, and 21 hanging vertices per 8 base cells of edge (12 around the inner
        // rectangle, 9 around the one on the top wall); the mesh is that of t = 0 at the end
        let k = (n / 8) as u64;
        let a = &s["adapt"];
        let hanging =
            a["hanging_vertices"].as_u64().unwrap_or_else(|| panic!("no adapt.hanging_vertices in {a}"));
        assert!(hanging > 0, "{n}²: no hanging vertices: {a}");
        assert_eq!(hanging, 21 * k, "{n}²: hanging vertices {a}");
        assert_eq!(a["levels"], 1, "{n}²: {a}");
        assert_eq!(a["cells"].as_u64(), Some(118 * k * k), "{n}²: cells {a}");
        assert_eq!(s["cells"], a["cells"], "{n}²: the final mesh is not the mesh of t = 0");
    }
    let errs: Vec<Value> = sums.iter().map(|s| s["mms"].clone()).collect();
    reference_matches_theory("space_tree", &FIELDS, 2.0, 1.0);
    let fails = compare("space_tree", &orders(&errs, &FIELDS));
    assert!(fails.is_empty(), "space convergence on a fixed tree off the reference:\n{}", fails.join("\n"));

    // the 16² rung on 2 ranks: the same mesh (hanging vertices counted once each) and errors
    // (the 32² rung on 2 ranks takes 10 to 25 s on a busy 2-core machine, the 16² one 1.5 s)
    let two = summaries("mms-space-tree-ranks-2", 2, "mms_tree.yaml", &runs[1..2]).remove(0);
    let one = &sums[1];
    assert_eq!(two["ranks"], 2);
    for key in ["cells", "hanging_vertices"] {
        assert_eq!(two["adapt"][key], one["adapt"][key], "adapt.{key} on 2 ranks");
    }
    for f in FIELDS {
        for n in ["l2", "h1", "exact_l2", "exact_h1"] {
            let (a, b) = (one["mms"][f][n].as_f64().unwrap(), two["mms"][f][n].as_f64().unwrap());
            assert!(close(a, b, 1e-9, 0.0), "{f} {n}: {a} on 1 rank, {b} on 2");
        }
    }
}

/// The `affine` family (Q1-exact in space) with fixed steps dt = 0.0125, 0.00625, 0.003125.
fn time_runs(extra: &[&str]) -> Vec<Vec<String>> {
    [0.0125, 0.00625, 0.003125]
        .iter()
        .map(|dt| {
            let mut a = vec!["--set".to_string(), format!("time.dt={dt}")];
            a.extend(extra.iter().map(|s| s.to_string()));
            a
        })
        .collect()
}

/// BDF2 in time: order 2 in both norms for every field (there is no spatial error).
#[test]
fn time_convergence_bdf2() {
    let errs = errors("mms-time-bdf2", 1, "mms_time.yaml", &time_runs(&[]));
    reference_matches_theory("time_bdf2", &FIELDS, 2.0, 2.0);
    let fails = compare("time_bdf2", &orders(&errs, &FIELDS));
    assert!(fails.is_empty(), "BDF2 time convergence off the reference:\n{}", fails.join("\n"));
}

/// Negative control: the same study with first-order BDF must fail the comparison above, and
/// show its own known order 1.
#[test]
fn first_order_time_stepping_fails_the_comparison() {
    let errs = errors("mms-time-bdf1", 1, "mms_time.yaml", &time_runs(&["-ts_bdf_order", "1"]));
    let observed = orders(&errs, &FIELDS);
    let fails = compare("time_bdf2", &observed);
    // every order is off, not only one
    let order_fails = fails.iter().filter(|f| f.contains("order")).count();
    assert_eq!(order_fails, 2 * FIELDS.len(), "BDF1 passed (part of) the BDF2 comparison: {fails:?}");
    let tol = reference()["tolerance"].as_f64().unwrap();
    for (f, n, o, _) in &observed {
        let got = *o.last().unwrap();
        assert!((got - 1.0).abs() <= tol, "BDF1 {f} {n}: order {got:.3}, expected 1 ± {tol}");
    }
}

/// The error norms are sums over the cells of all ranks: 1 and 2 ranks agree to solver tolerance.
#[test]
fn error_norms_same_on_1_and_2_ranks() {
    let extra = vec!["--set".to_string(), "solver.density=field".to_string()];
    let mut two_args = extra.clone();
    // PETSc's own LU is serial
    two_args.extend(["-pc_factor_mat_solver_type".to_string(), "mumps".to_string()]);
    let one = errors("mms-ranks-1", 1, "mms_space.yaml", &[extra]);
    let two = errors("mms-ranks-2", 2, "mms_space.yaml", &[two_args]);
    for f in ["phi", "v", "xi", "rho"] {
        for n in ["l2", "h1", "exact_l2", "exact_h1"] {
            let (a, b) = (one[0][f][n].as_f64().unwrap(), two[0][f][n].as_f64().unwrap());
            // measured: 3e-15 relative (PETSc LU on 1 rank, MUMPS on 2, snes_rtol 1e-12)
            assert!(close(a, b, 1e-9, 0.0), "{f} {n}: {a} on 1 rank, {b} on 2");
        }
    }
}
