//! Limits before allocation (issue 14, item 5): the size of a run estimated from the case alone
//! (cells, dofs, matrix nonzeros, peak memory), printed by `rmt-petsc check`, and the cases
//! refused before anything is allocated: more dofs or nonzeros than PETSc's 32-bit indices count,
//! more memory than the machine has, more output frames than [`MAX_OUTPUT_FRAMES`].
//!
//! The memory model (one rank) is `MEMORY_BASE_BYTES + dofs × b`, with `b` the bytes per dof
//! of the solver: [`TRANSPORT_BYTES_PER_DOF`] for the transport problem (GMRES, block Jacobi
//! with LU blocks), `MECHANICS_BYTES_PER_DOF[0] + MECHANICS_BYTES_PER_DOF[1] × log2(dofs)` for
//! the solid-mechanics problem (MUMPS LU, whose fill grows with the size). Calibrated on the
//! peak resident memory (`/usr/bin/time -v`, one rank, `output.fields: false`) of short runs of
//! `cases/translate_disc.yaml` (8085, 32165, 128325, 512645 dofs: 84, 183, 573, 2155 MB) and
//! `cases/bar_clamped.yaml` (15135, 60265, 240525 dofs: 145, 454, 1774 MB); the model meets
//! them within 5 %. Each further rank adds about [`MEMORY_BASE_BYTES`]. The Jacobian's COO
//! pattern (`src/problem.rs`) holds about 16 B per element-matrix entry (PETSc's permutation and
//! our values) on top of the matrix: 80 entries per dof with 5 unknowns per vertex when it was
//! fitted, 61–67 since the pattern holds only the coupled component pairs (an overestimate of
//! up to 0.3 kB per dof).

use super::*;
use crate::fem::ogrid::o_grid_counts;

/// The largest number of field frames a run may write (`time.t_end / output.interval`).
pub const MAX_OUTPUT_FRAMES: f64 = 100_000.0;

/// The largest count PETSc's 32-bit `PetscInt` holds (dofs, matrix nonzeros, cells).
pub const PETSC_INT_MAX: f64 = i32::MAX as f64;

/// Peak resident memory of a one-rank run that does not depend on its size (the PETSc, MPI and
/// MUMPS libraries, the process), in bytes.
pub const MEMORY_BASE_BYTES: f64 = 48e6;

/// Peak resident memory per dof of the transport problem, in bytes (the Jacobian and its COO
/// pattern, its LU blocks, the vectors).
pub const TRANSPORT_BYTES_PER_DOF: f64 = 4.1e3;

/// Peak resident memory per dof of the solid-mechanics problem, in bytes: `[a, b]` in
/// `a + b log2(dofs)` (MUMPS's factors fill more as the mesh grows).
pub const MECHANICS_BYTES_PER_DOF: [f64; 2] = [3800.0, 189.0];

/// The environment variable that replaces this machine's available memory as the limit (in GB),
/// for a run whose ranks span several machines.
pub const MEMORY_LIMIT_VAR: &str = "RMT_MEMORY_LIMIT_GB";

/// What a run of a case will need, from the case alone.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Cells of the mesh (an adaptive mesh: of its base grid, the fewest it can have).
    pub cells: f64,
    /// An adaptive mesh's most cells (`mesh.adapt.max_cells`, or its finest grid if fewer).
    pub max_cells: Option<f64>,
    /// Unknowns per mesh vertex.
    pub per_node: f64,
    /// Unknowns (the vertices times `per_node`; the walls' prescribed values included).
    pub dofs: f64,
    /// Nonzeros of the Jacobian (a Q1 vertex couples to 9 vertices).
    pub nonzeros: f64,
    /// Peak memory of a one-rank run, in bytes.
    pub bytes: f64,
    /// Output frames of the fields (`null` when fields are not written).
    pub frames: Option<f64>,
}

impl Estimate {
    /// Two YAML comment lines for `rmt-petsc check`: the estimate, and the memory the run may
    /// use (which changes with what else runs on the machine).
    pub fn report(&self) -> String {
        let max =
            self.max_cells.map(|m| format!(" (adaptive: up to {} cells)", fmt_count(m))).unwrap_or_default();
        let frames = self.frames.map(|f| format!(", {} output frames", fmt_count(f))).unwrap_or_default();
        let machine = match memory_limit() {
            Some((limit, what)) => format!("# memory limit: {} ({what})\n", fmt_bytes(limit)),
            None => String::new(),
        };
        format!(
            "# estimate: {} cells{max}, {} dofs, {} matrix nonzeros, peak memory about {} on 1 rank \
             (+ {} per further rank){frames}\n{machine}",
            fmt_count(self.cells),
            fmt_count(self.dofs),
            fmt_count(self.nonzeros),
            fmt_bytes(self.bytes),
            fmt_bytes(MEMORY_BASE_BYTES)
        )
    }
}

fn fmt_count(v: f64) -> String {
    if v < 1e7 {
        format!("{v:.0}")
    } else {
        format!("{v:.3e}")
    }
}

fn fmt_bytes(b: f64) -> String {
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.0} MB", b / 1e6)
    }
}

/// The memory a run may use, in bytes, and where the figure comes from: `RMT_MEMORY_LIMIT_GB`
/// if set, else this machine's `MemAvailable` (`/proc/meminfo`; there is no swap to fall back
/// on). `None` where neither is known.
pub fn memory_limit() -> Option<(f64, String)> {
    if let Some(gb) = std::env::var(MEMORY_LIMIT_VAR).ok().and_then(|v| v.trim().parse::<f64>().ok()) {
        return Some((gb * 1e9, format!("{MEMORY_LIMIT_VAR} = {gb}")));
    }
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kb = |key: &str| {
        info.lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|r| r.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
    };
    let (total, available) = (kb("MemTotal:")?, kb("MemAvailable:").or(kb("MemTotal:"))?);
    Some((
        available * 1e3,
        format!("this machine's MemAvailable in /proc/meminfo, of MemTotal {}", fmt_bytes(total * 1e3)),
    ))
}

/// Peak resident memory per dof (see the module's documentation).
pub fn bytes_per_dof(mechanics: bool, dofs: f64) -> f64 {
    if mechanics {
        MECHANICS_BYTES_PER_DOF[0] + MECHANICS_BYTES_PER_DOF[1] * dofs.max(2.0).log2()
    } else {
        TRANSPORT_BYTES_PER_DOF
    }
}

impl Case {
    /// The size of a run of this case (see [`Estimate`]).
    pub fn estimate(&self) -> Estimate {
        let lagrangian = self.solver.method == Method::Lagrangian && self.material.is_some();
        let per_node = if lagrangian {
            4.0
        } else if self.material.is_some() && self.solver.density == DensityMode::Field {
            6.0
        } else {
            5.0
        };
        let [nx, ny] = self.mesh.cells.map(f64::from);
        let (grid, max_cells) = match &self.mesh.adapt {
            None => {
                let f = 2f64.powi(self.mesh.refine as i32);
                ([nx * f, ny * f], None)
            }
            Some(a) => {
                let [fx, fy] = self.mesh.fine_cells();
                ([nx, ny], Some((a.max_cells as f64).min(fx * fy)))
            }
        };
        let (cells, vertices) = if lagrangian {
            let h = self.cell_size();
            let cells = match self.bodies.first() {
                Some(Body::Disc { radius, .. }) => {
                    let (n, m) = o_grid_counts(*radius, self.min_cell_size());
                    (n * n + 4 * n * m) as f64
                }
                Some(Body::Rectangle { lower, upper }) => (0..2)
                    .map(|k| {
                        let extent = upper[k].min(self.domain.upper[k]) - lower[k].max(self.domain.lower[k]);
                        (extent / h[k]).round().max(1.0)
                    })
                    .product(),
                None => 0.0,
            };
            (cells, cells + 2.0 * cells.sqrt() + 1.0)
        } else {
            (grid[0] * grid[1], (grid[0] + 1.0) * (grid[1] + 1.0))
        };
        let dofs = per_node * vertices;
        let frames = self.output.fields.then(|| (self.time.t_end / self.output.interval).ceil() + 1.0);
        Estimate {
            cells,
            max_cells,
            per_node,
            dofs,
            nonzeros: dofs * 9.0 * per_node,
            bytes: MEMORY_BASE_BYTES + dofs * bytes_per_dof(self.material.is_some(), dofs),
            frames,
        }
    }

    /// Refuses a case too large for PETSc's indices or this machine's memory, or one that
    /// asks for more than [`MAX_OUTPUT_FRAMES`] frames. Called by [`Case::validate`].
    pub(super) fn validate_limits(&self) -> Result<(), CaseError> {
        let frames = self.time.t_end / self.output.interval;
        if self.output.fields && (frames > MAX_OUTPUT_FRAMES || frames.is_nan()) {
            return Err(CaseError::new(
                "output.interval",
                format!(
                    "{} is not allowed; with time.t_end = {} it asks for {} field frames, at most \
                     {} are allowed: give output.interval >= {} (or output.fields: false)",
                    fmt_num(self.output.interval),
                    fmt_num(self.time.t_end),
                    fmt_num(round_sig(frames, 3)),
                    MAX_OUTPUT_FRAMES,
                    fmt_num(round_sig(self.time.t_end / MAX_OUTPUT_FRAMES, 3))
                ),
            ));
        }
        let e = self.estimate();
        let mesh = || {
            let refine = if self.mesh.refine > 0 {
                format!(" with mesh.refine = {}", self.mesh.refine)
            } else {
                String::new()
            };
            format!("[{}, {}]{refine} is not allowed", self.mesh.cells[0], self.mesh.cells[1])
        };
        let too_many = [("cells", e.cells), ("dofs", e.dofs), ("matrix nonzeros", e.nonzeros)];
        if let Some((what, n)) = too_many.iter().find(|(_, n)| *n > PETSC_INT_MAX) {
            return Err(CaseError::new(
                "mesh.cells",
                format!(
                    "{}; it gives {} {what}, more than the 32-bit indices (PetscInt) of this PETSc \
                     build count ({}); use fewer cells",
                    mesh(),
                    fmt_count(*n),
                    i32::MAX
                ),
            ));
        }
        if let Some((limit, what)) = memory_limit() {
            if e.bytes > limit {
                return Err(CaseError::new(
                    "mesh.cells",
                    format!(
                        "{}; it gives {} dofs, which need about {} of memory (rmt-petsc check \
                         prints the estimate), more than the {} the run may use ({what}); use \
                         fewer cells, or set {MEMORY_LIMIT_VAR} for ranks that span several \
                         machines",
                        mesh(),
                        fmt_count(e.dofs),
                        fmt_bytes(e.bytes),
                        fmt_bytes(limit)
                    ),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::case::test_cases::*;
    use crate::case::*;

    #[test]
    fn estimates_count_the_mesh() {
        // VALID: 32 × 32 refined once, transport: 5 unknowns per vertex
        let c = parse(VALID, "t", &[]).unwrap();
        let e = c.estimate();
        assert_eq!(e.cells, 4096.0);
        assert_eq!(e.dofs, 5.0 * 65.0 * 65.0);
        assert_eq!(e.nonzeros, e.dofs * 45.0);
        assert_eq!(e.bytes, MEMORY_BASE_BYTES + TRANSPORT_BYTES_PER_DOF * e.dofs);
        // the calibration runs (one rank, peak RSS): the model within 5 %
        for (mech, dofs, mb) in [
            (false, 8085.0, 83.8),
            (false, 32165.0, 182.7),
            (false, 128325.0, 573.5),
            (false, 512645.0, 2154.7),
            (true, 15135.0, 145.2),
            (true, 60265.0, 454.2),
            (true, 240525.0, 1774.3),
        ] {
            let model = (MEMORY_BASE_BYTES + dofs * bytes_per_dof(mech, dofs)) / 1e6;
            assert!((model / mb - 1.0).abs() < 0.05, "{dofs} dofs: model {model} MB, measured {mb} MB");
        }
        assert_eq!(e.frames, Some(11.0));
        let c = parse(MECH, "m", &s(&["solver.density=field"])).unwrap();
        assert_eq!(c.estimate().per_node, 6.0);
    }

    #[test]
    fn too_large_cases_are_refused() {
        assert_eq!(
            err(VALID, &["mesh.cells=[4096, 4096]", "mesh.refine=0"]),
            "mesh.cells: [4096, 4096] is not allowed; it gives 3.777e9 matrix nonzeros, more than \
             the 32-bit indices (PetscInt) of this PETSc build count (2147483647); use fewer cells"
        );
        assert_eq!(
            err(VALID, &["mesh.cells=[4096, 4096]", "mesh.refine=6"]),
            "mesh.cells: [4096, 4096] with mesh.refine = 6 is not allowed; it gives 6.872e10 \
             cells, more than the 32-bit indices (PetscInt) of this PETSc build count \
             (2147483647); use fewer cells"
        );
        assert_eq!(
            err(VALID, &["output.interval=1e-300"]),
            "output.interval: 1e-300 is not allowed; with time.t_end = 1 it asks for 1e300 field \
             frames, at most 100000 are allowed: give output.interval >= 1e-5 (or output.fields: \
             false)"
        );
        assert!(parse(VALID, "t", &s(&["output.interval=1e-5"])).is_ok());
        assert!(parse(VALID, "t", &s(&["output.interval=1e-300", "output.fields=false"])).is_ok());
    }
}
