//! `--set key.path=value` overrides on the value tree.

use super::*;
use serde_yaml::{Mapping, Value};

/// Applies one `key.path=value` override to a YAML tree. The path is dot-separated with numeric
/// list indices (`bodies.0.disc.radius`); the value is parsed as YAML; missing intermediate
/// mappings are created. Under `petsc`, a key matches an existing option with or without `-`.
pub fn apply_set(root: &mut Value, set: &str) -> Result<(), CaseError> {
    let Some((path, raw)) = set.split_once('=') else {
        return Err(CaseError::new(
            "--set",
            format!("`{set}` is not allowed; must be key.path=value (e.g. time.dt=0.005)"),
        ));
    };
    let path = path.trim();
    let segs: Vec<&str> = path.split('.').collect();
    if path.is_empty() || segs.iter().any(|s| s.is_empty()) {
        return Err(CaseError::new(
            "--set",
            format!(
                "`{set}` is not allowed; the key path `{path}` must be non-empty names or \
                 indices separated by single dots"
            ),
        ));
    }
    let value: Value = serde_yaml::from_str(raw)
        .map_err(|e| CaseError::new(path, format!("--set value `{raw}` is not valid YAML: {e}")))?;
    let value = untag(value);

    let mut node: &mut Value = root;
    for (i, seg) in segs.iter().enumerate() {
        let last = i + 1 == segs.len();
        let here = if i == 0 { "the case".to_string() } else { format!("`{}`", segs[..i].join(".")) };
        let is_index = seg.bytes().all(|b| b.is_ascii_digit());
        if node.is_null() && !is_index {
            *node = Value::Mapping(Mapping::new());
        }
        match node {
            Value::Mapping(m) => {
                if is_index {
                    return Err(CaseError::new(
                        path,
                        format!("--set: {here} is a mapping, not a list; it cannot be indexed with {seg}"),
                    ));
                }
                let mut key = Value::String(seg.to_string());
                if i == 1 && segs[0] == "petsc" {
                    let want = normalise_petsc_key(seg);
                    if let Some(k) =
                        m.keys().find(|k| k.as_str().map(normalise_petsc_key).as_deref() == Some(&want))
                    {
                        key = k.clone();
                    }
                }
                if last {
                    m.insert(key, value);
                    return Ok(());
                }
                node = m.entry(key).or_insert(Value::Null);
            }
            Value::Sequence(s) => {
                let len = s.len();
                if !is_index {
                    return Err(CaseError::new(
                        path,
                        format!("--set: {here} is a list; index it with a number (0..{len}), not `{seg}`"),
                    ));
                }
                let slot = seg.parse::<usize>().ok().and_then(|idx| s.get_mut(idx));
                let Some(slot) = slot else {
                    return Err(CaseError::new(
                        path,
                        format!("--set: index {seg} is out of range; {here} has {len} entries"),
                    ));
                };
                if last {
                    *slot = value;
                    return Ok(());
                }
                node = slot;
            }
            other => {
                let what = if is_index { "a list" } else { "a mapping" };
                let shown = match other {
                    Value::Bool(_) | Value::Number(_) | Value::String(_) => {
                        format!("{} ({})", kind_of(other), short(other))
                    }
                    _ => kind_of(other).to_string(),
                };
                return Err(CaseError::new(
                    path,
                    format!("--set: {here} is {shown}, not {what}; it cannot be indexed with `{seg}`"),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::test_cases::*;
    use std::path::PathBuf;

    #[test]
    fn set_overrides() {
        let c = parse(
            VALID,
            "t",
            &s(&[
                "time.dt=0.005",
                "mesh.cells=[64, 48]",
                "bodies.0.disc.radius=0.2",
                "bodies.1.rectangle.lower.1=0.05",
                "time.adaptive=false",
                "petsc.pc_type=ilu",
                "petsc.snes_type=newtonls",
                "petsc.-ts_monitor=",
                "velocity={rotation: {center: [0.5, 0.5], omega: 2}}",
                "name=renamed",
            ]),
        )
        .unwrap();
        assert_eq!(c.time.dt, 0.005);
        assert_eq!(c.mesh.cells, [64, 48]);
        assert_eq!(c.bodies[0], Body::Disc { center: [0.3, 0.5], radius: 0.2 });
        assert_eq!(c.bodies[1], Body::Rectangle { lower: [0.1, 0.05], upper: [0.4, 0.3] });
        assert!(!c.time.adaptive);
        // -pc_type replaced in place (file had `-pc_type`), new options appended.
        assert_eq!(c.petsc.0[1], ("-pc_type".to_string(), "ilu".to_string()));
        assert_eq!(c.petsc.get("snes_type"), Some("newtonls"));
        assert_eq!(c.petsc.get("-ts_monitor"), Some(""));
        assert_eq!(c.velocity, Some(Velocity::Rotation { center: [0.5, 0.5], omega: 2.0 }));
        assert_eq!(c.name, "renamed");
        assert_eq!(c.output.dir, PathBuf::from("out/renamed"));
        // Creating sections that are absent.
        let c = parse(MINIMAL, "m", &s(&["petsc.ksp_type=gmres", "output.interval=0.5"])).unwrap();
        assert_eq!(c.petsc.0, vec![("-ksp_type".to_string(), "gmres".to_string())]);
        assert_eq!(c.output.interval, 0.5);
        // Creating the whole case from nothing but overrides.
        let c = parse(
            "",
            "from-sets",
            &s(&[
                "domain={lower: [0, 0], upper: [1, 1]}",
                "mesh.cells=[8, 8]",
                "bodies=[{disc: {center: [0.5, 0.5], radius: 0.1}}]",
                "velocity.uniform=[1, 0]",
                "time.t_end=1",
                "time.dt=0.1",
            ]),
        )
        .unwrap();
        assert_eq!(c.mesh.cells, [8, 8]);
    }

    #[test]
    fn set_errors() {
        assert_eq!(
            err(VALID, &["time.dt"]),
            "--set: `time.dt` is not allowed; must be key.path=value (e.g. time.dt=0.005)"
        );
        assert!(err(VALID, &["=1"]).starts_with("--set: `=1` is not allowed"));
        assert!(err(VALID, &["time..dt=1"]).starts_with("--set: `time..dt=1` is not allowed"));
        assert_eq!(
            err(VALID, &["bodies.5.disc.radius=0.2"]),
            "bodies.5.disc.radius: --set: index 5 is out of range; `bodies` has 2 entries"
        );
        assert_eq!(
            err(VALID, &["mesh.0=1"]),
            "mesh.0: --set: `mesh` is a mapping, not a list; it cannot be indexed with 0"
        );
        assert_eq!(
            err(VALID, &["time.dt.x=1"]),
            "time.dt.x: --set: `time.dt` is a number (0.01), not a mapping; it cannot be indexed with `x`"
        );
        assert_eq!(
            err(VALID, &["bodies.first=1"]),
            "bodies.first: --set: `bodies` is a list; index it with a number (0..2), not `first`"
        );
        assert!(
            err(VALID, &["mesh.cells=[1,"]).starts_with("mesh.cells: --set value `[1,` is not valid YAML")
        );
        assert_eq!(err(VALID, &["time.dt=abc"]), "time.dt: invalid type: string \"abc\", expected f64");
        assert_eq!(
            err(VALID, &["bodies.99999999999999999999999=1"]),
            "bodies.99999999999999999999999: --set: index 99999999999999999999999 is out of range; `bodies` has 2 entries"
        );
    }

    #[test]
    fn set_gravity_and_other_mechanics_keys() {
        let c = parse(MECH_MINIMAL, "g", &s(&["gravity=[0,-9.81]"])).unwrap();
        assert_eq!(c.gravity, Some([0.0, -9.81]));
        let c = parse(MECH, "g", &s(&["gravity=null"])).unwrap();
        assert_eq!(c.gravity, None);
        let c = parse(MECH, "g", &s(&["gravity.1=-1.62"])).unwrap();
        assert_eq!(c.gravity, Some([0.0, -1.62]));
        let c = parse(
            MECH,
            "g",
            &s(&[
                "material.shear=2e4",
                "phase_field.heaviside.kind=raw",
                "phase_field.relaxation.epsilon=1e-4",
                "drives.0.release=null",
                "points.0.at=[0.9, 0.45]",
                "solver.density=field",
                "solver.background_map=transport",
            ]),
        )
        .unwrap();
        assert_eq!(c.material.as_ref().unwrap().shear, 2e4);
        assert_eq!(c.phase_field.heaviside.kind, HeavisideKind::Raw);
        assert_eq!(c.epsilon(), Some(1e-4));
        assert_eq!(c.drives[0].release, None);
        assert_eq!(c.points[0].at, [0.9, 0.45]);
        assert_eq!(c.solver.density, DensityMode::Field);
        assert_eq!(c.solver.background_map, BackgroundMap::Transport);
        // Turning a transport case into a mechanics case from the command line.
        let c = parse(
            MINIMAL,
            "m",
            &s(&["velocity=null", "material={shear: 1, bulk: 100, density: 1}", "gravity=[0, -1]"]),
        )
        .unwrap();
        assert!(c.is_mechanics());
        assert_eq!(c.background_density(), Some(1e-3));
    }
}
