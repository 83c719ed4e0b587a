//! Solid mechanics through the real binary (formulation §5, §9).
mod common;
use common::*;

/// The assembled Jacobian of every term at once (incl. the density-field variant and the exact
/// wall values) agrees with PETSc's finite differences at every Newton iterate of two time
/// steps, on 1 and 2 ranks.
#[test]
fn assembled_jacobian_matches_finite_differences() {
    for (ranks, set) in [
        (1, "solver.density=pointwise"),
        (2, "solver.density=pointwise"),
        (1, "solver.density=field"),
        (1, "solver.wall_values=exact"),
    ] {
        let name = format!("jacobian-{ranks}-{}", set.rsplit('=').next().unwrap());
        let run = Run::new(
            &name,
            ranks,
            &test_case("jacobian.yaml"),
            &["--set", set, "-ts_max_steps", "2", "-snes_test_jacobian"],
        );
        let text = format!("{}{}", run.proc.stdout, run.proc.stderr);
        let errs = jacobian_errors(&text);
        assert!(errs.len() >= 4, "expected a Jacobian test per Newton iterate:\n{}", run.proc.dump());
        let worst = errs.iter().cloned().fold(0.0, f64::max);
        // measured 1.3e-7: the noise of forward differences (the element Jacobians agree with
        // central differences to 1e-9 in the unit tests; the linear transport case gives 7e-10)
        assert!(worst < 1e-6, "{name}: ||J - Jfd||/||J|| = {worst:e}");
    }
}

/// Euler–Bernoulli deflection of a clamped–clamped beam under self-weight with Timoshenko's shear
/// correction (formulation §9), plane strain.
fn clamped_beam_deflection(shear: f64, bulk: f64, density: f64, g: f64, length: f64, thickness: f64) -> f64 {
    let e = 9.0 * bulk * shear / (3.0 * bulk + shear);
    let nu = (3.0 * bulk - 2.0 * shear) / (2.0 * (3.0 * bulk + shear));
    let e_plane = e / (1.0 - nu * nu);
    let q = density * g * thickness;
    let inertia = thickness.powi(3) / 12.0;
    q * length.powi(4) / (384.0 * e_plane * inertia)
        + q * length.powi(2) / (8.0 * 5.0 / 6.0 * shear * thickness)
}

/// The largest deflection of the material point `mid` from its start, over a run that lasts
/// to about the beam's first maximum (the test beam's `t_end`).
fn first_maximum(d: &Diagnostics) -> f64 {
    let y = d.col("mid_y");
    y.iter().map(|v| y[0] - v).fold(f64::NEG_INFINITY, f64::max)
}

/// First maximum of the mid-span deflection over twice the static deflection δ, and the largest
/// mass drift of the run.
fn beam_peak_ratio(name: &str, ranks: u32, extra: &[&str]) -> (f64, f64) {
    let run = Run::new(name, ranks, &test_case("beam.yaml"), extra);
    run.assert_success();
    let d = run.diagnostics();
    let peak = first_maximum(&d);
    let delta = clamped_beam_deflection(2.0e6, 2.0e8, 1000.0, 9.81, 1.0, 0.12);
    // no dissipation: the energy put in by gravity is all still there
    let (e, w) = (d.last("kinetic_energy") + d.last("elastic_energy"), d.last("external_work"));
    assert!((e - w).abs() < 0.01 * w, "{name}: energy {e} vs work of gravity {w}");
    let drift = d.col("mass_drift").iter().cloned().fold(0.0, f64::max);
    assert!(drift < 1e-2, "{name}: mass drift {drift}");
    eprintln!(
        "[{name}] first maximum {peak:.4e} m, 2δ = {:.4e} m, ratio {:.4}",
        2.0 * delta,
        peak / (2.0 * delta)
    );
    (peak / (2.0 * delta), drift)
}

/// The clamped beam oscillates about the Euler–Bernoulli deflection δ: its first maximum is 2δ
/// within 5 % (measured 0.959 with 12 cells through the thickness; t = 0.1 gives 0.953 with 10
/// cells and 0.904 with 5: the error is O(h),
/// the diffuse interface widening the section).
#[test]
fn clamped_beam_first_maximum_is_twice_the_static_deflection() {
    let (ratio, _) = beam_peak_ratio("beam-sri", 2, &[]);
    assert!((ratio - 1.0).abs() < 0.05, "first maximum / 2δ = {ratio}");
}

/// The interface viscosity (formulation §4.3) moves the interface's light half with the solid, so
/// the background's compression stays out of the cells the stress gate reads: the beam is the
/// same (first maximum 2δ within 5 %; measured 6.5707e-3 m against 6.5668e-3 m without it) and
/// its solid mass is conserved 10× better (measured drift 1.7e-5, against 1.8e-4 with
/// `interface_viscosity: 0`, which this bound fails; the default, 0.894 Pa·s here, is between).
#[test]
fn interface_viscosity_keeps_the_beam_and_its_mass() {
    let (ratio, drift) =
        beam_peak_ratio("beam-interface-viscosity", 2, &["--set", "background.interface_viscosity=1.0"]);
    assert!((ratio - 1.0).abs() < 0.05, "first maximum / 2δ = {ratio}");
    assert!(drift < 5e-5, "mass drift {drift:e} (1.8e-4 without the interface viscosity)");
}

/// The diffuse surfaces stiffen a beam in bending (formulation §3, "What h does to bending"):
/// they keep the section's mass but add `s² t` to its second moment, s the width of H in space.
/// Halving the Heaviside's width h brings the test beam's first maximum towards the Lagrangian
/// solver's (no interface) on the same cells: the deficit falls from 1.57 % to 0.58 % (measured;
/// the profile's second moment on the 2×2 rule, 12 cells through the beam, is 0.9 % and 0.25 %
/// too large).
#[test]
fn a_narrower_heaviside_stiffens_the_beam_less() {
    let first_max = |name: &str, extra: &[&str]| {
        let run = Run::new(name, 2, &test_case("beam.yaml"), extra);
        run.assert_success();
        first_maximum(&run.diagnostics())
    };
    let lagrangian = first_max("beam-h-lagrangian", &["--set", "solver.method=lagrangian"]);
    let deficit = |h: &str| {
        let peak = first_max(&format!("beam-h{h}"), &["--set", &format!("phase_field.heaviside.width={h}")]);
        let d = 1.0 - peak / lagrangian;
        eprintln!(
            "[beam, h = {h}] first maximum {peak:.5e} m, Lagrangian {lagrangian:.5e} m, deficit {d:.4}"
        );
        d
    };
    let (wide, narrow) = (deficit("0.1"), deficit("0.05"));
    assert!(wide > 0.012, "h = 0.1: deficit {wide} (the smeared surfaces should stiffen the beam)");
    assert!(narrow.abs() < 0.6 * wide, "h = 0.05: deficit {narrow} against {wide} at h = 0.1");
}

/// Without selective reduced integration Q1 locks (κ/G = 100): the same check must fail.
#[test]
fn clamped_beam_locks_without_reduced_integration() {
    let (ratio, _) = beam_peak_ratio("beam-full", 2, &["--set", "solver.volumetric=full"]);
    assert!(ratio < 0.95, "no locking seen: first maximum / 2δ = {ratio}");
}

/// The same mechanics scene on 1 and 2 ranks gives the same diagnostics to solver tolerance.
#[test]
fn mechanics_same_on_1_and_2_ranks() {
    let mut args = vec!["--set", "time.t_end=0.3"];
    args.extend(MECH_TIGHT);
    mechanics_same_on_1_and_2("mech", &test_case("jacobian.yaml"), &args, 1e-7);
}

/// Plane-strain uniaxial stress (formulation §9): `σ_yy = 0` with `λ₃ = 1` gives
/// `G J^{-5/3}(λ₂² − (λ₁² + λ₂² + 1)/3) + κ(J − 1) = 0`, `J = λ₁λ₂`, solved by Newton.
fn uniaxial_lateral_stretch(shear: f64, bulk: f64, l1: f64) -> f64 {
    let f = |l2: f64| {
        let j = l1 * l2;
        shear * j.powf(-5.0 / 3.0) * (l2 * l2 - (l1 * l1 + l2 * l2 + 1.0) / 3.0) + bulk * (j - 1.0)
    };
    let mut l2 = 1.0 / l1.sqrt();
    for _ in 0..50 {
        let h = 1e-7;
        l2 -= f(l2) / ((f(l2 + h) - f(l2 - h)) / (2.0 * h));
    }
    l2
}

#[test]
fn uniaxial_reference_values() {
    // formulation §9's own table, so the reference the bar test uses is right
    for (l1, l2) in [(1.2, 0.836210), (1.5, 0.671816), (2.0, 0.507297)] {
        assert!((uniaxial_lateral_stretch(1.0, 100.0, l1) - l2).abs() < 1e-6);
    }
}

/// A slowly stretched bar thins to the plane-strain uniaxial λ₂(λ₁) within 2 % at every step
/// (measured: within 0.6 %, the largest as the drive starts at t ≈ 0.1 s, flat after it), λ₁
/// and λ₂ from material points in its middle, to λ₁ ≈ 1.17 at t = 0.85 s (the case goes on to
/// 1.1 s and λ₁ = 1.21 with the same error; the test stops earlier to save 15 s).
#[test]
fn stretched_bar_thins_to_the_uniaxial_solution() {
    let run = Run::new("bar", 2, &test_case("bar.yaml"), &["--set", "time.t_end=0.85"]);
    run.assert_success();
    let d = run.diagnostics();
    let (ax, bx, top, bottom) = (d.col("a_x"), d.col("b_x"), d.col("top_y"), d.col("bottom_y"));
    let mut worst: f64 = 0.0;
    for i in 0..ax.len() {
        let l1 = (bx[i] - ax[i]) / 0.3;
        let l2 = (top[i] - bottom[i]) / 0.05;
        worst = worst.max((l2 / uniaxial_lateral_stretch(1.0e4, 1.0e6, l1) - 1.0).abs());
    }
    let l1_end = (bx[bx.len() - 1] - ax[ax.len() - 1]) / 0.3;
    eprintln!("[bar] λ₁ at the end {l1_end:.4}, worst relative error of λ₂ {worst:.2e}");
    assert!(l1_end > 1.15, "the bar was not stretched: λ₁ = {l1_end}");
    assert!(worst < 0.02, "λ₂ off the uniaxial solution by {worst}");
}

/// A drive is a penalty (formulation §4.6): it holds its region's material at `v_d` up to a slip
/// `F τ / (ρ_s ∫ H χ)`, with F the force it transmits. `drive0_vx` is that material's mean
/// velocity. A disc that nothing but the background's viscosity resists moves at `v_d`
/// (`tests/cases/hard_carry.yaml`, 1 m/s from rest at once: 0.981, 1.071, 1.023, 1.002 m/s at the
/// first four steps of 5 ms, then 0.99856–0.99989 m/s; the compact indicator); the
/// stretched bar resists, and its slip halves with τ (measured at t = 0.4 s, 1 rank: 0.0204 and
/// 0.0106 m/s at τ = 6.28e-4 s, the default, and its half; with the tanh indicator before
/// 2026-12-25 0.0210, 0.0109 and 0.0056 m/s at τ, τ/2 and τ/4), as in the Lagrangian solver with
/// the same τ (0.0206 m/s, tanh). The warning names the τ that holds it (formulation §4.6:
/// 0.01 ρ_s L_d |v_d| / E' = 5.05e-6 s here), and that τ holds it within 1 % of the drive's speed
/// per unit strain (measured: 0.095 % at a strain of 0.102).
#[test]
fn a_drive_holds_its_material_at_its_velocity_up_to_a_slip_proportional_to_tau() {
    let carry = Run::new("drive-carry", 1, &test_case("hard_carry.yaml"), &["--set", "time.t_end=0.1"]);
    carry.assert_success();
    let d = carry.diagnostics();
    for (t, v) in d.col("t").iter().zip(d.col("drive0_vx")).filter(|(t, _)| **t >= 0.025) {
        assert!((v - 1.0).abs() < 2e-3, "the carried disc moves at {v} m/s at t = {t}, not 1 m/s");
    }
    assert!(!carry.proc.stderr.contains("warning: drives[0]"), "{}", carry.proc.dump());
    let slip = |name: &str, tau: f64| {
        let tau = format!("drives.0.relaxation_time={tau:e}");
        let r = Run::new(name, 1, &test_case("bar.yaml"), &["--set", "time.t_end=0.4", "--set", &tau]);
        r.assert_success();
        let s = 0.2 - r.diagnostics().last("drive0_vx");
        // summary.json states the same slip, relative to the drive's speed, and the run warns of it
        let held = r.summary()["drives"][0]["slip"].as_f64().expect("summary.json drives[0].slip");
        assert!((held - s / 0.2).abs() < 1e-9, "summary slip {held} against the column's {}", s / 0.2);
        (
            s,
            r.proc.stderr.contains("warning: drives[0] held its material")
                && r.proc.stderr.contains("relaxation_time: 5.05e-6 would hold it"),
        )
    };
    let ((coarse, warned), (fine, _)) = (slip("drive-tau", 6.2828e-4), slip("drive-tau-half", 3.1414e-4));
    let holding = 0.01 * 1000.0 * 0.1 * 0.2 / (4.0 * 1e4 * (3e6 + 1e4) / (3e6 + 4e4));
    let tau = format!("drives.0.relaxation_time={holding:e}");
    let held =
        Run::new("drive-tau-holding", 1, &test_case("bar.yaml"), &["--set", "time.t_end=0.4", "--set", &tau]);
    held.assert_success();
    let d = held.diagnostics();
    let strain = (d.last("b_x") - d.last("a_x")) / 0.3 - 1.0;
    let holding_slip = (0.2 - d.last("drive0_vx")) / 0.2;
    eprintln!("[drive] τ = {holding:.3e} s: slip {:.3} % at a strain of {strain:.3}", 100.0 * holding_slip);
    assert!(
        holding_slip.abs() < 0.01 * strain.max(0.1),
        "τ = {holding:e} s slips {holding_slip} at a strain {strain}"
    );
    assert!(!held.proc.stderr.contains("warning: drives[0]"), "{}", held.proc.dump());
    eprintln!("[drive] slip {coarse:.5} m/s at τ, {fine:.5} m/s at τ/2");
    assert!(warned, "a {:.0} % slip gave no warning", 100.0 * coarse / 0.2);
    // the Lagrangian solver's drive is the same penalty: the same slip (measured 0.0206 m/s)
    let tau = "drives.0.relaxation_time=6.2828e-4";
    let lag = ["--set", "time.t_end=0.4", "--set", tau, "--set", "solver.method=lagrangian"];
    let l = Run::new("drive-tau-lagrangian", 1, &test_case("bar.yaml"), &lag);
    l.assert_success();
    let lagrangian = 0.2 - l.diagnostics().last("drive0_vx");
    assert!((lagrangian / coarse - 1.0).abs() < 0.1, "Lagrangian slip {lagrangian} against {coarse}");
    assert!(coarse > 0.01, "the bar does not resist its drive: slip {coarse} m/s");
    assert!((coarse / fine - 2.0).abs() < 0.15, "slip {coarse} at τ against {fine} at τ/2: not ∝ τ");
}

/// A stiff drive acts on its region's material only (formulation §4.6: the indicator's support
/// ends two smoothing widths outside the region). The test disc (32²) pulled by drives that hold
/// (τ = 0.01 ρ_s L_d |v_d| / E' = 1.5e-6 s): with the tanh indicator's tail the material between
/// the two drives, 2.2 widths from each, was held at rest, so the disc could not contract across
/// the stretch and its middle dilated (J_max 1.081 by t = 0.05 s, 1.199 by 0.2 s; it blew up
/// after the release). Measured with the compact indicator: J_max 1.027, slip 0.8 % by 0.05 s.
#[test]
fn a_stiff_drive_grips_only_its_region() {
    let tau = "drives.0.relaxation_time=1.5e-6";
    let tau1 = "drives.1.relaxation_time=1.5e-6";
    let r = Run::new(
        "drive-stiff",
        1,
        &test_case("disc.yaml"),
        &["--set", "time.t_end=0.05", "--set", tau, "--set", tau1],
    );
    r.assert_success();
    let d = r.diagnostics();
    let j_max = d.col("J_max").iter().fold(0.0f64, |m, j| m.max(*j));
    let slip = (0.1 + d.last("drive0_vx")) / 0.1;
    eprintln!("[drive-stiff] J_max {j_max:.4}, slip {:.3} %", 100.0 * slip);
    assert!(j_max < 1.05, "the disc dilated between its drives: J_max {j_max}");
    assert!(slip.abs() < 0.02, "the stiff drive slipped {slip}");
}

/// The interface Courant limit (`time.interface_courant`, formulation §5): with an adaptive step
/// each step is at most `C h / max |v|` over the interface's nodes, so a disc carried at 1 m/s
/// (`tests/cases/hard_carry.yaml`, h = 1/32 m) with loose tolerances moves at most the default
/// C = 0.1 cells per step: every step from t = 0.05 s is ≤ 0.1 h / (1 m/s) (the drive holds
/// its material at 0.9999 m/s; the background beside the disc moves faster: measured largest
/// step 2.99e-3 s against 3.125e-3 s), and the mass drifts far less. Measured to t = 0.2 s,
/// 1 rank: 82 steps and 0.123 % drift with the limit; without it (the velocity's error weighed
/// by density, the default) 13 steps of up to 4.6e-2 s and 3.19 % (on the error norm before
/// 2026-12-25, every velocity on `atol` and no limit: 33 steps, 0.213 %).
#[test]
fn the_interface_moves_at_most_a_tenth_of_a_cell_per_step() {
    let run = |name: &str, extra: &[&str]| {
        let mut args = vec!["--set", "time.adaptive=true", "--set", "time.t_end=0.2"];
        args.extend(["--set", "time.rtol=1e-2", "--set", "time.atol=1e-2"]);
        args.extend(extra);
        let r = Run::new(name, 1, &test_case("hard_carry.yaml"), &args);
        r.assert_success();
        let d = r.diagnostics();
        let late: Vec<f64> =
            d.col("t").iter().zip(d.col("dt")).filter(|(t, _)| **t > 0.05).map(|(_, dt)| dt).collect();
        let drift = d.col("mass_drift").iter().fold(0.0f64, |m, x| m.max(*x));
        (late, drift)
    };
    let cap = 0.1 / 32.0 / 1.0; // C h / v_d
    let (limited, drift_limited) = run("courant-limited", &[]);
    let (free, drift_free) = run("courant-free", &["--set", "time.interface_courant=null"]);
    let largest = |dts: &[f64]| dts.iter().fold(0.0f64, |m, x| m.max(*x));
    let mut sorted = limited.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    eprintln!(
        "[courant] limited: largest step {:.4e}, median {median:.4e}, drift {drift_limited:.4e}; \
         free: largest {:.4e}, drift {drift_free:.4e}; cap {cap:.4e}",
        largest(&limited),
        largest(&free)
    );
    assert!(largest(&limited) <= cap / 0.999, "a step moved the interface more than 0.1 cells");
    assert!(median >= 0.5 * cap, "the limit collapsed the step: median {median}");
    assert!(largest(&free) > 1.5 * cap, "the adaptor alone stays under the limit: the test shows nothing");
    assert!(drift_limited < 0.6 * drift_free, "the limit did not reduce the drift");
}

/// The paper's stretch-and-release disc (paper §3.3): pulled from both sides until t = 0.2 s, then
/// released. It must contract past its initial width and oscillate about it, and its energy
/// after the release must never grow and decay no faster than BDF2 and the background viscosity
/// dissipate it. Measured at 32² on 2 ranks: width 0.360 → 0.3865 at the release, then between
/// 0.334 and 0.3866 (mid-range 0.3603); energy down 5.4 % over the 0.24 s after the release,
/// never above its value at the release; mass drift ≤ 0.15 %.
#[test]
fn released_disc_oscillates_about_its_initial_shape() {
    let run = Run::new("disc", 2, &test_case("disc.yaml"), &[]);
    run.assert_success();
    let d = run.diagnostics();
    let (t, left, right) = (d.col("t"), d.col("left_x"), d.col("right_x"));
    let energy: Vec<f64> =
        d.col("kinetic_energy").iter().zip(d.col("elastic_energy")).map(|(k, e)| k + e).collect();
    let width: Vec<f64> = left.iter().zip(&right).map(|(l, r)| r - l).collect();
    let w0 = width[0];
    let release = 0.2;
    let at_release = t.iter().rposition(|&s| s <= release).unwrap();
    assert!(width[at_release] > 1.05 * w0, "not stretched: {} vs {w0}", width[at_release]);
    // after the drive's smooth switch-off (a few τ_drive, far below 0.01 s)
    let after: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= release + 0.01).collect();
    let (wmin, wmax) = after
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &i| (a.min(width[i]), b.max(width[i])));
    assert!(wmin < w0, "never contracted past the initial width {w0}: min {wmin}");
    assert!(
        ((wmin + wmax) / 2.0 - w0).abs() < 0.02 * w0,
        "oscillates about {} instead of {w0}",
        (wmin + wmax) / 2.0
    );
    let e0 = energy[after[0]];
    let emax = after.iter().map(|&i| energy[i]).fold(f64::NEG_INFINITY, f64::max);
    let elast = energy[*after.last().unwrap()];
    assert!(emax <= e0 * (1.0 + 1e-3), "energy grew after the release: {emax} > {e0}");
    assert!(elast >= 0.9 * e0, "energy decayed too fast: {elast} from {e0}");
    assert!(d.col("mass_drift").iter().all(|m| *m < 1e-2));
}

/// The ball bounces (issue 3): its centre's vertical velocity changes sign after contact, the
/// solid mass drift stays below 1 % and `J_dev_max` below 2 % (κ/G = 100). tests/cases/ball.yaml
/// (32², 2 ranks, plain Galerkin, a 2-cell interface): the centre falls from 0.300 to 0.173 m and
/// comes back to 0.293 m, the drift peaks at 0.61 % while the ball is squeezed against the wall and
/// `J_dev_max` at 0.33 %. The drift is a resolution error of the interface that contact compresses
/// into the last cell above the no-slip wall: at a fixed interface width of 0.047 m it falls from
/// 1.71 % (32², 1.5 cells) to 0.99 % (48², 2.25 cells); so the same test with the 1.5-cell
/// interface fails (1.71 %).
#[test]
fn ball_bounces_and_keeps_its_mass() {
    let r = Run::new("ball", 2, &test_case("ball.yaml"), &[]);
    r.assert_success();
    let d = r.diagnostics();
    let (t, y) = (d.col("t"), d.col("center_y"));
    let k_low = (0..y.len()).min_by(|&a, &b| y[a].total_cmp(&y[b])).unwrap();
    assert!(k_low > 0 && k_low + 1 < y.len(), "no lowest point inside the run");
    let v_before = (y[k_low] - y[k_low / 2]) / (t[k_low] - t[k_low / 2]);
    let v_after = (y[y.len() - 1] - y[k_low]) / (t[t.len() - 1] - t[k_low]);
    assert!(
        v_before < 0.0 && v_after > 0.0,
        "the centre's velocity must change sign: {v_before} then {v_after}"
    );
    let drift = d.col("mass_drift").into_iter().fold(0.0f64, f64::max);
    let jdev = d.col("J_dev_max").into_iter().fold(0.0f64, f64::max);
    assert!(jdev < 0.02, "J_dev_max {jdev}");
    assert!(drift < 0.01, "mass drift {drift}");
}

/// Issue 13, item 1: the default step adaptor (the velocity's error weighed by density,
/// `time.velocity_error_by_density`, with the interface Courant limit; formulation §5) carries
/// a light, stiff clamped beam (`tests/cases/beam_stiff.yaml`, which sets neither) at steps set
/// by its motion. Before 2026-12-25 the default weighed the velocity like the solid's, and the
/// near-void under the beam cut the step from 2.5e-3 s to 4e-5 s after t = 0.045 s (522 steps
/// to t = 0.1 s; this test failed on it). The motion is still resolved: the mid-span deflection
/// agrees with a run at 10× tighter tolerances.
#[test]
fn stiff_beam_steps_follow_the_motion() {
    let case = repo().join("tests/cases/beam_stiff.yaml");
    let short = ["--set", "time.t_end=0.1", "--set", "output.fields=false"];
    let run = Run::new("stiff-beam", 2, &case, &short);
    run.assert_success();
    let d = run.diagnostics();
    let steps = d.col("step").len() - 1;
    assert!(
        steps < 120,
        "stiff beam: {steps} steps to t = 0.1 s (measured 61; 4e-5 s steps would take over 1,000)"
    );
    let (t, dt) = (d.col("t"), d.col("dt"));
    // (the last two steps are shortened to land on t_end)
    let n = t.len() - 2;
    let dt_min =
        t[..n].iter().zip(&dt).filter(|(t, _)| **t > 0.02).map(|(_, dt)| *dt).fold(f64::INFINITY, f64::min);
    assert!(dt_min > 1.5e-4, "stiff beam: the step fell to {dt_min:e} s (measured 2.3e-4 s)");
    let mut tight = short.to_vec();
    tight.extend(["--set", "time.rtol=1e-5", "--set", "time.atol=1e-5"]);
    let reference = Run::new("stiff-beam-tight", 2, &case, &tight);
    reference.assert_success();
    let r = reference.diagnostics();
    let (y0, yr) = (d.first("mid_y"), r.last("mid_y"));
    // measured deflection 0.0487 m at t = 0.1 s
    assert!(y0 - yr > 0.03, "the beam sags: mid-span {y0} -> {yr}");
    let deflection_as_tight = |y: f64, how: &str| {
        assert!(
            ((y0 - y) - (y0 - yr)).abs() < 0.02 * (y0 - yr),
            "deflection {} {how} vs {} at 10x tighter tolerances",
            y0 - y,
            y0 - yr
        )
    };
    deflection_as_tight(d.last("mid_y"), "weighed by density");
    // The velocity on a tolerance of its own (`time.field_atol`, 1e-2 m/s, about 1 % of the
    // beam's largest speed) instead of the density weighing: the same steps and deflection
    // (measured to t = 0.34 s on 1 rank: 199 steps, lowest mid-span 0.17396 m against 0.17413 m).
    let mut own = short.to_vec();
    own.extend(["--set", "time.velocity_error_by_density=false", "--set", "time.field_atol={v: 1.0e-2}"]);
    let field = Run::new("stiff-beam-field-atol", 2, &case, &own);
    field.assert_success();
    let f = field.diagnostics();
    let steps = f.col("step").len() - 1;
    assert!(steps < 120, "stiff beam, field_atol.v = 1e-2: {steps} steps to t = 0.1 s");
    deflection_as_tight(f.last("mid_y"), "with field_atol.v = 1e-2");
}

/// Issue 13, item 2: why Newton fails on the stiff beam at a fixed step, and its cure. The
/// near-void under the sagging beam compresses in the interface's light half, where the nodes
/// have almost no mass and no stress; the gated stress then reads that compressed map and
/// Newton's full steps fold it (formulation §4.3, docs/accuracy.md "The stiff beam"). The
/// interface viscosity carries the light half with the beam. Without it (the default before
/// 2026-12-25) 46 of 71 steps to t = 0.1 s at the 128 × 32 cells and 2.5e-3 s were
/// shorter than `time.dt`, cut after a fold or growing back; at its default, 2e-3 √(ρ_s G) h =
/// 0.0156 Pa·s = 15.6 μ_b here, none are, with the same mid-span (measured at 10 μ_b: 0.200045
/// m against 0.200047 m).
#[test]
fn interface_viscosity_keeps_newton_on_the_stiff_beams_fixed_step() {
    let case = repo().join("tests/cases/beam_stiff.yaml");
    let fixed = |name: &str, mu_i: Option<&str>| {
        let mu = mu_i.map(|m| format!("background.interface_viscosity={m}"));
        let mut args = vec![
            "--set",
            "mesh.cells=[128,32]",
            "--set",
            "time.adaptive=false",
            "--set",
            "time.dt=2.5e-3",
            "--set",
            "time.t_end=0.1",
            "--set",
            "output.fields=false",
        ];
        if let Some(mu) = &mu {
            args.extend(["--set", mu.as_str()]);
        }
        let run = Run::new(name, 2, &case, &args);
        run.assert_success();
        let d = run.diagnostics();
        // a step shorter than time.dt follows a fold (cut to a quarter, then growing back)
        let cut = d.col("dt").iter().skip(1).filter(|dt| **dt < 0.99 * 2.5e-3).count();
        let j_min = d.col("J_min").into_iter().fold(f64::INFINITY, f64::min);
        assert!(j_min > 0.999, "mu_i = {mu_i:?}: J_min {j_min}");
        let mu = run.summary()["case"]["background"]["interface_viscosity"].as_f64().unwrap();
        (cut, d.last("mid_y"), mu)
    };
    let (cut_without, y_without, _) = fixed("stiff-beam-fixed", Some("0"));
    let (cut_with, y_with, mu_i) = fixed("stiff-beam-fixed-default", None);
    assert_eq!(mu_i, 0.0156, "the default interface viscosity on this mesh");
    assert!(
        cut_without >= 10,
        "without the interface viscosity only {cut_without} steps were short (measured 46)"
    );
    assert_eq!(cut_with, 0, "with the default interface viscosity {cut_with} steps were short");
    assert!(
        (y_with - y_without).abs() < 2e-4,
        "mid-span at t = 0.1 s: {y_with} with the interface viscosity, {y_without} without"
    );
}

/// The lowest tip of a swinging cantilever before it first turns back up, as the depth below its
/// start (`tip_y` at the first local minimum).
fn first_tip_minimum(d: &Diagnostics) -> f64 {
    let y = d.col("tip_y");
    let first =
        (1..y.len() - 1).find(|&i| y[i] < y[i - 1] && y[i] <= y[i + 1]).expect("the tip turns back up");
    y[0] - y[first]
}

/// A plain cantilever under gravity (`tests/cases/cantilever.yaml`: G = 2e6 Pa, 0.08 m thick,
/// 4.8 cells through the thickness at 60 × 30) with the background at its defaults, 5e-4 and
/// 2e-3 of the cell viscosity √(ρ_s G) h (formulation §4.1). With the former defaults, μ_b =
/// 1e-3 Pa·s and no interface viscosity, its map folds in the interface's light half within
/// 0.06 s (measured at t = 0.059 s, 972 steps). With the new ones it swings down and back; its
/// first minimum is within 12 % of the Lagrangian solver's on 160 × 80 cells (converged to 2e-5:
/// 0.13331 m; measured −8.9 %, the beam's resolution error at 4.8 cells through the thickness:
/// −6.4 % at 80 × 40, docs/accuracy.md "The background's defaults").
#[test]
fn a_cantilever_swings_on_the_default_background() {
    let case = test_case("cantilever.yaml");
    let mesh = ["--set", "mesh.cells=[60,30]"];
    let old = [
        mesh[0],
        mesh[1],
        "--set",
        "background.viscosity=1e-3",
        "--set",
        "background.interface_viscosity=0",
        "--set",
        "time.t_end=0.1",
    ];
    let folded = Run::new("cantilever-old-defaults", 2, &case, &old);
    let reason = folded.summary()["reason"].as_str().unwrap_or_default().to_string();
    assert!(
        folded.proc.code == Some(1) && reason.contains("det ∇ξ"),
        "the former defaults should fold: {reason}"
    );

    let run = Run::new("cantilever", 2, &case, &mesh);
    run.assert_success();
    let d = run.diagnostics();
    let lagrangian = Run::new(
        "cantilever-lagrangian",
        1,
        &case,
        &["--set", "solver.method=lagrangian", "--set", "mesh.cells=[160,80]"],
    );
    lagrangian.assert_success();
    let reference = first_tip_minimum(&lagrangian.diagnostics());
    let depth = first_tip_minimum(&d);
    assert!((reference - 0.13331).abs() < 2e-4, "the Lagrangian reference moved: {reference}");
    assert!(
        (depth / reference - 1.0).abs() < 0.12,
        "first tip minimum {depth} m against the Lagrangian {reference} m"
    );
    let drift = d.col("mass_drift").into_iter().map(f64::abs).fold(0.0, f64::max);
    assert!(drift < 5e-3, "mass drift {drift}");
}

/// Issue 13: a fixed-step run whose Newton solve fails is retried at a cut step, and the step
/// grows back (×2 per accepted step) to `time.dt` instead of staying cut, still landing on t_end.
/// Newton is limited to 2 iterations so that some steps of 0.01 s fail.
#[test]
fn fixed_step_grows_back_after_a_cut() {
    let args = [
        "--set",
        "time.adaptive=false",
        "--set",
        "time.dt=0.01",
        "--set",
        "time.t_end=0.3",
        "-snes_max_it",
        "2",
    ];
    let run = Run::new("fixed-grow-back", 1, &test_case("disc.yaml"), &args);
    run.assert_success();
    let d = run.diagnostics();
    let dt = d.col("dt");
    let first_cut = dt.iter().skip(1).position(|&h| h < 0.01 * (1.0 - 1e-12)).expect("no step was cut") + 1;
    assert!(
        dt[first_cut..].iter().any(|&h| (h - 0.01).abs() < 1e-12),
        "the step never grew back to 0.01 s after the cut at row {first_cut}: {dt:?}"
    );
    assert!(dt.iter().all(|&h| h <= 0.01 * (1.0 + 1e-12)), "a step above time.dt: {dt:?}");
    assert!((d.last("t") - 0.3).abs() < 1e-12, "the run ends at {}, not t_end", d.last("t"));
    // the two drives pull symmetrically: the left and right points stay mirror images
    let mirror = d.last("left_x") + d.last("right_x") - 1.0;
    assert!(mirror.abs() < 1e-6, "left + right - 1 = {mirror:e}");
}

/// Issue 16: identical runs give identical diagnostics, bit for bit (every column but `wall_s`):
/// on 1 rank with MUMPS, on 2 ranks with SuperLU_dist. (Parallel MUMPS schedules its tasks
/// dynamically: README "Repeatability".)
#[test]
fn runs_repeat_bit_for_bit() {
    let text = |run: &Run| {
        let d = std::fs::read_to_string(run.out.join("diagnostics.csv")).expect("diagnostics.csv");
        let wall = d.lines().next().unwrap().split(',').position(|c| c == "wall_s").expect("wall_s column");
        d.lines()
            .map(|l| {
                l.split(',')
                    .enumerate()
                    .filter(|(i, _)| *i != wall)
                    .map(|(_, v)| v)
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect::<Vec<_>>()
    };
    for (ranks, solver) in [(1, "mumps"), (2, "superlu_dist")] {
        let args = ["--set", "time.t_end=0.05", "-pc_factor_mat_solver_type", solver];
        let runs: Vec<Run> = (0..2)
            .map(|k| Run::new(&format!("repeat-{ranks}-{k}"), ranks, &test_case("disc.yaml"), &args))
            .collect();
        runs.iter().for_each(|r| {
            r.assert_success();
        });
        let (a, b) = (text(&runs[0]), text(&runs[1]));
        assert!(a.len() > 10, "{ranks} ranks: only {} rows", a.len());
        let first = a.iter().zip(&b).position(|(x, y)| x != y);
        assert!(
            first.is_none() && a.len() == b.len(),
            "{ranks} ranks, {solver}: runs differ from row {first:?}"
        );
    }
}

/// A lagged preconditioner (the ball's MUMPS LU, lagged over 4 Newton iterations) is rebuilt
/// when it no longer fits: the step changed by more than 25 % since the factorisation, or the
/// last linear solve took more than 30 GMRES iterations (README, "A lagged preconditioner is
/// refreshed when it degrades"). The rebuilds are counted in summary.json and cut the linear
/// iterations (measured 287 against 391 over the same 110 Newton iterations), and the answer is
/// that of the run without them, and of an LU at every Newton iteration, to solver tolerance.
#[test]
fn a_stale_lagged_preconditioner_is_rebuilt() {
    let args = ["--set", "time.t_end=0.08", "-snes_rtol", "1e-10"];
    let run = |name: &str, extra: &[&str]| {
        let r = Run::new(name, 1, &test_case("ball.yaml"), &[&args[..], extra].concat());
        r.assert_success();
        let s = r.summary();
        let n = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{k} in {s}"));
        (r.diagnostics(), n("preconditioner_refreshes"), n("linear_iterations"), n("newton_iterations"))
    };
    let (refreshed, rebuilds, its, newton) = run("refresh-on", &[]);
    let (kept, none, its_kept, newton_kept) =
        run("refresh-off", &["--set", "solver.refresh_preconditioner=false"]);
    let (fresh, _, its_fresh, newton_fresh) = run("refresh-lu", &["-snes_lag_preconditioner", "1"]);
    assert!(rebuilds > 0.0 && none == 0.0, "{rebuilds} rebuilds on, {none} off");
    assert_eq!((newton, newton_kept), (newton_fresh, newton_fresh), "the same Newton iterations");
    assert!(its < 0.85 * its_kept, "{its} linear iterations with the rebuilds, {its_kept} without");
    assert!(its >= its_fresh, "an LU at every iteration needs the fewest ({its_fresh})");
    for (d, what) in [(&kept, "without the rebuilds"), (&fresh, "with an LU at every iteration")] {
        assert_eq!(refreshed.col("t").len(), d.col("t").len(), "the same steps as {what}");
        for c in ["t", "center_y", "mass_drift", "J_min", "kinetic_energy"] {
            let (a, b) = (refreshed.last(c), d.last(c));
            assert!(close(a, b, 1e-6, 1e-12), "{c}: {a} with the rebuilds, {b} {what}");
        }
    }
}

/// The README's field split by physics (Schur complement of the transport fields, BoomerAMG on
/// the velocity's) solves the same Newton systems as the lagged LU (`solver.reuse_jacobian:
/// false`): on 2 ranks, the same steps and Newton iterations and the same answer to solver
/// tolerance; every one of its options
/// passes the unused-option check (no warning), and the PC is a field split of the DM's fields.
/// The field split by physics (`solver.preconditioning_matrix: condensed`, the default solver
/// from `SPLIT_MIN_DOFS` up) gives the lagged LU's steps, Newton iterations and answers, and it
/// is the condensed velocity block that makes it work: the same split on the Jacobian's own
/// velocity block (`jacobian`) needs several times the linear iterations.
#[test]
fn the_field_split_by_physics_gives_the_default_solvers_answer() {
    let case = test_case("bar.yaml");
    // steps of 0.01 s, where the elasticity dominates the velocity's Schur complement
    let short = [
        "--set",
        "time.t_end=0.03",
        "--set",
        "time.adaptive=false",
        "--set",
        "time.dt=0.01",
        "--set",
        "output.fields=false",
        "--set",
        "petsc={}",
    ];
    let mut lagged = short.to_vec();
    lagged.extend(["--set", "solver.reuse_jacobian=false"]);
    let default = Run::new("solver-split-default", 2, &case, &lagged);
    default.assert_success();
    let mut split = short.to_vec();
    split.extend(["--set", "solver.preconditioning_matrix=condensed", "-ksp_view"]);
    let fs = Run::new("solver-split", 2, &case, &split);
    fs.assert_success();
    assert!(!fs.proc.stderr.contains("warning"), "{}", fs.proc.dump());
    let chosen = fs.summary()["default_solver"].as_str().unwrap_or_default().to_string();
    assert!(chosen.contains("the field split by physics"), "{chosen}");
    for s in [
        "FieldSplit with Schur preconditioner",
        "Preconditioner for the Schur complement formed from A11",
        "PC Object: (fieldsplit_v_)",
        "type: hypre",
    ] {
        assert!(fs.proc.stdout.contains(s), "-ksp_view lacks `{s}`: {}", fs.proc.dump());
    }
    let (a, b) = (default.diagnostics(), fs.diagnostics());
    assert_eq!(a.rows.len(), b.rows.len(), "the same steps");
    let its = |r: &Run, k: &str| r.summary()[k].as_u64().unwrap();
    assert_eq!(
        its(&default, "newton_iterations"),
        its(&fs, "newton_iterations"),
        "the same Newton iterations"
    );
    for c in ["top_y", "bottom_y", "b_x", "elastic_energy", "mass"] {
        assert!(close(a.last(c), b.last(c), 1e-6, 1e-12), "{c}: {} vs {}", a.last(c), b.last(c));
    }
    // the README's recipe by hand on the Jacobian's velocity block (one step: it is slow)
    let mut plain = short.to_vec();
    plain.extend(["--set", "time.t_end=0.01", "--set", "solver.preconditioning_matrix=jacobian"]);
    let recipe = field_split_recipe();
    plain.extend(recipe.iter().copied());
    let p = Run::new("solver-split-plain", 2, &case, &plain);
    p.assert_success();
    let per_newton = |r: &Run| its(r, "linear_iterations") as f64 / its(r, "newton_iterations") as f64;
    let (cond, jac) = (per_newton(&fs), per_newton(&p));
    assert!(
        jac > 5.0 * cond,
        "linear iterations per Newton iteration: condensed {cond}, the Jacobian's block {jac}"
    );
}

/// A solid case that chooses no linear solver (no `ksp_type` or `pc_type` in its `petsc:`
/// section, on the command line or in `PETSC_OPTIONS`) gets rmt-petsc's default (issue 15,
/// item 2; PETSc's GMRES + ILU(0) failed on the bar at 128 × 64): MUMPS's LU on a Jacobian kept
/// across steps (`petsc::newton`), named in the banner and `summary.json`, which builds fewer
/// Jacobians than it takes steps and gives the case's own solver's answer to the step
/// adaptor's tolerance; `solver.reuse_jacobian: false` gives the lagged LU, and a choice on the
/// command line (here PETSc's own LU, no Krylov method) is left alone.
#[test]
fn a_solid_case_without_a_solver_gets_lu_on_a_reused_jacobian() {
    let case = test_case("bar.yaml");
    let short = ["--set", "time.t_end=0.03", "--set", "output.fields=false"];
    let own = Run::new("solver-own", 1, &case, &short);
    own.assert_success();
    assert!(own.summary().get("default_solver").is_none(), "the case chose its solver");
    assert!(own.summary()["jacobian_builds"].is_null(), "a Jacobian at every Newton iteration");
    let mut none = short.to_vec();
    none.extend(["--set", "petsc={}"]);
    let default = Run::new("solver-default", 1, &case, &none);
    default.assert_success();
    let s = default.summary();
    let chosen = s["default_solver"].as_str().expect("default_solver in summary.json");
    for o in [
        "-ksp_type preonly",
        "-pc_type lu",
        "-pc_factor_mat_solver_type mumps",
        "-snes_linesearch_type basic",
    ] {
        assert!(chosen.contains(o), "{chosen}");
    }
    assert!(
        default.proc.stdout.contains("  solver: rmt-petsc's default for solid mechanics"),
        "{}",
        default.proc.dump()
    );
    // the Jacobian is kept across steps: fewer builds than steps, and than Newton iterations
    let n = |r: &Run, k: &str| r.summary()[k].as_f64().unwrap_or_else(|| panic!("{k}: {}", r.proc.dump()));
    let (builds, newton, steps) =
        (n(&default, "jacobian_builds"), n(&default, "newton_iterations"), n(&default, "steps"));
    assert!(
        builds < 0.5 * steps && builds < 0.2 * newton,
        "{builds} builds, {steps} steps, {newton} Newton iterations"
    );
    // each build has its reason, the first one the run's first solve, and MUMPS's factorisation
    // gives the cost that decides when a kept one has done enough (128×64: 7.8 iterations)
    let by = s["jacobian_builds_by_reason"].as_object().expect("jacobian_builds_by_reason");
    let counted: f64 = by.values().map(|v| v.as_f64().unwrap_or(f64::NAN)).sum();
    assert_eq!(counted, builds, "{by:?}");
    assert_eq!(by["first"].as_f64(), Some(1.0), "{by:?}");
    let cost = n(&default, "jacobian_build_cost");
    assert!(cost > 1.5 && cost < 20.0, "a build costs {cost} Newton iterations");
    assert_eq!(by["count"].as_f64(), Some(0.0), "rebuilt by cost, not after 4 corrections: {by:?}");
    // the answer is the case's own solver's (Newton to snes_rtol 1e-8) to well within the step
    // adaptor's tolerance, which the default holds Newton's correction to a third of (measured:
    // with the rebuild after 4 corrections: the same 44 steps, 16 Jacobians for 141 Newton
    // iterations, b_x within 2e-8 m)
    let (a, b) = (own.diagnostics(), default.diagnostics());
    for c in ["t", "top_y", "bottom_y", "b_x"] {
        let (x, y) = (a.last(c), b.last(c));
        assert!(close(x, y, 1e-6, 1e-9), "{c}: {x} (own) vs {y} (default)");
    }
    // rebuilding after a fixed count of corrections builds more Jacobians for the same answer
    let mut by_count = none.clone();
    by_count.extend(["--set", "solver.rebuild_by_cost=false"]);
    let counted = Run::new("solver-default-by-count", 1, &case, &by_count);
    counted.assert_success();
    let reasons = &counted.summary()["jacobian_builds_by_reason"];
    assert_eq!(reasons["cost"].as_f64(), Some(0.0), "{reasons}");
    let count_builds = n(&counted, "jacobian_builds");
    assert!(count_builds >= builds, "{count_builds} by count against {builds} by cost");
    let e = counted.diagnostics();
    for k in ["t", "top_y", "bottom_y", "b_x"] {
        let (x, y) = (b.last(k), e.last(k));
        assert!(close(x, y, 1e-6, 1e-9), "{k}: {x} (by cost) vs {y} (by count)");
    }
    // and `solver.reuse_jacobian: false` is the lagged LU, which builds one every iteration
    let mut lagged = none.clone();
    lagged.extend(["--set", "solver.reuse_jacobian=false"]);
    let l = Run::new("solver-default-lagged", 1, &case, &lagged);
    l.assert_success();
    let chosen = l.summary()["default_solver"].as_str().unwrap_or_default().to_string();
    for o in ["-ksp_type gmres", "-pc_type lu", "-snes_lag_preconditioner 4"] {
        assert!(chosen.contains(o), "{chosen}");
    }
    assert!(l.summary()["jacobian_builds"].is_null(), "{}", l.proc.dump());
    let c = l.diagnostics();
    assert_eq!(a.rows.len(), c.rows.len(), "the lagged LU takes the case's own solver's steps");
    for k in ["top_y", "bottom_y", "b_x", "elastic_energy"] {
        assert!(close(a.last(k), c.last(k), 1e-6, 1e-12), "{k}: {} vs {}", a.last(k), c.last(k));
    }
    // (PETSc's own LU at every Newton iteration is slow: a few steps suffice)
    let mut lu = none.clone();
    lu.extend(["--set", "time.t_end=0.002", "-ksp_type", "preonly", "-pc_type", "lu"]);
    let chose = Run::new("solver-petsc-lu", 1, &case, &lu);
    chose.assert_success();
    assert!(chose.summary().get("default_solver").is_none(), "{}", chose.proc.dump());
}

/// The measured solid mass `∫ H ρ_s det ∇ξ` does not depend on where the interface lies in its
/// cells (formulation §8): the box filled with solid up to one planar interface (w = 1.5 cells),
/// at four heights a quarter cell apart, weighs ρ_s × the solid's area at t = 0 to 0.06 %. The
/// nodal interpolant of the profile leaves up to ±0.0024 cells of solid per interface (0.032 %
/// here); the 2×2 rule alone measured up to ±0.0109 cells (0.145 %, at a quarter cell), which
/// is why the mass takes a finer rule in the interface's cells.
#[test]
fn the_measured_mass_does_not_depend_on_the_interface_position_in_its_cells() {
    let h = 0.02; // tests/cases/bar.yaml: 70 × 20 cells on [0, 1.4] × [0, 0.4]
    for k in 0..4 {
        let top = 0.15 + 0.25 * h * k as f64;
        let body = format!("bodies=[{{rectangle: {{lower: [-0.1, -0.1], upper: [1.5, {top}]}}}}]");
        let run = Run::new(
            &format!("mass-offset-{k}"),
            1,
            &test_case("bar.yaml"),
            &[
                "--set",
                &body,
                "--set",
                "phase_field.width_cells=1.5",
                "--set",
                "points=[]",
                "--set",
                "time.t_end=1e-3",
                "--set",
                "time.dt=1e-3",
            ],
        );
        run.assert_success();
        let (m, exact) = (run.diagnostics().first("mass"), 1000.0 * 1.4 * top);
        eprintln!(
            "[mass-offset] interface {k}/4 cell above a vertex: mass {m:.6} against {exact:.6}: {:+.4} %",
            100.0 * (m / exact - 1.0)
        );
        assert!(
            (m / exact - 1.0).abs() < 6e-4,
            "interface {k}/4 cell above a vertex: mass {m} against ρ_s × area {exact}"
        );
    }
}

/// Dimensional consistency: the test ball (`tests/cases/ball.yaml`, falling under gravity in its
/// box) scaled to a millimetre and to a micrometre, with every dimensional input rescaled so that
/// the scene is the same in units of L (lengths × s, times × √s, stresses ρ g L × s, viscosities
/// × s^1.5, gravity and densities kept) and the tolerances as the user gave them, gives the 1 m
/// scene's answers in units of L. Every default that scales with the scene (the interface width
/// in cells, the background's density and viscosities, `dt_min`, the interface Courant limit)
/// must follow the scene, and the error norms must not lean on absolute lengths. Measured
/// (1 rank, 2026-12-25): the lowest centre 0.173836, 0.173928, 0.173927 L; the centre at the end
/// 0.288899, 0.288512, 0.288518 L; the largest mass drift 4.642e-3, 4.596e-3, 4.596e-3 (104, 102
/// and 102 steps: at 1 m the absolute `atol` of 1e-3 is a small length too).
#[test]
fn a_scene_scaled_to_millimetres_and_micrometres_gives_the_same_answers_in_its_units() {
    let answers = |s: f64| -> [f64; 3] {
        let t = s.sqrt();
        let sets = [
            format!("domain.upper=[{s:e},{s:e}]"),
            format!("bodies.0.disc.center=[{:e},{:e}]", 0.5 * s, 0.3 * s),
            format!("bodies.0.disc.radius={:e}", 0.15 * s),
            format!("material.shear={:e}", 1.0e5 * s),
            format!("material.bulk={:e}", 1.0e7 * s),
            format!("background.viscosity={:e}", 1.0 * s * t),
            format!("time.t_end={:e}", 0.34 * t),
            format!("time.dt={:e}", 1.0e-3 * t),
            format!("points.0.at=[{:e},{:e}]", 0.5 * s, 0.3 * s),
            format!("points.1.at=[{:e},{:e}]", 0.5 * s, 0.17 * s),
        ];
        let mut extra = Vec::new();
        for set in &sets {
            extra.extend(["--set", set.as_str()]);
        }
        let r = Run::new(&format!("ball-scaled-{s:e}"), 1, &test_case("ball.yaml"), &extra);
        r.assert_success();
        let d = r.diagnostics();
        let y = d.col("center_y");
        let low = y.iter().cloned().fold(f64::INFINITY, f64::min) / s;
        let drift = d.col("mass_drift").into_iter().fold(0.0f64, f64::max);
        [low, y[y.len() - 1] / s, drift]
    };
    let metre = answers(1.0);
    assert!(metre[0] < 0.2 && metre[1] > 0.25, "the 1 m ball must fall and rebound: {metre:?}");
    for s in [1.0e-3, 1.0e-6] {
        let a = answers(s);
        assert!(
            close(a[0], metre[0], 2e-3, 0.0),
            "lowest centre at L = {s:e}: {} L against {} L",
            a[0],
            metre[0]
        );
        assert!(
            close(a[1], metre[1], 5e-3, 0.0),
            "final centre at L = {s:e}: {} L against {} L",
            a[1],
            metre[1]
        );
        assert!(close(a[2], metre[2], 0.05, 0.0), "mass drift at L = {s:e}: {} against {}", a[2], metre[2]);
    }
}
