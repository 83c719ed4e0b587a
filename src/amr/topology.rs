//! The mesh a forest defines: vertices, cells, edges, hanging vertices, and the DAG arrays that
//! `DMPlexCreateFromDAG` and `DMPlexSetTree` take.
//!
//! Conventions (tested below):
//! - vertices are deduplicated by their integer coordinates in the finest (`levels`) lattice,
//!   numbered in order of first appearance over the leaves;
//! - a cell's vertices are counter-clockwise from the lower-left: SW, SE, NE, NW;
//! - an edge's two vertices go towards increasing coordinates (left to right, bottom to top);
//! - a cell's edges are bottom, right, top, left, i.e. `(v0,v1), (v1,v2), (v2,v3), (v3,v0)` as
//!   traversed counter-clockwise; with the edge direction above the bottom and right edges are
//!   traversed along their cone (orientation 0), the top and left against it (orientation -1,
//!   PETSc's reflection of a segment), so the closure of a cell lists its vertices CCW.
use super::quadtree::Forest;
use super::FastMap;

/// Orientation of a cell's edges (bottom, right, top, left) in its cone: see the module doc.
pub const CELL_EDGE_ORIENTATION: [i32; 4] = [0, 0, -1, -1];

/// A hanging vertex: the midpoint of a leaf's edge whose other side is refined.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Hanging {
    pub vertex: usize,
    /// The parent edge's end vertices; the hanging value is ½ of each.
    pub ends: [usize; 2],
}

/// A coarse edge with both halves present: the relation `DMPlexSetTree` needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EdgeSplit {
    pub coarse: usize,
    /// `halves[0]` contains the coarse edge's first vertex, `halves[1]` its second.
    pub halves: [usize; 2],
    pub midpoint: usize,
}

/// The mesh of a forest, as plain arrays indexed like [`Forest::leaves`] for cells.
#[derive(Clone, Debug)]
pub struct Topology {
    /// Vertex coordinates in the finest lattice.
    pub lattice: Vec<[u32; 2]>,
    /// Vertex coordinates in space.
    pub coords: Vec<[f64; 2]>,
    /// Per cell (leaf), its vertices counter-clockwise: SW, SE, NE, NW.
    pub cells: Vec<[usize; 4]>,
    /// Per edge, its two vertices towards increasing coordinates.
    pub edges: Vec<[usize; 2]>,
    /// Per cell, its edges bottom, right, top, left (orientations [`CELL_EDGE_ORIENTATION`]).
    pub cell_edges: Vec<[usize; 4]>,
    /// Hanging vertices, sorted by vertex.
    pub hanging: Vec<Hanging>,
    /// Split coarse edges, sorted by coarse edge (one per hanging vertex).
    pub splits: Vec<EdgeSplit>,
    vertex_index: FastMap<[u32; 2], usize>,
}

/// The arrays of `DMPlexCreateFromDAG(dm, depth, numPoints, coneSize, cones, coneOrientations,
/// vertexCoords)` for a 2-D mesh (`depth` = 2), and of `DMPlexSetTree`.
///
/// Points are numbered cells `[0, nc)`, vertices `[nc, nc + nv)`, edges `[nc + nv, nc + nv +
/// ne)`: the numbering `DMPlexInterpolate` produces. `DMPlexCreateFromDAG` takes the vertices
/// to be the contiguous run of points with an empty cone and reads `vertexCoords` for them.
#[derive(Clone, Debug, PartialEq)]
pub struct Dag {
    pub depth: i32,
    /// Points per depth: `[vertices, edges, cells]`.
    pub num_points: [i32; 3],
    pub cone_sizes: Vec<i32>,
    pub cones: Vec<i32>,
    pub cone_orientations: Vec<i32>,
    /// `2 × vertices` coordinates, vertex by vertex.
    pub vertex_coords: Vec<f64>,
    /// Tree: the points that have a parent, ascending (the parent section has one dof at each,
    /// offsets in this order), with their parents and child ids (0 and 1: the halves along the
    /// parent's direction; 2: the midpoint). No reference tree is used, so the ids only name the
    /// relationship.
    pub tree_children: Vec<i32>,
    pub tree_parents: Vec<i32>,
    pub tree_child_ids: Vec<i32>,
}

impl Topology {
    /// The mesh of `forest`'s leaves.
    pub fn new(forest: &Forest) -> Topology {
        let n = forest.leaves.len();
        let mut t = Topology {
            lattice: Vec::with_capacity(n + n / 2),
            coords: Vec::new(),
            cells: Vec::with_capacity(n),
            edges: Vec::with_capacity(2 * n),
            cell_edges: Vec::with_capacity(n),
            hanging: Vec::new(),
            splits: Vec::new(),
            vertex_index: FastMap::with_capacity_and_hasher(n + n / 2, Default::default()),
        };
        let mut edge_index: FastMap<[usize; 2], usize> =
            FastMap::with_capacity_and_hasher(2 * n, Default::default());
        for leaf in &forest.leaves {
            let (lo, hi) = leaf.lattice_box(forest.levels);
            let corners = [[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]];
            let v = corners.map(|p| t.vertex_or_insert(p));
            t.cells.push(v);
            let cone = [[v[0], v[1]], [v[1], v[2]], [v[3], v[2]], [v[0], v[3]]];
            let e = cone.map(|c| {
                *edge_index.entry(c).or_insert_with(|| {
                    t.edges.push(c);
                    t.edges.len() - 1
                })
            });
            t.cell_edges.push(e);
        }
        t.coords = t.lattice.iter().map(|p| forest.coordinates(*p)).collect();
        for (coarse, &[a, b]) in t.edges.iter().enumerate() {
            let (pa, pb) = (t.lattice[a], t.lattice[b]);
            // An edge of the finest lattice has no lattice midpoint.
            if pa[0].abs_diff(pb[0]) + pa[1].abs_diff(pb[1]) < 2 {
                continue;
            }
            let mid = [(pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2];
            let Some(&m) = t.vertex_index.get(&mid) else { continue };
            // A vertex at a leaf edge's midpoint is a corner of the finer leaves across it,
            // whose edges are the two halves (2:1 balance: no deeper leaves touch the edge).
            let halves = [edge_index.get(&[a, m]).copied(), edge_index.get(&[m, b]).copied()];
            let [Some(h0), Some(h1)] = halves else {
                unreachable!("a vertex at an edge's midpoint without both half edges")
            };
            t.splits.push(EdgeSplit { coarse, halves: [h0, h1], midpoint: m });
            t.hanging.push(Hanging { vertex: m, ends: [a, b] });
        }
        t.hanging.sort_by_key(|h| h.vertex);
        t
    }

    fn vertex_or_insert(&mut self, p: [u32; 2]) -> usize {
        *self.vertex_index.entry(p).or_insert_with(|| {
            self.lattice.push(p);
            self.lattice.len() - 1
        })
    }

    /// The vertex at finest-lattice point `p`, if there is one.
    pub fn vertex_at(&self, p: [u32; 2]) -> Option<usize> {
        self.vertex_index.get(&p).copied()
    }

    /// Per vertex, whether it is hanging.
    pub fn is_hanging(&self) -> Vec<bool> {
        let mut h = vec![false; self.lattice.len()];
        for x in &self.hanging {
            h[x.vertex] = true;
        }
        h
    }

    /// Sets every hanging vertex's value to the average of its parent-edge ends, for a nodal
    /// field of `ncomp` interleaved components (the Q1 constraint `u = C u`). Parent ends are
    /// never hanging (2:1 edge balance), so one pass is exact.
    pub fn apply_constraints(&self, values: &mut [f64], ncomp: usize) {
        for h in &self.hanging {
            for c in 0..ncomp {
                values[h.vertex * ncomp + c] =
                    0.5 * (values[h.ends[0] * ncomp + c] + values[h.ends[1] * ncomp + c]);
            }
        }
    }

    /// The DAG and tree arrays for PETSc; see [`Dag`].
    pub fn dag(&self) -> Dag {
        let (nc, nv, ne) = (self.cells.len(), self.lattice.len(), self.edges.len());
        let vertex_point = |v: usize| (nc + v) as i32;
        let edge_point = |e: usize| (nc + nv + e) as i32;
        let mut cone_sizes = Vec::with_capacity(nc + nv + ne);
        cone_sizes.extend(std::iter::repeat_n(4, nc));
        cone_sizes.extend(std::iter::repeat_n(0, nv));
        cone_sizes.extend(std::iter::repeat_n(2, ne));
        let mut cones = Vec::with_capacity(4 * nc + 2 * ne);
        let mut cone_orientations = Vec::with_capacity(4 * nc + 2 * ne);
        for e in &self.cell_edges {
            cones.extend(e.iter().map(|&e| edge_point(e)));
            cone_orientations.extend(CELL_EDGE_ORIENTATION);
        }
        for e in &self.edges {
            cones.extend(e.iter().map(|&v| vertex_point(v)));
            cone_orientations.extend([0, 0]);
        }
        let vertex_coords = self.coords.iter().flatten().copied().collect();
        let mut tree: Vec<(i32, i32, i32)> = Vec::with_capacity(3 * self.splits.len());
        for s in &self.splits {
            let parent = edge_point(s.coarse);
            tree.push((edge_point(s.halves[0]), parent, 0));
            tree.push((edge_point(s.halves[1]), parent, 1));
            tree.push((vertex_point(s.midpoint), parent, 2));
        }
        tree.sort_unstable();
        Dag {
            depth: 2,
            num_points: [nv as i32, ne as i32, nc as i32],
            cone_sizes,
            cones,
            cone_orientations,
            vertex_coords,
            tree_children: tree.iter().map(|t| t.0).collect(),
            tree_parents: tree.iter().map(|t| t.1).collect(),
            tree_child_ids: tree.iter().map(|t| t.2).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::amr::quadtree::tests::{point_forest, random_forest};
    use crate::amr::quadtree::{Balance, Forest};

    /// The vertices of a cell as PETSc's closure lists them: each edge of the cone in order,
    /// its vertices in the order its orientation gives, first appearances kept.
    fn closure_vertices(dag: &Dag, cell: usize) -> Vec<i32> {
        let edge_cone_start = |p: i32| -> usize {
            let off: usize = dag.cone_sizes[..p as usize].iter().map(|&s| s as usize).sum();
            off
        };
        let mut out = Vec::new();
        let start = edge_cone_start(cell as i32);
        for k in 0..4 {
            let e = dag.cones[start + k];
            let o = dag.cone_orientations[start + k];
            let s = edge_cone_start(e);
            let mut vs = [dag.cones[s], dag.cones[s + 1]];
            if o == -1 {
                vs.reverse();
            }
            for v in vs {
                if !out.contains(&v) {
                    out.push(v);
                }
            }
        }
        out
    }

    #[test]
    fn uniform_grid_counts_and_ccw_cells() {
        let f = Forest::uniform([3, 2], [0.0, 0.0], [3.0, 1.0], 2).unwrap();
        let t = Topology::new(&f);
        assert_eq!((t.cells.len(), t.lattice.len(), t.edges.len()), (6, 12, 17));
        assert!(t.hanging.is_empty() && t.splits.is_empty());
        for c in &t.cells {
            let x = c.map(|v| t.coords[v]);
            // Shoelace area positive: counter-clockwise; SW first.
            let a: f64 = (0..4).map(|k| x[k][0] * x[(k + 1) % 4][1] - x[(k + 1) % 4][0] * x[k][1]).sum();
            assert!((a / 2.0 - 0.5).abs() < 1e-14);
            assert!(x[0][0] < x[1][0] && x[0][1] < x[3][1]);
        }
        assert_eq!(t.coords[t.vertex_at([12, 8]).unwrap()], [3.0, 1.0]);
    }

    #[test]
    fn cone_orientations_give_ccw_closure() {
        let f = point_forest(2, 3, 0.3, 0.6, Balance::Edge);
        let t = Topology::new(&f);
        let dag = t.dag();
        let nc = t.cells.len() as i32;
        for (c, cell) in t.cells.iter().enumerate() {
            let expected: Vec<i32> = cell.iter().map(|&v| nc + v as i32).collect();
            assert_eq!(closure_vertices(&dag, c), expected);
            // Each oriented edge runs from vertex k to vertex k+1.
            for k in 0..4 {
                let mut e = t.edges[t.cell_edges[c][k]];
                if CELL_EDGE_ORIENTATION[k] == -1 {
                    e.reverse();
                }
                assert_eq!(e, [cell[k], cell[(k + 1) % 4]]);
            }
        }
    }

    #[test]
    fn dag_arrays_are_consistent() {
        let f = point_forest(2, 3, 0.3, 0.6, Balance::Edge);
        let t = Topology::new(&f);
        let d = t.dag();
        let (nc, nv, ne) = (t.cells.len(), t.lattice.len(), t.edges.len());
        assert_eq!(d.num_points, [nv as i32, ne as i32, nc as i32]);
        assert_eq!(d.cone_sizes.len(), nc + nv + ne);
        // Vertices are the one contiguous run of empty cones, right after the cells.
        let first_empty = d.cone_sizes.iter().position(|&s| s == 0).unwrap();
        assert_eq!(first_empty, nc);
        assert!(d.cone_sizes[nc..nc + nv].iter().all(|&s| s == 0));
        assert!(d.cone_sizes[nc + nv..].iter().all(|&s| s == 2));
        assert_eq!(d.cones.len(), d.cone_sizes.iter().sum::<i32>() as usize);
        assert_eq!(d.cone_orientations.len(), d.cones.len());
        assert_eq!(d.vertex_coords.len(), 2 * nv);
        // Cell cones hold edges, edge cones hold vertices.
        let edges = (nc + nv) as i32..(nc + nv + ne) as i32;
        let verts = nc as i32..(nc + nv) as i32;
        assert!(d.cones[..4 * nc].iter().all(|p| edges.contains(p)));
        assert!(d.cones[4 * nc..].iter().all(|p| verts.contains(p)));
        // Tree: three children per split, sorted, parents are edges.
        assert_eq!(d.tree_children.len(), 3 * t.splits.len());
        assert!(d.tree_children.windows(2).all(|w| w[0] < w[1]));
        assert!(d.tree_parents.iter().all(|p| edges.contains(p)));
        assert!(!t.splits.is_empty());
        // Edge supports: 2 cells inside, 1 on the boundary and on both sides of a split (the
        // coarse edge on the coarse side, each half on the fine side).
        let mut support = vec![0; ne];
        t.cell_edges.iter().flatten().for_each(|&e| support[e] += 1);
        let n = [(2u32 << f.levels), (2u32 << f.levels)];
        let mut split = vec![false; ne];
        for s in &t.splits {
            split[s.coarse] = true;
            split[s.halves[0]] = true;
            split[s.halves[1]] = true;
        }
        for (e, &[a, b]) in t.edges.iter().enumerate() {
            let (pa, pb) = (t.lattice[a], t.lattice[b]);
            let on_boundary = (0..2).any(|d| pa[d] == pb[d] && (pa[d] == 0 || pa[d] == n[d]));
            let expected = if on_boundary || split[e] { 1 } else { 2 };
            assert_eq!(support[e], expected, "edge {e} from {pa:?} to {pb:?}");
        }
    }

    #[test]
    fn hanging_vertices_and_splits() {
        for balance in [Balance::Edge, Balance::Corner] {
            let points = [(0.3, 0.6), (0.5, 0.5), (0.0, 1.0)].map(|(x, y)| point_forest(3, 5, x, y, balance));
            let random = (0..4).map(|seed| random_forest(3, 4, seed, balance));
            for f in points.into_iter().chain(random) {
                let t = Topology::new(&f);
                assert!(!t.splits.is_empty());
                assert_eq!(t.hanging.len(), t.splits.len());
                let hanging = t.is_hanging();
                for s in &t.splits {
                    let [a, b] = t.edges[s.coarse];
                    let (pa, pb, pm) = (t.lattice[a], t.lattice[b], t.lattice[s.midpoint]);
                    assert_eq!([pa[0] + pb[0], pa[1] + pb[1]], [2 * pm[0], 2 * pm[1]]);
                    assert_eq!(t.edges[s.halves[0]], [a, s.midpoint]);
                    assert_eq!(t.edges[s.halves[1]], [s.midpoint, b]);
                    // No chains: the parent edge's ends are regular vertices.
                    assert!(!hanging[a] && !hanging[b]);
                }
                // Every vertex in the interior of some cell edge is hanging, and only those.
                let mut on_edge_interior = vec![false; t.lattice.len()];
                for e in &t.edges {
                    let (pa, pb) = (t.lattice[e[0]], t.lattice[e[1]]);
                    for (v, p) in t.lattice.iter().enumerate() {
                        let inside = if pa[1] == pb[1] {
                            p[1] == pa[1] && pa[0] < p[0] && p[0] < pb[0]
                        } else {
                            p[0] == pa[0] && pa[1] < p[1] && p[1] < pb[1]
                        };
                        on_edge_interior[v] |= inside;
                    }
                }
                assert_eq!(on_edge_interior, hanging);
            }
        }
    }

    #[test]
    fn constraints_reproduce_linear_fields() {
        let f = point_forest(2, 4, 0.3, 0.6, Balance::Edge);
        let t = Topology::new(&f);
        let mut u: Vec<f64> =
            t.coords.iter().flat_map(|x| [1.0 + 2.0 * x[0] - 3.0 * x[1], x[0] * x[1]]).collect();
        let exact = u.clone();
        for h in &t.hanging {
            u[2 * h.vertex] = 99.0;
            u[2 * h.vertex + 1] = -99.0;
        }
        t.apply_constraints(&mut u, 2);
        for (a, b) in u.iter().zip(&exact) {
            assert!((a - b).abs() < 1e-14);
        }
    }
}
