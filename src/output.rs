//! Output: `fields.h5` (PETSc's HDF5 viewer: mesh once, fields at each output time),
//! `fields.xmf` (a ParaView time series over it), `diagnostics.csv`, `summary.json`.
use crate::mesh::Mesh;
use crate::petsc::{self, check, ffi, Dm, Section, Vector, Viewer};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A nodal output field: name and number of components.
#[derive(Debug, Clone)]
pub struct OutField {
    pub name: &'static str,
    pub components: usize,
}

/// Fields on a clone of the mesh DM without constraints, so that Dirichlet values and derived
/// quantities are written as they are, not as the solver's reduced vector holds them.
pub struct FieldWriter {
    dm: Dm,
    _section: Section,
    fields: Vec<OutField>,
    per_node: usize,
    offsets: Vec<usize>,
    global: Vector,
    viewer: Viewer,
    path: PathBuf,
    xdmf: PathBuf,
    times: Vec<f64>,
    cells: usize,
    vertices: usize,
    corners: usize,
}

impl FieldWriter {
    pub fn create(mesh: &Mesh, fields: Vec<OutField>, dir: &Path) -> petsc::Result<FieldWriter> {
        let comm = mesh.dm.comm()?;
        let mut raw = std::ptr::null_mut();
        unsafe { check(ffi::DMClone(mesh.dm.as_raw(), &mut raw))? };
        let dm = unsafe { Dm::from_raw(raw) };
        dm.set_name("mesh")?;
        let section = Section::create(comm)?;
        let s = section.as_raw();
        let per_node: usize = fields.iter().map(|f| f.components).sum();
        let (p0, p1) = dm.chart()?;
        unsafe {
            check(ffi::PetscSectionSetNumFields(s, fields.len() as i32))?;
            for (i, f) in fields.iter().enumerate() {
                check(ffi::PetscSectionSetFieldComponents(s, i as i32, f.components as i32))?;
                check(ffi::PetscSectionSetFieldName(s, i as i32, petsc::cstr(f.name).as_ptr()))?;
            }
            check(ffi::PetscSectionSetChart(s, p0, p1))?;
            for v in 0..mesh.coords.len() {
                let p = mesh.v_start + v as i32;
                check(ffi::PetscSectionSetDof(s, p, per_node as i32))?;
                for (i, f) in fields.iter().enumerate() {
                    check(ffi::PetscSectionSetFieldDof(s, p, i as i32, f.components as i32))?;
                }
            }
            check(ffi::PetscSectionSetUp(s))?;
        }
        dm.set_local_section(&section)?;
        let global = dm.create_global_vector()?;
        global.set_name("fields")?;
        let path = dir.join("fields.h5");
        let viewer = Viewer::hdf5_create(comm, &path)?;
        viewer.push_format(ffi::PETSC_VIEWER_HDF5_XDMF)?;
        unsafe { check(ffi::DMView(dm.as_raw(), viewer.as_raw()))? };
        let offsets = fields.iter().scan(0, |o, f| { let r = *o; *o += f.components; Some(r) }).collect();
        let vertices = global.global_size()? / per_node.max(1);
        Ok(FieldWriter {
            cells: mesh.global_cells(),
            vertices,
            corners: mesh.kind.nodes(),
            dm,
            _section: section,
            fields,
            per_node,
            offsets,
            global,
            viewer,
            path,
            xdmf: dir.join("fields.xmf"),
            times: Vec::new(),
        })
    }

    /// Writes one output time. `fill(v, out)` writes local vertex `v`'s values, field after field.
    pub fn write(&mut self, step: usize, t: f64, mut fill: impl FnMut(usize, &mut [f64])) -> petsc::Result<()> {
        {
            let local = self.dm.get_local_vector()?;
            let lsec = self.dm.local_section()?;
            let (v0, v1) = self.dm.depth_stratum(0)?;
            {
                let mut lr = local.as_ref();
                let mut a = lr.write()?;
                for v in 0..(v1 - v0) as usize {
                    let o = lsec.offset(v0 + v as i32)? as usize;
                    fill(v, &mut a[o..o + self.per_node]);
                }
            }
            unsafe {
                check(ffi::DMLocalToGlobalBegin(self.dm.as_raw(), local.raw(), ffi::INSERT_VALUES, self.global.as_raw()))?;
                check(ffi::DMLocalToGlobalEnd(self.dm.as_raw(), local.raw(), ffi::INSERT_VALUES, self.global.as_raw()))?;
            }
        }
        unsafe {
            check(ffi::DMSetOutputSequenceNumber(self.dm.as_raw(), step as i32, t))?;
            check(ffi::VecView(self.global.as_raw(), self.viewer.as_raw()))?;
        }
        self.viewer.flush()?;
        self.times.push(t);
        Ok(())
    }

    /// Rewrites `fields.xmf` for the times written so far (rank 0 only): a temporal collection
    /// that ParaView opens as one time series.
    pub fn write_xdmf(&self) -> std::io::Result<()> {
        let h5 = self.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let (nt, nv, nc) = (self.times.len(), self.vertices, self.cells);
        let topo = match self.corners {
            3 => "Triangle",
            _ => "Quadrilateral",
        };
        let mut x = String::new();
        let _ = writeln!(x, r#"<?xml version="1.0" ?>
<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>
<Xdmf xmlns:xi="http://www.w3.org/2001/XInclude" Version="2.2">
  <Domain>
    <DataItem Name="cells" ItemType="Uniform" Format="HDF" NumberType="Int" Precision="4" Dimensions="{nc} {corners}">{h5}:/viz/topology/cells</DataItem>
    <DataItem Name="vertices" Format="HDF" NumberType="Float" Precision="8" Dimensions="{nv} 2">{h5}:/geometry/vertices</DataItem>
    <Grid Name="TimeSeries" GridType="Collection" CollectionType="Temporal">"#, corners = self.corners);
        for (k, t) in self.times.iter().enumerate() {
            let _ = writeln!(x, r#"      <Grid Name="mesh" GridType="Uniform">
        <Topology TopologyType="{topo}" NumberOfElements="{nc}">
          <xi:include xpointer="xpointer(/Xdmf/Domain/DataItem[@Name='cells'])"/>
        </Topology>
        <Geometry GeometryType="XY">
          <xi:include xpointer="xpointer(/Xdmf/Domain/DataItem[@Name='vertices'])"/>
        </Geometry>
        <Time Value="{t:e}"/>"#);
            for f in &self.fields {
                let (kind, tail, rank) = if f.components == 1 { ("Scalar", String::new(), 2) } else { ("Vector", format!(" {}", f.components), 3) };
                let (start, stride, count) = if rank == 2 {
                    (format!("{k} 0"), "1 1".to_string(), format!("1 {nv}"))
                } else {
                    (format!("{k} 0 0"), "1 1 1".to_string(), format!("1 {nv} {}", f.components))
                };
                let _ = writeln!(x, r#"        <Attribute Name="{name}" Type="{kind}" Center="Node">
          <DataItem ItemType="HyperSlab" Dimensions="1 {nv}{tail}" Type="HyperSlab">
            <DataItem Dimensions="3 {rank}" Format="XML">{start} {stride} {count}</DataItem>
            <DataItem Dimensions="{nt} {nv}{tail}" Format="HDF" NumberType="Float" Precision="8">{h5}:/vertex_fields/fields_{name}</DataItem>
          </DataItem>
        </Attribute>"#, name = f.name);
            }
            let _ = writeln!(x, "      </Grid>");
        }
        let _ = writeln!(x, "    </Grid>\n  </Domain>\n</Xdmf>");
        write_atomically(&self.xdmf, x.as_bytes())
    }

    pub fn times(&self) -> &[f64] {
        &self.times
    }

    pub fn offset(&self, field: usize) -> usize {
        self.offsets[field]
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Writes `path` through a temporary file and a rename, so a reader never sees half a file.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
