//! Benchmark: the element kernel alone (pure Rust, no PETSc): time per cell of the residual and
//! of the Jacobian (the Jacobian pass skips the residual terms, and adds the pattern's pairs
//! of the element matrix by runs, as the solver's does) with the terms a case's scene assembles, on a
//! cell that straddles the interface with a stretched map and on a background cell (φ = 0).
//! Prints ns per cell for each, their ratio, and the terms.
//!
//!     cargo run --release --example kernel_bench [CASE.yaml] [cells]
//!
//! (default `tests/cases/bar.yaml`, 200000 cells, in 20 rounds: the fastest round is printed).
use rmt_petsc::fem::assemble::Workspace;
use rmt_petsc::fem::assemble::{compressed_runs, element_accumulate};
use rmt_petsc::fem::{ElementKind, Geometry, Pointwise};
use rmt_petsc::problem::Term;
use rmt_petsc::scene::Scene;
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).map_or("tests/cases/bar.yaml", |s| s.as_str());
    let cells: usize = args.get(2).map_or(200_000, |s| s.parse().expect("cells: a number"));
    let case = rmt_petsc::case::load(std::path::Path::new(path), &[]).unwrap_or_else(|e| panic!("{e}"));
    let scene = Scene::from_case(&case);
    let nc: usize = scene.layout.components.iter().sum();
    let (mut full, mut reduced): (Vec<&dyn Pointwise>, Vec<&dyn Pointwise>) = (Vec::new(), Vec::new());
    for t in &scene.terms {
        match t {
            Term::Full(p) => full.push(p.as_ref()),
            Term::Reduced(p) => reduced.push(p.as_ref()),
        }
    }
    let kind = ElementKind::Quad4;
    let h = 0.01;
    let xe = [[0.5, 0.2], [0.5 + h, 0.2], [0.5 + h, 0.2 + h], [0.5, 0.2 + h]];
    let geo_f = Geometry::new(kind, &kind.quadrature(), &xe).expect("cell");
    let geo_r = Geometry::new(kind, &kind.reduced_quadrature(), &xe).expect("cell");
    let ndof = 4 * nc;
    let mut ws = Workspace::new(nc);
    ws.set_pattern(full.iter().chain(&reduced).fold(0, |m, t| m | t.couplings(nc)));
    // the solver adds a cell's element matrix into the matrix's entries by runs; here into
    // the compressed element matrix itself
    let runs = compressed_runs(nc, 4, ws.pattern());
    let (mut re, mut ke) = (vec![0.0; ndof], vec![0.0; ndof * ndof]);
    // ns per cell of the residual and of the Jacobian on the state `ue`
    let mut time_cell = |ue: &[f64]| {
        let ue_t: Vec<f64> = ue.iter().map(|u| 0.1 * u).collect();
        // the fastest of 20 rounds: a shared machine's interruptions only slow some of them
        let rounds = 20;
        let mut round = |jacobian: bool| {
            let t = Instant::now();
            for _ in 0..cells / rounds {
                re.iter_mut().for_each(|v| *v = 0.0);
                for (geo, terms) in [(&geo_f, &full), (&geo_r, &reduced)] {
                    if terms.is_empty() {
                        continue;
                    }
                    let r = (!jacobian).then_some(&mut re[..]);
                    element_accumulate(geo, terms, &mut ws, 0.1, ue, &ue_t, 150.0, r, jacobian)
                        .expect("in domain");
                }
                if jacobian {
                    ws.add_element_matrix(4, &runs, &mut ke, None).expect("declared couplings");
                }
                black_box((&re, &ke));
            }
            t.elapsed().as_secs_f64() / (cells / rounds) as f64 * 1e9
        };
        let mut time = |jacobian: bool| (0..rounds).map(|_| round(jacobian)).fold(f64::INFINITY, f64::min);
        (time(false), time(true))
    };
    // across the interface: φ from 0.3 to 0.9 (every gate open), ξ a 10 % stretch, v and ρ
    // nonzero; in the background (most of a mesh's cells): the same with φ = 0
    let mut ue = vec![0.0; 4 * nc];
    let mut timed = Vec::new();
    for phi in [true, false] {
        for (a, x) in xe.iter().enumerate() {
            let u = &mut ue[a * nc..(a + 1) * nc];
            u[0] = if phi { 0.3 + 0.6 * (x[1] - 0.2) / h } else { 0.0 };
            u[1] = 0.1 + x[0];
            u[2] = -0.05 * x[1];
            u[3] = x[0] / 1.1;
            u[4] = x[1] * 1.05;
            if nc > 5 {
                u[5] = 900.0;
            }
        }
        timed.push(time_cell(&ue));
    }
    let pairs = ws.pattern().count_ones();
    println!(
        "case {path}: {} full-rule and {} one-point terms, {nc} components, {pairs} of {} component pairs coupled",
        full.len(),
        reduced.len(),
        nc * nc
    );
    println!("effects: {}", scene.effects.join(", "));
    for ((r, j), cell) in timed.iter().zip(["interface", "background"]) {
        println!("{cell} cell: residual {r:.0} ns, Jacobian {j:.0} ns, ratio {:.2}", j / r);
    }
}
