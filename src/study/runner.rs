//! Running one rung of a ladder: the planned runs, the child process, its measured quantities.
use super::diagnostics::Diagnostics;
use super::quantity::Quantity;
use super::spec::{Ladder, Study};
use super::{input, Failure};
use crate::case::{self, Case};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// One run of a ladder, as recorded.
#[derive(Debug, Clone)]
pub(super) struct RunRecord {
    pub(super) k: usize,
    pub(super) dir: PathBuf,
    pub(super) h: f64,
    pub(super) ok: bool,
    pub(super) reason: String,
    pub(super) dofs: Option<u64>,
    pub(super) cells: Option<u64>,
    pub(super) wall_s: f64,
    pub(super) elapsed_s: f64,
    pub(super) steps: Option<u64>,
    pub(super) newton: Option<u64>,
    /// Per quantity: value (or why not).
    pub(super) values: Vec<Result<f64, String>>,
    pub(super) errors: Vec<Option<f64>>,
    pub(super) refs: Vec<Option<f64>>,
    /// Per quantity: the column's first value in this run (for `Scale::Change`).
    pub(super) initials: Vec<Option<f64>>,
    /// Per quantity: what the error is divided by for the relative error (None: not asked).
    pub(super) scales: Vec<Option<f64>>,
}

/// The planned runs of a ladder: sets and the loaded (validated) case of each.
pub(super) fn plan(study: &Study, l: &Ladder) -> Result<Vec<(Vec<String>, Case)>, Failure> {
    (0..l.values.len())
        .map(|k| {
            let mut sets = study.sets.clone();
            sets.extend(l.sets(k));
            let case = case::load(&study.case, &sets).map_err(|e| {
                input(format!(
                    "ladder `{}`, value {} ({}): {e}",
                    l.name,
                    l.value_label(k),
                    l.sets(k).join(" ")
                ))
            })?;
            Ok((sets, case))
        })
        .collect()
}

/// Runs one child process and reads what it wrote.
pub(super) fn run_one(study: &Study, exe: &Path, dir: &Path, sets: &[String], k: usize, h: f64) -> RunRecord {
    let mut rec = RunRecord {
        k,
        dir: dir.to_path_buf(),
        h,
        ok: false,
        reason: String::new(),
        dofs: None,
        cells: None,
        wall_s: f64::NAN,
        elapsed_s: 0.0,
        steps: None,
        newton: None,
        values: vec![],
        errors: vec![None; study.quantities.len()],
        refs: vec![None; study.quantities.len()],
        initials: vec![None; study.quantities.len()],
        scales: vec![None; study.quantities.len()],
    };
    if let Err(e) = std::fs::create_dir_all(dir) {
        rec.reason = format!("cannot create {}: {e}", dir.display());
        return rec;
    }
    let launcher: Option<Vec<String>> = match (&study.mpirun, study.ranks) {
        (Some(m), _) => Some(m.clone()),
        (None, 1) => None,
        (None, _) => Some(vec!["mpirun".into()]),
    };
    let mut cmd = match &launcher {
        Some(m) => {
            let mut c = Command::new(&m[0]);
            c.args(&m[1..]).arg("-n").arg(study.ranks.to_string()).arg(exe);
            c
        }
        None => Command::new(exe),
    };
    cmd.arg(&study.case).arg("--out").arg(dir).arg("-q");
    for s in sets {
        cmd.arg("--set").arg(s);
    }
    if !study.petsc.is_empty() {
        cmd.arg("--").args(&study.petsc);
    }
    let log_path = dir.join("run.log");
    let header = format!("# {:?}", cmd);
    let summary_of = |rec: &mut RunRecord| -> Option<serde_json::Value> {
        let summary: Option<serde_json::Value> = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|s| serde_json::from_str(&s).ok());
        if let Some(s) = &summary {
            rec.dofs = s["dofs"].as_u64();
            rec.cells = s["cells"].as_u64();
            rec.steps = s["steps"].as_u64();
            rec.newton = s["newton_iterations"].as_u64();
            rec.wall_s = s["timings"]["total_s"].as_f64().unwrap_or(rec.elapsed_s);
        } else {
            rec.wall_s = rec.elapsed_s;
        }
        summary
    };
    if study.reuse
        && std::fs::read_to_string(&log_path).is_ok_and(|t| t.lines().next() == Some(header.as_str()))
    {
        if let Some(s) = summary_of(&mut rec).filter(|s| s["complete"] == serde_json::Value::Bool(true)) {
            rec.ok = true;
            rec.elapsed_s = rec.wall_s;
            rec.reason = format!("reused ({})", s["reason"].as_str().unwrap_or(""));
            return rec;
        }
    }
    let log = match std::fs::File::create(&log_path) {
        Ok(f) => f,
        Err(e) => {
            rec.reason = format!("cannot create {}: {e}", log_path.display());
            return rec;
        }
    };
    let _ = std::fs::remove_file(dir.join("summary.json"));
    let _ = std::fs::remove_file(dir.join("diagnostics.csv"));
    {
        use std::io::Write;
        let mut l = &log;
        let _ = writeln!(l, "{header}");
    }
    cmd.stdin(Stdio::null())
        .stdout(log.try_clone().map(Stdio::from).unwrap_or(Stdio::null()))
        .stderr(Stdio::from(log));
    let t0 = Instant::now();
    let status = match cmd.spawn() {
        Ok(mut child) => loop {
            match child.try_wait() {
                Ok(Some(s)) => break Ok(s),
                Ok(None) => {}
                Err(e) => break Err(format!("waiting for the run: {e}")),
            }
            if study.timeout_s.is_some_and(|t| t0.elapsed().as_secs_f64() > t) {
                // SIGTERM first, so that mpirun can stop its ranks; SIGKILL after 5 s.
                let _ = Command::new("kill").arg("-TERM").arg(child.id().to_string()).status();
                let grace = Instant::now();
                while grace.elapsed() < Duration::from_secs(5) && matches!(child.try_wait(), Ok(None)) {
                    std::thread::sleep(Duration::from_millis(50));
                }
                let _ = child.kill();
                let _ = child.wait();
                break Err(format!("timed out after {} s (--timeout)", study.timeout_s.unwrap_or(0.0)));
            }
            std::thread::sleep(Duration::from_millis(20));
        },
        Err(e) => Err(format!(
            "cannot start `{}`: {e}",
            launcher.as_ref().map(|m| m[0].clone()).unwrap_or_else(|| exe.display().to_string())
        )),
    };
    rec.elapsed_s = t0.elapsed().as_secs_f64();
    let summary = summary_of(&mut rec);
    let last_error = || {
        std::fs::read_to_string(&log_path).ok().and_then(|t| {
            t.lines()
                .rfind(|l| l.starts_with("error:"))
                .map(|l| l.trim_start_matches("error:").trim().to_string())
        })
    };
    match status {
        Err(e) => rec.reason = e,
        Ok(st) => {
            let complete = summary.as_ref().is_some_and(|s| s["complete"] == serde_json::Value::Bool(true));
            if st.success() && complete {
                rec.ok = true;
                rec.reason =
                    summary.as_ref().and_then(|s| s["reason"].as_str().map(String::from)).unwrap_or_default();
            } else {
                let code = st
                    .code()
                    .map(|c| format!("exit code {c}"))
                    .unwrap_or_else(|| "killed by a signal".into());
                let why = summary
                    .as_ref()
                    .filter(|s| s["complete"] == serde_json::Value::Bool(false))
                    .and_then(|s| s["reason"].as_str().map(String::from))
                    .filter(|r| r != "running")
                    .or_else(last_error);
                rec.reason = match why {
                    Some(w) => format!("{code}: {w}"),
                    None => format!("{code} (see {})", log_path.display()),
                };
            }
        }
    }
    rec
}

/// Evaluates the quantities of a finished run.
pub(super) fn measure(mut rec: RunRecord, qs: &[Quantity], known: &[String]) -> RunRecord {
    let diag = Diagnostics::read(&rec.dir.join("diagnostics.csv"));
    if let Ok(d) = &diag {
        // `diagnostics_columns` must list exactly what run.rs writes (tests/study.rs checks)
        let missing: Vec<&String> = known.iter().filter(|c| !d.header.contains(c)).collect();
        let extra: Vec<&String> = d.header.iter().filter(|c| !known.contains(c)).collect();
        if !missing.is_empty() || !extra.is_empty() {
            eprintln!("warning: {}: diagnostics.csv columns differ from run::diagnostics_columns (missing {missing:?}, extra {extra:?})", rec.dir.display());
        }
    }
    rec.values = qs
        .iter()
        .map(|q| match (&diag, rec.ok) {
            (_, false) => Err("run failed".to_string()),
            (Ok(d), true) => q.eval(d),
            (Err(e), true) => Err(e.clone()),
        })
        .collect();
    if let Ok(d) = &diag {
        rec.initials = qs.iter().map(|q| q.initial(d)).collect();
    }
    if rec.ok {
        if let Some(e) = rec.values.iter().find_map(|v| v.as_ref().err()) {
            rec.reason = format!("quantity: {e}");
        }
    }
    rec
}
