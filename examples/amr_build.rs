//! Benchmark: the cost of building and re-adapting the quadtree (pure Rust, rank 0), for a 64²
//! base with 5 levels around a disc of radius 0.3 (interface width 2 finest cells, buffer 4,
//! interior at level 2). Prints cells, vertices, hanging vertices and the time of each stage.
//!
//!     cargo run --release --example amr_build
use rmt_petsc::amr::{adapt_to_function, mark, transfer, Balance, Forest, MarkParams, Topology};
use std::time::Instant;

fn disc(w: f64) -> impl Fn([f64; 2]) -> f64 {
    move |x| {
        let r = ((x[0] - 0.5).powi(2) + (x[1] - 0.5).powi(2)).sqrt();
        0.5 * (1.0 - ((r - 0.3) / (2.0 * w)).tanh())
    }
}

fn main() {
    let (cells, levels, buffer) = (64u32, 5u8, 4u32);
    let h = 1.0 / (cells << levels) as f64;
    let p =
        MarkParams { levels, eps_a: 0.05, buffer, interior_level: Some(2), interface: true, regions: vec![] };
    let t = Instant::now();
    let f = adapt_to_function([cells; 2], [0.0; 2], [1.0; 2], &p, Balance::Edge, usize::MAX, disc(2.0 * h))
        .expect("initial adaptation");
    let initial = t.elapsed();
    let corner =
        adapt_to_function([cells; 2], [0.0; 2], [1.0; 2], &p, Balance::Corner, usize::MAX, disc(2.0 * h))
            .expect("corner-balanced adaptation");
    println!(
        "initial adaptation: {} cells edge-balanced ({initial:?}), {} corner-balanced",
        f.leaves.len(),
        corner.leaves.len()
    );
    // the disc moves 3 finest cells: mark on the old mesh, rebuild, transfer one field
    let topo = Topology::new(&f);
    let phi: Vec<f64> = topo.coords.iter().map(|x| disc(2.0 * h)([x[0] - 3.0 * h, x[1]])).collect();
    let t = Instant::now();
    let target = mark(&f, &topo, &phi, &p);
    let t_mark = t.elapsed();
    let t = Instant::now();
    let g = Forest::build(f.cells, f.lower, f.upper, levels, Balance::Edge, usize::MAX, |l| target.level(l))
        .expect("re-adaptation");
    let t_build = t.elapsed();
    let t = Instant::now();
    let tg = Topology::new(&g);
    let t_topo = t.elapsed();
    let t = Instant::now();
    let dag = tg.dag();
    let t_dag = t.elapsed();
    let t = Instant::now();
    let moved = transfer(&f, &topo, &phi, 1, &g, &tg);
    let t_transfer = t.elapsed();
    assert_eq!(moved.len(), tg.lattice.len());
    assert_eq!(dag.num_points[2] as usize, g.leaves.len());
    println!(
        "re-adaptation: {} cells, {} vertices ({} hanging), {} edges; mark {t_mark:?}, build {t_build:?}, \
         topology {t_topo:?}, DAG {t_dag:?}, transfer of 1 field {t_transfer:?}",
        g.leaves.len(),
        tg.lattice.len(),
        tg.hanging.len(),
        tg.edges.len(),
    );
}
