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
    /// `fields.xmf` so far (rank 0): the frames it lists and the byte length of its head and
    /// frames (the tail after them is rewritten with each new frame).
    xdmf_frames: usize,
    /// The file whose frames come last in `fields.xmf` and the byte offset where they start.
    xdmf_block: (usize, u64),
}

/// The most frames one HDF5 file holds; the next frame opens a new file on the same mesh, so
/// that updating `fields.xmf` (which names each dataset's current shape) costs at most this
/// many frames' entries.
pub const FRAMES_PER_FILE: usize = 200;

impl FieldWriter {
    /// Opens `dir/fields.h5` and writes the mesh. `cell_fields` may be empty.
    pub fn create(
        mesh: &Mesh,
        vertex_fields: Vec<OutField>,
        cell_fields: Vec<OutField>,
        dir: &Path,
    ) -> petsc::Result<FieldWriter> {
        let mut w = FieldWriter::with_files(mesh, vertex_fields, cell_fields, dir, Vec::new())?;
        w.open()?;
        Ok(w)
    }

    /// A writer on `mesh` into `dir` that already holds the field files `files`.
    fn with_files(
        mesh: &Mesh,
        vertex_fields: Vec<OutField>,
        cell_fields: Vec<OutField>,
        dir: &Path,
        files: Vec<MeshFile>,
    ) -> petsc::Result<FieldWriter> {
        let (vertex, cell) = Part::both(mesh, &vertex_fields, &cell_fields)?;
        Ok(FieldWriter {
            cells: mesh.global_cells(),
            corners: mesh.kind.nodes(),
            vertex_fields,
            cell_fields,
            vertex,
            cell,
            viewer: None,
            dir: dir.to_path_buf(),
            xdmf: dir.join("fields.xmf"),
            times: files.iter().flat_map(|f| f.times.iter().copied()).collect(),
            files,
            xdmf_frames: 0,
            xdmf_block: (0, 0),
        })
    }

    /// A writer that continues the field files of a checkpoint (`files`, all complete and
    /// closed) in `dir`: the next frame opens a new file, since PETSc's HDF5 output orders the
    /// vertices by the distribution, which a restart may change. Files after the checkpoint's
    /// (frames of the interrupted run after it) are removed and `fields.xmf` is rewritten for
    /// the checkpoint's frames (rank 0 only writes files).
    pub fn resume(
        mesh: &Mesh,
        vertex_fields: Vec<OutField>,
        cell_fields: Vec<OutField>,
        dir: &Path,
        files: &[crate::checkpoint::SavedFile],
        rank0: bool,
    ) -> petsc::Result<FieldWriter> {
        let saved = files
            .iter()
            .map(|f| MeshFile {
                name: f.name.clone(),
                vertices: f.vertices,
                cells: f.cells,
                times: f.times.clone(),
            })
            .collect();
        let mut w = FieldWriter::with_files(mesh, vertex_fields, cell_fields, dir, saved)?;
        if rank0 {
            remove_field_files(dir, files.len()).map_err(|e| file_error(format!("fields: {e}")))?;
            w.rewrite_xdmf().map_err(|e| file_error(format!("fields.xmf: {e}")))?;
        }
        Ok(w)
    }

    /// The field files so far, for a checkpoint.
    pub fn saved_files(&self) -> Vec<crate::checkpoint::SavedFile> {
        self.files
            .iter()
            .map(|f| crate::checkpoint::SavedFile {
                name: f.name.clone(),
                vertices: f.vertices,
                cells: f.cells,
                times: f.times.clone(),
            })
            .collect()
    }

    /// Closes the current file (a checkpoint: every file it lists is complete); the next frame
    /// opens a new one on the same mesh.
    pub fn close_file(&mut self) {
        self.viewer = None;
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
        if self.files.last().is_some_and(|f| f.times.len() >= FRAMES_PER_FILE) {
            self.viewer = None;
        }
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

    /// Whether the next frame fits (rank 0): its size (with a new file's mesh, if it opens
    /// one), twice over for HDF5's chunks and metadata, under `ulimit -f` for the file and in
    /// the free space of the disk. A parallel HDF5 write that fails on one rank leaves the
    /// others waiting inside HDF5, so a frame that cannot fit is refused on all ranks before it
    /// is written (`Err` says why).
    pub fn room_for_frame(&self) -> Result<(), String> {
        let cell_values = self.cell.as_ref().map_or(0, |c| c.count * c.per_point);
        let frame = 8 * (self.vertex.count * self.vertex.per_point + cell_values) as u64;
        let mesh = (8 * 2 * self.vertex.count + 4 * self.corners * self.cells) as u64;
        let new_file =
            self.viewer.is_none() || self.files.last().is_some_and(|f| f.times.len() >= FRAMES_PER_FILE);
        let (current, need) = match self.files.last() {
            Some(f) if !new_file => {
                (std::fs::metadata(self.dir.join(&f.name)).map_or(0, |m| m.len()), 2 * frame + (1 << 16))
            }
            _ => (0, 2 * (frame + mesh) + (1 << 20)),
        };
        if let Some(limit) = crate::petsc::signals::file_size_limit() {
            if current + need > limit {
                return Err(format!(
                    "the next frame (about {need} bytes) would take the field file past the file size limit of {limit} bytes (ulimit -f)"
                ));
            }
        }
        if let Some(free) = crate::petsc::signals::free_bytes(&self.dir) {
            if need > free {
                return Err(format!(
                    "the next frame needs about {need} bytes, more than the {free} bytes free on the disk of {}",
                    self.dir.display()
                ));
            }
        }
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

    /// The XDMF of frame `k` (in its file) at `t` of file `m`.
    fn xdmf_frame(&self, m: usize, k: usize, t: f64) -> String {
        let f = &self.files[m];
        let topo = if self.corners == 3 { "Triangle" } else { "Quadrilateral" };
        let (h5, nc, nt) = (&f.name, f.cells, f.times.len());
        let mut x = String::new();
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
        let parts = [(&self.vertex_fields, "Node", "vertex_fields", "fields", f.vertices)].into_iter().chain(
            (!self.cell_fields.is_empty()).then_some((
                &self.cell_fields,
                "Cell",
                "cell_fields",
                "cellfields",
                nc,
            )),
        );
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
                // the dataset's time dimension: the file's frames (it is extended with each)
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
        x
    }

    /// The end of `fields.xmf` after its frames: the mesh of every file, as DataItems the frames
    /// include (XInclude resolves them wherever they stand in the Domain).
    fn xdmf_tail(&self) -> String {
        let corners = self.corners;
        let mut x = String::from("    </Grid>\n");
        for (m, f) in self.files.iter().enumerate() {
            let (h5, nv, nc) = (&f.name, f.vertices, f.cells);
            let _ = writeln!(
                x,
                r#"    <DataItem Name="cells{m}" ItemType="Uniform" Format="HDF" NumberType="Int" Precision="4" Dimensions="{nc} {corners}">{h5}:/viz/topology/cells</DataItem>
    <DataItem Name="vertices{m}" Format="HDF" NumberType="Float" Precision="8" Dimensions="{nv} 2">{h5}:/geometry/vertices</DataItem>"#
            );
        }
        x.push_str("  </Domain>\n</Xdmf>\n");
        x
    }

    const XDMF_HEAD: &'static str = r#"<?xml version="1.0" ?>
<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>
<Xdmf xmlns:xi="http://www.w3.org/2001/XInclude" Version="2.2">
  <Domain>
    <Grid Name="TimeSeries" GridType="Collection" CollectionType="Temporal">
"#;

    /// The frames of files `from..` as XDMF, and the offset (in that text) where the last
    /// file's frames start.
    fn frames_from(&self, from: usize) -> (String, usize) {
        let mut x = String::new();
        let mut last_start = 0;
        for m in from..self.files.len() {
            last_start = x.len();
            for (k, &t) in self.files[m].times.iter().enumerate() {
                x.push_str(&self.xdmf_frame(m, k, t));
            }
        }
        (x, last_start)
    }

    /// Writes `fields.xmf` anew for every frame written so far, atomically (a restart).
    fn rewrite_xdmf(&mut self) -> std::io::Result<()> {
        let (frames, last_start) = self.frames_from(0);
        let head = Self::XDMF_HEAD.len();
        self.xdmf_block = (self.files.len().saturating_sub(1), (head + last_start) as u64);
        self.xdmf_frames = self.times.len();
        let x = format!("{}{frames}{}", Self::XDMF_HEAD, self.xdmf_tail());
        write_atomically(&self.xdmf, x.as_bytes())
    }

    /// Brings `fields.xmf` up to the frames written so far (rank 0 only). Only the current
    /// file's frames (each names its dataset's shape, which grows with every frame, at most
    /// [`FRAMES_PER_FILE`]) and the tail are rewritten, in one write in place, so a frame
    /// costs the same whatever the number of frames before it.
    pub fn write_xdmf(&mut self) -> std::io::Result<()> {
        if self.xdmf_frames == 0 || !self.xdmf.exists() {
            return self.rewrite_xdmf();
        }
        if self.xdmf_frames == self.times.len() {
            return Ok(());
        }
        let (file, offset) = self.xdmf_block;
        let (frames, last_start) = self.frames_from(file);
        let x = format!("{frames}{}", self.xdmf_tail());
        use std::os::unix::fs::FileExt;
        let f = std::fs::OpenOptions::new().write(true).open(&self.xdmf)?;
        f.write_all_at(x.as_bytes(), offset)?;
        let end = offset + x.len() as u64;
        if f.metadata()?.len() > end {
            f.set_len(end)?;
        }
        self.xdmf_block = (self.files.len() - 1, offset + last_start as u64);
        self.xdmf_frames = self.times.len();
        Ok(())
    }

    pub fn times(&self) -> &[f64] {
        &self.times
    }
}

fn file_error(message: String) -> petsc::PetscError {
    petsc::PetscError { code: ffi::PETSC_ERR_FILE_WRITE as i32, message }
}

/// Removes `fields.h5` (when `keep` is 0) and every `fields_<k>.h5` with `k >= keep`.
pub fn remove_field_files(dir: &Path, keep: usize) -> std::io::Result<()> {
    let gone = |r: std::io::Result<()>| match r {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    };
    if keep == 0 {
        gone(std::fs::remove_file(dir.join("fields.h5")))?;
    }
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let k = name.strip_prefix("fields_").and_then(|r| r.strip_suffix(".h5"));
            if let Some(k) = k.filter(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit())) {
                if k.parse::<usize>().is_ok_and(|k| k >= keep) {
                    gone(std::fs::remove_file(e.path()))?;
                }
            }
        }
    }
    Ok(())
}

/// Writes `path` through a temporary file and a rename, so a reader never sees half a file. A
/// failed write (a full disk) removes the temporary file, which also gives its space back.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).and_then(|_| std::fs::rename(&tmp, path)).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}
