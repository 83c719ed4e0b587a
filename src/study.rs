//! `rmt-petsc study`: convergence and work–precision studies.
//!
//! A study runs one case over one or more *ladders* (a `--set` key, or several set together,
//! with a list of values, coarse to fine), each run a child process of this binary. It measures
//! *quantities* (a diagnostics.csv column reduced to one number: final value, max, min, value at
//! a time, first local maximum, ...) against a *reference* (the last run of each ladder, an
//! exact value, or another run's output directory) and writes `study.csv`, `study.md` (tables
//! and observed orders) and `study.png` (error against wall time, log–log) into the study
//! directory. See README.md ("Studies") for the interface.
use crate::case::{self, kind_of, Case};
use clap::{Args, Parser};
use serde_yaml::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod plot;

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

/// How a column is reduced to one number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stat {
    Final,
    Initial,
    Max,
    Min,
    MaxAbs,
    /// The value at a time, by linear interpolation in `t`.
    At(f64),
    /// The first local maximum (interior), refined by a parabola through the three rows.
    FirstMax,
}

const STATS: &[&str] = &["final", "initial", "max", "min", "max_abs", "first_max"];

impl Stat {
    fn parse(s: &str) -> Option<Stat> {
        Some(match s {
            "final" => Stat::Final,
            "initial" => Stat::Initial,
            "max" => Stat::Max,
            "min" => Stat::Min,
            "max_abs" => Stat::MaxAbs,
            "first_max" => Stat::FirstMax,
            _ => return None,
        })
    }
    fn label(&self) -> String {
        match self {
            Stat::Final => "final".into(),
            Stat::Initial => "initial".into(),
            Stat::Max => "max".into(),
            Stat::Min => "min".into(),
            Stat::MaxAbs => "max_abs".into(),
            Stat::FirstMax => "first_max".into(),
            Stat::At(t) => format!("at{t}"),
        }
    }
}

/// What a quantity's error is made relative to, for the 1 % / 0.1 % recommendations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scale {
    /// A fixed positive number, in the column's unit (`/0.15`; `/1` for a column that is
    /// already a fraction, like `mass_drift`).
    Value(f64),
    /// `|reference − the column's initial value|`: the change the quantity measures (a beam's
    /// deflection, a bar's elongation), from the reference run (or the finest run).
    Change,
}

/// One measured quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct Quantity {
    pub column: String,
    pub stat: Stat,
    pub exact: Option<f64>,
    /// Relative errors (and the recommendation) are reported only when set.
    pub scale: Option<Scale>,
}

fn parse_scale(s: &str) -> Result<Scale, String> {
    let s = s.trim();
    if s == "change" {
        return Ok(Scale::Change);
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(Scale::Value(v)),
        _ => Err(format!("scale `{s}` is not allowed; give a finite number > 0 or `change`")),
    }
}

impl Quantity {
    /// `COLUMN[:STAT|@T][=EXACT][/SCALE]`, SCALE a number > 0 or `change`.
    pub fn parse(spec: &str) -> Result<Quantity, String> {
        let bad = |what: String| {
            format!("quantity `{spec}`: {what}; expected COLUMN[:STAT|@T][=EXACT][/SCALE] with STAT one of {} and SCALE a number > 0 or `change`", STATS.join(", "))
        };
        let (spec_body, scale) = match spec.rsplit_once('/') {
            Some((b, sc)) => (b, Some(parse_scale(sc).map_err(bad)?)),
            None => (spec, None),
        };
        let (body, exact) = match spec_body.split_once('=') {
            Some((b, e)) => {
                let v: f64 =
                    e.trim().parse().map_err(|_| bad(format!("exact value `{e}` is not a number")))?;
                if !v.is_finite() {
                    return Err(bad(format!("exact value `{e}` is not finite")));
                }
                (b, Some(v))
            }
            None => (spec_body, None),
        };
        let (column, stat) = if let Some((c, s)) = body.split_once(':') {
            let stat = Stat::parse(s.trim()).ok_or_else(|| {
                let hint = case::suggest(s.trim(), STATS)
                    .map(|h| format!(" (did you mean `{h}`?)"))
                    .unwrap_or_default();
                bad(format!("unknown statistic `{s}`{hint}"))
            })?;
            (c, stat)
        } else if let Some((c, t)) = body.split_once('@') {
            let t: f64 =
                t.trim().parse().map_err(|_| bad(format!("time `{t}` after `@` is not a number")))?;
            if !t.is_finite() {
                return Err(bad("the time after `@` is not finite".into()));
            }
            (c, Stat::At(t))
        } else {
            (body, Stat::Final)
        };
        let column = column.trim();
        if column.is_empty() || !column.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(bad(format!("`{column}` is not a column name")));
        }
        Ok(Quantity { column: column.to_string(), stat, exact, scale })
    }

    /// The quantity's name in study.csv and study.md, e.g. `phase_volume_final`.
    pub fn label(&self) -> String {
        format!("{}_{}", self.column, self.stat.label())
    }

    /// The column's first value (what `Scale::Change` measures the change from).
    fn initial(&self, d: &Diagnostics) -> Option<f64> {
        Quantity { stat: Stat::Initial, ..self.clone() }.eval(d).ok()
    }

    /// The quantity from a diagnostics table, or why it cannot be had.
    pub fn eval(&self, d: &Diagnostics) -> Result<f64, String> {
        let i = d
            .header
            .iter()
            .position(|h| *h == self.column)
            .ok_or_else(|| format!("no column `{}` in diagnostics.csv", self.column))?;
        let it = d.header.iter().position(|h| h == "t").ok_or("no column `t` in diagnostics.csv")?;
        if d.rows.is_empty() {
            return Err("diagnostics.csv has no rows".into());
        }
        let v: Vec<f64> = d.rows.iter().map(|r| r[i]).collect();
        let t: Vec<f64> = d.rows.iter().map(|r| r[it]).collect();
        let n = v.len();
        Ok(match self.stat {
            Stat::Final => v[n - 1],
            Stat::Initial => v[0],
            Stat::Max => v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            Stat::Min => v.iter().cloned().fold(f64::INFINITY, f64::min),
            Stat::MaxAbs => v.iter().map(|x| x.abs()).fold(0.0, f64::max),
            Stat::At(ta) => {
                if ta < t[0] - 1e-12 * t[n - 1].abs() || ta > t[n - 1] * (1.0 + 1e-12) + 1e-300 {
                    return Err(format!("t = {ta} is outside the run's times [{}, {}]", t[0], t[n - 1]));
                }
                let k = (1..n).find(|&k| t[k] >= ta).unwrap_or(n - 1);
                if k == 0 || t[k] == t[k - 1] {
                    v[k]
                } else {
                    let s = ((ta - t[k - 1]) / (t[k] - t[k - 1])).clamp(0.0, 1.0);
                    v[k - 1] + s * (v[k] - v[k - 1])
                }
            }
            Stat::FirstMax => {
                let k = (1..n.saturating_sub(1))
                    .find(|&k| v[k] >= v[k - 1] && v[k] > v[k + 1])
                    .ok_or("no interior local maximum")?;
                parabola_peak([t[k - 1], t[k], t[k + 1]], [v[k - 1], v[k], v[k + 1]])
            }
        })
    }
}

/// The maximum of the parabola through three points (non-uniform abscissae); the middle value
/// if the parabola is degenerate or its vertex falls outside the bracket.
fn parabola_peak(t: [f64; 3], v: [f64; 3]) -> f64 {
    let (d1, d2) = (t[1] - t[0], t[2] - t[1]);
    if d1 <= 0.0 || d2 <= 0.0 {
        return v[1];
    }
    let s1 = (v[1] - v[0]) / d1;
    let s2 = (v[2] - v[1]) / d2;
    let a = (s2 - s1) / (t[2] - t[0]);
    if a >= 0.0 {
        return v[1];
    }
    // p(x) = v1 + b (x - t1) + a (x - t1)², b the slope at t1
    let b = s1 + a * d1;
    let x = -b / (2.0 * a);
    if x < -d1 || x > d2 {
        return v[1];
    }
    v[1] + b * x + a * x * x
}

/// One ladder: keys set together to each value in turn.
#[derive(Debug, Clone, PartialEq)]
pub struct Ladder {
    pub name: String,
    pub keys: Vec<String>,
    /// YAML text of each value.
    pub values: Vec<String>,
}

/// Shorthand ladder keys.
const SHORTHANDS: &[(&str, &[&str])] = &[
    ("refine", &["mesh.refine"]),
    ("cells", &["mesh.cells"]),
    ("dt", &["time.dt"]),
    ("rtol", &["time.rtol"]),
    ("atol", &["time.atol"]),
    ("tol", &["time.rtol", "time.atol"]),
    ("width_cells", &["phase_field.width_cells"]),
];

fn expand_keys(keys: &str) -> Vec<String> {
    match SHORTHANDS.iter().find(|(s, _)| *s == keys.trim()) {
        Some((_, full)) => full.iter().map(|s| s.to_string()).collect(),
        None => keys.split('+').map(|k| k.trim().to_string()).collect(),
    }
}

fn default_name(keys_spec: &str) -> String {
    let s = keys_spec.trim();
    if SHORTHANDS.iter().any(|(k, _)| *k == s) {
        return s.to_string();
    }
    s.split('+').map(|k| k.rsplit('.').next().unwrap_or(k)).collect::<Vec<_>>().join("+")
}

/// Splits at commas outside brackets and braces.
fn split_top(s: &str) -> Vec<String> {
    let (mut out, mut cur, mut depth) = (Vec::new(), String::new(), 0i32);
    for c in s.chars() {
        match c {
            '[' | '{' => depth += 1,
            ']' | '}' => depth -= 1,
            ',' if depth == 0 => {
                out.push(cur.trim().to_string());
                cur.clear();
                continue;
            }
            _ => {}
        }
        cur.push(c);
    }
    out.push(cur.trim().to_string());
    out
}

impl Ladder {
    /// `[NAME:]KEY[+KEY...]=V1,V2,...`.
    pub fn parse(spec: &str) -> Result<Ladder, String> {
        let usage = "expected [NAME:]KEY[+KEY...]=V1,V2,... (e.g. refine=0,1,2 or tol:time.rtol+time.atol=1e-3,1e-4,1e-5)";
        let Some((lhs, rhs)) = spec.split_once('=') else {
            return Err(format!("ladder `{spec}`: no `=`; {usage}"));
        };
        let (name, keys_spec) = match lhs.split_once(':') {
            Some((n, k)) => (n.trim().to_string(), k),
            None => (default_name(lhs), lhs),
        };
        let values = split_top(rhs);
        if values.iter().any(|v| v.is_empty()) {
            return Err(format!("ladder `{spec}`: an empty value in `{rhs}`; {usage}"));
        }
        Ladder::new(name, expand_keys(keys_spec), values).map_err(|e| format!("ladder `{spec}`: {e}"))
    }

    fn new(name: String, keys: Vec<String>, values: Vec<String>) -> Result<Ladder, String> {
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || "_-+.".contains(c)) {
            return Err(format!("name `{name}` is not allowed; use letters, digits, _ - + ."));
        }
        if keys.is_empty() || keys.iter().any(|k| k.is_empty() || k.split('.').any(str::is_empty)) {
            return Err(format!("key `{}` is not a key path (names separated by dots)", keys.join("+")));
        }
        if values.len() < 2 {
            return Err(format!("{} value(s) given; a ladder needs at least 2", values.len()));
        }
        Ok(Ladder { name, keys, values })
    }

    fn sets(&self, k: usize) -> Vec<String> {
        self.keys.iter().map(|key| format!("{key}={}", self.values[k])).collect()
    }

    /// A value as shown in tables (YAML quotes dropped).
    fn value_label(&self, k: usize) -> String {
        self.values[k].trim_matches('"').to_string()
    }
}

/// What errors are measured against, for quantities without an exact value.
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// The last run of each ladder.
    Finest,
    /// Another run's results directory.
    Dir(PathBuf),
}

impl Reference {
    fn parse(s: &str) -> Reference {
        if s == "finest" {
            Reference::Finest
        } else {
            Reference::Dir(PathBuf::from(s))
        }
    }
}

/// A fully specified study.
#[derive(Debug, Clone)]
pub struct Study {
    pub case: PathBuf,
    pub sets: Vec<String>,
    pub ladders: Vec<Ladder>,
    pub quantities: Vec<Quantity>,
    pub reference: Reference,
    pub out: Option<PathBuf>,
    pub ranks: u32,
    pub mpirun: Option<Vec<String>>,
    pub timeout_s: Option<f64>,
    pub petsc: Vec<String>,
    pub reuse: bool,
}

const STUDY_KEYS: &[&str] =
    &["case", "set", "ladders", "quantities", "reference", "out", "ranks", "mpirun", "timeout_s", "petsc"];
const LADDER_KEYS: &[&str] = &["name", "key", "values"];
const QUANTITY_KEYS: &[&str] = &["column", "stat", "at", "exact", "scale"];

/// A study-file error: `<file>: <key>: <message>`.
fn ferr(file: &Path, key: &str, msg: impl std::fmt::Display) -> String {
    format!("{}: {key}: {msg}", file.display())
}

fn unknown_key(file: &Path, path: &str, key: &str, allowed: &[&str]) -> String {
    let hint = case::suggest(key, allowed).map(|h| format!("; did you mean `{h}`?")).unwrap_or_default();
    ferr(file, path, format!("unknown key `{key}`{hint} allowed: {}", allowed.join(", ")))
}

/// A YAML scalar as command-line text (strings as they are, others as flow YAML/JSON).
fn yaml_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => serde_json::to_string(other).unwrap_or_default(),
    }
}

/// A YAML value as the value of a `--set` (strings YAML-quoted only when needed).
fn yaml_set_value(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => serde_json::to_string(other).unwrap_or_default(),
    }
}

fn as_str<'a>(file: &Path, key: &str, v: &'a Value) -> Result<&'a str, String> {
    v.as_str()
        .ok_or_else(|| ferr(file, key, format!("expected a string, found {} `{}`", kind_of(v), yaml_text(v))))
}

/// Strings or a list of strings.
fn str_list(file: &Path, key: &str, v: &Value) -> Result<Vec<String>, String> {
    match v {
        Value::String(s) => Ok(vec![s.clone()]),
        Value::Sequence(items) => items
            .iter()
            .enumerate()
            .map(|(i, x)| as_str(file, &format!("{key}[{i}]"), x).map(str::to_string))
            .collect(),
        other => Err(ferr(
            file,
            key,
            format!(
                "expected a string or a list of strings, found {} `{}`",
                kind_of(other),
                yaml_text(other)
            ),
        )),
    }
}

fn map_entries<'a>(
    file: &Path,
    key: &str,
    v: &'a Value,
    allowed: &[&str],
) -> Result<Vec<(String, &'a Value)>, String> {
    let Value::Mapping(m) = v else {
        return Err(ferr(
            file,
            key,
            format!(
                "expected a mapping with keys {}, found {} `{}`",
                allowed.join(", "),
                kind_of(v),
                yaml_text(v)
            ),
        ));
    };
    let mut out = Vec::new();
    for (k, x) in m {
        let k =
            k.as_str().ok_or_else(|| ferr(file, key, format!("key `{}` is not a string", yaml_text(k))))?;
        if !allowed.contains(&k) {
            return Err(unknown_key(
                file,
                &if key.is_empty() { k.to_string() } else { format!("{key}.{k}") },
                k,
                allowed,
            ));
        }
        out.push((k.to_string(), x));
    }
    Ok(out)
}

impl Study {
    /// Reads a study file (`None` for a command-line-only study) and applies the command line.
    pub fn from_args(a: &StudyArgs) -> Result<Study, String> {
        let mut s = Study {
            case: PathBuf::new(),
            sets: vec![],
            ladders: vec![],
            quantities: vec![],
            reference: Reference::Finest,
            out: None,
            ranks: 0,
            mpirun: None,
            timeout_s: None,
            petsc: vec![],
            reuse: a.reuse,
        };
        if let Some(file) = &a.study {
            s.read_file(file)?;
        }
        if let Some(c) = &a.case {
            s.case = c.clone();
        }
        if s.case.as_os_str().is_empty() {
            return Err("no case given: pass --case CASE.yaml or a study file with `case:` (see `rmt-petsc study --help`)".into());
        }
        s.sets.extend(a.sets.iter().cloned());
        if !a.ladders.is_empty() {
            s.ladders = a.ladders.iter().map(|l| Ladder::parse(l)).collect::<Result<_, _>>()?;
        }
        if !a.quantities.is_empty() {
            s.quantities = a.quantities.iter().map(|q| Quantity::parse(q)).collect::<Result<_, _>>()?;
        }
        if let Some(r) = &a.reference {
            s.reference = Reference::parse(r);
        }
        if a.out.is_some() {
            s.out = a.out.clone();
        }
        if let Some(n) = a.ranks {
            s.ranks = n;
        }
        if let Some(m) = &a.mpirun {
            s.mpirun = Some(m.split_whitespace().map(String::from).collect());
        }
        if a.timeout_s.is_some() {
            s.timeout_s = a.timeout_s;
        }
        s.petsc.extend(a.petsc.iter().cloned());
        if s.ranks == 0 {
            s.ranks = match std::env::var("RMT_STUDY_RANKS") {
                Ok(v) => v.trim().parse().map_err(|_| {
                    format!("RMT_STUDY_RANKS: `{v}` is not allowed; must be a whole number >= 1")
                })?,
                Err(_) => 1,
            };
        }
        if s.ranks == 0 {
            return Err("--ranks: 0 is not allowed; must be >= 1".into());
        }
        if s.mpirun.is_none() {
            if let Ok(m) = std::env::var("RMT_STUDY_MPIRUN") {
                s.mpirun = Some(m.split_whitespace().map(String::from).collect());
            }
        }
        if s.mpirun.as_ref().is_some_and(|m| m.is_empty()) {
            return Err("--mpirun: an empty command is not allowed".into());
        }
        if let Some(t) = s.timeout_s {
            if !(t.is_finite() && t > 0.0) {
                return Err(format!("--timeout: {t} is not allowed; must be a number of seconds > 0"));
            }
        }
        if s.ladders.is_empty() {
            return Err("no ladder given: pass --ladder KEY=V1,V2,... (e.g. --ladder refine=0,1,2) or `ladders:` in the study file".into());
        }
        if s.quantities.is_empty() {
            return Err("no quantity given: pass --quantity COLUMN[:STAT][=EXACT][/SCALE] (e.g. --quantity phase_volume:final) or `quantities:` in the study file".into());
        }
        let mut names: Vec<&str> = s.ladders.iter().map(|l| l.name.as_str()).collect();
        names.sort();
        if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
            return Err(format!(
                "ladder name `{}` is given twice; name ladders apart with NAME:KEY=... (or `name:`)",
                w[0]
            ));
        }
        Ok(s)
    }

    fn read_file(&mut self, file: &Path) -> Result<(), String> {
        let text = std::fs::read_to_string(file)
            .map_err(|e| format!("cannot read study file `{}`: {e}", file.display()))?;
        let root: Value =
            serde_yaml::from_str(&text).map_err(|e| format!("{}: malformed YAML: {e}", file.display()))?;
        for (k, v) in map_entries(file, "", &root, STUDY_KEYS)? {
            match k.as_str() {
                "case" => self.case = PathBuf::from(as_str(file, "case", v)?),
                "out" => self.out = Some(PathBuf::from(as_str(file, "out", v)?)),
                "reference" => self.reference = Reference::parse(as_str(file, "reference", v)?),
                "mpirun" => {
                    self.mpirun =
                        Some(as_str(file, "mpirun", v)?.split_whitespace().map(String::from).collect())
                }
                "ranks" => {
                    self.ranks = v.as_u64().filter(|n| (1..=1 << 20).contains(n)).ok_or_else(|| {
                        ferr(
                            file,
                            "ranks",
                            format!("`{}` is not allowed; must be a whole number >= 1", yaml_text(v)),
                        )
                    })? as u32
                }
                "timeout_s" => {
                    self.timeout_s =
                        Some(v.as_f64().filter(|t| t.is_finite() && *t > 0.0).ok_or_else(|| {
                            ferr(
                                file,
                                "timeout_s",
                                format!("`{}` is not allowed; must be a number of seconds > 0", yaml_text(v)),
                            )
                        })?)
                }
                "petsc" => {
                    self.petsc = match v {
                        Value::String(s) => s.split_whitespace().map(String::from).collect(),
                        _ => str_list(file, "petsc", v)?,
                    }
                }
                "set" => {
                    self.sets = match v {
                        Value::Mapping(m) => {
                            m.iter().map(|(k, x)| format!("{}={}", yaml_text(k), yaml_set_value(x))).collect()
                        }
                        _ => str_list(file, "set", v)?,
                    }
                }
                "ladders" => {
                    let Value::Sequence(items) = v else {
                        return Err(ferr(file, "ladders", format!("expected a list of ladders ({{key: KEY, values: [...]}} or \"KEY=V1,V2\"), found {}", kind_of(v))));
                    };
                    self.ladders = items
                        .iter()
                        .enumerate()
                        .map(|(i, l)| ladder_from_yaml(file, i, l))
                        .collect::<Result<_, _>>()?;
                }
                "quantities" => {
                    let Value::Sequence(items) = v else {
                        return Err(ferr(
                            file,
                            "quantities",
                            format!("expected a list of quantities, found {}", kind_of(v)),
                        ));
                    };
                    self.quantities = items
                        .iter()
                        .enumerate()
                        .map(|(i, q)| quantity_from_yaml(file, i, q))
                        .collect::<Result<_, _>>()?;
                }
                _ => unreachable!(),
            }
        }
        Ok(())
    }
}

fn ladder_from_yaml(file: &Path, i: usize, v: &Value) -> Result<Ladder, String> {
    let key = format!("ladders[{i}]");
    if let Value::String(s) = v {
        return Ladder::parse(s).map_err(|e| ferr(file, &key, e));
    }
    let (mut name, mut keys, mut values) = (None, None, None);
    for (k, x) in map_entries(file, &key, v, LADDER_KEYS)? {
        match k.as_str() {
            "name" => name = Some(as_str(file, &format!("{key}.name"), x)?.to_string()),
            "key" => keys = Some(str_list(file, &format!("{key}.key"), x)?),
            "values" => {
                let Value::Sequence(vs) = x else {
                    return Err(ferr(
                        file,
                        &format!("{key}.values"),
                        format!("expected a list of values, found {} `{}`", kind_of(x), yaml_text(x)),
                    ));
                };
                values = Some(vs.iter().map(yaml_set_value).collect::<Vec<_>>());
            }
            _ => unreachable!(),
        }
    }
    let keys = keys.ok_or_else(|| {
        ferr(file, &key, "`key` is missing (a --set key path, or a list of them set together)")
    })?;
    let values = values.ok_or_else(|| ferr(file, &key, "`values` is missing (a list, coarse to fine)"))?;
    let keys: Vec<String> = if keys.len() == 1 { expand_keys(&keys[0]) } else { keys };
    let name = name.unwrap_or_else(|| default_name(&keys.join("+")));
    Ladder::new(name, keys, values).map_err(|e| ferr(file, &key, e))
}

fn quantity_from_yaml(file: &Path, i: usize, v: &Value) -> Result<Quantity, String> {
    let key = format!("quantities[{i}]");
    if let Value::String(s) = v {
        return Quantity::parse(s).map_err(|e| ferr(file, &key, e));
    }
    let (mut column, mut stat, mut at, mut exact, mut scale) = (None, None, None, None, None);
    for (k, x) in map_entries(file, &key, v, QUANTITY_KEYS)? {
        let kk = format!("{key}.{k}");
        match k.as_str() {
            "column" => column = Some(as_str(file, &kk, x)?.to_string()),
            "stat" => {
                let s = as_str(file, &kk, x)?;
                stat = Some(Stat::parse(s).ok_or_else(|| {
                    let hint =
                        case::suggest(s, STATS).map(|h| format!("did you mean `{h}`? ")).unwrap_or_default();
                    ferr(
                        file,
                        &kk,
                        format!("`{s}` is not allowed; {hint}allowed: {} (or `at: T`)", STATS.join(", ")),
                    )
                })?);
            }
            "scale" => {
                let text = match x {
                    Value::String(t) => t.clone(),
                    _ => yaml_text(x),
                };
                scale = Some(parse_scale(&text).map_err(|e| ferr(file, &kk, e))?);
            }
            "at" | "exact" => {
                let n = x.as_f64().filter(|t| t.is_finite()).ok_or_else(|| {
                    ferr(file, &kk, format!("`{}` is not allowed; must be a finite number", yaml_text(x)))
                })?;
                if k == "at" {
                    at = Some(n)
                } else {
                    exact = Some(n)
                }
            }
            _ => unreachable!(),
        }
    }
    let column = column.ok_or_else(|| ferr(file, &key, "`column` is missing (a diagnostics.csv column)"))?;
    let stat = match (stat, at) {
        (Some(_), Some(_)) => return Err(ferr(file, &key, "give `stat` or `at`, not both")),
        (Some(s), None) => s,
        (None, Some(t)) => Stat::At(t),
        (None, None) => Stat::Final,
    };
    let q = Quantity::parse(&column).map_err(|e| ferr(file, &format!("{key}.column"), e))?;
    Ok(Quantity { column: q.column, stat, exact, scale })
}

/// A diagnostics.csv.
#[derive(Debug, Clone)]
pub struct Diagnostics {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Diagnostics {
    pub fn read(path: &Path) -> Result<Diagnostics, String> {
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .ok_or_else(|| format!("{} is empty", path.display()))?
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let mut rows = Vec::new();
        for (i, l) in lines.enumerate() {
            if l.trim().is_empty() {
                continue;
            }
            let r: Vec<f64> = l.split(',').map(|x| x.trim().parse::<f64>().unwrap_or(f64::NAN)).collect();
            if r.len() != header.len() {
                return Err(format!(
                    "{} line {}: {} columns, the header has {}",
                    path.display(),
                    i + 2,
                    r.len(),
                    header.len()
                ));
            }
            rows.push(r);
        }
        Ok(Diagnostics { header, rows })
    }
}

/// One run of a ladder, as recorded.
#[derive(Debug, Clone)]
struct RunRecord {
    k: usize,
    dir: PathBuf,
    h: f64,
    ok: bool,
    reason: String,
    dofs: Option<u64>,
    cells: Option<u64>,
    wall_s: f64,
    elapsed_s: f64,
    steps: Option<u64>,
    newton: Option<u64>,
    /// Per quantity: value (or why not).
    values: Vec<Result<f64, String>>,
    errors: Vec<Option<f64>>,
    refs: Vec<Option<f64>>,
    /// Per quantity: the column's first value in this run (for `Scale::Change`).
    initials: Vec<Option<f64>>,
    /// Per quantity: what the error is divided by for the relative error (None: not asked).
    scales: Vec<Option<f64>>,
}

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

fn input(msg: String) -> Failure {
    Failure(2, msg)
}

/// The planned runs of a ladder: sets and the loaded (validated) case of each.
fn plan(study: &Study, l: &Ladder) -> Result<Vec<(Vec<String>, Case)>, Failure> {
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

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map(|x| x.to_string()).unwrap_or_else(|| "?".into())
}

/// Runs one child process and reads what it wrote.
fn run_one(study: &Study, exe: &Path, dir: &Path, sets: &[String], k: usize, h: f64) -> RunRecord {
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
fn measure(mut rec: RunRecord, qs: &[Quantity], known: &[String]) -> RunRecord {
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

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn num(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.10e}"),
        _ => String::new(),
    }
}

fn write_csv(study: &Study, results: &[Vec<RunRecord>]) -> String {
    let mut s = String::from(
        "ladder,k,key,value,h,status,reason,run_dir,dofs,cells,wall_s,elapsed_s,steps,newton_its",
    );
    for q in &study.quantities {
        let l = q.label();
        let _ = write!(s, ",{l},{l}_ref,{l}_error,{l}_rel_error");
    }
    s.push('\n');
    for (l, recs) in study.ladders.iter().zip(results) {
        for r in recs {
            let _ = write!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{},{:.4},{},{}",
                csv_field(&l.name),
                r.k,
                csv_field(&l.keys.join("+")),
                csv_field(&l.value_label(r.k)),
                num(Some(r.h)),
                if r.ok { "ok" } else { "failed" },
                csv_field(&r.reason),
                csv_field(&r.dir.display().to_string()),
                r.dofs.map(|x| x.to_string()).unwrap_or_default(),
                r.cells.map(|x| x.to_string()).unwrap_or_default(),
                num(Some(r.wall_s)),
                r.elapsed_s,
                r.steps.map(|x| x.to_string()).unwrap_or_default(),
                r.newton.map(|x| x.to_string()).unwrap_or_default()
            );
            for qi in 0..study.quantities.len() {
                let rel = r.errors[qi].zip(r.scales[qi]).map(|(e, sc)| e / sc);
                let _ = write!(
                    s,
                    ",{},{},{},{}",
                    num(r.values[qi].clone().ok()),
                    num(r.refs[qi]),
                    num(r.errors[qi]),
                    num(rel)
                );
            }
            s.push('\n');
        }
    }
    s
}

/// The abscissa of each run for orders: h when the ladder changes the cell size, else the
/// numeric value of the parameter (None if not numeric or not positive).
fn abscissa(l: &Ladder, recs: &[RunRecord]) -> (Option<Vec<f64>>, &'static str) {
    let h0 = recs[0].h;
    if recs.iter().any(|r| (r.h - h0).abs() > 1e-12 * h0) {
        return (Some(recs.iter().map(|r| r.h).collect()), "h");
    }
    let xs: Option<Vec<f64>> = (0..l.values.len())
        .map(|k| l.value_label(k).parse::<f64>().ok().filter(|x| *x > 0.0 && x.is_finite()))
        .collect();
    (xs, "value")
}

/// Least-squares slope of ln y against ln x over the points with both positive.
pub fn loglog_slope(pts: &[(f64, f64)]) -> Option<f64> {
    let p: Vec<(f64, f64)> = pts
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if p.len() < 2 {
        return None;
    }
    let n = p.len() as f64;
    let (mx, my) = (p.iter().map(|q| q.0).sum::<f64>() / n, p.iter().map(|q| q.1).sum::<f64>() / n);
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    Some(p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum::<f64>() / sxx)
}

fn g(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.digits$e}"),
        _ => "–".into(),
    }
}

fn f2(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.2}"),
        _ => "–".into(),
    }
}

/// Below this fitted order a ladder is not extrapolated: its error is dominated by another.
const MIN_ORDER: f64 = 0.5;

/// The cheapest settings that reach a relative error of 1 % and 0.1 % (for each quantity with a
/// scale): the cheapest measured run if one does, else an extrapolation along the fitted
/// error ∝ x^p and error ∝ wall^w from the most accurate measured run, marked as not run.
fn recommend(s: &mut String, l: &Ladder, recs: &[RunRecord], qs: &[Quantity], xs: Option<&[f64]>, wrt: &str) {
    for (qi, q) in qs.iter().enumerate() {
        let Some(scale) = recs.iter().find_map(|r| r.scales[qi]) else { continue };
        // runs with a measured error (the reference run itself has none worth the name)
        let runs: Vec<(usize, f64)> = recs
            .iter()
            .enumerate()
            .filter_map(|(i, r)| r.errors[qi].filter(|e| *e > 0.0).map(|e| (i, e / scale)))
            .collect();
        let _ = writeln!(
            s,
            "Cheapest settings of ladder `{}` for `{}` (relative error = error / {}):\n",
            l.name,
            q.label(),
            g(Some(scale), 3)
        );
        let fit = xs.and_then(|x| loglog_slope(&runs.iter().map(|&(i, e)| (x[i], e)).collect::<Vec<_>>()));
        let work = loglog_slope(&runs.iter().map(|&(i, e)| (recs[i].wall_s, e)).collect::<Vec<_>>());
        for target in [1e-2, 1e-3] {
            let pct = if target >= 1e-2 { "1 %" } else { "0.1 %" };
            let hit = runs
                .iter()
                .filter(|(_, e)| *e <= target)
                .min_by(|a, b| recs[a.0].wall_s.total_cmp(&recs[b.0].wall_s));
            let line = if let Some(&(i, e)) = hit {
                format!(
                    "{} = {} (run {}, measured): {:.3} %, {} s",
                    l.keys.join("+"),
                    l.value_label(i),
                    i,
                    100.0 * e,
                    f2(Some(recs[i].wall_s))
                )
            } else if let Some(p) = fit.filter(|p| *p < MIN_ORDER) {
                format!("not reached; the error barely falls along this ladder (p = {p:.2} < {MIN_ORDER}): another error dominates, so refining this parameter alone will not reach it")
            } else if let (Some(&(j, ej)), Some(p), Some(x)) =
                (runs.iter().min_by(|a, b| a.1.total_cmp(&b.1)), fit, xs)
            {
                let xt = x[j] * (target / ej).powf(1.0 / p);
                let wall = work.filter(|w| *w < 0.0).map(|w| recs[j].wall_s * (target / ej).powf(1.0 / w));
                let what = if wrt == "h" {
                    // a mesh.cells ladder: the cells that give that h
                    let cells = (l.keys == ["mesh.cells"])
                        .then(|| serde_yaml::from_str::<[f64; 2]>(&l.value_label(j)).ok())
                        .flatten()
                        .map(|c| {
                            format!(
                                ", mesh.cells ≈ [{:.0}, {:.0}]",
                                (c[0] * x[j] / xt).ceil(),
                                (c[1] * x[j] / xt).ceil()
                            )
                        })
                        .unwrap_or_default();
                    format!("h ≈ {} ({:.1}× finer than run {j}{cells})", g(Some(xt), 2), x[j] / xt)
                } else {
                    format!("{} ≈ {}", l.keys.join("+"), g(Some(xt), 2))
                };
                format!("not reached; extrapolated (not run) from run {j} ({:.3} %) with p = {:.2}: {what}, wall ≈ {} s", 100.0 * ej, p, wall.map(|w| format!("{w:.3e}")).unwrap_or_else(|| "?".into()))
            } else {
                "not reached, and the errors show no convergent trend to extrapolate".to_string()
            };
            let _ = writeln!(s, "- {pct}: {line}");
        }
        s.push('\n');
    }
}

fn write_md(study: &Study, base: &Case, results: &[Vec<RunRecord>]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Study of `{}` ({})\n", base.name, study.case.display());
    if !study.sets.is_empty() {
        let _ = writeln!(
            s,
            "Every run: `{}`.",
            study.sets.iter().map(|x| format!("--set {x}")).collect::<Vec<_>>().join(" ")
        );
    }
    let refs: Vec<String> = study
        .quantities
        .iter()
        .map(|q| match (q.exact, &study.reference) {
            (Some(e), _) => format!("`{}` against the exact value {e}", q.label()),
            (None, Reference::Finest) => {
                format!("`{}` against the last (finest) run of each ladder", q.label())
            }
            (None, Reference::Dir(d)) => format!("`{}` against the run in `{}`", q.label(), d.display()),
        })
        .collect();
    let _ = writeln!(
        s,
        "Errors are absolute: {}. {} rank(s) per run; wall time is summary.json `timings.total_s`.\n",
        refs.join("; "),
        study.ranks
    );
    for (l, recs) in study.ladders.iter().zip(results) {
        let (xs, wrt) = abscissa(l, recs);
        let _ = writeln!(s, "## Ladder `{}` ({})\n", l.name, l.keys.join(" + "));
        let mut head = format!("| k | {} | h | dofs | wall s | steps | Newton |", l.keys.join("+"));
        let mut rule = String::from("|---|---|---|---|---|---|---|");
        for q in &study.quantities {
            let _ = write!(head, " {} | error | order |", q.label());
            rule.push_str("---|---|---|");
        }
        let _ = writeln!(s, "{head}\n{rule}");
        for (i, r) in recs.iter().enumerate() {
            let mut row = format!(
                "| {} | {} | {} | {} | {} | {} | {} |",
                r.k,
                l.value_label(r.k),
                g(Some(r.h), 3),
                opt(r.dofs),
                f2(Some(r.wall_s)),
                opt(r.steps),
                opt(r.newton)
            );
            for qi in 0..study.quantities.len() {
                let order = match (&xs, i.checked_sub(1)) {
                    (Some(x), Some(p)) => match (recs[p].errors[qi], r.errors[qi]) {
                        (Some(e0), Some(e1)) if e0 > 0.0 && e1 > 0.0 && x[p] != x[i] => {
                            Some((e0 / e1).ln() / (x[p] / x[i]).ln())
                        }
                        _ => None,
                    },
                    _ => None,
                };
                let val = match &r.values[qi] {
                    Ok(v) => g(Some(*v), 6),
                    Err(_) if !r.ok => "failed".into(),
                    Err(e) => format!("– ({e})"),
                };
                let _ = write!(row, " {val} | {} | {} |", g(r.errors[qi], 3), f2(order));
            }
            let _ = writeln!(s, "{row}");
        }
        s.push('\n');
        for r in recs.iter().filter(|r| !r.ok) {
            let _ = writeln!(s, "- run {} **failed**: {}", r.k, r.reason.replace('|', "\\|"));
        }
        for (qi, q) in study.quantities.iter().enumerate() {
            let fit = xs.as_ref().and_then(|x| {
                loglog_slope(
                    &recs
                        .iter()
                        .zip(x)
                        .filter_map(|(r, x)| r.errors[qi].map(|e| (*x, e)))
                        .collect::<Vec<_>>(),
                )
            });
            let work = loglog_slope(
                &recs.iter().filter_map(|r| r.errors[qi].map(|e| (r.wall_s, e))).collect::<Vec<_>>(),
            );
            let _ = writeln!(
                s,
                "- `{}`: observed order (least squares, error ∝ {wrt}^p): p = {}; error ∝ wall^{}",
                q.label(),
                f2(fit),
                f2(work)
            );
        }
        s.push('\n');
        recommend(&mut s, l, recs, &study.quantities, xs.as_deref(), wrt);
    }
    s.push_str("Order column: log(e_{k-1}/e_k) / log(x_{k-1}/x_k), x = h (the finest cell size) when the ladder changes the mesh, else the ladder's value; the reference run itself has error 0 and no order.\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantity_specs() {
        assert_eq!(
            Quantity::parse("phase_volume").unwrap(),
            Quantity { column: "phase_volume".into(), stat: Stat::Final, exact: None, scale: None }
        );
        assert_eq!(
            Quantity::parse("tip_y:first_max=-0.2").unwrap(),
            Quantity { column: "tip_y".into(), stat: Stat::FirstMax, exact: Some(-0.2), scale: None }
        );
        assert_eq!(Quantity::parse("xi_error_max@0.5").unwrap().stat, Stat::At(0.5));
        let e = Quantity::parse("phase_volume:maxx").unwrap_err();
        assert!(e.contains("`maxx`") && e.contains("did you mean `max`?"), "{e}");
        assert!(Quantity::parse("a:max=x").unwrap_err().contains("not a number"));
    }

    #[test]
    fn scales() {
        assert_eq!(Quantity::parse("mid_y:min/change").unwrap().scale, Some(Scale::Change));
        let q = Quantity::parse("mass_drift:max=0/1").unwrap();
        assert_eq!((q.exact, q.scale), (Some(0.0), Some(Scale::Value(1.0))));
        assert_eq!(Quantity::parse("right_x@0.3/0.5").unwrap().stat, Stat::At(0.3));
        assert!(Quantity::parse("a:max/-1").unwrap_err().contains("scale `-1` is not allowed"));
    }

    fn record(k: usize, h: f64, wall_s: f64, error: f64) -> RunRecord {
        RunRecord {
            k,
            dir: PathBuf::new(),
            h,
            ok: true,
            reason: String::new(),
            dofs: None,
            cells: None,
            wall_s,
            elapsed_s: wall_s,
            steps: None,
            newton: None,
            values: vec![Ok(0.0)],
            errors: vec![Some(error)],
            refs: vec![Some(0.0)],
            initials: vec![None],
            scales: vec![Some(2.0)],
        }
    }

    /// Second order in h, wall ∝ h^-3 (relative errors 4 %, 1 %, 0.25 %): 1 % is measured at
    /// run 1; 0.1 % is extrapolated from run 2 to h = 0.025 / √2.5 and wall = 64 s · 2.5^{1.5}.
    #[test]
    fn recommendations() {
        let l = Ladder::parse("cells=[10,10],[20,20],[40,40]").unwrap();
        let recs = vec![record(0, 0.1, 1.0, 0.08), record(1, 0.05, 8.0, 0.02), record(2, 0.025, 64.0, 0.005)];
        let q = Quantity::parse("x:final/2").unwrap();
        let mut s = String::new();
        recommend(&mut s, &l, &recs, &[q], Some(&[0.1, 0.05, 0.025]), "h");
        assert!(s.contains("- 1 %: mesh.cells = [20,20] (run 1, measured): 1.000 %"), "{s}");
        let h = 0.025 / (0.0025f64 / 0.001).sqrt();
        let wall = 64.0 * (0.0025f64 / 0.001).powf(1.5);
        assert!(s.contains(&format!("h ≈ {h:.2e}")) && s.contains(&format!("wall ≈ {wall:.3e} s")), "{s}");
        assert!(s.contains("mesh.cells ≈ [64, 64]"), "40 · √2.5 = 63.2 cells: {s}");
        // a ladder along which the error hardly falls is not extrapolated
        let l = Ladder::parse("tol=1e-2,1e-3,1e-4").unwrap();
        let recs = vec![record(0, 0.1, 1.0, 0.08), record(1, 0.1, 2.0, 0.075), record(2, 0.1, 4.0, 0.072)];
        let mut s = String::new();
        recommend(
            &mut s,
            &l,
            &recs,
            &[Quantity::parse("x:final/2").unwrap()],
            Some(&[1e-2, 1e-3, 1e-4]),
            "value",
        );
        assert!(
            s.contains("- 1 %: not reached; the error barely falls along this ladder (p = 0.02 < 0.5)"),
            "{s}"
        );
    }

    #[test]
    fn ladder_specs() {
        let l = Ladder::parse("refine=0,1,2").unwrap();
        assert_eq!(
            (l.name.as_str(), l.keys.clone(), l.values.clone()),
            ("refine", vec!["mesh.refine".to_string()], vec!["0".to_string(), "1".into(), "2".into()])
        );
        let l = Ladder::parse("grid:mesh.cells=[16, 16],[32,32]").unwrap();
        assert_eq!(l.name, "grid");
        assert_eq!(l.values, ["[16, 16]", "[32,32]"]);
        let l = Ladder::parse("tol=1e-3,1e-4").unwrap();
        assert_eq!(l.keys, ["time.rtol", "time.atol"]);
        let l = Ladder::parse("time.rtol+time.atol=1e-3,1e-4").unwrap();
        assert_eq!(l.name, "rtol+atol");
        assert!(Ladder::parse("refine=0").unwrap_err().contains("at least 2"));
        assert!(Ladder::parse("refine").unwrap_err().contains("no `=`"));
    }

    fn diag(t: &[f64], v: &[f64]) -> Diagnostics {
        Diagnostics {
            header: vec!["t".into(), "q".into()],
            rows: t.iter().zip(v).map(|(a, b)| vec![*a, *b]).collect(),
        }
    }

    #[test]
    fn statistics() {
        let d = diag(&[0.0, 1.0, 2.0, 3.0, 4.0], &[0.0, 3.0, 4.0, 3.0, 5.0]);
        let q = |s: &str| Quantity::parse(s).unwrap().eval(&d).unwrap();
        assert_eq!(q("q"), 5.0);
        assert_eq!(q("q:initial"), 0.0);
        assert_eq!(q("q:min"), 0.0);
        assert_eq!(q("q:max"), 5.0);
        assert_eq!(q("q@1.5"), 3.5);
        assert!((q("q:first_max") - 4.0).abs() < 1e-12);
        // a parabola sampled off its vertex: the peak is recovered exactly
        let t = [0.0, 0.3, 0.7, 1.0];
        let v: Vec<f64> = t.iter().map(|x| 2.0 - (x - 0.4f64).powi(2)).collect();
        let d = diag(&t, &v);
        assert!((Quantity::parse("q:first_max").unwrap().eval(&d).unwrap() - 2.0).abs() < 1e-12);
        assert!(Quantity::parse("q@2").unwrap().eval(&d).is_err());
    }

    #[test]
    fn slopes() {
        let p: Vec<(f64, f64)> = [0.1, 0.05, 0.025].iter().map(|h: &f64| (*h, 3.0 * h * h)).collect();
        assert!((loglog_slope(&p).unwrap() - 2.0).abs() < 1e-12);
    }
}
