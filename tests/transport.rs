//! Known answers of the transport problem (formulation §9), checked on the real binary under
//! `mpirun -n 1` and `-n 2`, and the files a run writes (fields.h5, fields.xmf, diagnostics.csv,
//! summary.json).
//!
//! Each solver run is shared by the tests that read it (one `OnceLock` per run) and MPI jobs run
//! one at a time. The cases are in `tests/cases/`; a run takes 1–4 s in a release build.
mod common;

use common::*;
use std::collections::HashMap;
use std::path::Path;
use std::sync::OnceLock;

// ------------------------------------------------------------------------------------------------
// The cases' parameters (keep in sync with tests/cases/*.yaml)
// ------------------------------------------------------------------------------------------------

/// tests/cases/translate.yaml: uniform velocity c, final time, output interval, cells.
const TR_C: [f64; 2] = [0.3, 0.1];
const TR_T_END: f64 = 0.5;
const TR_INTERVAL: f64 = 0.15;
const TR_CELLS: usize = 24;
/// Disc (centre, radius) and initial interface width w = width_cells · h = 1.5 / 24, in m.
const TR_DISC: ([f64; 2], f64) = ([0.35, 0.45], 0.15);
const TR_W: f64 = 1.5 / 24.0;

/// tests/cases/rotate.yaml: centre and angular velocity of the rotation, disc centre, final time.
const ROT_CENTER: [f64; 2] = [0.5, 0.5];
const ROT_OMEGA: f64 = std::f64::consts::TAU;
const ROT_T_END: f64 = 1.0;
const ROT_CELLS: usize = 32;
/// Finest cell size of rotate.yaml, in m.
const ROT_H: f64 = 1.0 / ROT_CELLS as f64;
/// Disc (centre, radius) and initial interface width w = 2 h, in m.
const ROT_DISC: ([f64; 2], f64) = ([0.5, 0.72], 0.12);
const ROT_W: f64 = 2.0 / 32.0;

// ------------------------------------------------------------------------------------------------
// Shared runs
// ------------------------------------------------------------------------------------------------

fn translate(ranks: u32) -> &'static Run {
    static R1: OnceLock<Run> = OnceLock::new();
    static R2: OnceLock<Run> = OnceLock::new();
    let cell = if ranks == 1 { &R1 } else { &R2 };
    cell.get_or_init(|| Run::new(&format!("translate-n{ranks}"), ranks, &test_case("translate.yaml"), &[]))
        .assert_success()
}

fn rotate(ranks: u32) -> &'static Run {
    static R1: OnceLock<Run> = OnceLock::new();
    static R2: OnceLock<Run> = OnceLock::new();
    let cell = if ranks == 1 { &R1 } else { &R2 };
    cell.get_or_init(|| Run::new(&format!("rotate-n{ranks}"), ranks, &test_case("rotate.yaml"), &[]))
        .assert_success()
}

// ------------------------------------------------------------------------------------------------
// Checks every run must pass
// ------------------------------------------------------------------------------------------------

/// diagnostics.csv: the documented header, step 0 at t = 0, steps 0, 1, 2, ..., t increasing to
/// t_end, dt = t − t_prev, finite values, `nonfinite` = 0.
fn check_diagnostics(d: &Diagnostics, t_end: f64) {
    // a fixed-step run has no local-error columns (translation_fixed_step_2_ranks)
    let want = if d.header.iter().any(|h| h == "lte_phi") { CSV_HEADER } else { CSV_HEADER_FIXED_STEP };
    assert_eq!(d.header.join(","), want);
    assert!(d.rows.len() >= 2, "only {} rows", d.rows.len());
    let (step, t, dt) = (d.col("step"), d.col("t"), d.col("dt"));
    assert_eq!(t[0], 0.0);
    assert_eq!(dt[0], 0.0);
    for (i, s) in step.iter().enumerate() {
        assert_eq!(*s, i as f64, "row {i}: step {s}");
    }
    for i in 1..t.len() {
        assert!(t[i] > t[i - 1], "row {i}: t {} after {}", t[i], t[i - 1]);
        assert!(
            close(dt[i], t[i] - t[i - 1], 1e-9, 1e-15),
            "row {i}: dt {} but t − t_prev = {}",
            dt[i],
            t[i] - t[i - 1]
        );
    }
    assert!(close(d.last("t"), t_end, 1e-12, 0.0), "last t {} != t_end {t_end}", d.last("t"));
    for r in &d.rows {
        assert!(r.iter().all(|x| x.is_finite()), "non-finite value in row {r:?}");
    }
    assert!(d.col("nonfinite").iter().all(|&x| x == 0.0));
}

/// summary.json of a finished run: complete, and consistent with diagnostics.csv.
fn check_summary(run: &Run, t_end: f64, name: &str) {
    let s = run.summary();
    let d = run.diagnostics();
    assert_eq!(s["complete"], true, "summary: {s:#}");
    assert_eq!(s["reason"], "CONVERGED_TIME");
    assert_eq!(s["ranks"], run.ranks);
    assert_eq!(s["case"]["name"], name);
    assert_eq!(s["steps"].as_u64(), Some(d.rows.len() as u64 - 1), "steps vs diagnostics rows");
    assert!(close(s["t_final"].as_f64().unwrap(), t_end, 1e-12, 0.0));
    for (key, row) in [("initial", &d.rows[0]), ("final", &d.rows[d.rows.len() - 1])] {
        for (i, col) in d.header.iter().enumerate() {
            let v = s[key][col].as_f64().unwrap_or_else(|| panic!("summary.{key}.{col} missing: {s:#}"));
            // the CSV holds 13 significant digits
            assert!(close(v, row[i], 1e-11, 1e-300), "summary.{key}.{col} = {v}, CSV {}", row[i]);
        }
    }
    for k in ["setup_s", "solve_s", "output_s", "total_s"] {
        assert!(s["timings"][k].as_f64().is_some_and(|x| x >= 0.0), "timings.{k}: {s:#}");
    }
}

/// What fields.h5 holds, read with hdf5-metno.
struct Fields {
    /// (nv, 2), row-major
    vertices: Vec<f64>,
    nv: usize,
    /// (ncells, corners)
    cells: Vec<i32>,
    corners: usize,
    times: Vec<f64>,
    /// name → (nt, nv, components) values, row-major
    fields: HashMap<&'static str, (usize, Vec<f64>)>,
    /// dataset path → shape, for the XDMF check
    shapes: HashMap<String, Vec<usize>>,
}

impl Fields {
    fn at(&self, name: &str, k: usize, v: usize) -> &[f64] {
        let (nc, data) = &self.fields[name];
        let o = (k * self.nv + v) * nc;
        &data[o..o + nc]
    }
    fn x(&self, v: usize) -> [f64; 2] {
        [self.vertices[2 * v], self.vertices[2 * v + 1]]
    }
}

/// Opens fields.h5 and checks the documented datasets exist with consistent shapes, the cells
/// are int32 indices of vertices that form proper quadrilaterals, every value is finite and φ is
/// within [-0.2, 1.2]; `/time` ends at t_end and equals summary.json's output_times.
fn read_fields(run: &Run, t_end: f64, cells_expected: usize) -> Fields {
    let path = run.out.join("fields.h5");
    let f = hdf5::File::open(&path).unwrap_or_else(|e| panic!("open {}: {e}", path.display()));
    let mut shapes = HashMap::new();
    let mut ds = |name: &str| {
        let d = f.dataset(name).unwrap_or_else(|e| panic!("{}: no dataset {name}: {e}", path.display()));
        shapes.insert(format!("/{name}"), d.shape());
        d
    };
    let geo = ds("geometry/vertices");
    let gs = geo.shape();
    assert_eq!(gs.len(), 2);
    assert_eq!(gs[1], 2, "vertices shape {gs:?}");
    let nv = gs[0];
    let vertices: Vec<f64> = geo.read_raw().unwrap();
    let topo = ds("viz/topology/cells");
    assert!(topo.dtype().unwrap().is::<i32>(), "/viz/topology/cells is not int32");
    let ts = topo.shape();
    assert_eq!(ts, vec![cells_expected, 4], "cells shape");
    let cells: Vec<i32> = topo.read_raw().unwrap();
    let time = ds("time");
    let tsh = time.shape();
    assert_eq!(tsh.len(), 2);
    assert_eq!(tsh[1], 1, "/time shape {tsh:?}");
    let nt = tsh[0];
    let times: Vec<f64> = time.read_raw().unwrap();
    let mut fields = HashMap::new();
    for (name, nc) in [("phi", 1usize), ("v", 2), ("xi", 2), ("u", 2)] {
        let d = ds(&format!("vertex_fields/fields_{name}"));
        let want: Vec<usize> = if nc == 1 { vec![nt, nv] } else { vec![nt, nv, nc] };
        assert_eq!(d.shape(), want, "fields_{name} shape");
        let data: Vec<f64> = d.read_raw().unwrap();
        assert!(data.iter().all(|x| x.is_finite()), "non-finite value in fields_{name}");
        fields.insert(name, (nc, data));
    }
    let fl = Fields { vertices, nv, cells, corners: 4, times, fields, shapes };

    // vertices inside the unit box, each referenced by a cell; cells are non-degenerate quads
    // (counter-clockwise or clockwise, consistently signed shoelace area = h²)
    assert!(fl.vertices.iter().all(|&c| (-1e-12..=1.0 + 1e-12).contains(&c)));
    let side = (cells_expected as f64).sqrt().round() as usize;
    assert_eq!(nv, (side + 1) * (side + 1), "vertex count of a {side}×{side} quad mesh");
    let mut used = vec![false; nv];
    let h2 = 1.0 / (side * side) as f64;
    let mut sign = 0.0;
    for c in fl.cells.chunks(fl.corners) {
        let mut area = 0.0;
        for j in 0..4 {
            let (a, b) = (c[j], c[(j + 1) % 4]);
            assert!(a >= 0 && (a as usize) < nv, "cell vertex {a} out of range");
            used[a as usize] = true;
            let (p, q) = (fl.x(a as usize), fl.x(b as usize));
            area += 0.5 * (p[0] * q[1] - q[0] * p[1]);
        }
        assert!(close(area.abs(), h2, 1e-9, 0.0), "cell {c:?} has area {area}, expected ±{h2}");
        if sign == 0.0 {
            sign = area.signum();
        }
        assert_eq!(area.signum(), sign, "cells with both orientations");
    }
    assert!(used.iter().all(|&u| u), "a vertex belongs to no cell");

    // φ within [-0.2, 1.2] at every output time
    let (_, phi) = &fl.fields["phi"];
    let (lo, hi) = phi.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(lo >= -0.2 && hi <= 1.2, "phi in [{lo}, {hi}], allowed [-0.2, 1.2]");

    // times: increasing, from 0 to t_end, equal to summary.json's output_times
    assert_eq!(fl.times[0], 0.0);
    assert!(fl.times.windows(2).all(|w| w[1] > w[0]), "/time not increasing: {:?}", fl.times);
    let last = fl.times[nt - 1];
    assert!((last - t_end).abs() <= 1e-12, "/time ends at {last}, t_end {t_end}");
    let s = run.summary();
    let ot: Vec<f64> =
        s["output_times"].as_array().expect("output_times").iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(ot.len(), nt, "output_times {ot:?} vs /time {:?}", fl.times);
    for (a, b) in ot.iter().zip(&fl.times) {
        assert!(close(*a, *b, 1e-14, 0.0), "output_times {ot:?} vs /time {:?}", fl.times);
    }
    fl
}

/// fields.xmf parses as XML; it is a temporal collection with one uniform grid per output time
/// (Time values = /time), and every HDF reference names a dataset of fields.h5 with the shape
/// given in `Dimensions`.
fn check_xdmf(run: &Run, fl: &Fields) {
    let path = run.out.join("fields.xmf");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    let opts = roxmltree::ParsingOptions { allow_dtd: true, ..Default::default() };
    let doc = roxmltree::Document::parse_with_options(&text, opts)
        .unwrap_or_else(|e| panic!("{} is not XML: {e}", path.display()));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "Xdmf");
    let collection = root
        .descendants()
        .find(|n| n.has_tag_name("Grid") && n.attribute("CollectionType") == Some("Temporal"))
        .expect("a temporal collection");
    let grids: Vec<_> = collection.children().filter(|n| n.has_tag_name("Grid")).collect();
    assert_eq!(grids.len(), fl.times.len(), "one <Grid> per output time");
    let mut attributes = 0;
    for (g, t) in grids.iter().zip(&fl.times) {
        let tv: f64 = g
            .children()
            .find(|n| n.has_tag_name("Time"))
            .and_then(|n| n.attribute("Value"))
            .expect("<Time Value=..>")
            .parse()
            .unwrap();
        assert!(close(tv, *t, 1e-14, 0.0), "grid time {tv}, /time {t}");
        let names: Vec<&str> = g
            .children()
            .filter(|n| n.has_tag_name("Attribute"))
            .filter_map(|n| n.attribute("Name"))
            .collect();
        // the documented fields, first, in this order (more may follow, e.g. H)
        assert!(names.len() >= 4 && names[..4] == ["phi", "v", "xi", "u"], "attributes {names:?}");
        attributes += names.len();
    }
    let mut refs = 0;
    for item in
        doc.descendants().filter(|n| n.has_tag_name("DataItem") && n.attribute("Format") == Some("HDF"))
    {
        let r = item.text().unwrap_or("").trim();
        let (file, dataset) = r.split_once(':').unwrap_or_else(|| panic!("HDF reference `{r}`"));
        assert_eq!(file, "fields.h5");
        let shape = match fl.shapes.get(dataset) {
            Some(s) => s.clone(),
            None => {
                let f = hdf5::File::open(run.out.join("fields.h5")).unwrap();
                let d = f
                    .dataset(dataset)
                    .unwrap_or_else(|e| panic!("fields.xmf references {dataset}, not in fields.h5: {e}"));
                d.shape()
            }
        };
        let dims: Vec<usize> =
            item.attribute("Dimensions").unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect();
        assert_eq!(dims, shape, "Dimensions of {dataset}");
        refs += 1;
    }
    // cells, vertices and one per attribute of each grid
    assert_eq!(refs, 2 + attributes);
}

/// The max over rows of the max over columns of |a − b| / (1e-8·max(|a|, |b|) + floor): ≤ 1 when
/// the diagnostics agree to 1e-8 relative. Floors: t, dt and phase_volume 1e-12; φ and
/// xi_error_max 1e-10 (values near 0 carry no relative meaning). Iteration counts and wall time
/// are not compared (block-Jacobi iterates differently on 2 ranks).
fn compare_ranks(a: &Diagnostics, b: &Diagnostics) {
    assert_eq!(a.header, b.header);
    assert_eq!(a.rows.len(), b.rows.len(), "number of accepted steps on 1 and 2 ranks");
    assert_eq!(a.col("step"), b.col("step"));
    let mut worst = (0.0f64, String::new());
    for (col, floor) in [
        ("t", 1e-12),
        ("dt", 1e-12),
        ("phi_min", 1e-10),
        ("phi_max", 1e-10),
        ("phase_volume", 1e-12),
        ("xi_error_max", 1e-10),
        ("nonfinite", 0.0),
    ] {
        for (i, (x, y)) in a.col(col).into_iter().zip(b.col(col)).enumerate() {
            let r = (x - y).abs() / (1e-8 * x.abs().max(y.abs()) + floor).max(1e-300);
            if r > worst.0 {
                worst = (r, format!("{col} row {i}: 1 rank {x:e}, 2 ranks {y:e}"));
            }
        }
    }
    eprintln!("largest 1-vs-2-rank difference (in units of the tolerance): {:.3e} at {}", worst.0, worst.1);
    assert!(worst.0 <= 1.0, "1 and 2 ranks differ: {}", worst.1);
}

// ------------------------------------------------------------------------------------------------
// Exact translation
// ------------------------------------------------------------------------------------------------

/// ξ = x − c t is exact for Q1 in space and BDF2 in time: xi_error_max < 1e-9 at every accepted
/// step (measured with SUPG, the default: ≤ 2.3e-15 on 1 rank, ≤ 8.1e-15 on 2 ranks; SUPG keeps
/// it exact because its strong residual vanishes for the exact solution).
fn check_translation_exact(run: &Run) {
    let d = run.diagnostics();
    check_diagnostics(&d, TR_T_END);
    let xi = d.col("xi_error_max");
    let worst = xi.iter().cloned().fold(0.0, f64::max);
    eprintln!("translation on {} ranks: {} steps, max xi_error_max {worst:e}", run.ranks, d.rows.len() - 1);
    for (i, e) in xi.iter().enumerate() {
        assert!(*e < 1e-9, "step {i}: xi_error_max {e:e} >= 1e-9");
    }
    // phase volume at t = 0 is ∫φ₀ (measured relative difference 1.5e-4, from the Q1
    // interpolation and quadrature of φ₀; tolerance 1e-3)
    let (v0, v1) = (d.first("phase_volume"), d.last("phase_volume"));
    let exact = disc_phase_volume(TR_DISC.0, TR_DISC.1, TR_W, 2000);
    assert!(((v0 - exact) / exact).abs() < 1e-3, "phase_volume(0) = {v0}, ∫φ₀ = {exact}");
    // ∫φ is not conserved exactly: the φ tail flows through the boundary (exactly +1.8e-3 by
    // t_end), and at the inflow side x = 0 φ has no boundary condition, so its values there
    // drift (formulation §5 assumes v·n = 0 on ∂Ω). Measured relative change by t_end −8.8e-3
    // with SUPG (the default; −3.2e-3 with `stabilization: none`), almost all of it from the
    // inflow boundary: |φ − φ_exact| ≤ 0.047 on x = 0 (Galerkin 0.022), ≤ 0.016 inside
    // (Galerkin 0.018) → tolerance 1.5e-2
    eprintln!(
        "translation: phase_volume(0) = {v0:.6e} (∫φ₀ = {exact:.6e}), relative change by t_end {:.3e}",
        (v1 - v0) / v0
    );
    assert!(((v1 - v0) / v0).abs() < 1.5e-2, "phase volume {v0} → {v1}");
    check_summary(run, TR_T_END, "test-translate");
}

#[test]
fn translation_xi_exact_1_rank() {
    check_translation_exact(translate(1));
}

#[test]
fn translation_xi_exact_2_ranks() {
    check_translation_exact(translate(2));
}

/// The step adaptor's local-error columns (README "Output"): on the translation, whose ξ = x − c t
/// BDF2 and Q1 integrate exactly, `lte_xi` is round-off (< 1e-9; measured ≤ 3e-12) while φ's
/// estimate is what the adaptor controls (`lte_phi` ≥ 0.1 after the first step; measured
/// 0.2–10 under the RMS norm); the fields' maxima and the regions' are the same maximum; the disc
/// (w = 1.5 cells) has no node with φ ≥ 0.999, so `lte_solid` is 0; step 0 has no error (0); and
/// 1 and 2 ranks give the same columns to 1e-6.
#[test]
fn the_local_error_columns_say_what_sets_the_step() {
    let (one, two) = (translate(1).diagnostics(), translate(2).diagnostics());
    let fields = ["lte_phi", "lte_xi"];
    let regions = ["lte_solid", "lte_interface", "lte_background"];
    for c in fields.iter().chain(&regions) {
        assert_eq!(one.col(c)[0], 0.0, "{c} at step 0");
        for (i, (a, b)) in one.col(c).iter().zip(two.col(c)).enumerate() {
            // ξ's estimate is round-off: compared to 1e-9
            assert!(close(*a, b, 1e-6, 1e-9), "{c} row {i}: 1 rank {a:e}, 2 ranks {b:e}");
        }
    }
    for i in 1..one.rows.len() {
        let at = |c: &str| one.col(c)[i];
        assert!(at("lte_xi") < 1e-9, "row {i}: lte_xi {:e}", at("lte_xi"));
        assert!(at("lte_phi") >= 0.1 || i == 1, "row {i}: lte_phi {:e}", at("lte_phi"));
        assert_eq!(at("lte_solid"), 0.0, "row {i}");
        let by_field = fields.iter().map(|c| at(c)).fold(0.0, f64::max);
        let by_region = regions.iter().map(|c| at(c)).fold(0.0, f64::max);
        assert_eq!(by_field, by_region, "row {i}: the largest error by field and by region");
    }
}

/// Under the maximum norm (`-ts_adapt_wnormtype infinity`) the largest column is the adaptor's
/// own weighted error: at most 1 at every accepted step, and near PETSc's target (the basic
/// adaptor's safety 0.9 cubed for BDF2, about 0.73) on the steps it chose freely (measured
/// 0.70–0.81; the last, shortened to land on t_end, 0.22).
#[test]
fn under_the_maximum_norm_the_largest_local_error_is_the_adaptors() {
    let run =
        Run::new("translate-inf", 1, &test_case("translate.yaml"), &["-ts_adapt_wnormtype", "infinity"]);
    let d = run.assert_success().diagnostics();
    let largest: Vec<f64> = (1..d.rows.len()).map(|i| d.col("lte_phi")[i].max(d.col("lte_xi")[i])).collect();
    assert!(largest.iter().all(|&e| e <= 1.0 + 1e-9), "an accepted step above 1: {largest:?}");
    let mut sorted = largest.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    assert!((0.6..=0.9).contains(&median), "median {median} of {largest:?}");
}

/// The fields of the translation run on 2 ranks: readable, consistent, and at every output time
/// and vertex ξ = x − c t, u = x − ξ = c t, v = c (to 1e-9), which also shows that
/// /geometry/vertices and /vertex_fields/* are in the same (parallel) vertex order.
#[test]
fn translation_fields_h5_and_xdmf() {
    let run = translate(2);
    let fl = read_fields(run, TR_T_END, TR_CELLS * TR_CELLS);
    // outputs at 0, 0.15, 0.3, 0.45 and the final time 0.5
    let n_out = (TR_T_END / TR_INTERVAL).ceil() as usize + 1;
    assert_eq!(fl.times.len(), n_out, "/time = {:?}", fl.times);
    for (k, &t) in fl.times.iter().enumerate() {
        let expect = if k + 1 == n_out { TR_T_END } else { k as f64 * TR_INTERVAL };
        assert!(close(t, expect, 1e-12, 1e-15), "output {k} at {t}, expected {expect}");
        let mut worst = 0.0f64;
        for v in 0..fl.nv {
            let x = fl.x(v);
            let (xi, u, vel) = (fl.at("xi", k, v), fl.at("u", k, v), fl.at("v", k, v));
            for c in 0..2 {
                worst = worst
                    .max((xi[c] - (x[c] - TR_C[c] * t)).abs())
                    .max((u[c] - TR_C[c] * t).abs())
                    .max((vel[c] - TR_C[c]).abs());
            }
        }
        assert!(worst < 1e-9, "t = {t}: max |ξ − (x − ct)|, |u − ct|, |v − c| = {worst:e}");
    }
    check_xdmf(run, &fl);
}

// ------------------------------------------------------------------------------------------------
// Rotated disc
// ------------------------------------------------------------------------------------------------

/// One full turn of a rigid rotation on the 32 × 32 mesh (h = 1/32): the solution must return
/// to the initial one.
///
/// Measured with SUPG, the default (1 and 2 ranks agree to 1e-10): 84 steps, no rejected step;
/// |phase_volume(1) − phase_volume(0)| / phase_volume(0) = 1.21e-2 → tolerance 2.5e-2 (the
/// volume swings with the quarter turn, up to 1.9e-2 during the turn, as the φ tail passes the
/// parts of ∂Ω where the rotation flows in and φ has no boundary condition; with
/// `stabilization: none`: 4.96e-3 at t_end, up to 1.30e-2 during the turn);
/// xi_error_max(t_end) = 6.40e-3 = 0.21 h → tolerance 0.4 h (Galerkin 0.18 h);
/// max over all steps of xi_error_max = 7.53e-3 = 0.24 h → tolerance 0.5 h (Galerkin 0.22 h);
/// φ in [-0.103, 0.936] over all steps, the minimum at the corners of Ω (Galerkin
/// [-0.101, 0.936]) → checked within [-0.2, 1.2].
fn check_rotation(run: &Run) {
    let d = run.diagnostics();
    check_diagnostics(&d, ROT_T_END);
    let (v0, v1) = (d.first("phase_volume"), d.last("phase_volume"));
    let drift = ((v1 - v0) / v0).abs();
    let xi_end = d.last("xi_error_max");
    let xi_max = d.col("xi_error_max").into_iter().fold(0.0, f64::max);
    let phi_lo = d.col("phi_min").into_iter().fold(f64::INFINITY, f64::min);
    let phi_hi = d.col("phi_max").into_iter().fold(f64::NEG_INFINITY, f64::max);
    eprintln!(
        "rotation on {} ranks: {} steps, volume drift {drift:.3e}, xi_error_max end {xi_end:.3e} = {:.3} h, max {xi_max:.3e} = {:.3} h, phi in [{phi_lo:.3}, {phi_hi:.3}]",
        run.ranks,
        d.rows.len() - 1,
        xi_end / ROT_H,
        xi_max / ROT_H
    );
    assert!(
        drift < 2.5e-2,
        "phase volume drift {drift:e} over one turn (measured 1.21e-2, tolerance 2.5e-2)"
    );
    assert!(xi_end < 0.4 * ROT_H, "xi_error_max at t_end {xi_end:e} >= 0.4 h (measured 0.21 h)");
    assert!(xi_max < 0.5 * ROT_H, "xi_error_max {xi_max:e} >= 0.5 h at some step (measured 0.24 h)");
    assert!(phi_lo >= -0.2 && phi_hi <= 1.2, "phi in [{phi_lo}, {phi_hi}]");
    // phase_volume(0) = ∫φ₀ (measured relative difference 8.6e-5; tolerance 1e-3)
    let exact = disc_phase_volume(ROT_DISC.0, ROT_DISC.1, ROT_W, 2000);
    assert!(((v0 - exact) / exact).abs() < 1e-3, "phase_volume(0) = {v0}, ∫φ₀ = {exact}");
    check_summary(run, ROT_T_END, "test-rotate");
}

#[test]
fn rotation_one_turn_1_rank() {
    check_rotation(rotate(1));
}

#[test]
fn rotation_one_turn_2_ranks() {
    check_rotation(rotate(2));
}

/// The fields of the rotation run on 1 rank: readable and consistent; v is the rigid rotation
/// at every vertex; the φ-weighted centroid of the disc (weights max(φ, 0) at the vertices)
/// follows the rotation of its initial position: after a quarter turn, half a turn, three
/// quarters and a full turn it is within 0.25 h of the exact position (measured ≤ 0.22 h with
/// SUPG, the default, ≤ 0.12 h with `stabilization: none`; the difference is the positive φ
/// that drifts in at the corners of Ω, where the rotation flows in and φ has no boundary
/// condition: weighting only vertices within 0.4 of the centre, both give 0.15 h).
#[test]
fn rotation_fields_follow_the_rotation() {
    let run = rotate(1);
    let fl = read_fields(run, ROT_T_END, ROT_CELLS * ROT_CELLS);
    assert_eq!(fl.times.len(), 5, "/time = {:?}", fl.times);
    let centroid = |k: usize| {
        let (mut w, mut cx, mut cy) = (0.0, 0.0, 0.0);
        for v in 0..fl.nv {
            let p = fl.at("phi", k, v)[0].max(0.0);
            let x = fl.x(v);
            w += p;
            cx += p * x[0];
            cy += p * x[1];
        }
        [cx / w, cy / w]
    };
    let c0 = centroid(0);
    assert!(
        (c0[0] - 0.5).abs() < 0.1 * ROT_H && (c0[1] - 0.72).abs() < 0.1 * ROT_H,
        "initial centroid {c0:?}"
    );
    let mut worst = 0.0f64;
    for (k, &t) in fl.times.iter().enumerate() {
        let a = ROT_OMEGA * t;
        let (dx, dy) = (c0[0] - ROT_CENTER[0], c0[1] - ROT_CENTER[1]);
        let exact =
            [ROT_CENTER[0] + a.cos() * dx - a.sin() * dy, ROT_CENTER[1] + a.sin() * dx + a.cos() * dy];
        let c = centroid(k);
        let err = (c[0] - exact[0]).hypot(c[1] - exact[1]);
        eprintln!("t = {t}: centroid {c:?}, exact {exact:?}, error {:.3} h", err / ROT_H);
        worst = worst.max(err);
        assert!(err < 0.25 * ROT_H, "t = {t}: centroid {c:?} is {:.3} h from {exact:?}", err / ROT_H);
        let mut vmax = 0.0f64;
        for v in 0..fl.nv {
            let x = fl.x(v);
            let vel = fl.at("v", k, v);
            let ex = [-ROT_OMEGA * (x[1] - ROT_CENTER[1]), ROT_OMEGA * (x[0] - ROT_CENTER[0])];
            vmax = vmax.max((vel[0] - ex[0]).abs()).max((vel[1] - ex[1]).abs());
        }
        assert!(vmax < 1e-9, "t = {t}: |v − ω × (x − c)| = {vmax:e}");
    }
    eprintln!("worst centroid error {:.3} h", worst / ROT_H);
    check_xdmf(run, &fl);
}

// ------------------------------------------------------------------------------------------------
// 1 rank == 2 ranks
// ------------------------------------------------------------------------------------------------

/// Formulation §9 "Parallel": the same case on 1 and 2 ranks gives the same diagnostics to
/// solver tolerance (same steps; t, dt, φ range, phase volume, xi_error_max to 1e-8 relative;
/// measured ≤ 5e-11).
#[test]
fn rotation_same_on_1_and_2_ranks() {
    compare_ranks(&rotate(1).diagnostics(), &rotate(2).diagnostics());
}

#[test]
fn translation_same_on_1_and_2_ranks() {
    compare_ranks(&translate(1).diagnostics(), &translate(2).diagnostics());
}

// ------------------------------------------------------------------------------------------------
// Command line reaching the run
// ------------------------------------------------------------------------------------------------

/// PETSc options on the command line override the case's `petsc:` section, and `--set`
/// overrides a case value. With the case's exact (LU) block solver GMRES needs one iteration
/// per Newton iteration on 1 rank; `-sub_pc_type jacobi` on the command line must make it need
/// many more. `--set time.t_end=0.2` must end the run (and the summary's case) at 0.2.
#[test]
fn command_line_overrides_case() {
    let base = translate(1).diagnostics();
    let (snes, ksp) = (base.col("snes_its"), base.col("ksp_its"));
    for i in 1..base.rows.len() {
        assert!(
            ksp[i] <= snes[i],
            "step {i}: {} linear iterations for {} Newton iterations with LU blocks",
            ksp[i],
            snes[i]
        );
    }
    let run = Run::new(
        "override-n1",
        1,
        &test_case("translate.yaml"),
        &["--set", "time.t_end=0.2", "-sub_pc_type", "jacobi"],
    );
    run.assert_success();
    let d = run.diagnostics();
    check_diagnostics(&d, 0.2);
    let (snes, ksp) = (d.col("snes_its").iter().sum::<f64>(), d.col("ksp_its").iter().sum::<f64>());
    assert!(
        ksp > 5.0 * snes,
        "-sub_pc_type jacobi did not take effect: {ksp} linear for {snes} Newton iterations"
    );
    let s = run.summary();
    assert_eq!(s["complete"], true);
    assert_eq!(s["case"]["time"]["t_end"].as_f64(), Some(0.2));
    assert!(d.col("xi_error_max").iter().all(|&e| e < 1e-9));
}

/// A run that stops before t_end (here: `time.max_steps` = 3) exits with 1, says so on stderr,
/// and leaves summary.json with complete = false and the diagnostics of the steps it took.
#[test]
fn incomplete_run_exits_1() {
    let run = Run::new("incomplete-n2", 2, &test_case("translate.yaml"), &["--set", "time.max_steps=3"]);
    assert_eq!(run.proc.code, Some(1), "{}", run.proc.dump());
    let errs = run.proc.error_lines();
    assert_eq!(errs.len(), 1, "one error line (rank 0 only): {}", run.proc.dump());
    assert!(errs[0].starts_with("error: run incomplete: "), "{}", errs[0]);
    assert!(errs[0].contains("max_steps"), "{}", errs[0]);
    let s = run.summary();
    assert_eq!(s["complete"], false);
    assert!(s["reason"].as_str().unwrap().contains("max_steps"), "{s:#}");
    assert_eq!(s["steps"], 3);
    let d = run.diagnostics();
    assert_eq!(d.col("step"), vec![0.0, 1.0, 2.0, 3.0]);
    assert!(d.last("t") < TR_T_END);
    assert!(run.out.join("fields.h5").exists() && run.out.join("fields.xmf").exists());
}

// ------------------------------------------------------------------------------------------------
// Shipped cases
// ------------------------------------------------------------------------------------------------

/// cases/translate_disc.yaml runs to the end on 2 ranks (~1 s) with ξ exact (< 1e-9 at every
/// step; measured 1.5e-12), as cases/README.md says. (cases/rotate_disc.yaml takes ~80 s on 2
/// ranks and is only validated, by `check`, in tests/cli.rs.)
#[test]
fn shipped_translate_disc_runs() {
    let case = repo().join("cases").join("translate_disc.yaml");
    let run = Run::new("shipped-translate-disc-n2", 2, Path::new(&case), &[]);
    run.assert_success();
    let d = run.diagnostics();
    check_diagnostics(&d, 1.0);
    assert!(d.col("xi_error_max").iter().all(|&e| e < 1e-9), "{:?}", d.col("xi_error_max"));
    check_summary(&run, 1.0, "translate-disc");
}

// ------------------------------------------------------------------------------------------------
// Variants of the translation case
// ------------------------------------------------------------------------------------------------

/// `time.adaptive: false` with a step that does not divide t_end (0.03 into 0.5): the run ends
/// exactly at t_end after ceil(t_end / dt) = 17 steps, ξ still exact, all steps but the last
/// two (which PETSc shortens to land on t_end; measured 0.025 each) of size dt.
#[test]
fn translation_fixed_step_2_ranks() {
    let run = Run::new(
        "fixed-step-n2",
        2,
        &test_case("translate.yaml"),
        &["--set", "time.adaptive=false", "--set", "time.dt=0.03"],
    );
    run.assert_success();
    let d = run.diagnostics();
    check_diagnostics(&d, TR_T_END);
    assert_eq!(d.header.join(","), CSV_HEADER_FIXED_STEP);
    assert_eq!(d.rows.len() - 1, 17, "steps: {:?}", d.col("t"));
    let dt = d.col("dt");
    for (i, &h) in dt.iter().enumerate().skip(1) {
        if i + 2 < dt.len() {
            assert!(close(h, 0.03, 1e-12, 0.0), "step {i}: dt {h}");
        } else {
            assert!(h > 0.0 && h <= 0.03 * (1.0 + 1e-12), "step {i}: dt {h}");
        }
    }
    assert!(d.col("xi_error_max").iter().all(|&e| e < 1e-9));
    check_summary(&run, TR_T_END, "test-translate");
}

/// `output.fields: false`: no fields.h5 / fields.xmf, summary output_times is null, the run
/// is otherwise the same (same steps and final diagnostics as with fields).
#[test]
fn translation_without_fields() {
    let run = Run::new("no-fields-n1", 1, &test_case("translate.yaml"), &["--set", "output.fields=false"]);
    run.assert_success();
    let mut files: Vec<String> = std::fs::read_dir(&run.out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files, ["diagnostics.csv", "summary.json"]);
    let s = run.summary();
    assert!(s["output_times"].is_null(), "{s:#}");
    let (d, base) = (run.diagnostics(), translate(1).diagnostics());
    assert_eq!(d.rows.len(), base.rows.len());
    for c in ["t", "phase_volume", "phi_min", "phi_max"] {
        assert!(close(d.last(c), base.last(c), 1e-12, 1e-15), "{c}: {} vs {}", d.last(c), base.last(c));
    }
    check_summary(&run, TR_T_END, "test-translate");
}
