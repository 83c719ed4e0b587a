//! Shared helpers of the integration tests: spawn the real `rmt-petsc` binary (directly, or
//! under `timeout … mpirun -n N`), and read what a run wrote (diagnostics.csv, summary.json).
//!
//! The test process never initialises MPI or PETSc itself: every solver run is a child process.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Mutex;
use std::time::Instant;

/// The binary under test (built by cargo for the integration tests).
pub const BIN: &str = env!("CARGO_BIN_EXE_rmt-petsc");

/// Seconds after which `timeout` stops an `mpirun` (a hung MPI job must fail the test, not the
/// suite). Each test run takes a few seconds; 300 s is generous even for a debug build.
pub const MPI_TIMEOUT_S: u32 = 300;

/// At most one MPI job at a time per test binary: the machine may have only 2 cores, and two
/// 2-rank jobs at once would oversubscribe it and make the runs slow and noisy.
static MPI_LOCK: Mutex<()> = Mutex::new(());

/// The repository root (for `cases/` and `tests/cases/`).
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A test case in `tests/cases/`.
pub fn test_case(name: &str) -> PathBuf {
    repo().join("tests").join("cases").join(name)
}

/// A fresh (emptied) scratch directory for one test, under cargo's per-target tmp dir, kept
/// after the test for inspection.
pub fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("rmt-tests").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("create scratch dir");
    d
}

/// The environment every child gets: OpenMPI may run as root (CI runs as root), and PT-Scotch
/// must not start threads of its own (it can deadlock in DMPlexDistribute).
fn child_env(cmd: &mut Command) -> &mut Command {
    cmd.env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("SCOTCH_PTHREAD_NUMBER", "1")
        // no stray PETSc options from the caller's environment
        .env_remove("PETSC_OPTIONS")
}

/// What a child process did.
#[derive(Debug)]
pub struct Proc {
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
    pub wall_s: f64,
}

impl Proc {
    fn from(o: Output, wall_s: f64) -> Proc {
        Proc {
            code: o.status.code(),
            stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
            wall_s,
        }
    }

    /// Everything the process printed, for assertion messages.
    pub fn dump(&self) -> String {
        format!(
            "exit code {:?} after {:.1} s\n--- stdout ---\n{}\n--- stderr ---\n{}",
            self.code, self.wall_s, self.stdout, self.stderr
        )
    }

    /// The lines of stderr that start with `error:`.
    pub fn error_lines(&self) -> Vec<&str> {
        self.stderr.lines().filter(|l| l.starts_with("error:")).collect()
    }
}

/// Runs the binary directly (no mpirun; MPI then starts as a singleton), in `cwd`.
pub fn run_direct(args: &[&str], cwd: &Path) -> Proc {
    let t0 = Instant::now();
    let mut cmd = Command::new("timeout");
    cmd.arg("--kill-after=10").arg("120").arg(BIN).args(args).current_dir(cwd);
    let o = child_env(&mut cmd).output().expect("spawn `timeout` (coreutils) to run rmt-petsc");
    let p = Proc::from(o, t0.elapsed().as_secs_f64());
    assert_ne!(p.code, Some(124), "rmt-petsc timed out:\n{}", p.dump());
    p
}

/// Runs `mpirun -n ranks rmt-petsc args...` under `timeout`, one MPI job at a time.
pub fn run_mpi(ranks: u32, args: &[&str], cwd: &Path) -> Proc {
    let _guard = MPI_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let t0 = Instant::now();
    let mut cmd = Command::new("timeout");
    cmd.arg("--kill-after=10")
        .arg(MPI_TIMEOUT_S.to_string())
        .arg("mpirun")
        .arg("-n")
        .arg(ranks.to_string())
        .arg("--oversubscribe")
        .arg("--bind-to")
        .arg("none")
        .arg(BIN)
        .args(args)
        .current_dir(cwd);
    let o = child_env(&mut cmd)
        .output()
        .expect("spawn `timeout mpirun` (needs coreutils and OpenMPI's mpirun on PATH)");
    let p = Proc::from(o, t0.elapsed().as_secs_f64());
    assert_ne!(
        p.code,
        Some(124),
        "mpirun -n {ranks} rmt-petsc {args:?} did not finish within {MPI_TIMEOUT_S} s:\n{}",
        p.dump()
    );
    p
}

/// A finished solver run: its output directory and what the process printed.
#[derive(Debug)]
pub struct Run {
    pub ranks: u32,
    pub out: PathBuf,
    pub proc: Proc,
}

impl Run {
    /// Runs `case` on `ranks` ranks into a fresh scratch directory `name`, with extra arguments
    /// (`--set ...`, PETSc options) after the case file.
    pub fn new(name: &str, ranks: u32, case: &Path, extra: &[&str]) -> Run {
        let out = scratch(name).join("out");
        let case_s = case.to_str().expect("utf-8 path");
        let out_s = out.to_str().expect("utf-8 path");
        let mut args = vec![case_s, "--out", out_s, "-q"];
        args.extend_from_slice(extra);
        let proc = run_mpi(ranks, &args, out.parent().unwrap());
        eprintln!("[{name}] mpirun -n {ranks}: exit {:?} in {:.1} s", proc.code, proc.wall_s);
        Run { ranks, out, proc }
    }

    /// Asserts that the run exited with 0.
    pub fn assert_success(&self) -> &Run {
        assert_eq!(self.proc.code, Some(0), "run in {} failed:\n{}", self.out.display(), self.proc.dump());
        self
    }

    pub fn diagnostics(&self) -> Diagnostics {
        Diagnostics::read(&self.out.join("diagnostics.csv"))
    }

    pub fn summary(&self) -> serde_json::Value {
        read_json(&self.out.join("summary.json"))
    }
}

pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("parse {}: {e}", path.display()))
}

/// The documented header of diagnostics.csv.
pub const CSV_HEADER: &str =
    "step,t,dt,snes_its,ksp_its,phi_min,phi_max,phase_volume,xi_error_max,nonfinite,wall_s";

/// diagnostics.csv: the header and one row of numbers per accepted step.
#[derive(Debug, Clone)]
pub struct Diagnostics {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Diagnostics {
    pub fn read(path: &Path) -> Diagnostics {
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
        let mut lines = text.lines();
        let header: Vec<String> =
            lines.next().expect("a header line").split(',').map(str::to_string).collect();
        let rows: Vec<Vec<f64>> = lines
            .enumerate()
            .map(|(i, l)| {
                let r: Vec<f64> = l
                    .split(',')
                    .map(|x| {
                        x.parse::<f64>()
                            .unwrap_or_else(|e| panic!("{} line {}: `{x}`: {e}", path.display(), i + 2))
                    })
                    .collect();
                assert_eq!(
                    r.len(),
                    header.len(),
                    "{} line {}: {} columns, header has {}",
                    path.display(),
                    i + 2,
                    r.len(),
                    header.len()
                );
                r
            })
            .collect();
        Diagnostics { header, rows }
    }

    /// Index of column `name`.
    pub fn idx(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column `{name}` in {:?}", self.header))
    }

    /// Column `name`, one value per row.
    pub fn col(&self, name: &str) -> Vec<f64> {
        let i = self.idx(name);
        self.rows.iter().map(|r| r[i]).collect()
    }

    pub fn first(&self, name: &str) -> f64 {
        self.rows[0][self.idx(name)]
    }

    pub fn last(&self, name: &str) -> f64 {
        self.rows[self.rows.len() - 1][self.idx(name)]
    }
}

/// `|a − b| ≤ rel·max(|a|, |b|) + abs`.
pub fn close(a: f64, b: f64, rel: f64, abs: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + abs
}

/// ∫ φ₀ over the unit box for a single disc, φ₀ = ½[1 − tanh(d / (√2 w))] with d the signed
/// distance to the disc (formulation §3), by the midpoint rule on an n × n grid: an answer
/// independent of the solver's mesh and quadrature for `phase_volume` at t = 0.
pub fn disc_phase_volume(center: [f64; 2], radius: f64, w: f64, n: usize) -> f64 {
    let h = 1.0 / n as f64;
    let mut sum = 0.0;
    for i in 0..n {
        let x = (i as f64 + 0.5) * h;
        for j in 0..n {
            let y = (j as f64 + 0.5) * h;
            let d = (x - center[0]).hypot(y - center[1]) - radius;
            sum += 0.5 * (1.0 - (d / (std::f64::consts::SQRT_2 * w)).tanh());
        }
    }
    sum * h * h
}

/// `||J − J_fd||_F / ||J||_F` values printed by `-snes_test_jacobian`.
pub fn jacobian_errors(out: &str) -> Vec<f64> {
    out.lines()
        .filter_map(|l| l.split("||J - Jfd||_F/||J||_F = ").nth(1))
        .filter_map(|r| r.split(',').next()?.trim().parse::<f64>().ok())
        .collect()
}

/// The diagnostics columns `cols` of a 1-rank and a 2-rank run agree row by row to `rel`
/// (relative) or 1e-10 (absolute).
pub fn assert_same_columns(one: &Diagnostics, two: &Diagnostics, cols: &[&str], rel: f64) {
    for col in cols {
        let (x, y) = (one.col(col), two.col(col));
        assert_eq!(x.len(), y.len(), "{col}: step counts differ");
        for (i, (a, b)) in x.iter().zip(&y).enumerate() {
            assert!(close(*a, *b, rel, 1e-10), "{col} at row {i}: {a} (1 rank) vs {b} (2 ranks)");
        }
    }
}

/// The mechanics diagnostics compared between 1 and 2 ranks.
pub const MECH_COLUMNS: [&str; 11] = [
    "t",
    "mass",
    "phase_volume",
    "J_min",
    "J_max",
    "kinetic_energy",
    "elastic_energy",
    "contact_energy",
    "external_work",
    "phi_min",
    "phi_max",
];

/// Arguments of the 1-vs-2-rank mechanics comparisons: the transported background map and tight
/// Newton tolerances, so that the runs agree to solver tolerance.
pub const MECH_TIGHT: [&str; 6] =
    ["--set", "solver.background_map=transport", "-snes_rtol", "1e-12", "-snes_atol", "1e-13"];

/// Runs `case` with `args` on 1 and 2 ranks (`name-1`, `name-2`), asserts both succeed and
/// give the same [`MECH_COLUMNS`] to `rel`; returns the 1-rank diagnostics.
pub fn mechanics_same_on_1_and_2(name: &str, case: &Path, args: &[&str], rel: f64) -> Diagnostics {
    let one = Run::new(&format!("{name}-1"), 1, case, args);
    let two = Run::new(&format!("{name}-2"), 2, case, args);
    one.assert_success();
    two.assert_success();
    let (a, b) = (one.diagnostics(), two.diagnostics());
    assert_same_columns(&a, &b, &MECH_COLUMNS, rel);
    a
}
