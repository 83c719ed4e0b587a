//! Small checks and formatting for error messages.

use super::*;
use serde_yaml::Value;

/// What kind of YAML value `v` is, for error messages ("a list", "a number", ...).
pub(crate) fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Sequence(_) => "a list",
        Value::Mapping(_) => "a mapping",
        Value::Tagged(_) => "a tagged value",
    }
}

pub(super) fn short(v: &Value) -> String {
    match v {
        Value::String(s) => format!("{s:?}"),
        Value::Number(n) => n.to_string(),
        Value::Bool(b) => b.to_string(),
        Value::Null => "null".to_string(),
        other => kind_of(other).to_string(),
    }
}

/// Formats a number for messages: `-0.01`, `1e-10`, `NaN`, `inf`.
pub fn fmt_num(v: f64) -> String {
    if v.is_nan() {
        "NaN".to_string()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.to_string()
    } else if v != 0.0 && (v.abs() < 1e-4 || v.abs() >= 1e7) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `v` rounded to `digits` significant digits (for derived numbers in messages).
pub(super) fn round_sig(v: f64, digits: usize) -> f64 {
    format!("{v:.*e}", digits.saturating_sub(1)).parse().unwrap_or(v)
}

pub(super) fn fmt_pt(p: [f64; 2]) -> String {
    format!("[{}, {}]", fmt_num(p[0]), fmt_num(p[1]))
}

pub(super) fn check_finite(key: &str, v: f64) -> Result<(), CaseError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(CaseError::new(key, format!("{} is not allowed; must be a finite number", fmt_num(v))))
    }
}

pub(super) fn check_finite_pt(key: &str, p: [f64; 2]) -> Result<(), CaseError> {
    for (i, &x) in p.iter().enumerate() {
        check_finite(&format!("{key}[{i}]"), x)?;
    }
    Ok(())
}

pub(super) fn check_positive(key: &str, v: f64) -> Result<(), CaseError> {
    check_finite(key, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(CaseError::new(key, format!("{} is not allowed; must be > 0", fmt_num(v))))
    }
}

pub(super) fn check_non_negative(key: &str, v: f64) -> Result<(), CaseError> {
    check_finite(key, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(CaseError::new(key, format!("{} is not allowed; must be >= 0", fmt_num(v))))
    }
}

/// `lo < v < hi`.
pub(super) fn check_open_interval(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), CaseError> {
    check_finite(key, v)?;
    if lo < v && v < hi {
        Ok(())
    } else {
        Err(CaseError::new(
            key,
            format!(
                "{} is not allowed; must be in ({}, {}) (both ends excluded)",
                fmt_num(v),
                fmt_num(lo),
                fmt_num(hi)
            ),
        ))
    }
}

pub(super) fn both_problems_error() -> CaseError {
    CaseError::new(
        "velocity",
        "`velocity` and `material` are both given; give exactly one: `velocity:` for the \
         transport problem (a prescribed velocity) or `material:` for the solid-mechanics problem",
    )
}

pub(super) fn mechanics_only_error(key: &str) -> CaseError {
    CaseError::new(key, "only for the solid-mechanics problem (remove `velocity:` to solve it)")
}

/// `upper[i] > lower[i]` for each component.
pub(super) fn check_above(
    key: &str,
    upper: [f64; 2],
    lower_key: &str,
    lower: [f64; 2],
) -> Result<(), CaseError> {
    for i in 0..2 {
        if upper[i] <= lower[i] || upper[i].is_nan() || lower[i].is_nan() {
            return Err(CaseError::new(
                format!("{key}[{i}]"),
                format!(
                    "{} is not allowed; must be > {lower_key}[{i}] = {}",
                    fmt_num(upper[i]),
                    fmt_num(lower[i])
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::test_cases::*;

    #[test]
    fn range_errors_name_key_value_and_rule() {
        assert_eq!(
            err(&VALID.replace("dt: 0.01", "dt: -0.01"), &[]),
            "time.dt: -0.01 is not allowed; must be > 0"
        );
        assert_eq!(
            err(&VALID.replace("dt: 0.01", "dt: 2"), &[]),
            "time.dt: 2 is not allowed; must be <= time.t_end = 1"
        );
        assert_eq!(
            err(VALID, &["time.dt_max=0.001"]),
            "time.dt_max: 0.001 is not allowed; must be >= time.dt = 0.01 (or null for no limit)"
        );
        assert_eq!(
            err(VALID, &["time.interface_courant=0"]),
            "time.interface_courant: 0 is not allowed; must be > 0"
        );
        assert!(parse(VALID, "t", &s(&["time.interface_courant=null"]))
            .is_ok_and(|c| c.time.interface_courant.is_none()));
        assert_eq!(
            err(VALID, &["time.dt_min=0.1"]),
            "time.dt_min: 0.1 is not allowed; must be <= time.dt = 0.01"
        );
        assert_eq!(
            err(VALID, &["time.adaptive=false", "time.max_steps=10"]),
            "time.max_steps: 10 is not allowed; the fixed step time.dt = 0.01 needs 100 steps to \
             reach time.t_end = 1"
        );
        assert!(parse(VALID, "t", &s(&["time.adaptive=false", "time.max_steps=100"])).is_ok());
        assert_eq!(
            err(VALID, &["domain.upper=[1, 0]"]),
            "domain.upper[1]: 0 is not allowed; must be > domain.lower[1] = 0"
        );
        assert_eq!(
            err(VALID, &["mesh.cells=[0, 32]"]),
            "mesh.cells[0]: 0 is not allowed; must be in 1..=4096"
        );
        assert_eq!(
            err(VALID, &["mesh.cells.1=5000"]),
            "mesh.cells[1]: 5000 is not allowed; must be in 1..=4096"
        );
        assert_eq!(err(VALID, &["mesh.refine=7"]), "mesh.refine: 7 is not allowed; must be in 0..=6");
        assert_eq!(
            err(VALID, &["bodies.1.rectangle.upper=[0.05, 0.3]"]),
            "bodies[1].rectangle.upper[0]: 0.05 is not allowed; must be > bodies[1].rectangle.lower[0] = 0.1"
        );
        assert_eq!(
            err(VALID, &["bodies.0.disc.radius=0"]),
            "bodies[0].disc.radius: 0 is not allowed; must be > 0"
        );
        assert_eq!(
            err(VALID, &["bodies=[]"]),
            "bodies: an empty list is not allowed; give at least one body (disc or rectangle)"
        );
        assert_eq!(
            err(VALID, &["phase_field.width=0.02"]),
            "phase_field: both `width` and `width_cells` are given; give exactly one (width in m, \
             or width_cells in cells of the finest mesh)"
        );
        assert_eq!(
            err(VALID, &["phase_field.width_cells=-1"]),
            "phase_field.width_cells: -1 is not allowed; must be > 0"
        );
        // an interface narrower than half a finest cell is a step between nodes
        let e = err(VALID, &["phase_field.width_cells=0.4"]);
        assert!(e.starts_with("phase_field.width_cells: 0.4 is not allowed; the initial interface"), "{e}");
        assert!(e.contains("width_cells >= 0.5"), "{e}");
        let e = err(VALID, &["phase_field.width_cells=null", "phase_field.width=1e-9"]);
        assert!(e.starts_with("phase_field.width: 1e-9 is not allowed"), "{e}");
        assert_eq!(err(VALID, &["output.interval=0"]), "output.interval: 0 is not allowed; must be > 0");
        assert_eq!(
            err(VALID, &["output.dir=''"]),
            "output.dir: an empty path is not allowed; must name a directory"
        );
        assert_eq!(err(VALID, &["name=' '"]), "name: \" \" is not allowed; must be a non-empty name");
        assert_eq!(err(VALID, &["time.rtol=0"]), "time.rtol: 0 is not allowed; must be > 0");
        assert_eq!(err(VALID, &["time.max_steps=0"]), "time.max_steps: 0 is not allowed; must be >= 1");
        let e = err(VALID, &["petsc.ksp type=gmres"]);
        assert!(e.starts_with("petsc.-ksp type: option name \"-ksp type\" is not allowed"), "{e}");
        let e = err(VALID, &["petsc.--x=1"]);
        assert!(e.starts_with("petsc.--x: option name"), "{e}");
    }

    #[test]
    fn mechanics_range_errors_name_key_value_and_rule() {
        let cases: &[(&[&str], &str)] = &[
            (&["material.shear=0"], "material.shear: 0 is not allowed; must be > 0"),
            (&["material.shear=-1e4"], "material.shear: -10000 is not allowed; must be > 0"),
            (&["material.bulk=0"], "material.bulk: 0 is not allowed; must be > 0"),
            (&["material.bulk=-5"], "material.bulk: -5 is not allowed; must be > 0"),
            (&["material.density=0"], "material.density: 0 is not allowed; must be > 0"),
            (&["material.density=-1"], "material.density: -1 is not allowed; must be > 0"),
            (
                &["background={density: 0, viscosity: 0}"],
                "background: density 0 and viscosity 0 leave the velocity undetermined outside \
                 the solid (formulation §4.1); give a positive density or viscosity",
            ),
            (&["background.density=-1"], "background.density: -1 is not allowed; must be >= 0"),
            (&["background.viscosity=-0.5"], "background.viscosity: -0.5 is not allowed; must be >= 0"),
            (
                &["phase_field.relaxation.epsilon=0"],
                "phase_field.relaxation.epsilon: 0 is not allowed; must be > 0 (a length in m) \
                 or `auto`",
            ),
            (
                &["phase_field.relaxation.epsilon=-1e-4"],
                "phase_field.relaxation.epsilon: -0.0001 is not allowed; must be > 0 (a length in \
                 m) or `auto`",
            ),
            (
                &["phase_field.relaxation.epsilon=foo"],
                "phase_field.relaxation.epsilon: `foo` is not allowed; give a length in m (> 0) \
                 or `auto`",
            ),
            (
                &["phase_field.relaxation.epsilon=true"],
                "phase_field.relaxation.epsilon: invalid type: boolean `true`, expected a length \
                 in m (> 0) or `auto`",
            ),
            (
                &["phase_field.relaxation.mobility=0"],
                "phase_field.relaxation.mobility: 0 is not allowed; must be > 0",
            ),
            (
                &["phase_field.heaviside.center=0"],
                "phase_field.heaviside.center: 0 is not allowed; must be in (0, 1) (both ends \
                 excluded)",
            ),
            (
                &["phase_field.heaviside.center=1"],
                "phase_field.heaviside.center: 1 is not allowed; must be in (0, 1) (both ends \
                 excluded)",
            ),
            (
                &["phase_field.heaviside.center=1.5"],
                "phase_field.heaviside.center: 1.5 is not allowed; must be in (0, 1) (both ends \
                 excluded)",
            ),
            (
                &["phase_field.heaviside.width=0"],
                "phase_field.heaviside.width: 0 is not allowed; must be > 0",
            ),
            (
                &["phase_field.solid_threshold=0.5"],
                "phase_field.solid_threshold: 0.5 is not allowed; must be in (0, 0.5) (both ends \
                 excluded)",
            ),
            (
                &["phase_field.solid_threshold=0"],
                "phase_field.solid_threshold: 0 is not allowed; must be in (0, 0.5) (both ends \
                 excluded)",
            ),
            (
                &["drives.0.region={lower: [2, 2], upper: [3, 3]}"],
                "drives[0].region: the rectangle from [2, 2] to [3, 3] (reference coordinates) \
                 does not overlap any body; the drive would act on nothing",
            ),
            // Touching a body's edge is no overlap.
            (
                &["drives.0.region={lower: [1.0, 0.4], upper: [1.1, 0.6]}"],
                "drives[0].region: the rectangle from [1, 0.4] to [1.1, 0.6] (reference \
                 coordinates) does not overlap any body; the drive would act on nothing",
            ),
            (
                &["drives.1.region.upper=[0.1, 0.6]"],
                "drives[1].region.upper[0]: 0.1 is not allowed; must be > \
                 drives[1].region.lower[0] = 0.2",
            ),
            (&["drives.0.release=0"], "drives[0].release: 0 is not allowed; must be > 0"),
            (&["drives.1.relaxation_time=-1"], "drives[1].relaxation_time: -1 is not allowed; must be > 0"),
            (&["drives.0.smoothing=0"], "drives[0].smoothing: 0 is not allowed; must be > 0"),
            (
                &["drives.0.velocity=[1, .nan]"],
                "drives[0].velocity[1]: NaN is not allowed; numbers must be finite",
            ),
            (
                &["points.0.at=[0.1, 0.5]"],
                "points[0].at: [0.1, 0.5] is not allowed; must lie inside a body (its signed \
                 distance to the solid is 0.1 m, must be < 0)",
            ),
            (
                &["points.1.at=[0.5, 0.6]"],
                "points[1].at: [0.5, 0.6] is not allowed; must lie inside a body (its signed \
                 distance to the solid is 0 m, must be < 0)",
            ),
            (
                &["bodies.0.rectangle.upper=[1.5, 0.6]", "points.0.at=[1.3, 0.5]"],
                "points[0].at: [1.3, 0.5] is not allowed; must lie inside the domain [0, 0] .. \
                 [1.2, 1] (the point is inside a body, but in its part outside the domain)",
            ),
            (
                &["points.1.name=tip"],
                "points[1].name: \"tip\" is not allowed; points[0] has the same name (points[0] \
                 and points[1]); names must be unique",
            ),
            (
                &["points.1.name=tip top"],
                "points[1].name: \"tip top\" is not allowed; must be a non-empty name of \
                 letters, digits and _ ([A-Za-z0-9_]+)",
            ),
            (
                &["points.0.name=''"],
                "points[0].name: \"\" is not allowed; must be a non-empty name of letters, \
                 digits and _ ([A-Za-z0-9_]+)",
            ),
            (&["points.0.name=1"], "points[0].name: invalid type: integer `1`, expected a string"),
            (
                &["solver.background_map_diffusion=-1"],
                "solver.background_map_diffusion: -1 is not allowed; must be >= 0",
            ),
            (&["gravity=[0, .inf]"], "gravity[1]: inf is not allowed; numbers must be finite"),
            (&["gravity=[0]"], "gravity: invalid length 1, expected a list of 2 entries"),
            (&["time.field_atol={v: 0}"], "time.field_atol.v: 0 is not allowed; must be > 0"),
            (&["time.field_atol={xi: -1e-6}"], "time.field_atol.xi: -1e-6 is not allowed; must be > 0"),
            (
                &["time.field_atol={rho: 1e-3}"],
                "time.field_atol.rho: `rho` is not a field of this problem; allowed: phi, v, xi",
            ),
            (
                &["solver.method=lagrangian", "time.field_atol={xi: 1e-3}"],
                "time.field_atol.xi: `xi` is not a field of this problem; allowed: u, v",
            ),
        ];
        for (sets, want) in cases {
            assert_eq!(err(MECH, sets), *want, "{sets:?}");
        }
        // a density field is a field the tolerances may name
        let c = parse(MECH, "test", &s(&["solver.density=field", "time.field_atol={rho: 1e-3, v: 1e-2}"]))
            .unwrap();
        assert_eq!(c.time.field_atol.get("rho"), Some(&1e-3));
        assert_eq!(c.field_names(), ["phi", "v", "xi", "rho"]);
        // Duplicates name both indices, also further apart.
        let e = err(
            &MECH.replace(
                "    at: [0.6, 0.8]
",
                "    at: [0.6, 0.8]
  - name: disc_centre
    at: [0.6, 0.75]
",
            ),
            &[],
        );
        assert_eq!(
            e,
            "points[2].name: \"disc_centre\" is not allowed; points[1] has the same name \
             (points[1] and points[2]); names must be unique"
        );
        // A drive region needs only to overlap some body, possibly partly.
        let c = parse(MECH, "m", &s(&["drives.0.region={lower: [0.95, 0.0], upper: [2, 0.45]}"])).unwrap();
        assert_eq!(c.drives[0].region.upper, [2.0, 0.45]);
        // Either ρ_b or μ_b may be 0 alone.
        assert!(parse(MECH, "m", &s(&["background={density: 0}"])).is_ok());
        assert!(parse(MECH, "m", &s(&["background={viscosity: 0}"])).is_ok());
        // Built in code, too.
        let mut c = parse(MECH, "m", &[]).unwrap();
        c.background =
            Background { density: 0.0, viscosity: 0.0, bulk_viscosity: 0.0, interface_viscosity: 0.0 };
        assert!(c.validate().unwrap_err().to_string().starts_with("background: density 0 and viscosity 0"));
        c.background.viscosity = 1e-3;
        c.material.as_mut().unwrap().bulk = f64::NAN;
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "material.bulk: NaN is not allowed; must be a finite number"
        );
        c.material.as_mut().unwrap().bulk = 1e6;
        c.gravity = Some([f64::INFINITY, 0.0]);
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "gravity[0]: inf is not allowed; must be a finite number"
        );
    }
}
