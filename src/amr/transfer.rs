//! Q1 solution transfer between two forests over the same base grid.
//!
//! A new vertex takes the old Q1 field's value at its position: bilinear interpolation in the
//! old leaf containing it, located through the integer lattice (no floating-point search).
//! Where the new mesh is coarser, the new vertex is an old vertex and the interpolation is the
//! old value exactly (injection). Hanging vertices of the new mesh then take the average of
//! their parent-edge ends, which is what the new Q1 space allows there.
use super::quadtree::Forest;
use super::topology::Topology;

/// The value at lattice point `p` (in level `scale`'s lattice) of the Q1 field with nodal
/// `values` (`ncomp` interleaved components per vertex of `topo`; hanging entries must already
/// satisfy the constraints), written to `out[..ncomp]`.
pub fn eval_lattice(
    forest: &Forest,
    topo: &Topology,
    values: &[f64],
    ncomp: usize,
    p: [u64; 2],
    scale: u8,
    out: &mut [f64],
) {
    let (k, [x, y]) = forest.locate(p, scale);
    let v = topo.cells[k];
    let n = [(1.0 - x) * (1.0 - y), x * (1.0 - y), x * y, (1.0 - x) * y];
    for (c, o) in out[..ncomp].iter_mut().enumerate() {
        *o = (0..4).map(|a| n[a] * values[v[a] * ncomp + c]).sum();
    }
}

/// The nodal values on `new_topo` (of `new_forest`) of the Q1 field `old_values` on `old_topo`
/// (of `old_forest`), `ncomp` interleaved components per vertex. The old field's hanging
/// entries are ignored (recomputed from the constraints); the result satisfies the new ones.
///
/// # Panics
/// If the two forests do not share the base grid and box.
pub fn transfer(
    old_forest: &Forest,
    old_topo: &Topology,
    old_values: &[f64],
    ncomp: usize,
    new_forest: &Forest,
    new_topo: &Topology,
) -> Vec<f64> {
    assert!(
        old_forest.cells == new_forest.cells
            && old_forest.lower == new_forest.lower
            && old_forest.upper == new_forest.upper,
        "transfer between forests over different base grids"
    );
    assert_eq!(old_values.len(), old_topo.lattice.len() * ncomp);
    let mut old = old_values.to_vec();
    old_topo.apply_constraints(&mut old, ncomp);
    let hanging = new_topo.is_hanging();
    let mut new = vec![0.0; new_topo.lattice.len() * ncomp];
    for (v, p) in new_topo.lattice.iter().enumerate() {
        if !hanging[v] {
            let p = [p[0] as u64, p[1] as u64];
            eval_lattice(old_forest, old_topo, &old, ncomp, p, new_forest.levels, &mut new[v * ncomp..]);
        }
    }
    new_topo.apply_constraints(&mut new, ncomp);
    new
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::amr::quadtree::tests::point_forest;
    use crate::amr::quadtree::{Balance, Leaf};

    /// A forest strictly finer than `f`: every leaf of `f` refined once more, then balanced.
    fn refinement_of(f: &Forest) -> Forest {
        Forest::build(f.cells, f.lower, f.upper, f.levels + 1, Balance::Edge, usize::MAX, |l: &Leaf| {
            (0..=l.level)
                .rev()
                .find_map(|m| f.find(&l.ancestor(m)).map(|k| f.leaves[k].level + 1))
                .unwrap_or(u8::MAX)
        })
        .unwrap()
    }

    fn nodal(t: &Topology, g: impl Fn([f64; 2]) -> f64) -> Vec<f64> {
        t.coords.iter().map(|x| g(*x)).collect()
    }

    /// Deterministic pseudo-random numbers in [0, 1).
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    fn assert_hanging_averaged(t: &Topology, u: &[f64]) {
        for h in &t.hanging {
            assert_eq!(u[h.vertex], 0.5 * (u[h.ends[0]] + u[h.ends[1]]));
        }
    }

    #[test]
    fn bilinear_fields_transfer_exactly_across_any_adaptation() {
        // x y is in the Q1 space with hanging vertices (linear along every axis-parallel edge).
        let g = |x: [f64; 2]| 0.25 + 1.5 * x[0] - 0.75 * x[1] + 2.0 * x[0] * x[1];
        let a = point_forest(4, 4, 0.3, 0.6, Balance::Edge);
        let b = point_forest(4, 5, 0.7, 0.2, Balance::Corner);
        let base = Forest::uniform([4, 4], [0.0, 0.0], [1.0, 1.0], 4).unwrap();
        let fine = refinement_of(&a);
        let pairs = [(&a, &fine), (&fine, &a), (&a, &b), (&b, &a), (&a, &base), (&base, &b)];
        for (old, new) in pairs {
            let (to, tn) = (Topology::new(old), Topology::new(new));
            let u = transfer(old, &to, &nodal(&to, g), 1, new, &tn);
            for (v, x) in tn.coords.iter().enumerate() {
                assert!((u[v] - g(*x)).abs() < 1e-14, "vertex {v} at {x:?}: {} vs {}", u[v], g(*x));
            }
            assert_hanging_averaged(&tn, &u);
        }
    }

    #[test]
    fn linear_vector_field_on_a_general_box() {
        let g = |x: [f64; 2]| [3.0 - x[0] + 0.5 * x[1], 0.125 * x[0] + x[1]];
        let mk = |x: f64, y: f64, levels| {
            Forest::build([8, 4], [-1.0, 0.0], [3.0, 2.0], levels, Balance::Edge, usize::MAX, |l| {
                let n = (8u32 << l.level) as f64;
                let (cx, cy) = ((x + 1.0) / 4.0 * n, y / 2.0 * (n / 2.0));
                let near = (l.i as f64 - cx).abs() < 2.0 && (l.j as f64 - cy).abs() < 2.0;
                if near {
                    levels
                } else {
                    0
                }
            })
            .unwrap()
        };
        let (old, new) = (mk(0.2, 1.1, 3), mk(2.1, 0.4, 5));
        let (to, tn) = (Topology::new(&old), Topology::new(&new));
        let u0: Vec<f64> = to.coords.iter().flat_map(|x| g(*x)).collect();
        let u = transfer(&old, &to, &u0, 2, &new, &tn);
        for (v, x) in tn.coords.iter().enumerate() {
            let e = g(*x);
            assert!((u[2 * v] - e[0]).abs() < 1e-14 && (u[2 * v + 1] - e[1]).abs() < 1e-14);
        }
    }

    #[test]
    fn any_q1_field_survives_refinement_and_is_injected_back() {
        let a = point_forest(3, 3, 0.45, 0.55, Balance::Edge);
        let fine = refinement_of(&a);
        let (ta, tf) = (Topology::new(&a), Topology::new(&fine));
        let mut seed = 7;
        let mut u: Vec<f64> = (0..ta.lattice.len()).map(|_| lcg(&mut seed)).collect();
        ta.apply_constraints(&mut u, 1);
        let w = transfer(&a, &ta, &u, 1, &fine, &tf);
        assert_hanging_averaged(&tf, &w);
        // The refined field is the same function: compare at points of a finer lattice.
        let scale = fine.levels + 2;
        let n = 3u64 << scale;
        let (mut x, mut y) = ([0.0], [0.0]);
        for _ in 0..2000 {
            let p = [(lcg(&mut seed) * n as f64) as u64, (lcg(&mut seed) * n as f64) as u64];
            eval_lattice(&a, &ta, &u, 1, p, scale, &mut x);
            eval_lattice(&fine, &tf, &w, 1, p, scale, &mut y);
            assert!((x[0] - y[0]).abs() < 1e-14);
        }
        // Back to the coarse mesh: every vertex of it is a vertex of the fine one.
        let back = transfer(&fine, &tf, &w, 1, &a, &ta);
        for (v, p) in ta.lattice.iter().enumerate() {
            let q = [p[0] * 2, p[1] * 2]; // fine.levels = a.levels + 1
            assert_eq!(back[v], w[tf.vertex_at(q).unwrap()]);
            assert_eq!(back[v], u[v]);
        }
    }
}
