//! The Eulerian method's mesh in time (formulation §10): re-adaptation as the interface moves,
//! with the state transferred onto the new mesh.
//!
//! Rank 0 keeps the forest of the current mesh. An adaptation gathers the state's nodal values
//! there (keyed by their exact lattice points), marks the new forest from φ, builds it, transfers
//! every field (Q1 interpolation in the old leaf: exact where a cell is refined, injection where
//! it is coarsened; [`crate::amr::transfer`]), makes the new distributed mesh and sends each rank
//! the values at its vertices. Each local cell also learns from rank 0 whether it lies within
//! half the buffer of the band's edge, so that after every step each rank can tell, from its own
//! cells, whether the interface has come that near ([`Adaptive::near_edge`]).
use crate::amr::{self, Balance, Forest, MarkParams, Target, Topology};
use crate::mesh::{Mesh, Tree};
use mpi::topology::SimpleCommunicator;

/// The adaptive mesh's settings and rank 0's forest.
pub(super) struct Adaptive {
    pub params: MarkParams,
    pub max_cells: usize,
    /// Re-adapt every `interval` of simulated time.
    pub interval: Option<f64>,
    /// Re-adapt when the interface nears its band's edge.
    pub follow: bool,
    /// The current mesh's forest and topology (rank 0 only).
    pub tree: Option<Tree>,
    /// Per local cell: within half the buffer of the band's edge (or coarser than the finest).
    pub near_edge: Vec<bool>,
}

impl Adaptive {
    pub fn new(
        a: &crate::case::Adapt,
        tree: Option<Tree>,
        mesh: &Mesh,
        world: &SimpleCommunicator,
    ) -> Adaptive {
        let mut ad = Adaptive {
            params: a.mark_params(),
            max_cells: a.max_cells as usize,
            interval: a.interval,
            follow: a.follows(),
            tree,
            near_edge: vec![],
        };
        ad.near_edge = ad.edge_flags(world, mesh);
        ad
    }

    /// Finest cells this close to a coarser one count as at the band's edge: half the buffer,
    /// so that the interface, which starts `buffer` cells inside, is caught halfway.
    fn margin(&self) -> u32 {
        self.params.buffer.div_ceil(2)
    }

    /// The near-edge flag of each local cell of `mesh`, from rank 0's forest (collective).
    pub fn edge_flags(&self, world: &SimpleCommunicator, mesh: &Mesh) -> Vec<bool> {
        let keys: Vec<u32> = (0..mesh.local_cells()).flat_map(|c| mesh.cell_lattice(c)).collect();
        let margin = self.margin();
        let tree = self.tree.as_ref();
        let flags = crate::comm::ask_root(world, &keys, 2, 1, |all| {
            let Some(tree) = tree else { return vec![1.0; all.len() / 2] };
            let f = &tree.forest;
            let edge = edge_target(f, margin);
            all.chunks_exact(2)
                .map(|p| {
                    let (k, _) = f.locate([p[0] as u64, p[1] as u64], f.levels + 1);
                    if edge.level(&f.leaves[k]) > 0 {
                        1.0
                    } else {
                        0.0
                    }
                })
                .collect()
        });
        flags.iter().map(|&x| x > 0.5).collect()
    }

    /// The next scheduled adaptation after `t`.
    pub fn next_time(&self, t: f64) -> Option<f64> {
        let dt = self.interval?;
        let k = (t / dt * (1.0 + 1e-12) + 1e-9).floor() + 1.0;
        Some(k * dt)
    }
}

/// The forest whose leaves are `leaves` (`(level, i, j)`, a checkpoint's) over the base grid
/// `cells` with `a`'s levels: each leaf is refined until it is one of them; refused unless the
/// result is exactly that set (a checkpoint of another case or a damaged one).
pub(super) fn forest_of_leaves(
    cells: [u32; 2],
    lower: [f64; 2],
    upper: [f64; 2],
    a: &crate::case::Adapt,
    leaves: &[[u32; 3]],
) -> Result<Forest, String> {
    use crate::amr::Leaf;
    let want: std::collections::HashSet<Leaf> =
        leaves.iter().map(|&[level, i, j]| Leaf { level: level as u8, i, j }).collect();
    let levels = a.levels as u8;
    let forest = Forest::build(cells, lower, upper, levels, Balance::Edge, usize::MAX, |l| {
        if want.contains(l) {
            l.level
        } else {
            l.level + 1
        }
    })
    .map_err(|e| e.to_string())?;
    let got: std::collections::HashSet<Leaf> = forest.leaves.iter().copied().collect();
    if got != want {
        return Err(format!(
            "its {} leaves do not form a balanced forest of mesh.cells {cells:?} with {levels} levels ({} leaves rebuilt)",
            want.len(),
            got.len()
        ));
    }
    Ok(forest)
}

/// Boxes over every leaf coarser than the finest, widened by `margin` finest cells: a leaf they
/// overlap is near the band's edge (a coarser leaf overlaps its own box).
fn edge_target(forest: &Forest, margin: u32) -> Target {
    let mut t = Target::new(forest.cells, forest.levels);
    let m = margin as i64;
    for l in forest.leaves.iter().filter(|l| l.level < forest.levels) {
        let (lo, hi) = l.lattice_box(forest.levels);
        t.add_box([lo[0] as i64 - m, lo[1] as i64 - m], [hi[0] as i64 + m, hi[1] as i64 + m], forest.levels);
    }
    t
}

/// On rank 0: the new tree marked from the old state and the state transferred onto it.
pub(super) struct Rebuilt {
    /// `None`: the new forest is the old one (nothing to do).
    pub tree: Option<Tree>,
    /// `nc` values per vertex of the new topology.
    pub values: Vec<f64>,
}

/// Rank 0's part of an adaptation: the old nodal values (`keys` the lattice points of every
/// rank's owned, non-hanging vertices, `values` their `nc` values, in the same order) onto the
/// old topology, the new forest marked from component `phi` and the transfer.
pub(super) fn rebuild(
    ad: &Adaptive,
    keys: &[u32],
    values: &[f64],
    nc: usize,
    phi: usize,
) -> Result<Rebuilt, String> {
    let tree = ad.tree.as_ref().ok_or("rank 0 has no forest")?;
    let (f, topo) = (&tree.forest, &tree.topo);
    let nv = topo.lattice.len();
    let mut old = vec![0.0; nv * nc];
    let mut seen = vec![false; nv];
    for (p, vals) in keys.chunks_exact(2).zip(values.chunks_exact(nc)) {
        let k = topo
            .vertex_at([p[0], p[1]])
            .ok_or_else(|| format!("a mesh vertex at lattice point {p:?} is not in the forest"))?;
        old[k * nc..(k + 1) * nc].copy_from_slice(vals);
        seen[k] = true;
    }
    let hanging = topo.is_hanging();
    if let Some(k) = (0..nv).find(|&k| !seen[k] && !hanging[k]) {
        return Err(format!("no rank sent the value at lattice point {:?}", topo.lattice[k]));
    }
    let phis: Vec<f64> = (0..nv).map(|k| old[k * nc + phi]).collect();
    let target = amr::mark(f, topo, &phis, &ad.params);
    let forest =
        Forest::build(f.cells, f.lower, f.upper, f.levels, Balance::Edge, ad.max_cells, |l| target.level(l))
            .map_err(|e| format!("mesh.adapt: {e}"))?;
    if forest.leaves == f.leaves {
        return Ok(Rebuilt { tree: None, values: vec![] });
    }
    let new_topo = Topology::new(&forest);
    let values = amr::transfer(f, topo, &old, nc, &forest, &new_topo);
    Ok(Rebuilt { tree: Some(Tree { forest, topo: new_topo }), values })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::amr::Leaf;

    /// A 4 × 4 base with one base cell refined to level 2 (2:1 balance refines its neighbours
    /// to level 1): with a margin of 1, the level-2 leaves next to a level-1 leaf are near the
    /// edge, the inner ones are not, and every coarser leaf is.
    #[test]
    fn edge_flags_mark_the_finest_cells_next_to_coarser_ones() {
        let f = Forest::build([4, 4], [0.0, 0.0], [1.0, 1.0], 2, Balance::Edge, usize::MAX, |l: &Leaf| {
            if (l.i >> l.level, l.j >> l.level) == (1, 1) {
                2
            } else {
                0
            }
        })
        .unwrap();
        let t = edge_target(&f, 1);
        let near = |l: &Leaf| t.level(l) > 0;
        for l in f.leaves.iter().filter(|l| l.level < 2) {
            assert!(near(l), "{l:?} is coarser than the finest");
        }
        // the 4 × 4 level-2 leaves of base cell (1, 1) (lattice i, j in 4..8): a margin of 1
        // leaves the inner 2 × 2 away from the edge
        let inner: Vec<_> = f.leaves.iter().filter(|l| l.level == 2 && !near(l)).collect();
        assert_eq!(inner.len(), 4, "{inner:?}");
        assert!(inner.iter().all(|l| (5..7).contains(&l.i) && (5..7).contains(&l.j)));
        // a margin of 2 leaves none
        let t2 = edge_target(&f, 2);
        assert!(f.leaves.iter().all(|l| t2.level(l) > 0));
    }

    #[test]
    fn scheduled_times_are_multiples_of_the_interval() {
        let ad = |interval| Adaptive {
            params: MarkParams {
                levels: 1,
                eps_a: 0.01,
                buffer: 2,
                interior_level: None,
                interface: true,
                regions: vec![],
            },
            max_cells: 100,
            interval,
            follow: true,
            tree: None,
            near_edge: vec![],
        };
        assert_eq!(ad(None).next_time(0.3), None);
        let a = ad(Some(0.05));
        assert!((a.next_time(0.0).unwrap() - 0.05).abs() < 1e-15);
        // at a scheduled time (as TS lands on it, to rounding) the next one is one interval on
        assert!((a.next_time(0.1 - 1e-15).unwrap() - 0.15).abs() < 1e-12);
        assert!((a.next_time(0.1).unwrap() - 0.15).abs() < 1e-12);
        assert!((a.next_time(0.12).unwrap() - 0.15).abs() < 1e-12);
    }
}
