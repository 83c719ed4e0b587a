//! Output: `fields.h5` (PETSc's HDF5 viewer: mesh once, fields at each output time),
//! `fields.xmf` (a ParaView time series over it; a new file per mesh when the mesh adapts), `diagnostics.csv`, `summary.json`.
use crate::mesh::Mesh;
use crate::petsc::{self, ffi, Dm, Section, Vector, Viewer};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// An output field: name and number of components.
#[derive(Debug, Clone)]
pub struct OutField {
    pub name: &'static str,
    pub components: usize,
}

/// One family of output fields (on vertices or on cells) on a clone of the mesh DM with its own
/// section without constraints, so Dirichlet values and derived quantities are written as they are.
struct Part {
    dm: Dm,
    _section: Section,
    fields: Vec<OutField>,
    per_point: usize,
    global: Vector,
    count: usize,
}

impl Part {
    fn create(mesh: &Mesh, fields: Vec<OutField>, on_cells: bool) -> petsc::Result<Part> {
        let comm = mesh.dm.comm()?;
        let dm = mesh.dm.shallow_clone()?;
        dm.set_name("mesh")?;
        let named: Vec<(&str, usize)> = fields.iter().map(|f| (f.name, f.components)).collect();
        let mut b = Section::builder(comm, &named)?;
        let per_point: usize = fields.iter().map(|f| f.components).sum();
        let (p0, p1) = dm.chart()?;
        let (q0, q1) = if on_cells { dm.height_stratum(0)? } else { dm.depth_stratum(0)? };
        b.chart(p0, p1)?;
        for p in q0..q1 {
            b.dof(p, per_point)?;
            for (i, f) in fields.iter().enumerate() {
                b.field_dof(p, i, f.components)?;
            }
        }
        let section = b.set_up()?;
        if mesh.has_tree() {
            // PETSc's HDF5 VecView scatters global-to-local, which applies C: with means, a
            // hanging vertex is written as the mean of its parent edge's ends, which is the
            // state's value there (C u; for derived fields, their Q1-conforming value)
            dm.set_local_section_on_tree(&section, true)?;
        } else {
            dm.set_local_section(&section)?;
        }
        let global = dm.create_global_vector()?;
        // PETSc names the datasets `/vertex_fields/fields_<field>`, `/cell_fields/cellfields_<field>`
        global.set_name(if on_cells { "cellfields" } else { "fields" })?;
        let count = global.global_size()? / per_point.max(1);
        Ok(Part { dm, _section: section, fields, per_point, global, count })
    }

    /// The vertex part and (unless `cell_fields` is empty) the cell part on `mesh`.
    fn both(
        mesh: &Mesh,
        vertex_fields: &[OutField],
        cell_fields: &[OutField],
    ) -> petsc::Result<(Part, Option<Part>)> {
        let cell =
            if cell_fields.is_empty() { None } else { Some(Part::create(mesh, cell_fields.to_vec(), true)?) };
        Ok((Part::create(mesh, vertex_fields.to_vec(), false)?, cell))
    }

    fn offset(&self, field: usize) -> usize {
        self.fields[..field].iter().map(|f| f.components).sum()
    }

    /// Fills the local vector point by point (`fill(local index, values)`), then the global one.
    fn fill(&mut self, on_cells: bool, mut fill: impl FnMut(usize, &mut [f64])) -> petsc::Result<()> {
        let local = self.dm.get_local_vector()?;
        let lsec = self.dm.local_section()?;
        let (q0, q1) = if on_cells { self.dm.height_stratum(0)? } else { self.dm.depth_stratum(0)? };
        {
            let mut lr = local.as_ref();
            let mut a = lr.write()?;
            for q in 0..(q1 - q0) as usize {
                let o = lsec.offset(q0 + q as i32)? as usize;
                fill(q, &mut a[o..o + self.per_point]);
            }
        }
        self.dm.local_to_global_insert(local.as_ref(), self.global.vec_ref())
    }

    /// Writes the frame with index `k` of its file.
    fn view(&self, k: usize, t: f64, viewer: &Viewer) -> petsc::Result<()> {
        self.dm.set_output_sequence_number(k as i32, t)?;
        self.global.view_in(viewer)
    }
}

/// One HDF5 file of the output: one mesh and its frames.
#[derive(Debug, Clone)]
struct MeshFile {
    name: String,
    vertices: usize,
    cells: usize,
    times: Vec<f64>,
}

/// `fields.h5` through PETSc's HDF5 viewer (XDMF layout: mesh once, fields at each output time)
/// and the `fields.xmf` that ParaView opens as one time series. A run whose mesh changes (an
/// adaptive mesh) writes each new mesh with its frames to a file of its own, `fields_<k>.h5`
/// (`k` = 1, 2, …, opened at the new mesh's first frame), and `fields.xmf` lists every frame on
/// its own mesh.
pub struct FieldWriter {
    vertex_fields: Vec<OutField>,
    cell_fields: Vec<OutField>,
    vertex: Part,
    cell: Option<Part>,
    /// The file of the current mesh, once its first frame is written.
    viewer: Option<Viewer>,
    dir: PathBuf,
    xdmf: PathBuf,
    files: Vec<MeshFile>,
    times: Vec<f64>,
    cells: usize,
    corners: usize,
}

impl FieldWriter {
    /// Opens `dir/fields.h5` and writes the mesh. `cell_fields` may be empty.
    pub fn create(
        mesh: &Mesh,
        vertex_fields: Vec<OutField>,
        cell_fields: Vec<OutField>,
        dir: &Path,
    ) -> petsc::Result<FieldWriter> {
        let (vertex, cell) = Part::both(mesh, &vertex_fields, &cell_fields)?;
        let mut w = FieldWriter {
            cells: mesh.global_cells(),
            corners: mesh.kind.nodes(),
            vertex_fields,
            cell_fields,
            vertex,
            cell,
            viewer: None,
            dir: dir.to_path_buf(),
            xdmf: dir.join("fields.xmf"),
            files: Vec::new(),
            times: Vec::new(),
        };
        w.open()?;
        Ok(w)
    }

    /// Opens the current mesh's file and writes the mesh into it.
    fn open(&mut self) -> petsc::Result<()> {
        let name = if self.files.is_empty() {
            "fields.h5".to_string()
        } else {
            format!("fields_{}.h5", self.files.len())
        };
        let viewer = Viewer::hdf5_create(self.vertex.dm.comm()?, &self.dir.join(&name))?;
        viewer.push_format(ffi::PETSC_VIEWER_HDF5_XDMF)?;
        self.vertex.dm.view_in(&viewer)?;
        self.files.push(MeshFile { name, vertices: self.vertex.count, cells: self.cells, times: Vec::new() });
        self.viewer = Some(viewer);
        Ok(())
    }

    /// The mesh changed (an adaptation): the next frame goes to a new file with the new mesh.
    /// The current file is closed now (complete); a mesh that gets no frame writes no file.
    pub fn remesh(&mut self, mesh: &Mesh) -> petsc::Result<()> {
        self.viewer = None;
        (self.vertex, self.cell) = Part::both(mesh, &self.vertex_fields, &self.cell_fields)?;
        self.cells = mesh.global_cells();
        Ok(())
    }

    /// Writes one output time: `fill_vertex(v, out)` for local vertex `v`, `fill_cell(c, out)`
    /// for local cell `c`, each writing its fields one after the other.
    pub fn write(
        &mut self,
        t: f64,
        fill_vertex: impl FnMut(usize, &mut [f64]),
        fill_cell: impl FnMut(usize, &mut [f64]),
    ) -> petsc::Result<()> {
        if self.viewer.is_none() {
            self.open()?;
        }
        let file = self.files.last_mut().expect("a file is open");
        // the frame's index in its own file
        let k = file.times.len();
        let viewer = self.viewer.as_ref().expect("a file is open");
        self.vertex.fill(false, fill_vertex)?;
        self.vertex.view(k, t, viewer)?;
        if let Some(c) = self.cell.as_mut() {
            c.fill(true, fill_cell)?;
            c.view(k, t, viewer)?;
        }
        viewer.flush()?;
        file.times.push(t);
        self.times.push(t);
        Ok(())
    }

    /// Offset of vertex field `i` within a vertex's values.
    pub fn vertex_offset(&self, i: usize) -> usize {
        self.vertex.offset(i)
    }

    /// Offset of cell field `i` within a cell's values.
    pub fn cell_offset(&self, i: usize) -> usize {
        self.cell.as_ref().map_or(0, |c| c.offset(i))
    }

    /// The files written so far, in order (`fields.h5`, then `fields_1.h5`, …).
    pub fn files(&self) -> Vec<String> {
        self.files.iter().map(|f| f.name.clone()).collect()
    }

    /// Rewrites `fields.xmf` for the times written so far (rank 0 only).
    pub fn write_xdmf(&self) -> std::io::Result<()> {
        let corners = self.corners;
        let topo = if corners == 3 { "Triangle" } else { "Quadrilateral" };
        let mut x = String::new();
        let _ = writeln!(
            x,
            r#"<?xml version="1.0" ?>
<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>
<Xdmf xmlns:xi="http://www.w3.org/2001/XInclude" Version="2.2">
  <Domain>"#
        );
        for (m, f) in self.files.iter().enumerate() {
            let (h5, nv, nc) = (&f.name, f.vertices, f.cells);
            let _ = writeln!(
                x,
                r#"    <DataItem Name="cells{m}" ItemType="Uniform" Format="HDF" NumberType="Int" Precision="4" Dimensions="{nc} {corners}">{h5}:/viz/topology/cells</DataItem>
    <DataItem Name="vertices{m}" Format="HDF" NumberType="Float" Precision="8" Dimensions="{nv} 2">{h5}:/geometry/vertices</DataItem>"#
            );
        }
        let _ =
            writeln!(x, r#"    <Grid Name="TimeSeries" GridType="Collection" CollectionType="Temporal">"#);
        for (m, f) in self.files.iter().enumerate() {
            let (h5, nc, nt) = (&f.name, f.cells, f.times.len());
            for (k, t) in f.times.iter().enumerate() {
                let _ = writeln!(
                    x,
                    r#"      <Grid Name="mesh" GridType="Uniform">
        <Topology TopologyType="{topo}" NumberOfElements="{nc}">
          <xi:include xpointer="xpointer(/Xdmf/Domain/DataItem[@Name='cells{m}'])"/>
        </Topology>
        <Geometry GeometryType="XY">
          <xi:include xpointer="xpointer(/Xdmf/Domain/DataItem[@Name='vertices{m}'])"/>
        </Geometry>
        <Time Value="{t:e}"/>"#
                );
                let parts = [(&self.vertex_fields, "Node", "vertex_fields", "fields", f.vertices)]
                    .into_iter()
                    .chain((!self.cell_fields.is_empty()).then_some((
                        &self.cell_fields,
                        "Cell",
                        "cell_fields",
                        "cellfields",
                        nc,
                    )));
                for (fields, center, group, vec, n) in parts {
                    for fd in fields {
                        let (kind, tail, rank, start, stride, count) = if fd.components == 1 {
                            ("Scalar", String::new(), 2, format!("{k} 0"), "1 1", format!("1 {n}"))
                        } else {
                            (
                                "Vector",
                                format!(" {}", fd.components),
                                3,
                                format!("{k} 0 0"),
                                "1 1 1",
                                format!("1 {n} {}", fd.components),
                            )
                        };
                        let _ = writeln!(
                            x,
                            r#"        <Attribute Name="{name}" Type="{kind}" Center="{center}">
          <DataItem ItemType="HyperSlab" Dimensions="1 {n}{tail}" Type="HyperSlab">
            <DataItem Dimensions="3 {rank}" Format="XML">{start} {stride} {count}</DataItem>
            <DataItem Dimensions="{nt} {n}{tail}" Format="HDF" NumberType="Float" Precision="8">{h5}:/{group}/{vec}_{name}</DataItem>
          </DataItem>
        </Attribute>"#,
                            name = fd.name,
                        );
                    }
                }
                let _ = writeln!(x, "      </Grid>");
            }
        }
        let _ = writeln!(x, "    </Grid>\n  </Domain>\n</Xdmf>");
        write_atomically(&self.xdmf, x.as_bytes())
    }

    pub fn times(&self) -> &[f64] {
        &self.times
    }
}

/// Writes `path` through a temporary file and a rename, so a reader never sees half a file.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
