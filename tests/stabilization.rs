//! SUPG on the φ and ξ transport equations (formulation §6, `src/model/stabilization.rs`) through the
//! real binary: the assembled Jacobian with SUPG equals PETSc's finite differences (both
//! problems, 1 and 2 ranks), and a sharp interface carried a long way stays within
//! [−0.05, 1.05] with SUPG where plain Galerkin leaves it (the negative control).
mod common;
use common::*;

/// `||J − J_fd||_F / ||J||_F` values printed by `-snes_test_jacobian`.
fn jacobian_errors(out: &str) -> Vec<f64> {
    out.lines()
        .filter_map(|l| l.split("||J - Jfd||_F/||J||_F = ").nth(1))
        .filter_map(|r| r.split(',').next()?.trim().parse::<f64>().ok())
        .collect()
}

fn worst_jacobian_error(name: &str, ranks: u32, case: &str, extra: &[&str]) -> f64 {
    let mut args = vec!["-ts_max_steps", "2", "-snes_test_jacobian"];
    args.extend_from_slice(extra);
    let run = Run::new(name, ranks, &test_case(case), &args);
    let text = format!("{}{}", run.proc.stdout, run.proc.stderr);
    let errs = jacobian_errors(&text);
    assert!(errs.len() >= 2, "{name}: expected a Jacobian test per Newton iterate:\n{}", run.proc.dump());
    let s = run.summary();
    let effects = s["active_effects"].as_array().expect("active_effects");
    assert!(
        effects.iter().any(|e| e.as_str().unwrap().starts_with("SUPG on phase transport")),
        "{name}: {effects:?}"
    );
    assert!(
        effects.iter().any(|e| e.as_str().unwrap().starts_with("SUPG on reference-map transport")),
        "{name}: {effects:?}"
    );
    let worst = errs.iter().cloned().fold(0.0, f64::max);
    eprintln!("[{name}] ||J - Jfd||/||J|| <= {worst:e} over {} Newton iterates", errs.len());
    worst
}

/// The assembled Jacobian with SUPG (and Allen–Cahn relaxation, whose reaction enters the strong
/// residual and whose diffusion enters τ) agrees with PETSc's finite differences: the transport
/// problem (v a projected field) and the solid problem with every mechanics effect (v an
/// unknown), on 1 and 2 ranks.
#[test]
fn assembled_jacobian_with_supg_matches_finite_differences() {
    for ranks in [1, 2] {
        // the transport problem is linear in U: forward differences are exact up to rounding
        // (measured 1.6e-9)
        let e = worst_jacobian_error(
            &format!("supg-jacobian-transport-{ranks}"),
            ranks,
            "supg_jacobian.yaml",
            &[],
        );
        assert!(e < 1e-7, "transport with SUPG on {ranks} ranks: ||J - Jfd||/||J|| = {e:e}");
        // measured 1.33e-7, as without SUPG: the noise of forward differences on the nonlinear
        // solid (tests/solid.rs)
        let e = worst_jacobian_error(
            &format!("supg-jacobian-solid-{ranks}"),
            ranks,
            "jacobian.yaml",
            &["--set", "stabilization=supg"],
        );
        assert!(e < 1e-6, "solid with SUPG on {ranks} ranks: ||J - Jfd||/||J|| = {e:e}");
    }
}

/// φ at every vertex and output time of fields.h5, and the vertices.
fn read_phi(run: &Run) -> (Vec<[f64; 2]>, Vec<Vec<f64>>) {
    let f = hdf5::File::open(run.out.join("fields.h5")).expect("fields.h5");
    let xy: Vec<f64> = f.dataset("geometry/vertices").unwrap().read_raw().unwrap();
    let x: Vec<[f64; 2]> = xy.chunks(2).map(|c| [c[0], c[1]]).collect();
    let d = f.dataset("vertex_fields/fields_phi").unwrap();
    let (nt, nv) = (d.shape()[0], d.shape()[1]);
    assert_eq!(nv, x.len());
    let phi: Vec<f64> = d.read_raw().unwrap();
    (x, (0..nt).map(|k| phi[k * nv..(k + 1) * nv].to_vec()).collect())
}

/// What one run of supg_rotate.yaml measured.
struct Ranges {
    /// φ range over every step (diagnostics.csv: all of Ω)
    global: (f64, f64),
    /// φ range over the output times within 0.35 of the centre of rotation: the disc's path
    /// (radius 0.2 ± 0.1) and its wake, 5 cells clear of ∂Ω
    path: (f64, f64),
    /// |∫φ(t_end) − ∫φ(0)| / ∫φ(0)
    volume_drift: f64,
}

fn rotate(stabilization: &str) -> Ranges {
    let name = format!("supg-rotate-{stabilization}");
    let run = Run::new(
        &name,
        1,
        &test_case("supg_rotate.yaml"),
        &["--set", &format!("stabilization={stabilization}")],
    );
    run.assert_success();
    let d = run.diagnostics();
    let lo = d.col("phi_min").into_iter().fold(f64::INFINITY, f64::min);
    let hi = d.col("phi_max").into_iter().fold(f64::NEG_INFINITY, f64::max);
    let (v0, v1) = (d.first("phase_volume"), d.last("phase_volume"));
    let (x, phi) = read_phi(&run);
    assert_eq!(phi.len(), 5, "outputs at 0, 0.25, 0.5, 0.75, 1");
    let mut path = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &phi {
        for (xv, &pv) in x.iter().zip(p) {
            if (xv[0] - 0.5).hypot(xv[1] - 0.5) <= 0.35 {
                path = (path.0.min(pv), path.1.max(pv));
            }
        }
    }
    let r = Ranges { global: (lo, hi), path, volume_drift: ((v1 - v0) / v0).abs() };
    eprintln!(
        "[{name}] {:.1} s: phi over Omega in [{:.4}, {:.4}], on the path in [{:.4}, {:.4}], phase volume drift {:.3e}",
        run.proc.wall_s, r.global.0, r.global.1, r.path.0, r.path.1, r.volume_drift
    );
    r
}

/// A sharp disc (w = 1 cell) carried once around (40 cells). Plain Galerkin rings: measured φ
/// in [−0.0625, 1.0661] on the disc's path at the output times, and in [−0.343, 1.071] over Ω
/// and all steps (the minimum near the corners, where the rotation flows in through ∂Ω and the
/// boundary values, which have no boundary condition, drift). With SUPG φ stays in
/// [−0.0228, 1.0169] on the path and in [−0.0233, 1.0278] over Ω at every step. Phase-volume
/// drift by t_end: 1.15e-3 with SUPG, 1.59e-2 without. ~20 s per run.
#[test]
fn supg_keeps_a_sharp_rotating_disc_within_bounds() {
    let (lo, hi) = (-0.05, 1.05);
    let g = rotate("none");
    assert!(g.path.0 < lo || g.path.1 > hi, "Galerkin stayed within [{lo}, {hi}] on the path: {:?}", g.path);
    assert!(g.global.0 < lo || g.global.1 > hi, "Galerkin stayed within [{lo}, {hi}]: {:?}", g.global);
    let s = rotate("supg");
    assert!(s.path.0 >= lo && s.path.1 <= hi, "SUPG left [{lo}, {hi}] on the path: {:?}", s.path);
    assert!(s.global.0 >= lo && s.global.1 <= hi, "SUPG left [{lo}, {hi}] at some step: {:?}", s.global);
    assert!(s.volume_drift < 1e-2, "SUPG phase volume drift {:e}", s.volume_drift);
}
