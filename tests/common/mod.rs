//! Shared helpers of the integration tests: spawn the real `rmt-petsc` binary (directly, or
//! under `timeout … mpirun -n N`), and read what a run wrote (diagnostics.csv, summary.json).
//! Every child runs under `timeout` with the limit `RMT_TEST_TIMEOUT_S` ([`timeout_s`]).
//!
//! The test process never initialises MPI or PETSc itself: every solver run is a child process.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::{Mutex, OnceLock};
use std::time::Instant;

/// The binary under test (built by cargo for the integration tests).
pub const BIN: &str = env!("CARGO_BIN_EXE_rmt-petsc");

/// The environment variable that sets the time limit of every child run (seconds, a whole
/// number ≥ 1), e.g. `RMT_TEST_TIMEOUT_S=3600 cargo test --release`. README "Tests" names it.
pub const TIMEOUT_VAR: &str = "RMT_TEST_TIMEOUT_S";

/// The time limit of a child run when [`TIMEOUT_VAR`] is not set. The longest single run of the
/// suite (tests/hard.rs's ball) took 177 s on 2 cores with other work on them, and at load
/// average 5–10 several runs passed 300 s; 1800 s leaves room for a machine several times
/// slower than that, and a hung MPI job still fails its test instead of hanging the suite.
pub const DEFAULT_TIMEOUT_S: u64 = 1800;

/// Seconds `timeout` waits after its SIGTERM before it sends SIGKILL.
const KILL_AFTER_S: u64 = 10;

/// The exit code of coreutils `timeout` when the command reached the limit.
const TIMED_OUT: i32 = 124;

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
    /// The signal that ended the process (`timeout` itself dies by SIGKILL when it had to send
    /// SIGKILL after [`KILL_AFTER_S`]), `None` if it exited.
    pub signal: Option<i32>,
    pub stdout: String,
    pub stderr: String,
    pub wall_s: f64,
}

impl Proc {
    fn from(o: Output, wall_s: f64) -> Proc {
        use std::os::unix::process::ExitStatusExt;
        Proc {
            code: o.status.code(),
            signal: o.status.signal(),
            stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
            wall_s,
        }
    }

    /// Everything the process printed, for assertion messages.
    pub fn dump(&self) -> String {
        let ended = match (self.code, self.signal) {
            (None, Some(sig)) => format!("killed by signal {sig}"),
            (code, _) => format!("exit code {code:?}"),
        };
        format!(
            "{ended} after {:.1} s\n--- stdout ---\n{}\n--- stderr ---\n{}",
            self.wall_s, self.stdout, self.stderr
        )
    }

    /// The lines of stderr that start with `error:`.
    pub fn error_lines(&self) -> Vec<&str> {
        self.stderr.lines().filter(|l| l.starts_with("error:")).collect()
    }
}

/// The time limit of a child run, in seconds: [`TIMEOUT_VAR`] if set, else [`DEFAULT_TIMEOUT_S`].
/// Panics, naming the variable, when the value is not a whole number of seconds ≥ 1.
pub fn timeout_s() -> u64 {
    static LIMIT: OnceLock<u64> = OnceLock::new();
    *LIMIT.get_or_init(|| {
        let value = std::env::var_os(TIMEOUT_VAR).map(|v| v.to_string_lossy().into_owned());
        parse_timeout(value.as_deref()).unwrap_or_else(|e| panic!("{e}"))
    })
}

/// Parses the value of [`TIMEOUT_VAR`] (`None`: not set).
pub fn parse_timeout(value: Option<&str>) -> Result<u64, String> {
    let Some(v) = value else { return Ok(DEFAULT_TIMEOUT_S) };
    match v.trim().parse::<u64>() {
        Ok(s) if s >= 1 => Ok(s),
        _ => Err(format!(
            "{TIMEOUT_VAR}=`{v}` is not allowed: it must be a whole number of seconds >= 1 (the time \
             limit of each run the tests spawn; unset, it is {DEFAULT_TIMEOUT_S})"
        )),
    }
}

/// Whether `p`, a process run under `timeout LIMIT`, was stopped by that limit: `timeout`
/// exits with 124, or dies by SIGKILL itself when the command ignored SIGTERM.
pub fn timed_out(p: &Proc, limit_s: u64) -> bool {
    p.code == Some(TIMED_OUT) || (p.code.is_none() && p.signal == Some(9) && p.wall_s >= limit_s as f64)
}

/// The failure message of a run that reached the time limit.
pub fn timeout_message(limit_s: u64, argv: &[&str], p: &Proc) -> String {
    format!(
        "TIME LIMIT: `{}` did not finish within {limit_s} s and was stopped; this is the time limit \
         of the test harness, not a wrong result. On a slow or busy machine raise it with \
         {TIMEOUT_VAR}=<seconds> (now {limit_s}; default {DEFAULT_TIMEOUT_S}).\n{}",
        argv.join(" "),
        p.dump()
    )
}

/// Runs `argv` (a program and its arguments) in `cwd` under `timeout` with the time limit
/// [`timeout_s`] and the environment of [`child_env`]. Every child process of the tests goes
/// through here (or [`run_with_limit`]), so a run that reaches the limit fails its test with
/// [`timeout_message`] before the caller looks at any result.
pub fn run_limited(argv: &[&str], cwd: &Path) -> Proc {
    run_with_limit(timeout_s(), argv, cwd)
}

/// [`run_limited`] with the time limit `limit_s` given.
pub fn run_with_limit(limit_s: u64, argv: &[&str], cwd: &Path) -> Proc {
    let (program, args) = argv.split_first().expect("a program to run");
    let t0 = Instant::now();
    let mut cmd = Command::new("timeout");
    cmd.arg(format!("--kill-after={KILL_AFTER_S}"))
        .arg(limit_s.to_string())
        .arg(program)
        .args(args)
        .current_dir(cwd);
    let o = child_env(&mut cmd)
        .output()
        .unwrap_or_else(|e| panic!("spawn `timeout {program} ...` (needs coreutils' timeout on PATH): {e}"));
    let p = Proc::from(o, t0.elapsed().as_secs_f64());
    if timed_out(&p, limit_s) {
        panic!("{}", timeout_message(limit_s, argv, &p));
    }
    if matches!(p.code, Some(126 | 127)) && p.stderr.starts_with("timeout: failed to run command") {
        panic!("`timeout` could not start `{program}` (is it on PATH?):\n{}", p.dump());
    }
    p
}

/// Runs the binary directly (no mpirun; MPI then starts as a singleton), in `cwd`.
pub fn run_direct(args: &[&str], cwd: &Path) -> Proc {
    let mut argv = vec![BIN];
    argv.extend_from_slice(args);
    run_limited(&argv, cwd)
}

/// Runs `mpirun -n ranks rmt-petsc args...` under `timeout`, one MPI job at a time.
pub fn run_mpi(ranks: u32, args: &[&str], cwd: &Path) -> Proc {
    run_mpi_env(ranks, args, &[], cwd)
}

/// [`run_mpi`] with extra environment variables (`env NAME=VALUE … mpirun …`).
pub fn run_mpi_env(ranks: u32, args: &[&str], env: &[(&str, &str)], cwd: &Path) -> Proc {
    let _guard = MPI_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let n = ranks.to_string();
    let pairs: Vec<String> = env.iter().map(|(k, v)| format!("{k}={v}")).collect();
    let mut argv = vec!["env"];
    argv.extend(pairs.iter().map(String::as_str));
    argv.extend(["mpirun", "-n", &n, "--oversubscribe", "--bind-to", "none", BIN]);
    argv.extend_from_slice(args);
    run_limited(&argv, cwd)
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

/// The documented header of diagnostics.csv of a fixed-step transport run.
pub const CSV_HEADER_FIXED_STEP: &str =
    "step,t,dt,snes_its,ksp_its,phi_min,phi_max,phase_volume,xi_error_max,nonfinite,wall_s";

/// The documented header of diagnostics.csv of a transport run with adaptive steps (with the
/// step adaptor's local-error columns).
pub const CSV_HEADER: &str =
    "step,t,dt,snes_its,ksp_its,phi_min,phi_max,phase_volume,xi_error_max,nonfinite,lte_phi,lte_xi,\
     lte_solid,lte_interface,lte_background,wall_s";

/// diagnostics.csv: the header and one row of numbers per accepted step; an empty field (a
/// material point not found) reads as NaN, and `NaN` itself must never be in the file.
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
                    .map(|x| match x {
                        "" => f64::NAN,
                        _ => x.parse::<f64>().ok().filter(|v| !v.is_nan()).unwrap_or_else(|| {
                            panic!("{} line {}: `{x}` is not a number", path.display(), i + 2)
                        }),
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

    /// Whether every value of column `name` is finite, or missing where a material point is
    /// not found (`<p>_x`, `<p>_y` empty on a row with `<p>_found` = 0).
    pub fn finite_or_not_found(&self, name: &str) -> bool {
        let found = name
            .strip_suffix("_x")
            .or_else(|| name.strip_suffix("_y"))
            .and_then(|p| self.header.iter().position(|h| *h == format!("{p}_found")));
        let i = self.idx(name);
        self.rows.iter().all(|r| r[i].is_finite() || (r[i].is_nan() && found.is_some_and(|f| r[f] == 0.0)))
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
pub const MECH_COLUMNS: [&str; 13] = [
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
    "drive0_vx",
    "drive0_vy",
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

/// README "Solvers and their cost": the field split by physics, as the README gives it (the
/// library's own default from `SPLIT_MIN_DOFS` up), flattened into arguments (run by
/// `tests/solid.rs::the_field_split_by_physics_gives_the_default_solvers_answer`; its names
/// are among those `tests/cli.rs::readme_petsc_options_run` requires a test of).
pub fn field_split_recipe() -> Vec<&'static str> {
    rmt_petsc::run::PHYSICS_SPLIT_SOLVER.iter().flat_map(|&(k, v)| [k, v]).collect()
}
