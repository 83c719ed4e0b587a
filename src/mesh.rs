//! The distributed mesh and the nodal discretization built on it.
//!
//! Rebuilding the [`Discretization`] on a new DM (after refinement) is a normal operation: it
//! only needs the [`Mesh`] and the [`Layout`].
use crate::fem::ElementKind;
use crate::model::Layout;
use crate::petsc::{self, ffi, Dm, Section};

/// The mesh as the element loop sees it: local cells with counter-clockwise vertices.
pub struct Mesh {
    pub dm: Dm,
    pub kind: ElementKind,
    pub lower: [f64; 2],
    pub upper: [f64; 2],
    /// First vertex point; vertex `v` has local index `v - v_start`.
    pub v_start: i32,
    /// Local vertex coordinates.
    pub coords: Vec<[f64; 2]>,
    /// Whether a local vertex lies on ∂Ω.
    pub on_boundary: Vec<bool>,
    /// `cell_vertices[c * nodes + a]`: local vertex index of node `a` of local cell `c`.
    pub cell_vertices: Vec<usize>,
    /// First cell point; local cell `c` is point `c_start + c`.
    pub c_start: i32,
    /// Whether a local vertex is hanging (constrained to its anchors by the plex tree).
    pub hanging: Vec<bool>,
    /// The local vertices a hanging vertex follows (the ends of its parent edge; its value is
    /// their mean); empty for every other vertex.
    pub anchors: Vec<Vec<usize>>,
    /// The adapted mesh's description; `None` for a uniform mesh.
    pub adapt: Option<AdaptInfo>,
}

/// Rank 0's forest of an adapted mesh and its topology (vertex numbering, hanging vertices).
pub struct Tree {
    pub forest: crate::amr::Forest,
    pub topo: crate::amr::Topology,
}

/// What [`Mesh::adapted`] built, for `summary.json` (global numbers, equal on every rank).
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptInfo {
    pub levels: u32,
    /// The base grid.
    pub base: [u32; 2],
    pub cells: usize,
    pub hanging_vertices: usize,
    /// Forest, topology and DAG on rank 0, plus `DMPlexCreateFromDAG` and `DMPlexSetTree`, in s.
    pub build_s: f64,
    /// Both `DMPlexDistribute` calls, in s.
    pub distribute_s: f64,
    /// Largest over mean cells per rank after the second distribution.
    pub max_over_avg_cells: f64,
    /// Refinement level of each local cell.
    pub cell_level: Vec<u8>,
}

impl Mesh {
    /// A box of `cells` quadrilaterals (or each split into two triangles), distributed, then
    /// refined uniformly `refine` times.
    pub fn boxed(
        kind: ElementKind,
        cells: [usize; 2],
        lower: [f64; 2],
        upper: [f64; 2],
        refine: u32,
    ) -> petsc::Result<Mesh> {
        let comm = petsc::comm_world();
        let serial = match kind {
            ElementKind::Quad4 => Dm::plex_box_quads(comm, [cells[0] as i32, cells[1] as i32], lower, upper)?,
            ElementKind::Tri3 => {
                let (cells, coords) = if crate::comm::rank(&*comm.mpi()) == 0 {
                    triangulated_box(cells, lower, upper)
                } else {
                    (vec![], vec![])
                };
                Dm::plex_from_cells(comm, 3, &cells, &coords)?
            }
        };
        let mut dm = serial.distribute()?;
        for _ in 0..refine {
            dm = dm.refine()?;
        }
        dm.set_name("mesh")?;
        Mesh::from_dm(dm, kind, lower, upper)
    }

    /// A quadrilateral mesh adapted to the function `phi` (the initial phase field): the 2:1
    /// edge-balanced forest over `cells` base cells marked by `params` is built on rank 0 (at
    /// most `max_cells` leaves) and made a distributed mesh by [`Mesh::from_forest`].
    pub fn adapted(
        cells: [u32; 2],
        lower: [f64; 2],
        upper: [f64; 2],
        params: &crate::amr::MarkParams,
        max_cells: usize,
        phi: impl Fn([f64; 2]) -> f64,
    ) -> petsc::Result<(Mesh, Option<Tree>)> {
        use crate::amr::{adapt_to_function, Balance};
        let world = mpi::topology::SimpleCommunicator::world();
        let t0 = std::time::Instant::now();
        let forest = (crate::comm::rank(&world) == 0).then(|| {
            adapt_to_function(cells, lower, upper, params, Balance::Edge, max_cells, phi)
                .map_err(|e| e.to_string())
        });
        let forest = crate::comm::root_result(&world, forest).map_err(|e| petsc::PetscError {
            code: ffi::PETSC_ERR_ARG_OUTOFRANGE as i32,
            message: format!("mesh.adapt: {e}"),
        })?;
        let tree = forest.map(|forest| {
            let topo = crate::amr::Topology::new(&forest);
            Tree { forest, topo }
        });
        Mesh::from_forest(tree, lower, upper, params.levels as u32, t0)
    }

    /// The distributed mesh of rank 0's forest and topology (`None` on the other ranks): its DAG
    /// with the tree of hanging vertices, distributed, and distributed again to rebalance the
    /// cells over the ranks. Returns the tree with it (for marking and transfer at the next
    /// adaptation). `t0` is when the forest's build started.
    pub fn from_forest(
        tree: Option<Tree>,
        lower: [f64; 2],
        upper: [f64; 2],
        levels: u32,
        t0: std::time::Instant,
    ) -> petsc::Result<(Mesh, Option<Tree>)> {
        use crate::amr::Dag;
        let comm = petsc::comm_world();
        let world = mpi::topology::SimpleCommunicator::world();
        let dag = tree.as_ref().map(|t| t.topo.dag());
        // the base grid, known on rank 0
        let base = crate::comm::max_all(&world, &tree.as_ref().map_or([0, 0], |t| t.forest.cells));
        let cells = [base[0], base[1]];
        let empty = Dag {
            depth: 2,
            num_points: [0, 0, 0],
            cone_sizes: vec![],
            cones: vec![],
            cone_orientations: vec![],
            vertex_coords: vec![],
            tree_children: vec![],
            tree_parents: vec![],
            tree_child_ids: vec![],
        };
        let d = dag.as_ref().unwrap_or(&empty);
        let serial = Dm::plex_from_dag(
            comm,
            d.num_points,
            &d.cone_sizes,
            &d.cones,
            &d.cone_orientations,
            &d.vertex_coords,
        )?;
        serial.set_tree(&d.tree_children, &d.tree_parents, &d.tree_child_ids)?;
        drop(dag);
        let build_s = crate::comm::max(&world, t0.elapsed().as_secs_f64());
        let t1 = std::time::Instant::now();
        // The first distribution partitions the serial mesh; the second rebalances the
        // distributed one (amr-petsc318.md: max/avg 1.34 → 1.00).
        let dm = serial.distribute()?.distribute()?;
        let distribute_s = crate::comm::max(&world, t1.elapsed().as_secs_f64());
        dm.set_adjacency_use_anchors(true)?;
        dm.prepare_coordinate_constraints()?;
        dm.set_name("mesh")?;
        let mut mesh = Mesh::from_dm(dm, ElementKind::Quad4, lower, upper)?;
        let local = mesh.local_cells();
        let total = crate::comm::sum(&world, local as u64) as usize;
        let most = crate::comm::max(&world, local as u64) as f64;
        let avg = total as f64 / crate::comm::size(&world) as f64;
        let owned_hanging = mesh.owned_hanging_vertices()?;
        let h0 = (upper[0] - lower[0]) / cells[0] as f64;
        let mut xe = [[0.0; 2]; 4];
        let cell_level = (0..local)
            .map(|c| {
                mesh.cell_coords(c, &mut xe);
                let dx = xe.iter().map(|x| x[0]).fold(f64::NEG_INFINITY, f64::max)
                    - xe.iter().map(|x| x[0]).fold(f64::INFINITY, f64::min);
                (h0 / dx).log2().round().max(0.0) as u8
            })
            .collect();
        mesh.adapt = Some(AdaptInfo {
            levels,
            base: cells,
            cells: total,
            hanging_vertices: crate::comm::sum(&world, owned_hanging as u64) as usize,
            build_s,
            distribute_s,
            max_over_avg_cells: if avg > 0.0 { most / avg } else { 1.0 },
            cell_level,
        });
        Ok((mesh, tree))
    }

    /// The lattice point (of the finest level's lattice) of local vertex `v` of an adapted mesh.
    pub fn vertex_lattice(&self, v: usize) -> [u32; 2] {
        let a = self.adapt.as_ref().expect("an adapted mesh");
        crate::amr::lattice_point(a.base, self.lower, self.upper, a.levels as u8, self.coords[v])
    }

    /// The centre of local cell `c` of an adapted mesh, in the lattice one level finer than the
    /// finest (where it is a lattice point).
    pub fn cell_lattice(&self, c: usize) -> [u32; 2] {
        let a = self.adapt.as_ref().expect("an adapted mesh");
        let mut xe = [[0.0; 2]; 4];
        self.cell_coords(c, &mut xe);
        let centre =
            [0.25 * xe.iter().map(|x| x[0]).sum::<f64>(), 0.25 * xe.iter().map(|x| x[1]).sum::<f64>()];
        crate::amr::lattice_point(a.base, self.lower, self.upper, a.levels as u8 + 1, centre)
    }

    /// The local vertices this rank owns (not its ghosts), in local order: each vertex of the
    /// mesh is owned by exactly one rank.
    pub fn owned_vertices(&self) -> petsc::Result<Vec<usize>> {
        let ghosts = self.dm.ghost_points()?;
        Ok((0..self.coords.len())
            .filter(|&v| ghosts.binary_search(&(self.v_start + v as i32)).is_err())
            .collect())
    }

    /// Hanging vertices this rank owns (so their sum over ranks counts each once).
    fn owned_hanging_vertices(&self) -> petsc::Result<usize> {
        Ok(self.owned_vertices()?.into_iter().filter(|&v| self.hanging[v]).count())
    }

    /// Whether the mesh has a tree (hanging vertices on some rank).
    pub fn has_tree(&self) -> bool {
        self.adapt.is_some()
    }

    /// Reads local cells, vertex coordinates and the boundary from a distributed DMPlex.
    pub fn from_dm(dm: Dm, kind: ElementKind, lower: [f64; 2], upper: [f64; 2]) -> petsc::Result<Mesh> {
        let (c_start, c_end) = dm.height_stratum(0)?;
        let (v_start, v_end) = dm.depth_stratum(0)?;
        let (csec, cdata) = dm.local_coordinates()?;
        let mut coords = Vec::with_capacity((v_end - v_start) as usize);
        for v in v_start..v_end {
            let o = csec.offset(v)? as usize;
            coords.push([cdata[o], cdata[o + 1]]);
        }
        let tol = 1e-10 * (upper[0] - lower[0]).abs().max((upper[1] - lower[1]).abs());
        let on_boundary = coords
            .iter()
            .map(|x| (0..2).any(|i| (x[i] - lower[i]).abs() < tol || (x[i] - upper[i]).abs() < tol))
            .collect();
        let nn = kind.nodes();
        let mut cell_vertices = Vec::with_capacity((c_end - c_start) as usize * nn);
        for c in c_start..c_end {
            let cl = dm.closure(c)?;
            let mut vs: Vec<usize> = cl
                .points()
                .filter(|p| (v_start..v_end).contains(p))
                .map(|p| (p - v_start) as usize)
                .collect();
            if vs.len() != nn {
                return Err(petsc::PetscError {
                    code: ffi::PETSC_ERR_ARG_WRONG as i32,
                    message: format!("cell {c} has {} vertices; a {kind:?} mesh needs {nn}", vs.len()),
                });
            }
            order_counter_clockwise(&mut vs, &coords);
            cell_vertices.extend(vs);
        }
        let mut hanging = vec![false; coords.len()];
        let mut anchors = vec![Vec::new(); coords.len()];
        for (p, of) in dm.anchors()?.points {
            if (v_start..v_end).contains(&p) {
                let v = (p - v_start) as usize;
                hanging[v] = true;
                // the anchors that carry dofs: the vertices (the parent edge itself has none)
                anchors[v] = of
                    .iter()
                    .filter(|a| (v_start..v_end).contains(*a))
                    .map(|a| (a - v_start) as usize)
                    .collect();
            }
        }
        Ok(Mesh {
            dm,
            kind,
            lower,
            upper,
            v_start,
            coords,
            on_boundary,
            cell_vertices,
            c_start,
            hanging,
            anchors,
            adapt: None,
        })
    }

    pub fn local_cells(&self) -> usize {
        self.cell_vertices.len() / self.kind.nodes()
    }

    pub fn cell(&self, c: usize) -> &[usize] {
        let nn = self.kind.nodes();
        &self.cell_vertices[c * nn..(c + 1) * nn]
    }

    pub fn cell_coords(&self, c: usize, out: &mut [[f64; 2]]) {
        for (o, &v) in out.iter_mut().zip(self.cell(c)) {
            *o = self.coords[v];
        }
    }
}

/// Sorts a convex cell's vertices counter-clockwise around their centroid (independent of
/// PETSc's closure order, which the Q1/P1 node numbering must not rely on).
fn order_counter_clockwise(vs: &mut [usize], coords: &[[f64; 2]]) {
    let n = vs.len() as f64;
    let c = vs.iter().fold([0.0, 0.0], |s, &v| [s[0] + coords[v][0] / n, s[1] + coords[v][1] / n]);
    let angle = |v: usize| (coords[v][1] - c[1]).atan2(coords[v][0] - c[0]);
    vs.sort_by(|&a, &b| angle(a).total_cmp(&angle(b)));
    // start at the vertex nearest the lower-left, so that structured cells look alike
    let start = (0..vs.len())
        .min_by(|&i, &j| {
            let s = |v: usize| coords[v][0] + coords[v][1];
            s(vs[i]).total_cmp(&s(vs[j]))
        })
        .unwrap_or(0);
    vs.rotate_left(start);
}

/// A structured box with each square split along its diagonal.
fn triangulated_box(cells: [usize; 2], lower: [f64; 2], upper: [f64; 2]) -> (Vec<i32>, Vec<f64>) {
    let (nx, ny) = (cells[0], cells[1]);
    let mut coords = Vec::with_capacity(2 * (nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            coords.push(lower[0] + (upper[0] - lower[0]) * i as f64 / nx as f64);
            coords.push(lower[1] + (upper[1] - lower[1]) * j as f64 / ny as f64);
        }
    }
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as i32;
    let mut tris = Vec::with_capacity(6 * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            tris.extend([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tris.extend([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (tris, coords)
}

/// The section (dof layout, with Dirichlet constraints) and the element restriction: for each
/// local cell, the local offset of each node's dofs and their global indices (−1 where constrained).
pub struct Discretization {
    pub layout: Layout,
    pub section: Section,
    /// Local-vector offset of local vertex `v`'s first dof.
    pub vertex_offset: Vec<usize>,
    /// Global row of each element dof, `cell * nodes * nc + a * nc + i`; −1 for constrained dofs.
    pub global_rows: Vec<i32>,
    /// Global row of each local vertex's dofs, `v * nc + i`; −1 for constrained dofs.
    pub vertex_rows: Vec<i32>,
    /// Local-vector offsets of the Dirichlet-constrained dofs with their vertex and component
    /// (hanging vertices' dofs are constrained through the constraint matrix instead).
    pub constrained: Vec<(usize, usize, usize)>,
}

impl Discretization {
    pub fn new(mesh: &Mesh, layout: Layout) -> petsc::Result<Discretization> {
        let comm = mesh.dm.comm()?;
        let nc = layout.per_node();
        let (p_start, p_end) = mesh.dm.chart()?;
        let nv = mesh.coords.len();
        let bc_comps: usize = layout.dirichlet.iter().map(|&f| layout.components[f]).sum();
        let named: Vec<(&str, usize)> =
            layout.names.iter().copied().zip(layout.components.iter().copied()).collect();
        let mut b = Section::builder(comm, &named)?;
        b.chart(p_start, p_end)?;
        for v in 0..nv {
            let p = mesh.v_start + v as i32;
            b.dof(p, nc)?;
            for (f, ncomp) in layout.components.iter().enumerate() {
                b.field_dof(p, f, *ncomp)?;
            }
            if mesh.hanging[v] {
                // a hanging vertex: every dof follows its anchors (the constraint matrix)
                b.constraint_dof(p, nc)?;
                for (f, ncomp) in layout.components.iter().enumerate() {
                    b.field_constraint_dof(p, f, *ncomp)?;
                }
            } else if mesh.on_boundary[v] && bc_comps > 0 {
                b.constraint_dof(p, bc_comps)?;
                for &f in &layout.dirichlet {
                    b.field_constraint_dof(p, f, layout.components[f])?;
                }
            }
        }
        let mut section = b.set_up()?;
        for v in (0..nv).filter(|&v| mesh.hanging[v]) {
            let p = mesh.v_start + v as i32;
            for (f, &ncomp) in layout.components.iter().enumerate() {
                let comps: Vec<i32> = (0..ncomp as i32).collect();
                section.set_field_constraint_indices(p, f as i32, &comps)?;
            }
            section.set_constraint_indices(p, &(0..nc as i32).collect::<Vec<_>>())?;
        }
        for v in (0..nv).filter(|&v| !mesh.hanging[v] && mesh.on_boundary[v] && bc_comps > 0) {
            let p = mesh.v_start + v as i32;
            let mut all = Vec::with_capacity(bc_comps);
            for &f in &layout.dirichlet {
                let comps: Vec<i32> = (0..layout.components[f] as i32).collect();
                section.set_field_constraint_indices(p, f as i32, &comps)?;
                all.extend(comps.iter().map(|c| c + layout.offset(f) as i32));
            }
            section.set_constraint_indices(p, &all)?;
        }
        if mesh.has_tree() {
            mesh.dm.set_local_section_on_tree(&section, true)?;
        } else {
            mesh.dm.set_local_section(&section)?;
        }
        let local = section.as_ref();
        let global = mesh.dm.global_section()?;
        let mut vertex_offset = Vec::with_capacity(nv);
        let mut vertex_rows = Vec::with_capacity(nv * nc);
        let mut constrained = Vec::new();
        for v in 0..nv {
            let p = mesh.v_start + v as i32;
            let off = local.offset(p)? as usize;
            for f in 0..layout.names.len() {
                // the element loop assumes a vertex's dofs are contiguous, in field order
                debug_assert_eq!(local.field_offset(p, f as i32)? as usize, off + layout.offset(f));
            }
            vertex_offset.push(off);
            let cind = local.constraint_indices(p)?;
            let mut g = global.offset(p)?;
            if g < 0 {
                g = -(g + 1); // owned by another rank
            }
            let mut k = 0;
            for i in 0..nc {
                if cind.contains(&(i as i32)) {
                    vertex_rows.push(-1);
                    if !mesh.hanging[v] {
                        constrained.push((off + i, v, i));
                    }
                } else {
                    vertex_rows.push(g + k);
                    k += 1;
                }
            }
        }
        let global_rows = mesh
            .cell_vertices
            .iter()
            .flat_map(|&v| vertex_rows[v * nc..(v + 1) * nc].iter().copied())
            .collect();
        Ok(Discretization { layout, section, vertex_offset, global_rows, vertex_rows, constrained })
    }

    pub fn per_node(&self) -> usize {
        self.layout.per_node()
    }
}

impl Mesh {
    /// Cells over all ranks.
    pub fn global_cells(&self) -> usize {
        let world = mpi::topology::SimpleCommunicator::world();
        crate::comm::sum(&world, self.local_cells() as u64) as usize
    }
}
