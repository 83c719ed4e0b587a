//! What a study is: its ladders, its reference and its settings, from the command line and the
//! study file (read in `file.rs`).
use super::quantity::Quantity;
use super::StudyArgs;
use std::path::PathBuf;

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

pub(super) fn expand_keys(keys: &str) -> Vec<String> {
    match SHORTHANDS.iter().find(|(s, _)| *s == keys.trim()) {
        Some((_, full)) => full.iter().map(|s| s.to_string()).collect(),
        None => keys.split('+').map(|k| k.trim().to_string()).collect(),
    }
}

pub(super) fn default_name(keys_spec: &str) -> String {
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

    pub(super) fn new(name: String, keys: Vec<String>, values: Vec<String>) -> Result<Ladder, String> {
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

    pub(super) fn sets(&self, k: usize) -> Vec<String> {
        self.keys.iter().map(|key| format!("{key}={}", self.values[k])).collect()
    }

    /// A value as shown in tables (YAML quotes dropped).
    pub(super) fn value_label(&self, k: usize) -> String {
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
    pub(super) fn parse(s: &str) -> Reference {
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
            super::file::read(file, &mut s)?;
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
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
