//! Deserialising the tree into [`Case`] and turning serde's errors into [`CaseError`]s: key
//! paths, "did you mean" suggestions, the allowed names.

use super::de::ValueDe;
use super::*;
use serde_yaml::Value;

pub(super) fn deserialize_case(v: Value) -> Result<Case, CaseError> {
    serde_path_to_error::deserialize::<_, Case>(ValueDe(v)).map_err(|e| {
        let segments: Vec<&serde_path_to_error::Segment> = e.path().iter().collect();
        let path = format_path(&segments);
        let (parent, last) = match segments.split_last() {
            Some((serde_path_to_error::Segment::Map { key }, parent)) => {
                (format_path(parent), Some(key.clone()))
            }
            _ => (path.clone(), None),
        };
        describe(path, parent, last, &e.into_inner().to_string())
    })
}

/// `bodies[1].disc.radius` style.
fn format_path(segments: &[&serde_path_to_error::Segment]) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for seg in segments {
        match seg {
            Segment::Seq { index } => out.push_str(&format!("[{index}]")),
            Segment::Map { key } => push_key(&mut out, key),
            Segment::Enum { variant } => push_key(&mut out, variant),
            Segment::Unknown => push_key(&mut out, "?"),
        }
    }
    out
}

fn push_key(out: &mut String, key: &str) {
    if !out.is_empty() {
        out.push('.');
    }
    out.push_str(key);
}

fn join_key(parent: &str, child: &str) -> String {
    if parent.is_empty() {
        child.to_string()
    } else {
        format!("{parent}.{child}")
    }
}

/// Names quoted in backticks: "expected one of `a`, `b`" → [a, b].
fn backticked(s: &str) -> Vec<&str> {
    s.split('`').skip(1).step_by(2).collect()
}

/// The closest allowed name, if close enough to be a likely typo.
pub fn suggest<'a>(given: &str, allowed: &[&'a str]) -> Option<&'a str> {
    allowed
        .iter()
        .map(|a| (strsim::jaro_winkler(given, a), *a))
        .filter(|(score, _)| *score >= 0.8)
        .max_by(|x, y| x.0.total_cmp(&y.0))
        .map(|(_, a)| a)
}

/// Turns a serde error message at `path` into a [`CaseError`] with a helpful message.
/// `path` is where the error is; when its last segment is a map key, `parent` is the path
/// without it and `last` that key.
fn describe(path: String, parent: String, last: Option<String>, msg: &str) -> CaseError {
    // Unknown key: the path already ends with the unknown key.
    if let Some(rest) = msg.strip_prefix("unknown field `") {
        let (parent, given) = match last {
            Some(g) => (parent, g),
            None => (path.clone(), rest.split('`').next().unwrap_or(rest).to_string()),
        };
        let tail = rest.strip_prefix(given.as_str()).and_then(|t| t.strip_prefix("`, ")).unwrap_or(rest);
        let allowed = backticked(tail);
        let hint = match suggest(&given, &allowed) {
            Some(s) => format!("; did you mean `{s}`?"),
            None => ";".to_string(),
        };
        let m = if allowed.is_empty() {
            format!("unknown key `{given}`; this section takes no keys")
        } else {
            format!("unknown key `{given}`{hint} allowed: {}", allowed.join(", "))
        };
        return CaseError::new(join_key(&parent, &given), m);
    }
    if let Some(rest) = msg.strip_prefix("unknown variant `") {
        let (given, tail) = rest.split_once("`, ").unwrap_or((rest, ""));
        let allowed = backticked(tail);
        let what = match last.as_deref().unwrap_or(path.as_str()) {
            "velocity" => "velocity kind",
            "element" => "element",
            "kind" => "Heaviside kind",
            p if p.starts_with("bodies") => "body kind",
            _ => "value",
        };
        let mut m = format!("unknown {what} `{given}`");
        match suggest(given, &allowed) {
            Some(s) => m.push_str(&format!("; did you mean `{s}`? allowed: ")),
            None => m.push_str("; allowed: "),
        }
        m.push_str(&allowed.join(", "));
        return CaseError::new(path, m);
    }
    if let Some(rest) = msg.strip_prefix("missing field `") {
        let field = rest.split('`').next().unwrap_or(rest);
        let key = join_key(&path, field);
        let m = if path.is_empty() { "required section is missing" } else { "required key is missing" };
        return CaseError::new(key, m);
    }
    if let Some(rest) = msg.strip_prefix("invalid type: string \"") {
        if let Some((s, expected)) = rest.rsplit_once("\", expected ") {
            if matches!(expected, "f64" | "f32") {
                if let Ok(f) = s.trim().parse::<f64>() {
                    if !f.is_finite() {
                        return CaseError::new(
                            path,
                            format!("{s} is not allowed; numbers must be finite (|x| < 1.8e308)"),
                        );
                    }
                }
            }
        }
    }
    CaseError::new(path, msg)
}

#[cfg(test)]
mod tests {
    use crate::case::test_cases::*;

    #[test]
    fn unknown_keys_get_suggestions() {
        assert_eq!(
            err(&VALID.replace("  cells:", "  cels:"), &[]),
            "mesh.cels: unknown key `cels`; did you mean `cells`? allowed: cells, element, refine, adapt"
        );
        assert_eq!(
            err(&VALID.replace("time:", "tiem:"), &[]),
            format!("tiem: unknown key `tiem`; did you mean `time`? allowed: {TOP}")
        );
        assert_eq!(
            err(&format!("{VALID}colour: red\n"), &[]),
            format!("colour: unknown key `colour`; allowed: {TOP}")
        );
        assert_eq!(
            err(&VALID.replace("radius: 0.15", "radius: 0.15, radus: 1"), &[]),
            "bodies[0].disc.radus: unknown key `radus`; did you mean `radius`? allowed: center, radius"
        );
        assert_eq!(
            err(&VALID.replace("- disc:", "- disk:"), &[]),
            "bodies[0]: unknown body kind `disk`; did you mean `disc`? allowed: disc, rectangle"
        );
        assert_eq!(
            err(&VALID.replace("element: quad", "element: hex"), &[]),
            "mesh.element: unknown element `hex`; allowed: quad, tri"
        );
    }

    #[test]
    fn enum_shape_errors() {
        assert_eq!(
            err(VALID, &["velocity={uniform: [1, 0], rotation: {center: [0, 0], omega: 1}}"]),
            "velocity: found 2 keys (uniform, rotation); give exactly one of `uniform`, `rotation`"
        );
        assert_eq!(
            err(VALID, &["velocity={}"]),
            "velocity: found an empty mapping; give exactly one of `uniform`, `rotation`"
        );
        assert_eq!(
            err(VALID, &["velocity=[1, 2]"]),
            "velocity: invalid type: sequence, expected one of `uniform`, `rotation` (e.g. `uniform: ...`)"
        );
        assert_eq!(
            err(VALID, &["velocity.uniform=[1, 2, 3]"]),
            "velocity.uniform: invalid length 3, expected a list of 2 entries"
        );
        assert_eq!(
            err(VALID, &["velocity=uniform"]),
            "velocity.uniform: invalid type: unit variant, expected a value after the kind (e.g. `uniform: [0.1, 0]`)"
        );
        assert_eq!(
            err(&format!("{VALID}\"a.b\": 1\n"), &[]),
            format!("a.b: unknown key `a.b`; allowed: {TOP}")
        );
        assert_eq!(
            err(VALID, &["mesh.element=Quad"]),
            "mesh.element: unknown element `Quad`; did you mean `quad`? allowed: quad, tri"
        );
        assert_eq!(err(VALID, &["time="]), "time.t_end: required key is missing");
        assert_eq!(
            err(VALID, &["mesh.element=null"]),
            "mesh.element: a value is missing (null); give one of `quad`, `tri`"
        );
        assert_eq!(
            err(MECH, &["solver.volumetric="]),
            "solver.volumetric: a value is missing (null); give one of `reduced`, `full`"
        );
    }

    #[test]
    fn type_errors_name_the_path() {
        assert_eq!(
            err(&VALID.replace("dt: 0.01", "dt: abc"), &[]),
            "time.dt: invalid type: string \"abc\", expected f64"
        );
        assert_eq!(
            err(&VALID.replace("cells: [32, 32]", "cells: [32, x]"), &[]),
            "mesh.cells[1]: invalid type: string \"x\", expected u32"
        );
        assert_eq!(
            err(&VALID.replace("cells: [32, 32]", "cells: [32]"), &[]),
            "mesh.cells: invalid length 1, expected a list of 2 entries"
        );
        assert_eq!(
            err(&VALID.replace("radius: 0.15", "radius: 1e400"), &[]),
            "bodies[0].disc.radius: 1e400 is not allowed; numbers must be finite (|x| < 1.8e308)"
        );
        let e = err(
            &VALID.replace(
                "  uniform: [0.2, 0.0]",
                "  uniform: [0.2, 0.0]\n  rotation: {center: [0, 0], omega: 1}",
            ),
            &[],
        );
        assert!(e.starts_with("velocity: ") && e.contains("exactly one"), "{e}");
        let e = err(&VALID.replace("snes_max_it: 20", "snes_max_it: [1, 2]"), &[]);
        assert!(e.starts_with("petsc.snes_max_it: invalid type: sequence"), "{e}");
        assert_eq!(
            err(&VALID.replace("-pc_type: lu", "-pc_type: lu\n  pc_type: ilu"), &[]),
            "petsc: option `-pc_type` is given twice (with and without the leading '-'); give \
             each option once"
        );
        assert_eq!(
            err("domain: {lower: [0, 0], upper: [1, 1]}\n1: x\n", &[]),
            "key 1 (a number) is not allowed; keys must be names"
        );
    }

    #[test]
    fn missing_sections_and_keys() {
        assert_eq!(
            err(&MINIMAL.replace("time: {t_end: 2, dt: 0.1}\n", ""), &[]),
            "time: required section is missing"
        );
        assert_eq!(err(&MINIMAL.replace("t_end: 2, ", ""), &[]), "time.t_end: required key is missing");
        assert!(err("", &[]).contains("is empty"));
        assert!(err("- a\n- b\n", &[]).contains("must be a mapping of sections"));
    }

    #[test]
    fn mechanics_type_and_key_errors() {
        assert_eq!(
            err(MECH, &["material.shaer=1"]),
            "material.shaer: unknown key `shaer`; did you mean `shear`? allowed: shear, bulk, density"
        );
        assert_eq!(
            err(MECH_MINIMAL, &["material={shear: 1, bulk: 100}"]),
            "material.density: required key is missing"
        );
        assert_eq!(
            err(MECH, &["background.viscocity=1"]),
            "background.viscocity: unknown key `viscocity`; did you mean `viscosity`? allowed: \
             density, viscosity, bulk_viscosity, interface_viscosity"
        );
        assert_eq!(
            err(MECH, &["phase_field.heavyside.center=0.4"]),
            "phase_field.heavyside: unknown key `heavyside`; did you mean `heaviside`? allowed: \
             width, width_cells, heaviside, relaxation, solid_threshold"
        );
        assert_eq!(
            err(MECH, &["phase_field.heaviside.centre=0.4"]),
            "phase_field.heaviside.centre: unknown key `centre`; did you mean `center`? allowed: \
             center, width, kind"
        );
        assert_eq!(
            err(MECH, &["phase_field.heaviside.kind=rescale"]),
            "phase_field.heaviside.kind: unknown Heaviside kind `rescale`; did you mean \
             `rescaled`? allowed: rescaled, raw"
        );
        assert_eq!(
            err(MECH, &["phase_field.relaxation.mobilty=1"]),
            "phase_field.relaxation.mobilty: unknown key `mobilty`; did you mean `mobility`? \
             allowed: mobility, epsilon"
        );
        assert_eq!(
            err(MECH, &["drives.0.relese=1"]),
            "drives[0].relese: unknown key `relese`; did you mean `release`? allowed: region, \
             velocity, release, relaxation_time, smoothing"
        );
        assert_eq!(
            err(MECH, &["drives.0.region.lowr=[0, 0]"]),
            "drives[0].region.lowr: unknown key `lowr`; did you mean `lower`? allowed: lower, upper"
        );
        assert_eq!(
            err(MECH, &["drives.0={region: {lower: [0.8, 0.4], upper: [1, 0.6]}}"]),
            "drives[0].velocity: required key is missing"
        );
        assert_eq!(
            err(MECH, &["points.0.nme=x"]),
            "points[0].nme: unknown key `nme`; did you mean `name`? allowed: name, at"
        );
        assert_eq!(
            err(MECH, &["solver.volumetrc=full"]),
            "solver.volumetrc: unknown key `volumetrc`; did you mean `volumetric`? allowed: \
             volumetric, convection, density, background_map, background_map_diffusion, method, \
             wall_values, refresh_preconditioner, preconditioning_matrix, reuse_jacobian, \
             rebuild_by_cost"
        );
        assert_eq!(
            err(MECH, &["solver.density=fields"]),
            "solver.density: unknown value `fields`; did you mean `field`? allowed: pointwise, field"
        );
        assert_eq!(
            err(MECH, &["solver.background_map=advect"]),
            "solver.background_map: unknown value `advect`; allowed: diffuse, transport"
        );
        assert_eq!(
            err(MECH, &["solver.volumetric=Reduced"]),
            "solver.volumetric: unknown value `Reduced`; did you mean `reduced`? allowed: reduced, full"
        );
        assert_eq!(
            err(MECH, &["gravity=-9.81"]),
            "gravity: invalid type: floating point `-9.81`, expected an array of length 2"
        );
        assert_eq!(
            err(&format!("{MECH}gravty: [0, -1]\n"), &[]),
            format!("gravty: unknown key `gravty`; did you mean `gravity`? allowed: {TOP}")
        );
    }
}
