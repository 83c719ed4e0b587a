//! Loading: YAML text → value tree → checks on the tree → dependent defaults → [`Case`].

use super::*;
use serde_yaml::{Mapping, Value};
use std::path::Path;

/// Reads the case file at `path` (errors name the path), applies the `--set key.path=value`
/// overrides, parses, fills the defaults (the default name is the file stem) and validates.
pub fn load(path: &Path, sets: &[String]) -> Result<Case, CaseError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CaseError::file(format!("cannot read case file `{}`: {e}", path.display())))?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "case".to_string());
    parse_from(&text, &stem, &path.display().to_string(), sets)
}

/// Parses case text: applies the `--set` overrides, fills the defaults (`default_name` when the
/// case has no `name`) and validates. Syntax errors name `default_name` as the source.
pub fn parse(yaml: &str, default_name: &str, sets: &[String]) -> Result<Case, CaseError> {
    parse_from(yaml, default_name, &format!("case `{default_name}`"), sets)
}

fn parse_from(yaml: &str, default_name: &str, origin: &str, sets: &[String]) -> Result<Case, CaseError> {
    let root: Value = serde_yaml::from_str(yaml).map_err(|e| yaml_error(origin, &e))?;
    let mut root = match untag(root) {
        Value::Mapping(m) => Value::Mapping(m),
        Value::Null if !sets.is_empty() => Value::Mapping(Mapping::new()),
        Value::Null => {
            return Err(CaseError::file(format!(
                "{origin}: the case file is empty; expected the sections {}",
                SECTIONS.join(", ")
            )))
        }
        other => {
            return Err(CaseError::file(format!(
                "{origin}: a case file must be a mapping of sections ({}), found {}",
                SECTIONS.join(", "),
                kind_of(&other)
            )))
        }
    };
    for set in sets {
        apply_set(&mut root, set)?;
    }
    let Value::Mapping(mut map) = root else {
        return Err(CaseError::file(format!("{origin}: a case file must be a mapping of sections")));
    };
    // A null section is an empty one (every key at its default).
    for section in
        ["domain", "mesh", "phase_field", "material", "background", "time", "solver", "output", "petsc"]
    {
        if let Some(v) = map.get_mut(section) {
            if v.is_null() {
                *v = Value::Mapping(Mapping::new());
            }
        }
    }
    for list in ["drives", "points", "expect"] {
        if let Some(v) = map.get_mut(list) {
            if v.is_null() {
                *v = Value::Sequence(Vec::new());
            }
        }
    }
    if let Some(Value::Mapping(pf)) = map.get_mut("phase_field") {
        if let Some(v) = pf.get_mut("heaviside") {
            if v.is_null() {
                *v = Value::Mapping(Mapping::new());
            }
        }
    }
    check_tree(&Value::Mapping(map.clone()), &mut String::new())?;
    check_problem(&map)?;
    fill_dependent_defaults(&mut map, default_name);
    let mut case = deserialize_case(Value::Mapping(canonical_order(map)))?;
    resolve_relaxation_times(&mut case);
    resolve_viscosities(&mut case);
    case.validate()?;
    Ok(case)
}

fn yaml_error(origin: &str, e: &serde_yaml::Error) -> CaseError {
    let msg = e.to_string();
    let msg = match msg.rfind(" at line ") {
        Some(i) if e.location().is_some() => msg.get(..i).unwrap_or(&msg).to_string(),
        _ => msg.clone(),
    };
    // serde_yaml cannot hold integers beyond 64 bits and reports them as a type error.
    let msg = match (msg.find("invalid type: integer `"), msg.find("` as u128").or(msg.find("` as i128"))) {
        (Some(a), Some(b)) if a < b => {
            let key = msg.get(..a).unwrap_or("").trim_end_matches(": ");
            let num = msg.get(a + "invalid type: integer `".len()..b).unwrap_or("");
            let what = format!(
                "integer {num} is out of range; integers must fit in 64 bits (write a float such \
                 as 1e20 where a real number is meant)"
            );
            if key.is_empty() {
                what
            } else {
                format!("{key}: {what}")
            }
        }
        _ => msg,
    };
    let what = if msg.contains("duplicate entry with key") {
        "a key is given twice in the mapping that starts"
    } else {
        "malformed YAML"
    };
    match e.location() {
        Some(loc) => CaseError::file(format!(
            "{origin}: {what} at line {}, column {}: {msg}",
            loc.line(),
            loc.column()
        )),
        None => CaseError::file(format!("{origin}: malformed YAML: {msg}")),
    }
}

/// Rewrites enum tags (`!disc {..}`) to the map form (`disc: {..}`), recursively.
pub(super) fn untag(v: Value) -> Value {
    match v {
        Value::Tagged(t) => {
            let tag = t.tag.to_string();
            let name = tag.trim_start_matches('!').to_string();
            let mut m = Mapping::new();
            m.insert(Value::String(name), untag(t.value));
            Value::Mapping(m)
        }
        Value::Sequence(s) => Value::Sequence(s.into_iter().map(untag).collect()),
        Value::Mapping(m) => Value::Mapping(m.into_iter().map(|(k, v)| (k, untag(v))).collect()),
        other => other,
    }
}

/// Rejects non-string keys and non-finite numbers anywhere in the tree.
fn check_tree(v: &Value, path: &mut String) -> Result<(), CaseError> {
    match v {
        Value::Number(n) => {
            if let Some(f) = n.as_f64() {
                if !f.is_finite() {
                    return Err(CaseError::new(
                        path.clone(),
                        format!("{} is not allowed; numbers must be finite", fmt_num(f)),
                    ));
                }
            }
        }
        Value::Sequence(s) => {
            for (i, item) in s.iter().enumerate() {
                let len = path.len();
                path.push_str(&format!("[{i}]"));
                check_tree(item, path)?;
                path.truncate(len);
            }
        }
        Value::Mapping(m) => {
            for (k, item) in m {
                let Value::String(k) = k else {
                    return Err(CaseError::new(
                        path.clone(),
                        format!("key {} ({}) is not allowed; keys must be names", short(k), kind_of(k)),
                    ));
                };
                let len = path.len();
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
                check_tree(item, path)?;
                path.truncate(len);
            }
        }
        Value::Tagged(t) => check_tree(&t.value, path)?,
        _ => {}
    }
    Ok(())
}

fn missing_or_null(m: &Mapping, key: &str) -> bool {
    m.get(key).is_none_or(Value::is_null)
}

/// The problem's sections, on the tree (so that an empty `drives: []` or `background: {}` in
/// a transport case is caught too): `velocity` (non-null) and `material` not both; in a
/// transport case none of [`MECHANICS_ONLY`]. That neither is given is left to
/// [`Case::validate`], after deserialisation has had the chance to point out a misspelt key.
fn check_problem(root: &Mapping) -> Result<(), CaseError> {
    if missing_or_null(root, "velocity") {
        return Ok(());
    }
    if root.contains_key("material") {
        return Err(both_problems_error());
    }
    match MECHANICS_ONLY.iter().find(|k| root.contains_key(**k)) {
        Some(key) => Err(mechanics_only_error(key)),
        None => Ok(()),
    }
}

/// Fills `name`, `output.dir`, `output.interval`, `time.dt_min`, `phase_field.width_cells`,
/// and `background.density` where absent or null (a null `drives[i].relaxation_time` is removed,
/// for [`resolve_relaxation_times`], and a null `background.viscosity` or
/// `background.interface_viscosity`, for [`resolve_viscosities`]), and, for the
/// solid-mechanics problem, the absent sections `background`, `gravity` (null), `drives`,
/// `points` and `solver`. Leaves anything of the wrong type alone (deserialisation reports it).
fn fill_dependent_defaults(root: &mut Mapping, default_name: &str) {
    let mechanics = missing_or_null(root, "velocity") && root.contains_key("material");
    if missing_or_null(root, "stabilization") {
        // SUPG where it is needed: the transport problem carries sharp profiles at any speed;
        // in the measured solid scenes plain Galerkin stayed in bounds and conserved mass better
        // (see the `Stabilization` docs), and SUPG stiffened the background cushion of the ball.
        let s = if mechanics { "none" } else { "supg" };
        root.insert("stabilization".into(), s.into());
    }
    if mechanics {
        for (section, empty) in [
            ("background", Value::Mapping(Mapping::new())),
            ("gravity", Value::Null),
            ("drives", Value::Sequence(Vec::new())),
            ("points", Value::Sequence(Vec::new())),
            ("solver", Value::Mapping(Mapping::new())),
        ] {
            if !root.contains_key(section) {
                root.insert(section.into(), empty);
            }
        }
        let rho_s = root
            .get("material")
            .and_then(Value::as_mapping)
            .and_then(|m| m.get("density"))
            .and_then(Value::as_f64);
        if let (Some(rho_s), Some(Value::Mapping(bg))) = (rho_s, root.get_mut("background")) {
            if missing_or_null(bg, "density") {
                bg.insert("density".into(), (DEFAULT_BACKGROUND_DENSITY_FRACTION * rho_s).into());
            }
        }
        // a null viscosity is an absent one: resolved on the typed case (resolve_viscosities)
        if let Some(Value::Mapping(bg)) = root.get_mut("background") {
            for key in ["viscosity", "interface_viscosity"] {
                if bg.get(key).is_some_and(Value::is_null) {
                    bg.remove(key);
                }
            }
        }
    }

    if missing_or_null(root, "name") {
        root.insert("name".into(), Value::String(default_name.to_string()));
    }
    let name = root.get("name").and_then(Value::as_str).map(str::to_string);
    let time = root.get("time").and_then(Value::as_mapping);
    let t_end = time.and_then(|t| t.get("t_end")).and_then(Value::as_f64);
    let dt = time.and_then(|t| t.get("dt")).and_then(Value::as_f64);

    // the Lagrangian reference run must not overwrite the Eulerian run's results
    let lagrangian =
        root.get("solver").and_then(Value::as_mapping).and_then(|m| m.get("method")).and_then(Value::as_str)
            == Some("lagrangian");
    // a null τ_d is an absent one: resolved on the typed case (drives::resolve_relaxation_times)
    if let Some(Value::Sequence(drives)) = root.get_mut("drives") {
        for drive in drives.iter_mut() {
            if let Value::Mapping(d) = drive {
                if d.get("relaxation_time").is_some_and(Value::is_null) {
                    d.remove("relaxation_time");
                }
            }
        }
    }

    if let Some(Value::Mapping(time)) = root.get_mut("time") {
        if missing_or_null(time, "dt_min") {
            if let Some(t_end) = t_end {
                let mut dt_min = DEFAULT_DT_MIN_FRACTION * t_end;
                if let Some(dt) = dt {
                    dt_min = dt_min.min(dt);
                }
                time.insert("dt_min".into(), dt_min.into());
            }
        }
    }

    if !root.contains_key("output") {
        root.insert("output".into(), Value::Mapping(Mapping::new()));
    }
    if let Some(Value::Mapping(out)) = root.get_mut("output") {
        if missing_or_null(out, "dir") {
            if let Some(name) = &name {
                let suffix = if lagrangian { "-lagrangian" } else { "" };
                out.insert("dir".into(), Value::String(format!("out/{name}{suffix}")));
            }
        }
        if missing_or_null(out, "interval") {
            if let Some(t_end) = t_end {
                out.insert("interval".into(), (DEFAULT_OUTPUT_FRACTION * t_end).into());
            }
        }
    }

    if !root.contains_key("phase_field") {
        root.insert("phase_field".into(), Value::Mapping(Mapping::new()));
    }
    if let Some(Value::Mapping(pf)) = root.get_mut("phase_field") {
        if missing_or_null(pf, "width") && missing_or_null(pf, "width_cells") {
            pf.insert("width_cells".into(), DEFAULT_WIDTH_CELLS.into());
        }
    }
}

/// Top-level keys: unknown keys first (a typo explains a missing section), then the sections
/// in the order of [`SECTIONS`].
fn canonical_order(root: Mapping) -> Mapping {
    let mut known = Mapping::new();
    let mut out = Mapping::new();
    for (k, v) in root {
        if k.as_str().is_some_and(|k| SECTIONS.contains(&k)) {
            known.insert(k, v);
        } else {
            out.insert(k, v);
        }
    }
    for s in SECTIONS {
        if let Some(v) = known.remove(*s) {
            out.insert(Value::String(s.to_string()), v);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::test_cases::*;
    use std::path::PathBuf;

    #[test]
    fn missing_file_names_the_path() {
        let p = Path::new("/nonexistent/dir/no-such-case.yaml");
        let e = load(p, &[]).unwrap_err();
        assert_eq!(e.key, "");
        assert!(
            e.to_string().starts_with("cannot read case file `/nonexistent/dir/no-such-case.yaml`: "),
            "{e}"
        );
    }

    #[test]
    fn load_uses_file_stem_and_reports_yaml_location() {
        let dir = std::env::temp_dir().join(format!("rmt-case-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("my-disc.yaml");
        std::fs::write(&p, VALID.replace("name: translate-disc", "")).unwrap();
        let c = load(&p, &s(&["mesh.refine=0"])).unwrap();
        assert_eq!(c.name, "my-disc");
        assert_eq!(c.output.dir, PathBuf::from("out/my-disc"));
        assert_eq!(c.mesh.refine, 0);
        let bad = dir.join("bad.yaml");
        std::fs::write(&bad, "domain:\n  lower: [0, 0\n  upper: [1, 1]\nmesh: {cells: [1, 1]}\n").unwrap();
        let e = load(&bad, &[]).unwrap_err().to_string();
        assert!(e.starts_with(&format!("{}: malformed YAML at line ", bad.display())), "{e}");
        assert!(e.contains("column"), "{e}");
        let e = err("a: 1\na: 2\n", &[]);
        assert_eq!(
            e,
            "case `test`: a key is given twice in the mapping that starts at line 1, column 1: \
             duplicate entry with key \"a\""
        );
        let e = err(&VALID.replace("refine: 1", "refine: 99999999999999999999"), &[]);
        assert_eq!(
            e,
            "case `test`: malformed YAML at line 8, column 11: mesh.refine: integer \
             99999999999999999999 is out of range; integers must fit in 64 bits (write a float \
             such as 1e20 where a real number is meant)"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn non_finite_numbers_are_rejected() {
        assert_eq!(
            err(&VALID.replace("radius: 0.15", "radius: .nan"), &[]),
            "bodies[0].disc.radius: NaN is not allowed; numbers must be finite"
        );
        assert_eq!(
            err(VALID, &["time.t_end=.inf"]),
            "time.t_end: inf is not allowed; numbers must be finite"
        );
        assert_eq!(
            err(VALID, &["petsc.snes_rtol=-.inf"]),
            "petsc.snes_rtol: -inf is not allowed; numbers must be finite"
        );
        assert_eq!(
            err(VALID, &["velocity.uniform=[.nan, 0]"]),
            "velocity.uniform[0]: NaN is not allowed; numbers must be finite"
        );
        // Also for a case built in code.
        let mut c = parse(VALID, "t", &[]).unwrap();
        c.time.rtol = f64::NAN;
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "time.rtol: NaN is not allowed; must be a finite number"
        );
    }

    use crate::fuzz::{mutate, Rng};

    #[test]
    fn mutation_fuzz_never_panics() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let (mut ok, mut failed, mut ok_mech) = (0, 0, 0);
        for round in 0..600 {
            let base = if round % 2 == 0 { VALID } else { MECH };
            let mut text = base.to_string();
            for _ in 0..1 + round % 3 {
                text = mutate(&text, &mut rng);
            }
            let sets = match (round / 2) % 8 {
                0 => vec![],
                1 => s(&["bodies.1.rectangle.lower.0=-5"]),
                2 => s(&["mesh.cells.1=[1]"]),
                3 => s(&["petsc.x.y=1"]),
                4 => s(&["time=3"]),
                5 => s(&["gravity=[0,-9.81]"]),
                6 => s(&["phase_field.relaxation.epsilon=auto"]),
                _ => s(&["drives.0.release=2"]),
            };
            let t = text.clone();
            let result = std::panic::catch_unwind(move || parse(&t, "fuzz", &sets));
            match result {
                Ok(Ok(c)) => {
                    ok += 1;
                    if c.is_mechanics() {
                        ok_mech += 1;
                    }
                    // A case that parsed must round-trip.
                    let again = parse(&c.to_yaml(), "fuzz", &[]);
                    assert_eq!(again.as_ref().ok(), Some(&c), "round trip of mutated case:\n{text}");
                }
                Ok(Err(e)) => {
                    failed += 1;
                    if std::env::var_os("CASE_FUZZ_PRINT").is_some() {
                        println!("{e}");
                    }
                    assert!(!e.message.is_empty());
                }
                Err(_) => panic!("parse panicked on:\n{text}"),
            }
        }
        assert!(ok > 0 && failed > 0, "ok {ok}, failed {failed}");
        assert!(ok_mech > 0, "no mutated mechanics case parsed");
    }
}
