//! `rmt-petsc study`: convergence and work–precision studies.
//!
//! A study runs one case over one or more *ladders* (a `--set` key, or several set together,
//! with a list of values, coarse to fine), each run a child process of this binary. It measures
//! *quantities* (a diagnostics.csv column reduced to one number: final value, max, min, value at
//! a time, first local maximum, ...) against a *reference* (the last run of each ladder, an
//! exact value, or another run's output directory) and writes `study.csv`, `study.md` (tables
//! and observed orders) and `study.png` (error against wall time, log–log) into the study
//! directory. See README.md ("Studies") for the interface.
//!
//! The module is split by concern: `spec` (the study: ladders, reference, command line),
//! `file` (the study file, read through serde), `quantity` (quantities and their statistics),
//! `diagnostics` (reading diagnostics.csv), `runner` (planning and running one rung of a
//! ladder), `report` (study.csv, study.md, orders, recommendations) and `plot` (study.png).
use crate::case;
use clap::{Args, Parser};
use std::path::PathBuf;

mod diagnostics;
mod file;
mod plot;
mod quantity;
mod report;
mod runner;
mod spec;

pub use diagnostics::Diagnostics;
pub use quantity::{Quantity, Scale, Stat};
pub use report::loglog_slope;
use report::{opt, write_csv, write_md};
use runner::{measure, plan, run_one, RunRecord};
pub use spec::{Ladder, Reference, Study};

/// The arguments of `rmt-petsc study`.
#[derive(Args, Debug, Clone, Default)]
pub struct StudyArgs {
    /// A study file (YAML) with the keys case, set, ladders, quantities, reference, out, ranks,
    /// mpirun, timeout_s, petsc. Command-line flags override it (--ladder and --quantity replace
    /// the file's lists; --set and PETSc options are appended).
    pub study: Option<PathBuf>,
    /// The case file to study (instead of, or overriding, the study file's `case`).
    #[arg(long, value_name = "CASE.yaml")]
    pub case: Option<PathBuf>,
    /// A ladder: `[NAME:]KEY[+KEY...]=V1,V2,...` (values are YAML, coarse to fine, split at
    /// commas outside brackets). Shorthand keys: refine, cells, dt, rtol, atol,
    /// tol (= time.rtol+time.atol), width_cells; cells values may be multiples of the case's
    /// cells: cells=x1,x2,x4. Repeatable.
    #[arg(long = "ladder", value_name = "[NAME:]KEY=V1,V2,...")]
    pub ladders: Vec<String>,
    /// A quantity: `COLUMN[:STAT|@T][=EXACT][/SCALE]`, STAT one of final (default), initial,
    /// max, min, max_abs, first_max; `@T` the value at time T (linear interpolation); `=EXACT`
    /// measures the error against an exact value; `/SCALE` (a number > 0 or `change`) adds the
    /// relative error and the 1 % / 0.1 % recommendation. Repeatable.
    #[arg(long = "quantity", value_name = "COLUMN[:STAT|@T][=EXACT][/SCALE]")]
    pub quantities: Vec<String>,
    /// The reference of quantities without an exact value: `finest` (the last run of each
    /// ladder; default) or a results directory (its diagnostics.csv).
    #[arg(long, value_name = "finest|DIR")]
    pub reference: Option<String>,
    /// Override a case value in every run (before the ladder's value). Repeatable.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub sets: Vec<String>,
    /// The study directory (default: out/study-<case name>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// MPI ranks per run (default: $RMT_STUDY_RANKS, else 1). With 1 rank and no --mpirun the
    /// binary runs directly (no mpirun).
    #[arg(long, value_name = "N")]
    pub ranks: Option<u32>,
    /// The MPI launcher, split at spaces, to which `-n N BINARY ...` is appended (default:
    /// $RMT_STUDY_MPIRUN, else `mpirun`).
    #[arg(long, value_name = "CMD")]
    pub mpirun: Option<String>,
    /// Reuse a run whose directory holds a complete run made by the identical command line (the
    /// first line of its run.log), instead of running it again: to resume a study or to
    /// re-measure with other quantities. It cannot tell whether the binary was rebuilt since.
    #[arg(long)]
    pub reuse: bool,
    /// Stop a run after this many seconds (it is then recorded as failed). Default: no limit.
    #[arg(long = "timeout", value_name = "SECONDS")]
    pub timeout_s: Option<f64>,
    /// PETSc options passed to every run (after `--`).
    #[arg(last = true, value_name = "PETSC OPTIONS")]
    pub petsc: Vec<String>,
}

#[derive(Parser, Debug)]
#[command(name = "rmt-petsc study", about = "Convergence / work–precision study over ladders of runs", after_help = STUDY_HELP)]
struct StudyCli {
    #[command(flatten)]
    args: StudyArgs,
}

const STUDY_HELP: &str = "\
Examples:
  rmt-petsc study --case cases/translate_disc.yaml --set mesh.cells=[16,16] --set time.t_end=0.2 \\
      --ladder refine=0,1,2 --quantity phase_volume=0.0706858347 --out out/study-disc
  rmt-petsc study study.yaml --ranks 2 -- -pc_type lu
Writes study.csv, study.md and study.png into the study directory, each run in runs/<ladder>-<k>/.
Exit codes: 0 every run succeeded, 1 some run failed (still recorded), 2 bad input.";

/// Exit code and message.
pub struct Failure(pub i32, pub String);

/// `rmt-petsc study ...` (argv with the program name first and `study` second).
pub fn main(args: &[String]) -> i32 {
    let argv: Vec<String> =
        std::iter::once("rmt-petsc study".to_string()).chain(args.iter().skip(2).cloned()).collect();
    let cli = match StudyCli::try_parse_from(&argv) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    match run_study(&cli.args) {
        Ok(code) => code,
        Err(Failure(code, msg)) => {
            eprintln!("error: {msg}");
            code
        }
    }
}

pub(super) fn input(msg: String) -> Failure {
    Failure(2, msg)
}

fn run_study(a: &StudyArgs) -> Result<i32, Failure> {
    let mut study = Study::from_args(a).map_err(input)?;
    // Validate everything before running anything: every run's case, the quantities' columns,
    // the reference directory.
    let base = case::load(&study.case, &study.sets).map_err(|e| input(e.to_string()))?;
    // `mesh.cells` values `xF`: F times the base case's cells (rounded).
    for l in &mut study.ladders {
        if l.keys.iter().all(|k| k == "mesh.cells") {
            for v in &mut l.values {
                if let Some(f) = v.strip_prefix('x') {
                    let f: f64 = f.parse().ok().filter(|f: &f64| f.is_finite() && *f > 0.0).ok_or_else(|| {
                        input(format!("ladder `{}`: value `{v}` is not allowed; mesh.cells values are [nx, ny] or xF, a factor F > 0 of the case's cells {:?}", l.name, base.mesh.cells))
                    })?;
                    let c = base.mesh.cells.map(|n| ((n as f64 * f).round() as u64).max(1));
                    *v = format!("[{}, {}]", c[0], c[1]);
                }
            }
        }
    }
    let plans: Vec<_> = study.ladders.iter().map(|l| plan(&study, l)).collect::<Result<_, _>>()?;
    let columns = crate::run::diagnostics_columns(&base);
    for q in &study.quantities {
        if !columns.contains(&q.column) {
            let allowed: Vec<&str> = columns.iter().map(String::as_str).collect();
            let hint = case::suggest(&q.column, &allowed)
                .map(|h| format!("did you mean `{h}`? "))
                .unwrap_or_default();
            return Err(input(format!(
                "quantity `{}`: not a diagnostics.csv column of this case; {hint}allowed: {}",
                q.column,
                allowed.join(", ")
            )));
        }
    }
    let ref_diag = match &study.reference {
        Reference::Finest => None,
        Reference::Dir(d) => {
            let p = d.join("diagnostics.csv");
            if !p.is_file() {
                return Err(input(format!("reference: `{}` is not a results directory (no diagnostics.csv); allowed: `finest` or the output directory of a run", d.display())));
            }
            let diag = Diagnostics::read(&p).map_err(|e| input(format!("reference: {e}")))?;
            if let Ok(s) = std::fs::read_to_string(d.join("summary.json")) {
                if let Ok(j) = serde_json::from_str::<serde_json::Value>(&s) {
                    if j["complete"] != serde_json::Value::Bool(true) {
                        eprintln!(
                            "warning: reference run in {} is incomplete ({})",
                            d.display(),
                            j["reason"]
                        );
                    }
                }
            }
            Some(diag)
        }
    };
    let mut ref_values = Vec::new();
    let ref_initials: Vec<Option<f64>> =
        study.quantities.iter().map(|q| ref_diag.as_ref().and_then(|d| q.initial(d))).collect();
    for q in &study.quantities {
        ref_values.push(match (&q.exact, &ref_diag) {
            (Some(e), _) => Some(*e),
            (None, Some(d)) => {
                Some(q.eval(d).map_err(|e| input(format!("reference: quantity `{}`: {e}", q.label())))?)
            }
            (None, None) => None,
        });
    }
    let out = study.out.clone().unwrap_or_else(|| PathBuf::from("out").join(format!("study-{}", base.name)));
    std::fs::create_dir_all(out.join("runs"))
        .map_err(|e| input(format!("--out: cannot create {}: {e}", out.display())))?;
    for f in ["study.csv", "study.md", "study.png"] {
        let _ = std::fs::remove_file(out.join(f));
    }
    let exe = std::env::current_exe().map_err(|e| Failure(1, format!("cannot find this executable: {e}")))?;

    let total: usize = study.ladders.iter().map(|l| l.values.len()).sum();
    let mut done = 0;
    let mut results: Vec<Vec<RunRecord>> = Vec::new();
    for (l, plans) in study.ladders.iter().zip(&plans) {
        let mut recs = Vec::new();
        for (k, (sets, case)) in plans.iter().enumerate() {
            done += 1;
            let dir = out.join("runs").join(format!("{}-{k}", l.name));
            let h = {
                let c = case.cell_size();
                c[0].max(c[1])
            };
            let rec = run_one(&study, &exe, &dir, sets, k, h);
            let rec = measure(rec, &study.quantities, &columns);
            println!(
                "[{done}/{total}] {} {}: {} in {:.2} s ({} dofs, {} steps){}",
                l.name,
                l.sets(k).join(" "),
                if rec.ok { "ok" } else { "FAILED" },
                rec.elapsed_s,
                opt(rec.dofs),
                opt(rec.steps),
                if rec.ok { String::new() } else { format!(": {}", rec.reason) }
            );
            recs.push(rec);
        }
        // errors
        let last = recs.len() - 1;
        for (qi, given) in ref_values.iter().enumerate() {
            let reference = match *given {
                Some(r) => Some(r),
                None => {
                    if recs[last].ok {
                        recs[last].values[qi].clone().ok()
                    } else {
                        None
                    }
                }
            };
            let q = &study.quantities[qi];
            let scale = match q.scale {
                None => None,
                Some(Scale::Value(v)) => Some(v),
                Some(Scale::Change) => match (reference, ref_initials[qi].or(recs[last].initials[qi])) {
                    (Some(r), Some(i)) if (r - i).abs() > 0.0 => Some((r - i).abs()),
                    _ => {
                        eprintln!("warning: quantity `{}`: scale `change` is undefined (no reference or no change); no relative error", q.label());
                        None
                    }
                },
            };
            for r in recs.iter_mut() {
                r.scales[qi] = scale;
                r.refs[qi] = reference;
                r.errors[qi] = match (&r.values[qi], reference, r.ok) {
                    (Ok(v), Some(rv), true) => Some((v - rv).abs()),
                    _ => None,
                };
            }
        }
        results.push(recs);
    }

    let csv = write_csv(&study, &results);
    std::fs::write(out.join("study.csv"), csv)
        .map_err(|e| Failure(1, format!("cannot write study.csv: {e}")))?;
    let md = write_md(&study, &base, &results);
    std::fs::write(out.join("study.md"), &md)
        .map_err(|e| Failure(1, format!("cannot write study.md: {e}")))?;
    let mut curves = Vec::new();
    for (l, recs) in study.ladders.iter().zip(&results) {
        for (qi, q) in study.quantities.iter().enumerate() {
            let pts: Vec<(f64, f64)> = recs
                .iter()
                .filter_map(|r| r.errors[qi].map(|e| (r.wall_s, e)))
                .filter(|(w, e)| *w > 0.0 && *e > 0.0 && e.is_finite())
                .collect();
            curves.push(plot::Curve { label: format!("{}: {}", l.name, q.label()), points: pts });
        }
    }
    let png =
        plot::work_precision(&format!("work-precision: {}", base.name), "wall time (s)", "error", &curves);
    std::fs::write(out.join("study.png"), png)
        .map_err(|e| Failure(1, format!("cannot write study.png: {e}")))?;
    print!("\n{md}");
    let failed: usize = results.iter().flatten().filter(|r| !r.ok).count();
    println!("study: {} (study.csv, study.md, study.png)", out.display());
    if failed > 0 {
        eprintln!("error: {failed} of {total} runs failed (recorded in {}/study.csv)", out.display());
        return Ok(1);
    }
    Ok(0)
}
