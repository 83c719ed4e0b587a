//! Checkpoint and restart (README "Checkpoint and restart"), signals, and output that is never
//! wrong (issue 14), tested on the real binary:
//!
//! - a run killed with SIGKILL in the middle of a checkpoint leaves the previous one, and a
//!   restart from it on 1, 2 or 3 ranks repeats the uninterrupted run's diagnostics to solver
//!   tolerance, row by row, with every row and every output frame once (a transport, a solid and
//!   an adaptive case);
//! - SIGTERM (to the ranks) ends a 2-rank run after a step with a checkpoint,
//!   `summary.json` says `interrupted by SIGTERM at t = …` and the exit code is 1; the restart
//!   on 1 rank completes the run and repeats the uninterrupted run's rows to solver tolerance
//!   (the checkpoint holds BDF2's history, so nothing restarts at the signal's step);
//! - a second run into a directory in use exits 2 naming the first's pid and host; a dead run's
//!   lock is taken over; a stale result that cannot be removed is refused; a restart of another
//!   case names the differing keys; a write past `ulimit -f` is an error with a final reason,
//!   whole diagnostics rows and a `fields.xmf` that lists exactly the frames in the HDF5 files;
//!   so is a full disk (a tmpfs of its own, as root), with no temporary file left.
mod common;

use common::*;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// One test of this file at a time: several spawn MPI jobs of their own.
static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

const CRASH_VAR: &str = "RMT_PETSC_TEST_CRASH_IN_CHECKPOINT";

/// `mpirun -n ranks rmt-petsc args…` under `timeout`, with extra environment variables.
fn mpi_env(ranks: u32, args: &[&str], env: &[(&str, &str)]) -> Proc {
    run_mpi_env(ranks, args, env, Path::new(env!("CARGO_TARGET_TMPDIR")))
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Copies directory `from` to `to` (files and one level of subdirectories, as a run writes).
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let dst = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dst);
        } else {
            std::fs::copy(e.path(), dst).unwrap();
        }
    }
}

/// Every step once, in order, and `t` increasing.
fn assert_rows_once(d: &Diagnostics, what: &str) {
    let (steps, t) = (d.col("step"), d.col("t"));
    for (i, st) in steps.iter().enumerate() {
        assert_eq!(*st, i as f64, "{what}: row {i} is step {st} (a row duplicated or lost)");
    }
    assert!(t.windows(2).all(|w| w[1] > w[0]), "{what}: t does not increase");
}

/// The rows of `got` equal those of `want` in every column but the wall clock and the
/// iteration counts (which depend on the rank count), to `rel`.
fn assert_same_rows(want: &Diagnostics, got: &Diagnostics, rel: f64, what: &str) {
    assert_eq!(want.header, got.header, "{what}: header");
    assert_eq!(want.rows.len(), got.rows.len(), "{what}: row count");
    for (c, name) in want.header.iter().enumerate() {
        if ["wall_s", "snes_its", "ksp_its"].contains(&name.as_str()) {
            continue;
        }
        // the step adaptor's weighted error estimates are round-off at about eps |u| / atol where
        // a field is integrated exactly (1e-11 for ξ on an affine map): 1e-9 is far below 1
        let floor = if name.starts_with("lte_") { 1e-9 } else { 1e-12 };
        for (i, (a, b)) in want.rows.iter().zip(&got.rows).enumerate() {
            let (a, b) = (a[c], b[c]);
            let same = (a.is_nan() && b.is_nan()) || close(a, b, rel, floor);
            assert!(same, "{what}: {name} at row {i}: {a} uninterrupted, {b} restarted");
        }
    }
}

/// fields.xmf lists exactly the frames of the HDF5 files (every file's `/time` length), at the
/// summary's output times, and every file it names exists.
fn assert_frames(out: &Path, summary: &serde_json::Value) {
    let xmf = std::fs::read_to_string(out.join("fields.xmf")).expect("fields.xmf");
    let opts = roxmltree::ParsingOptions { allow_dtd: true, ..Default::default() };
    let doc = roxmltree::Document::parse_with_options(&xmf, opts).expect("fields.xmf is XML");
    let times: Vec<f64> = doc
        .descendants()
        .filter(|n| n.has_tag_name("Time"))
        .map(|n| n.attribute("Value").unwrap().parse().unwrap())
        .collect();
    let want: Vec<f64> =
        summary["output_times"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(times.len(), want.len(), "fields.xmf frames vs summary output_times");
    for (a, b) in times.iter().zip(&want) {
        assert!(close(*a, *b, 1e-12, 0.0), "frame time {a} vs {b}");
    }
    let mut frames = 0;
    for f in summary["field_files"].as_array().unwrap() {
        let name = f.as_str().unwrap();
        let h5 = hdf5::File::open(out.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let n = h5.dataset("vertex_fields/fields_phi").map(|d| d.shape()[0]).unwrap_or(0);
        frames += n;
    }
    assert_eq!(frames, want.len(), "frames in the HDF5 files vs fields.xmf");
    for e in std::fs::read_dir(out).unwrap().flatten() {
        let n = e.file_name().to_string_lossy().into_owned();
        if n.ends_with(".h5") {
            assert!(
                summary["field_files"].as_array().unwrap().iter().any(|f| f == n.as_str()),
                "{n} is not one of the run's field files"
            );
        }
    }
}

/// Runs `case` (with `args`) uninterrupted on 1 rank, then again on `crash_ranks` ranks killed
/// with SIGKILL while it writes checkpoint `k`, and restarts a copy of the killed run on each of
/// `restart_ranks`: each must repeat the uninterrupted diagnostics to `rel` and its frames.
fn crash_and_restart(
    name: &str,
    case: &Path,
    args: &[&str],
    k: u32,
    crash_ranks: u32,
    restart_ranks: &[u32],
    rel: f64,
) {
    let full = Run::new(&format!("{name}-full"), 1, case, args);
    full.assert_success();
    let want = full.diagnostics();
    assert_rows_once(&want, "uninterrupted");
    let crashed = scratch(&format!("{name}-crash")).join("out");
    let mut a = vec![s(case), "--out", s(&crashed), "-q"];
    a.extend_from_slice(args);
    let kk = k.to_string();
    let p = mpi_env(crash_ranks, &a, &[(CRASH_VAR, &kk)]);
    assert_ne!(p.code, Some(0), "the run should have been killed in checkpoint {k}:\n{}", p.dump());
    let ck = crashed.join("checkpoint");
    assert!(!ck.join(format!("ckpt_{k}.bin")).exists(), "checkpoint {k} was being written: not renamed");
    let latest = std::fs::read_to_string(ck.join("latest")).expect("latest");
    assert_eq!(latest.trim(), format!("ckpt_{}.bin", k - 1), "latest names the previous checkpoint");
    assert_eq!(read_json(&crashed.join("summary.json"))["reason"], "running", "a SIGKILL leaves `running`");
    for &n in restart_ranks {
        let out = scratch(&format!("{name}-restart-{n}")).join("out");
        copy_dir(&crashed, &out);
        let mut a = vec![s(case), "--restart", s(&out), "-q"];
        a.extend_from_slice(args);
        let p = run_mpi(n, &a, out.parent().unwrap());
        assert_eq!(p.code, Some(0), "restart on {n} ranks:\n{}", p.dump());
        let summary = read_json(&out.join("summary.json"));
        assert_eq!(summary["complete"], true);
        assert!(
            summary["restarted_from"].as_str().unwrap().ends_with(&format!("ckpt_{}.bin", k - 1)),
            "{}",
            summary["restarted_from"]
        );
        let got = Diagnostics::read(&out.join("diagnostics.csv"));
        assert_rows_once(&got, &format!("restart on {n} ranks"));
        assert_same_rows(&want, &got, rel, &format!("{name}, restart on {n} ranks"));
        if full.summary()["output_times"].is_array() {
            assert_eq!(summary["output_times"], full.summary()["output_times"], "the same frames");
            assert_frames(&out, &summary);
        }
        for key in ["steps", "t_final"] {
            assert_eq!(summary[key], full.summary()[key], "{key}");
        }
    }
}

/// A rotating disc (transport, SUPG, adaptive steps): killed in checkpoint 3 on 2 ranks,
/// restarted from checkpoint 2 (t = 0.3) on 1, 2 and 3 ranks.
#[test]
fn transport_restart_repeats_the_run_on_1_2_and_3_ranks() {
    let _g = serial();
    let args = ["--set", "time.t_end=0.5", "--set", "output.checkpoint_interval=0.1"];
    crash_and_restart("transport", &test_case("rotate.yaml"), &args, 3, 2, &[1, 2, 3], 1e-9);
}

/// The clamped bar (solid mechanics, a drive, material points): killed in checkpoint 2 on 1
/// rank, restarted from checkpoint 1 on 2 ranks.
#[test]
fn solid_restart_repeats_the_run_on_another_rank_count() {
    let _g = serial();
    let mut args = vec!["--set", "time.t_end=0.02", "--set", "output.checkpoint_interval=0.005"];
    args.extend(MECH_TIGHT);
    crash_and_restart("solid", &test_case("bar.yaml"), &args, 2, 1, &[2], 1e-8);
}

/// The Lagrangian solver to t = 0.02 with tight Newton tolerances and the checkpoint setting
/// `checkpoints`.
fn lagrangian_to_0_02(checkpoints: &str) -> [&str; 10] {
    [
        "--set",
        "solver.method=lagrangian",
        "--set",
        "time.t_end=0.02",
        "--set",
        checkpoints,
        "-snes_rtol",
        "1e-12",
        "-snes_atol",
        "1e-13",
    ]
}

/// The Lagrangian reference solver (its own mesh of the body, clamped at a wall, a drive):
/// killed in checkpoint 2 on 2 ranks, restarted from checkpoint 1 on 1 and 3 ranks.
#[test]
fn lagrangian_restart_repeats_the_run_on_1_and_3_ranks() {
    let _g = serial();
    let args = lagrangian_to_0_02("output.checkpoint_interval=0.005");
    crash_and_restart("lagrangian", &test_case("bar.yaml"), &args, 2, 2, &[1, 3], 1e-8);
}

/// An adaptive mesh (adapted at t = 0.1 on schedule and at its band's edge): the checkpoint
/// holds the adapted forest; killed in checkpoint 3 (t = 0.2) on 2 ranks, restarted from
/// checkpoint 2 on 3 ranks, with the same cells, adaptations and mass bookkeeping.
#[test]
fn adaptive_restart_keeps_the_adapted_mesh() {
    let _g = serial();
    let args = ["--set", "output.checkpoint_interval=0.05", "--set", "mesh.adapt.interval=0.1"];
    crash_and_restart("adaptive", &test_case("adapt_translate.yaml"), &args, 3, 2, &[3], 1e-9);
}

/// Waits (polling) until `f` holds, at most `limit`.
fn wait_until(limit: Duration, mut f: impl FnMut() -> bool) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    false
}

/// The pause after each step of a run that is to be signalled (ms): 100 steps last 10 s or more.
const STEP_DELAY_MS: &str = "100";

/// `mpirun -n ranks rmt-petsc case --out out -q args…`, started and left running.
/// Every step is followed by a pause of [`STEP_DELAY_MS`], so that a short run is still going
/// when the signal comes, even on a quiet machine.
fn spawn_run(ranks: u32, case: &Path, out: &Path, args: &[&str]) -> std::process::Child {
    let n = ranks.to_string();
    Command::new("mpirun")
        .args(["-n", &n, "--oversubscribe", "--bind-to", "none", BIN, s(case), "--out", s(out), "-q"])
        .args(args)
        .env(rmt_petsc::run::STEP_DELAY_VAR, STEP_DELAY_MS)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("SCOTCH_PTHREAD_NUMBER", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn mpirun")
}

/// Sends `signal` to the ranks of `child` (an `mpirun`), as a batch system sends it to every
/// task (Open MPI's mpirun, sent SIGTERM itself, follows it with SIGKILL after 1 s: README
/// "Checkpoint and restart"), and waits at most 120 s for mpirun to end: its exit status
/// (`None`: it did not end) and what it printed.
fn stop_by_signal(
    mut child: std::process::Child,
    signal: &str,
) -> (Option<std::process::ExitStatus>, String) {
    let ranks = Command::new("pgrep").args(["-P", &child.id().to_string()]).output().unwrap();
    for pid in String::from_utf8_lossy(&ranks.stdout).split_whitespace() {
        let _ = Command::new("kill").args([&format!("-{signal}"), pid]).status();
    }
    let t0 = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break Some(st);
        }
        if t0.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            break None;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let output = child.wait_with_output().unwrap();
    let dump =
        format!("{}\n{}", String::from_utf8_lossy(&output.stdout), String::from_utf8_lossy(&output.stderr));
    (status, dump)
}

/// The lines of `csv` so far (0 before it exists).
fn lines_in(csv: &Path) -> usize {
    std::fs::read_to_string(csv).map_or(0, |t| t.lines().count())
}

/// Restarts the stopped run in `out` on `ranks` ranks: it completes, every row once, and repeats
/// the uninterrupted run's rows `want` to solver tolerance (the checkpoint held BDF2's history
/// and the next step); `stopped`: the rows before the restart. Returns the rows.
fn restart_repeats(
    case: &Path,
    out: &Path,
    args: &[&str],
    ranks: u32,
    want: &Diagnostics,
    stopped: usize,
    what: &str,
) -> Diagnostics {
    let mut again = vec![s(case), "--restart", s(out), "-q"];
    again.extend_from_slice(args);
    let p = run_mpi(ranks, &again, out.parent().unwrap());
    assert_eq!(p.code, Some(0), "{}", p.dump());
    let got = Diagnostics::read(&out.join("diagnostics.csv"));
    assert_rows_once(&got, what);
    assert!(got.rows.len() > stopped);
    assert_same_rows(want, &got, 1e-8, what);
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["complete"], true);
    assert_frames(out, &summary);
    got
}

/// SIGUSR1 (Slurm's warning signal) to a 1-rank run: it stops with a checkpoint, exit 1; the
/// restart on 3 ranks repeats the uninterrupted run's rows to solver tolerance.
#[test]
fn sigusr1_to_one_rank_and_the_restart_on_three() {
    let _g = serial();
    let case = test_case("rotate.yaml");
    let args = ["--set", "time.t_end=0.2", "--set", "time.dt=2e-3", "--set", "time.dt_max=2e-3"];
    let want = Run::new("usr1-full", 1, &case, &args);
    want.assert_success();
    let want = want.diagnostics();
    let out = scratch("usr1").join("out");
    let child = spawn_run(1, &case, &out, &args);
    let csv = out.join("diagnostics.csv");
    let started = wait_until(Duration::from_secs(120), || lines_in(&csv) >= 4);
    let (status, dump) = stop_by_signal(child, "USR1");
    assert!(started, "the run wrote no rows:\n{dump}");
    assert_eq!(status.expect("mpirun did not end after SIGUSR1").code(), Some(1), "{dump}");
    let summary = read_json(&out.join("summary.json"));
    let reason = summary["reason"].as_str().unwrap();
    assert!(reason.starts_with("interrupted by SIGUSR1 at t = "), "{reason}");
    let stopped = Diagnostics::read(&csv);
    assert!(stopped.last("t") < 0.2, "stopped before the end");
    let what = "uninterrupted (1 rank) vs stopped by SIGUSR1, restarted on 3";
    restart_repeats(&case, &out, &args, 3, &want, stopped.rows.len(), what);
}

/// SIGTERM to the ranks of a 2-rank run: it stops after a step with a checkpoint, exit 1 and the
/// reason in summary.json; while it ran, summary.json had its pid and host and a second run
/// into its directory was refused with exit 2 naming them; the restart (on 1 rank) completes it.
#[test]
fn sigterm_checkpoints_and_the_restart_completes_the_run() {
    let _g = serial();
    let case = test_case("rotate.yaml");
    // 100 steps of at most 2e-3 s; the signalled run pauses after each (spawn_run)
    let args = ["--set", "time.t_end=0.2", "--set", "time.dt=2e-3", "--set", "time.dt_max=2e-3"];
    let want = Run::new("signal-full", 1, &case, &args);
    want.assert_success();
    let want = want.diagnostics();
    let out = scratch("signal").join("out");
    let child = spawn_run(2, &case, &out, &args);
    let csv = out.join("diagnostics.csv");
    let started = wait_until(Duration::from_secs(120), || lines_in(&csv) >= 4);
    // while it runs: the heartbeat fields, and the lock
    let running = read_json(&out.join("summary.json"));
    let second = run_mpi(1, &[s(&case), "--out", s(&out), "-q"], out.parent().unwrap());
    let (status, dump) = stop_by_signal(child, "TERM");
    assert!(started, "the run wrote no rows:\n{dump}");
    assert_eq!(running["reason"], "running");
    let pid = running["pid"].as_u64().expect("pid");
    let host = running["host"].as_str().expect("host").to_string();
    assert!(running["updated_at"].as_str().is_some_and(|t| t.ends_with('Z')), "{running}");
    assert_eq!(second.code, Some(2), "a second run into the directory:\n{}", second.dump());
    let named = format!("pid {pid} on host {host}");
    assert!(second.error_lines().iter().any(|l| l.contains(&named)), "no `{named}` in:\n{}", second.dump());
    let status = status.expect("mpirun did not end after SIGTERM");
    assert_eq!(status.code(), Some(1), "exit code after SIGTERM:\n{dump}");
    let summary = read_json(&out.join("summary.json"));
    let reason = summary["reason"].as_str().unwrap();
    assert!(reason.starts_with("interrupted by SIGTERM at t = "), "{reason}");
    assert_eq!(summary["complete"], false);
    let d = Diagnostics::read(&csv);
    let t_stop = summary["t_final"].as_f64().unwrap();
    assert!(close(d.last("t"), t_stop, 1e-11, 0.0), "the last row is the checkpoint's step");
    assert!(t_stop < 0.2);
    assert!(!out.join(LOCK).exists(), "the lock is removed at the end");
    // the restart (on another rank count) completes it as the uninterrupted run
    let what = "uninterrupted vs stopped by SIGTERM and restarted";
    let got = restart_repeats(&case, &out, &args, 1, &want, d.rows.len(), what);
    assert!(close(got.last("t"), 0.2, 1e-12, 0.0));
}

const LOCK: &str = ".rmt-petsc.lock";

/// Refusals before a run: a stale summary.json that cannot be removed (a directory), a restart
/// of a case that differs in a key other than t_end, output and PETSc options (named), a
/// restart whose t_end is not after the checkpoint; a lock on another host (exit 2, named) and
/// a dead process's lock on this host (taken over).
#[test]
fn refusals_before_the_run_and_stale_locks() {
    let _g = serial();
    let case = test_case("translate.yaml");
    // dt_min is given: its default follows t_end, which a restart below changes
    let short =
        ["--set", "time.t_end=0.05", "--set", "output.checkpoint_interval=0.02", "--set", "time.dt_min=1e-6"];
    let dir = scratch("refusals");
    let out = dir.join("out");
    let run = |extra: &[&str]| {
        let mut a = vec![s(&case), "-q"];
        a.extend_from_slice(extra);
        run_mpi(1, &a, &dir)
    };
    // a stale summary.json that cannot be removed
    std::fs::create_dir_all(out.join("summary.json").join("x")).unwrap();
    let p = run(&[&["--out", s(&out)][..], &short[..]].concat());
    assert_eq!(p.code, Some(2), "{}", p.dump());
    assert!(
        p.error_lines().iter().any(|l| l.contains("summary.json") && l.contains("earlier run")),
        "{}",
        p.dump()
    );
    std::fs::remove_dir_all(out.join("summary.json")).unwrap();
    // a lock left by a process that is gone, on this host: taken over
    let host = String::from_utf8(Command::new("hostname").output().unwrap().stdout).unwrap();
    std::fs::write(
        out.join(LOCK),
        format!(r#"{{"pid": 2147483600, "host": "{}", "since": "x"}}"#, host.trim()),
    )
    .unwrap();
    let p = run(&[&["--out", s(&out)][..], &short[..]].concat());
    assert_eq!(p.code, Some(0), "{}", p.dump());
    assert!(p.stderr.contains("taking over the lock"), "{}", p.dump());
    assert!(!out.join(LOCK).exists());
    // a lock of another host: refused
    std::fs::write(out.join(LOCK), r#"{"pid": 4242, "host": "elsewhere", "since": "2026-01-01T00:00:00Z"}"#)
        .unwrap();
    let p = run(&[&["--out", s(&out)][..], &short[..]].concat());
    assert_eq!(p.code, Some(2), "{}", p.dump());
    assert!(p.error_lines().iter().any(|l| l.contains("pid 4242 on host elsewhere")), "{}", p.dump());
    std::fs::remove_file(out.join(LOCK)).unwrap();
    // restarts that are refused: another mesh; a t_end before the checkpoint (the end's, at 0.05)
    let p = run(&["--restart", s(&out), "--set", "time.t_end=0.1", "--set", "mesh.cells=[20, 24]"]);
    assert_eq!(p.code, Some(2), "{}", p.dump());
    assert!(
        p.error_lines().iter().any(|l| l.contains("mesh.cells") && l.contains("[24,24]")),
        "{}",
        p.dump()
    );
    let p = run(&["--restart", s(&out), "--set", "time.t_end=0.04", "--set", "time.dt_min=1e-6"]);
    assert_eq!(p.code, Some(2), "{}", p.dump());
    assert!(
        p.error_lines().iter().any(|l| l.contains("time.t_end") && l.contains("after the checkpoint")),
        "{}",
        p.dump()
    );
    // a longer t_end continues the completed run from its last checkpoint
    let p = run(&["--restart", s(&out), "--set", "time.t_end=0.08", "--set", "time.dt_min=1e-6"]);
    assert_eq!(p.code, Some(0), "{}", p.dump());
    let d = Diagnostics::read(&out.join("diagnostics.csv"));
    assert_rows_once(&d, "extended");
    assert!(close(d.last("t"), 0.08, 1e-12, 0.0));
    // translate.yaml's Q1 + BDF2 keep ξ exact through the restart too
    assert!(d.col("xi_error_max").iter().all(|&e| e < 1e-9), "{:?}", d.col("xi_error_max"));
}

/// `ulimit -f`: the field file would pass the limit; the run stops with an error (exit 1, not
/// SIGXFSZ's 153), summary.json gives the reason, diagnostics.csv ends with a whole row and
/// fields.xmf lists exactly the frames fields.h5 holds.
#[test]
fn a_file_size_limit_is_an_error_with_whole_output() {
    let _g = serial();
    let dir = scratch("fsize");
    let out = dir.join("out");
    let cmd = format!(
        "ulimit -f 20000; exec mpirun -n 2 --oversubscribe --bind-to none {BIN} {} --out {} -q --set time.t_end=0.01 --set 'mesh.cells=[96,96]' --set output.interval=0.00025",
        s(&test_case("translate.yaml")),
        s(&out)
    );
    let p = run_limited(&["sh", "-c", &cmd], &dir);
    assert_eq!(p.code, Some(1), "{}", p.dump());
    assert!(p.error_lines().iter().any(|l| l.contains("ulimit -f")), "{}", p.dump());
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["complete"], false);
    assert!(summary["reason"].as_str().unwrap().contains("ulimit -f"), "{}", summary["reason"]);
    let text = std::fs::read_to_string(out.join("diagnostics.csv")).unwrap();
    assert!(text.ends_with('\n'), "diagnostics.csv ends mid-row");
    let d = Diagnostics::read(&out.join("diagnostics.csv"));
    assert_rows_once(&d, "diagnostics.csv");
    assert_frames(&out, &summary);
}

/// A small file system of its own (tmpfs) for the full-disk test, unmounted on drop; `None`
/// when this process may not mount (not root): the caller then says so and skips.
struct SmallDisk(std::path::PathBuf);

impl SmallDisk {
    fn mount(dir: &Path, bytes: u64) -> Option<SmallDisk> {
        let at = dir.join("disk");
        std::fs::create_dir_all(&at).unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={bytes}"), "tmpfs", s(&at)])
            .status()
            .is_ok_and(|st| st.success());
        if !ok {
            // only root may mount; as root a refused mount is a failure of the test
            let root = Command::new("id").arg("-u").output().is_ok_and(|o| o.stdout == b"0\n");
            assert!(!root, "mount -t tmpfs failed as root");
            return None;
        }
        Some(SmallDisk(at))
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// A full disk (ENOSPC, on a 4 MiB tmpfs): with fields, the frame that would not fit is refused
/// before it is written (a parallel HDF5 write failing on one rank would hang the other);
/// without, diagnostics.csv and the heartbeat meet ENOSPC itself. Either way the run stops
/// with exit 1, summary.json says why (`"complete": false`), diagnostics.csv has whole rows
/// only, no temporary file is left, and the frames written are exactly those fields.xmf lists.
#[test]
fn a_full_disk_is_an_error_with_whole_output() {
    const DISK: u64 = 4 << 20;
    let _g = serial();
    let dir = scratch("enospc");
    let Some(disk) = SmallDisk::mount(&dir, DISK) else {
        eprintln!("a_full_disk_is_an_error_with_whole_output: skipped (mounting a tmpfs needs root)");
        return;
    };
    let case = test_case("translate.yaml");
    // runs translate.yaml into `out` with `sets`; it must stop on a full disk, saying `why`
    let stopped = |ranks: u32, out: &Path, sets: &[&str], why: &str| {
        let mut args = vec![s(&case), "--out", s(out), "-q"];
        for set in sets {
            args.extend(["--set", set]);
        }
        let p = mpi_env(ranks, &args, &[]);
        assert_eq!(p.code, Some(1), "{}", p.dump());
        assert!(p.error_lines().iter().any(|l| l.contains(why)), "{}", p.dump());
        let summary = read_json(&out.join("summary.json"));
        assert_eq!(summary["complete"], false);
        assert!(summary["reason"].as_str().unwrap().contains(why), "{}", summary["reason"]);
        let text = std::fs::read_to_string(out.join("diagnostics.csv")).unwrap();
        assert!(text.ends_with('\n'), "diagnostics.csv ends mid-row");
        let d = Diagnostics::read(&out.join("diagnostics.csv"));
        assert_rows_once(&d, "diagnostics.csv");
        (summary, d)
    };
    // fields on: 20 frames of a 96^2 mesh (~0.5 MB each) do not fit
    let out = disk.0.join("fields");
    let sets = ["time.t_end=0.01", "mesh.cells=[96,96]", "output.interval=0.0005"];
    let (summary, _) = stopped(2, &out, &sets, "bytes free on the disk");
    let frames = summary["output_times"].as_array().map_or(0, |a| a.len());
    assert!((1..21).contains(&frames), "some frames fit, not all: {frames}");
    assert_frames(&out, &summary);
    std::fs::remove_dir_all(&out).unwrap();
    // no fields: fill the disk to ~40 kB from full; diagnostics.csv meets ENOSPC
    std::fs::write(disk.0.join("filler"), vec![0u8; DISK as usize - 40 * 1024]).unwrap();
    let out = disk.0.join("rows");
    let sets = ["output.fields=false", "time.t_end=1", "time.adaptive=false", "time.dt=0.001"];
    let (_, d) = stopped(1, &out, &sets, "No space left on device");
    assert!(d.last("t") < 1.0 && d.rows.len() > 10, "stopped part-way: {} rows", d.rows.len());
    let left: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

/// scripts/slurm/rmt-petsc.sbatch, run locally with `mpirun` as its launcher and a fake
/// `sbatch` that records what it is asked to submit: SIGUSR1 to the job script (what Slurm's
/// `--signal=B:USR1@…` does) reaches the run, which checkpoints; the script submits itself again
/// with `CHAIN=1`; the next job continues from the checkpoint to the end and submits nothing.
#[test]
fn slurm_job_script_resubmits_itself_until_complete() {
    let _g = serial();
    let dir = scratch("slurm");
    let out = dir.join("out");
    let log = dir.join("sbatch.log");
    let fake = dir.join("fake-sbatch");
    std::fs::write(&fake, format!("#!/bin/sh\necho \"$@\" >> {}\n", s(&log))).unwrap();
    let _ = Command::new("chmod").args(["+x", s(&fake)]).status();
    let script = repo().join("scripts/slurm/rmt-petsc.sbatch");
    let job = |chain: &str| {
        let mut c = Command::new("bash");
        c.arg(&script)
            .env("CASE", test_case("rotate.yaml"))
            .env("OUT", &out)
            .env("RMT_PETSC", BIN)
            .env("LAUNCH", "mpirun -n 2 --oversubscribe --bind-to none")
            .env("SBATCH", &fake)
            .env("CHAIN", chain)
            .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
            .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
            .env("SCOTCH_PTHREAD_NUMBER", "1")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        c
    };
    let mut first = job("0").spawn().expect("bash");
    let csv = out.join("diagnostics.csv");
    let started = wait_until(Duration::from_secs(120), || {
        std::fs::read_to_string(&csv).is_ok_and(|t| t.lines().count() >= 4)
    });
    let _ = Command::new("kill").args(["-USR1", &first.id().to_string()]).status();
    let done = wait_until(Duration::from_secs(120), || first.try_wait().unwrap().is_some());
    if !done {
        let _ = first.kill();
    }
    let o = first.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(started && done, "the job did not start or end:\n{text}");
    assert_eq!(o.status.code(), Some(0), "a job that submitted its successor exits 0:\n{text}");
    assert!(text.contains("interrupted with a checkpoint; submitting job 1"), "{text}");
    let summary = read_json(&out.join("summary.json"));
    assert!(summary["reason"].as_str().unwrap().starts_with("interrupted by SIGUSR1 at t = "), "{summary}");
    let submitted = std::fs::read_to_string(&log).expect("sbatch was called");
    assert!(submitted.contains("CHAIN=1") && submitted.contains("rmt-petsc.sbatch"), "{submitted}");
    // the job that fake sbatch would have started
    let o = job("1").output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(0), "{text}");
    assert!(text.contains("continuing") && text.contains("complete"), "{text}");
    assert_eq!(std::fs::read_to_string(&log).unwrap().lines().count(), 1, "the chain ends when complete");
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["complete"], true);
    assert_rows_once(&Diagnostics::read(&csv), "the chain's diagnostics");
    assert!(close(Diagnostics::read(&csv).last("t"), 1.0, 1e-12, 0.0));
}

/// `output.checkpoint_wall_s`: checkpoints by the wall clock, after the step that passes the
/// mark. Killed in its second one, the run restarts from the first, and the restarted rows
/// repeat the killed run's from that checkpoint up to where it was killed (the checkpoint holds
/// BDF2's history: neither restarts the order there).
#[test]
fn wall_clock_checkpoints_restart_where_the_run_restarted() {
    let _g = serial();
    let case = test_case("rotate.yaml");
    let out = scratch("wall").join("out");
    // three turns (6-9 s), so that the second checkpoint, 2 s in, is not the run's last one
    let args = ["--set", "output.checkpoint_wall_s=1", "--set", "time.t_end=3"];
    let mut a = vec![s(&case), "--out", s(&out), "-q"];
    a.extend_from_slice(&args);
    let p = mpi_env(1, &a, &[(CRASH_VAR, "1")]);
    assert_ne!(p.code, Some(0), "the run should have been killed in its second checkpoint:\n{}", p.dump());
    let killed = Diagnostics::read(&out.join("diagnostics.csv"));
    // no wall-clock checkpoint in the restarted run before the kill's step (output.* may change)
    let a = [
        s(&case),
        "--restart",
        s(&out),
        "-q",
        "--set",
        "output.checkpoint_wall_s=1000",
        "--set",
        "time.t_end=3",
    ];
    let p = run_mpi(2, &a, out.parent().unwrap());
    assert_eq!(p.code, Some(0), "{}", p.dump());
    let summary = read_json(&out.join("summary.json"));
    assert!(summary["restarted_from"].as_str().unwrap().ends_with("ckpt_0.bin"));
    let got = Diagnostics::read(&out.join("diagnostics.csv"));
    assert_rows_once(&got, "restarted");
    // the rows the killed run wrote up to its death, the restarted run wrote the same
    let n = killed.rows.len();
    assert!(got.rows.len() > n, "the restart went on to t_end");
    let mine = Diagnostics { header: got.header.clone(), rows: got.rows[..n].to_vec() };
    assert_same_rows(&killed, &mine, 1e-9, "killed vs restarted, to the kill");
}

/// The checkpoint keys are typed and range-checked like the rest of the case (exit 2, the key,
/// the value and what is allowed); a misspelt one gets a suggestion.
#[test]
fn checkpoint_keys_are_checked() {
    let case = test_case("translate.yaml");
    let dir = scratch("ckpt-keys");
    for (set, want) in [
        ("output.checkpoint_interval=0", "output.checkpoint_interval: 0 is not allowed; must be > 0"),
        ("output.checkpoint_interval=1e-9", "must be at least time.t_end / 10000"),
        ("output.checkpoint_wall_s=0.5", "output.checkpoint_wall_s: 0.5 is not allowed; must be at least 1"),
        ("output.checkpoint_intervall=1", "did you mean `checkpoint_interval`?"),
    ] {
        let p = run_direct(&["check", s(&case), "--set", set], &dir);
        assert_eq!(p.code, Some(2), "{set}: {}", p.dump());
        assert!(p.error_lines().iter().any(|l| l.contains(want)), "{set}: no `{want}` in\n{}", p.dump());
    }
    let p = run_direct(&["check", s(&case), "--set", "output.checkpoint_interval=0.1"], &dir);
    assert_eq!(p.code, Some(0), "{}", p.dump());
    assert!(p.stdout.contains("checkpoint_interval: 0.1"), "{}", p.stdout);
}

/// Rewrites the header of checkpoint file `path` (its JSON, between the magic line and the
/// state) with `edit`.
fn edit_checkpoint_header(path: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let bytes = std::fs::read(path).unwrap();
    let magic = b"rmt-petsc checkpoint 1\n".len();
    let n = u64::from_le_bytes(bytes[magic..magic + 8].try_into().unwrap()) as usize;
    let mut header: serde_json::Value = serde_json::from_slice(&bytes[magic + 8..magic + 8 + n]).unwrap();
    edit(&mut header);
    let json = serde_json::to_vec(&header).unwrap();
    let mut out = bytes[..magic].to_vec();
    out.extend((json.len() as u64).to_le_bytes());
    out.extend(json);
    out.extend(&bytes[magic + 8 + n..]);
    std::fs::write(path, out).unwrap();
}

/// Runs `case` with `args` to t = 0.02 with a checkpoint at t = 0.01, makes that checkpoint look
/// older (no `mass_rule_points`; `mass(0)` and the last row's mass × `scale`) and restarts from it
/// on 1 rank. Returns the restart's stderr, the checkpoint's step and each step's drift, the
/// uninterrupted run's and the restart's.
fn restart_without_the_mass_rule(name: &str, case: &std::path::Path, args: &[&str], scale: f64) -> Restarted {
    let full = Run::new(&format!("{name}-full"), 1, case, args);
    full.assert_success();
    let want = full.diagnostics();
    let out = scratch(&format!("{name}-restart")).join("out");
    copy_dir(&full.out, &out);
    let ck = out.join("checkpoint");
    // the run's last checkpoint is at its end; the one before it (kept) is at t = 0.01
    let latest = std::fs::read_to_string(ck.join("latest")).unwrap();
    let k: u32 = latest.trim().trim_start_matches("ckpt_").trim_end_matches(".bin").parse().unwrap();
    let before = format!("ckpt_{}.bin", k - 1);
    std::fs::write(ck.join("latest"), format!("{before}\n")).unwrap();
    let (mut t_ck, mut step_ck, mut rule) = (0.0, 0, None);
    edit_checkpoint_header(&ck.join(&before), |h| {
        t_ck = h["t"].as_f64().unwrap();
        step_ck = h["step"].as_i64().unwrap() as usize;
        let harness = h["harness"].as_object_mut().unwrap();
        rule = harness.remove("mass_rule_points").and_then(|r| r.as_u64());
        let m0 = harness["mass0"].as_f64().unwrap();
        harness.insert("mass0".into(), serde_json::json!(m0 * scale));
        let last = harness["last"].as_object_mut().unwrap();
        let i = last["names"].as_array().unwrap().iter().position(|n| n == "mass").unwrap();
        let m = last["values"][i].as_f64().unwrap();
        last.get_mut("values").unwrap()[i] = serde_json::json!(m * scale);
    });
    assert!(t_ck > 0.0 && t_ck < 0.02, "a checkpoint inside the run: t = {t_ck}");
    let mut a = vec![s(case), "--restart", s(&out)];
    a.extend_from_slice(args);
    let p = run_mpi(1, &a, out.parent().unwrap());
    assert_eq!(p.code, Some(0), "restart:\n{}", p.dump());
    let got = Diagnostics::read(&out.join("diagnostics.csv"));
    let (want, got) = (want.col("mass_drift"), got.col("mass_drift"));
    assert_eq!(want.len(), got.len(), "the same steps");
    Restarted { stderr: p.stderr, rule, step: step_ck, want, got }
}

struct Restarted {
    stderr: String,
    /// The checkpoint's own `mass_rule_points`, before the edit removed it.
    rule: Option<u64>,
    step: usize,
    want: Vec<f64>,
    got: Vec<f64>,
}

impl Restarted {
    /// After the checkpoint, the restart's drift is the uninterrupted run's to 1e-9.
    fn assert_drift_is_the_uninterrupted_runs(&self) {
        for i in self.step + 1..self.want.len() {
            let (got, want) = (self.got[i], self.want[i]);
            assert!((got - want).abs() <= 1e-9, "step {i}: drift {got} against the uninterrupted {want}");
        }
    }
}

/// A checkpoint written before the mass took its finer rule in the interface's cells (formulation
/// §8) holds `mass(0)` and the last row's mass on the 2×2 rule. Made here from a new one: no
/// `mass_rule_points`, both masses 0.3 % high (the old rule's error, far above the drift of a
/// step). The restart says so, carries the drift at the checkpoint over and measures on the new
/// rule from there: the drift is the uninterrupted run's to 1e-9, where taking the old
/// `mass(0)` as it is would be 0.3 % off.
#[test]
fn a_checkpoint_from_before_the_finer_mass_rule_carries_its_drift_over() {
    let _g = serial();
    let mut args = vec!["--set", "time.t_end=0.02", "--set", "output.checkpoint_interval=0.01"];
    args.extend(MECH_TIGHT);
    let r = restart_without_the_mass_rule("mass-rule", &test_case("bar.yaml"), &args, 1.003);
    assert_eq!(r.rule, Some(6), "the checkpoint records its mass rule");
    assert!(r.stderr.contains("measured the mass on 2×2 points"), "the restart says so:\n{}", r.stderr);
    r.assert_drift_is_the_uninterrupted_runs();
    // the offset stands out of the run's own drift: taking the old mass(0) as it is would fail
    let one_step = (r.want[r.step + 1] - r.want[r.step]).abs();
    assert!(one_step < 3e-4, "the test's 0.3 % offset must stand out of a step's drift {one_step:e}");
}

/// The Lagrangian solver's mass `∫ ρ₀` is on the full rule, before 2026-12-24 and since: its
/// checkpoint records 2 points, one from before (no `mass_rule_points`) is on the same rule, and
/// the restart neither rebases its mass nor warns. The drift is the uninterrupted run's.
#[test]
fn a_lagrangian_checkpoint_keeps_its_mass_rule() {
    let _g = serial();
    let args = lagrangian_to_0_02("output.checkpoint_interval=0.01");
    let r = restart_without_the_mass_rule("mass-rule-lagrangian", &test_case("bar.yaml"), &args, 1.0);
    assert_eq!(r.rule, Some(2), "a Lagrangian checkpoint records the full rule");
    assert!(!r.stderr.contains("measured the mass on"), "no rebase, no warning:\n{}", r.stderr);
    r.assert_drift_is_the_uninterrupted_runs();
}
