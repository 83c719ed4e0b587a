//! Checkpoints: the state a run needs to continue (`--restart DIR`) on any number of ranks.
//!
//! Rank 0 gathers the state and writes one file, `DIR/checkpoint/ckpt_<k>.bin`, through a
//! temporary name, `fsync` and a rename, then points `DIR/checkpoint/latest` at it (written the
//! same way); the checkpoint before it is kept, older ones are removed. A process killed while
//! writing leaves the previous checkpoint and `latest` as they were.
//!
//! The file is ours, not PETSc's DMPlex HDF5 storage (`DMPlexTopologyView`, …): in PETSc 3.18
//! that storage does not hold a mesh's reference tree (`DMPlexSetTree`'s parents and child ids),
//! so an adaptive mesh would load without its hanging-vertex constraints; and the state is read
//! back on another number of ranks through [`crate::comm::ask_root`], keyed by each vertex's
//! position, the way an adaptation moves it. Layout (little endian):
//!
//! ```text
//! "rmt-petsc checkpoint 1\n"
//! u64 n, then n bytes of JSON: the [`Header`] (t, dt, step, counters, the harness's
//!        accumulators, the adaptive forest's leaves, the resolved case)
//! u64 vertices, u64 components
//! vertices × 2 i64: each vertex's key (its position in units of 2⁻⁴⁰ of the domain)
//! vertices × components f64: the state there (boundary values included)
//! "end\n"
//! ```
use crate::error::Error;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

const MAGIC: &[u8] = b"rmt-petsc checkpoint 1\n";
const END: &[u8] = b"end\n";
/// The checkpoint directory inside the output directory.
pub const SUBDIR: &str = "checkpoint";
/// The file naming the newest complete checkpoint.
pub const LATEST: &str = "latest";
/// Test hook: a run with this variable set to `k` kills itself with SIGKILL while writing its
/// `k`-th checkpoint, after the data and before the rename (tests/restart.rs).
pub const CRASH_VAR: &str = "RMT_PETSC_TEST_CRASH_IN_CHECKPOINT";

/// A diagnostics row as stored (NaN, a point not found, as `null`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SavedRow {
    pub names: Vec<String>,
    pub values: Vec<Option<f64>>,
}

impl SavedRow {
    pub fn of(r: &crate::diagnostics::Row) -> SavedRow {
        SavedRow {
            names: r.columns.iter().map(|c| c.0.clone()).collect(),
            values: r.columns.iter().map(|c| c.1.is_finite().then_some(c.1)).collect(),
        }
    }
    pub fn row(&self) -> crate::diagnostics::Row {
        crate::diagnostics::Row {
            columns: self
                .names
                .iter()
                .cloned()
                .zip(self.values.iter().map(|v| v.unwrap_or(f64::NAN)))
                .collect(),
        }
    }
}

/// One HDF5 file of the fields as a checkpoint records it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SavedFile {
    pub name: String,
    pub vertices: usize,
    pub cells: usize,
    pub times: Vec<f64>,
}

/// What the run harness keeps between steps, as of the checkpoint.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Harness {
    pub mass0: Option<f64>,
    /// Gauss points per direction of the mass in the cells where H turns
    /// ([`crate::method::Method::mass_rule_points`]: [`crate::eulerian::MASS_RULE_POINTS`], or 2
    /// for the Lagrangian solver); 2 in a checkpoint that predates the field (the full rule
    /// everywhere).
    #[serde(default = "legacy_mass_rule")]
    pub mass_rule_points: usize,
    pub work: f64,
    pub prev_power: Option<f64>,
    /// The index of the next output time.
    pub next_output: usize,
    pub prev_t: f64,
    /// The wall clock of the `wall_s` column at the checkpoint.
    pub wall_s: f64,
    pub output_s: f64,
    pub first: Option<SavedRow>,
    pub last: Option<SavedRow>,
    pub adaptations: Vec<crate::method::Adaptation>,
    pub cells: usize,
    pub dofs: usize,
    /// Rejected steps, SNES failures, Newton and linear iterations so far.
    pub counts: [i32; 4],
    /// The byte length of `diagnostics.csv` (rank 0) after the checkpoint's step.
    pub csv_bytes: u64,
    /// The field files (all closed) and their frames; `None` without field output.
    pub files: Option<Vec<SavedFile>>,
}

fn legacy_mass_rule() -> usize {
    2
}

/// The checkpoint's header.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Header {
    /// The checkpoint's number `k` (`ckpt_<k>.bin`).
    pub index: u64,
    /// What made it: `interval`, `wall clock`, `end`, or a signal's name.
    pub reason: String,
    pub t: f64,
    pub step: i32,
    /// The first step after the checkpoint.
    pub dt_next: f64,
    /// The times of BDF2's history (the states of the two steps before `t`), stored after the
    /// state at every vertex; `None`: the checkpoint holds the state only, and BDF2 restarts
    /// there with a first-order step.
    #[serde(default)]
    pub history_times: Option<[f64; 2]>,
    pub ranks: i32,
    pub written_at: String,
    pub harness: Harness,
    /// The adaptive forest's leaves (level, i, j), `None` for a mesh made from the case alone.
    pub leaves: Option<Vec<[u32; 3]>>,
    /// The resolved case of the run that wrote it.
    pub case: serde_json::Value,
}

/// A checkpoint read back (rank 0 has the state; the other ranks the header only).
pub struct Loaded {
    pub header: Header,
    pub path: PathBuf,
    pub keys: Vec<[i64; 2]>,
    pub values: Vec<f64>,
    pub components: usize,
}

/// The key of a vertex at `x` in the box `[lower, upper]`: its position in units of 2⁻⁴⁰ of the
/// box, rounded, the same on every rank count (vertex coordinates are copied, never recomputed,
/// by the distribution).
pub fn key(x: [f64; 2], lower: [f64; 2], upper: [f64; 2]) -> [i64; 2] {
    let s = (1u64 << 40) as f64;
    [0, 1].map(|d| ((x[d] - lower[d]) / (upper[d] - lower[d]) * s).round() as i64)
}

fn io(path: &Path, e: std::io::Error) -> Error {
    Error::Io(format!("checkpoint {}: {e}", path.display()))
}

/// The path of checkpoint `k` in `out_dir`.
pub fn path_of(out_dir: &Path, k: u64) -> PathBuf {
    out_dir.join(SUBDIR).join(format!("ckpt_{k}.bin"))
}

/// Writes checkpoint `header.index` (rank 0): the file, then `latest`, then removes the one
/// before the previous.
pub fn write(
    out_dir: &Path,
    header: &Header,
    keys: &[[i64; 2]],
    values: &[f64],
    components: usize,
) -> Result<PathBuf, Error> {
    let dir = out_dir.join(SUBDIR);
    std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
    let path = path_of(out_dir, header.index);
    let json = serde_json::to_vec(header).map_err(|e| Error::Io(format!("checkpoint header: {e}")))?;
    let mut bytes = Vec::with_capacity(json.len() + 64 + keys.len() * 16 + values.len() * 8);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&(json.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&json);
    bytes.extend_from_slice(&(keys.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&(components as u64).to_le_bytes());
    for k in keys {
        bytes.extend_from_slice(&k[0].to_le_bytes());
        bytes.extend_from_slice(&k[1].to_le_bytes());
    }
    for v in values {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    bytes.extend_from_slice(END);
    let tmp = path.with_extension("bin.tmp");
    {
        let mut f = std::fs::File::create(&tmp).map_err(|e| io(&tmp, e))?;
        f.write_all(&bytes).and_then(|_| f.sync_all()).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            io(&tmp, e)
        })?;
    }
    if std::env::var(CRASH_VAR).ok().and_then(|v| v.parse::<u64>().ok()) == Some(header.index) {
        crate::petsc::signals::kill_self();
    }
    std::fs::rename(&tmp, &path).map_err(|e| io(&path, e))?;
    let name = format!("ckpt_{}.bin\n", header.index);
    crate::output::write_atomically(&dir.join(LATEST), name.as_bytes())
        .map_err(|e| io(&dir.join(LATEST), e))?;
    if header.index >= 2 {
        let _ = std::fs::remove_file(path_of(out_dir, header.index - 2));
    }
    Ok(path)
}

fn take<'a>(b: &mut &'a [u8], n: usize, path: &Path) -> Result<&'a [u8], Error> {
    if b.len() < n {
        return Err(Error::Input(format!("--restart: {} is truncated", path.display())));
    }
    let (h, t) = b.split_at(n);
    *b = t;
    Ok(h)
}

fn u64_of(b: &mut &[u8], path: &Path) -> Result<u64, Error> {
    Ok(u64::from_le_bytes(take(b, 8, path)?.try_into().expect("8 bytes")))
}

/// Reads one checkpoint file.
pub fn read(path: &Path) -> Result<Loaded, Error> {
    let data = std::fs::read(path)
        .map_err(|e| Error::Input(format!("--restart: cannot read {}: {e}", path.display())))?;
    let mut b = &data[..];
    if take(&mut b, MAGIC.len(), path)? != MAGIC {
        return Err(Error::Input(format!("--restart: {} is not an rmt-petsc checkpoint", path.display())));
    }
    let n = u64_of(&mut b, path)? as usize;
    let header: Header = serde_json::from_slice(take(&mut b, n, path)?)
        .map_err(|e| Error::Input(format!("--restart: {}: unreadable header: {e}", path.display())))?;
    let nv = u64_of(&mut b, path)? as usize;
    let nc = u64_of(&mut b, path)? as usize;
    let kb = take(&mut b, nv.saturating_mul(16), path)?;
    let keys = kb
        .chunks_exact(16)
        .map(|c| {
            [
                i64::from_le_bytes(c[..8].try_into().expect("8 bytes")),
                i64::from_le_bytes(c[8..].try_into().expect("8 bytes")),
            ]
        })
        .collect();
    let vb = take(&mut b, nv.saturating_mul(nc).saturating_mul(8), path)?;
    let values = vb.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))).collect();
    if b != END {
        return Err(Error::Input(format!("--restart: {} is truncated or has trailing data", path.display())));
    }
    Ok(Loaded { header, path: path.to_path_buf(), keys, values, components: nc })
}

/// The newest readable checkpoint of the run in `out_dir`: the one `latest` names, else (with a
/// warning) the highest-numbered one that reads.
pub fn read_latest(out_dir: &Path) -> Result<Loaded, Error> {
    let dir = out_dir.join(SUBDIR);
    let named = std::fs::read_to_string(dir.join(LATEST)).ok().map(|s| dir.join(s.trim()));
    if let Some(p) = &named {
        match read(p) {
            Ok(l) => return Ok(l),
            Err(e) => eprintln!("warning: {e}; looking for an older checkpoint"),
        }
    }
    let mut found: Vec<(u64, PathBuf)> = std::fs::read_dir(&dir)
        .map_err(|e| {
            Error::Input(format!(
                "--restart: {} has no checkpoint ({}: {e}); a run writes them with output.checkpoint_interval, output.checkpoint_wall_s or on SIGTERM/SIGINT/SIGUSR1",
                out_dir.display(),
                dir.display()
            ))
        })?
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let k = name.strip_prefix("ckpt_")?.strip_suffix(".bin")?.parse().ok()?;
            Some((k, e.path()))
        })
        .collect();
    found.sort();
    for (_, p) in found.iter().rev() {
        if Some(p) == named.as_ref() {
            continue;
        }
        if let Ok(l) = read(p) {
            return Ok(l);
        }
    }
    Err(Error::Input(format!("--restart: {} holds no readable checkpoint", dir.display())))
}

/// The keys of `a` and `b` (JSON objects, nested) whose values differ, as `section.key` paths;
/// keys under `ignore` prefixes are skipped.
pub fn differing_keys(a: &serde_json::Value, b: &serde_json::Value, ignore: &[&str]) -> Vec<String> {
    fn walk(
        a: Option<&serde_json::Value>,
        b: Option<&serde_json::Value>,
        path: &str,
        ignore: &[&str],
        out: &mut Vec<String>,
    ) {
        if ignore.iter().any(|p| path == *p || path.starts_with(&format!("{p}."))) {
            return;
        }
        match (a, b) {
            (Some(serde_json::Value::Object(x)), Some(serde_json::Value::Object(y))) => {
                let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                keys.sort();
                keys.dedup();
                for k in keys {
                    let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                    walk(x.get(k), y.get(k), &p, ignore, out);
                }
            }
            (x, y) if x == y => {}
            _ => out.push(path.to_string()),
        }
    }
    let mut out = Vec::new();
    walk(Some(a), Some(b), "", ignore, &mut out);
    out
}

/// A value of `v` at a dotted path, for error messages.
pub fn value_at<'a>(v: &'a serde_json::Value, path: &str) -> Option<&'a serde_json::Value> {
    path.split('.').try_fold(v, |v, k| v.get(k))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differing_keys_skip_what_a_restart_may_change() {
        let a = serde_json::json!({"time": {"t_end": 1.0, "dt": 0.1}, "output": {"dir": "a"}, "mesh": {"cells": [4, 4]}});
        let b = serde_json::json!({"time": {"t_end": 2.0, "dt": 0.2}, "output": {"dir": "b"}, "mesh": {"cells": [4, 8]}});
        assert_eq!(differing_keys(&a, &b, &["time.t_end", "output", "petsc"]), ["mesh.cells", "time.dt"]);
    }

    #[test]
    fn a_restart_may_change_the_newton_control_but_not_the_model() {
        let a = serde_json::json!({"solver": {"rebuild_by_cost": false, "reuse_jacobian": true, "density": "pointwise"}});
        let b = serde_json::json!({"solver": {"rebuild_by_cost": true, "reuse_jacobian": false, "density": "field"}});
        assert_eq!(differing_keys(&a, &b, crate::run::RESTART_MAY_CHANGE), ["solver.density"]);
        assert_eq!(
            crate::run::restart_may_change_text(),
            "time.t_end, output.*, expect, solver.reuse_jacobian, solver.rebuild_by_cost and PETSc options"
        );
    }

    #[test]
    fn keys_are_exact_lattice_positions() {
        let k = key([0.25, 1.0], [0.0, -1.0], [1.0, 1.0]);
        assert_eq!(k, [1 << 38, 1 << 40]);
    }
}
