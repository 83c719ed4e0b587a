//! The YAML writer behind [`Case::to_yaml`] (`rmt-petsc check`): block style, lists of
//! numbers inline.

use super::*;
use serde_yaml::Value;

impl Case {
    /// The fully resolved case as YAML, in the layout of the documented schema (enums in map
    /// form, e.g. `- disc: {center: [0.3, 0.5], radius: 0.15}` style, lists of numbers inline).
    pub fn to_yaml(&self) -> String {
        match serde_yaml::to_value(self) {
            Ok(v) => {
                let mut out = String::new();
                emit_block(&untag(v), 0, &mut out);
                out
            }
            Err(e) => format!("# cannot write the case as YAML: {e}\n"),
        }
    }
}

/// A scalar, or a list of scalars, written on one line.
fn is_inline(v: &Value) -> bool {
    match v {
        Value::Sequence(s) => s.iter().all(|x| is_inline(x) && !x.is_sequence()),
        Value::Mapping(m) => m.is_empty(),
        Value::Tagged(_) => false,
        _ => true,
    }
}

fn emit_inline(v: &Value, in_flow: bool) -> String {
    match v {
        Value::Sequence(s) => {
            let items: Vec<String> = s.iter().map(|x| emit_inline(x, true)).collect();
            format!("[{}]", items.join(", "))
        }
        Value::Mapping(_) => "{}".to_string(),
        Value::String(text) => {
            let plain = serde_yaml::to_string(v).unwrap_or_default();
            let plain = plain.trim_end_matches('\n');
            if in_flow || plain.contains('\n') || plain.starts_with('|') || plain.starts_with('>') {
                serde_json::to_string(text).unwrap_or_else(|_| "''".to_string())
            } else {
                plain.to_string()
            }
        }
        other => serde_yaml::to_string(other)
            .map(|t| t.trim_end_matches('\n').to_string())
            .unwrap_or_else(|_| "null".to_string()),
    }
}

/// Writes `v` in block style at `indent` spaces (mappings and lists of mappings as blocks).
fn emit_block(v: &Value, indent: usize, out: &mut String) {
    let pad = " ".repeat(indent);
    match v {
        Value::Mapping(m) if !m.is_empty() => {
            for (k, item) in m {
                let key = emit_inline(k, false);
                if is_inline(item) {
                    out.push_str(&format!("{pad}{key}: {}\n", emit_inline(item, false)));
                } else {
                    out.push_str(&format!("{pad}{key}:\n"));
                    emit_block(item, indent + 2, out);
                }
            }
        }
        Value::Sequence(s) if !s.is_empty() => {
            for item in s {
                if is_inline(item) {
                    out.push_str(&format!("{pad}- {}\n", emit_inline(item, false)));
                } else {
                    let mut inner = String::new();
                    emit_block(item, indent + 2, &mut inner);
                    let inner = inner.get(indent + 2..).unwrap_or(&inner);
                    out.push_str(&format!("{pad}- {inner}"));
                }
            }
        }
        Value::Tagged(_) => {
            let text = serde_yaml::to_string(v).unwrap_or_default();
            for line in text.lines() {
                out.push_str(&format!("{pad}{line}\n"));
            }
        }
        other => out.push_str(&format!("{pad}{}\n", emit_inline(other, false))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::test_cases::*;
    use std::path::PathBuf;

    #[test]
    fn round_trip_to_yaml_and_json() {
        for text in [VALID, MINIMAL] {
            let c = parse(text, "rt", &[]).unwrap();
            let y = c.to_yaml();
            assert!(y.contains("- disc:"), "{y}");
            assert!(y.contains("  lower: [0"), "{y}");
            assert!(!y.contains('!'), "{y}");
            let back = parse(&y, "other-name", &[]).unwrap_or_else(|e| panic!("{e}\n{y}"));
            assert_eq!(back, c, "{y}");
            let j = c.to_json();
            assert_eq!(j["name"], serde_json::json!(c.name));
            assert_eq!(j["time"]["t_end"], serde_json::json!(c.time.t_end));
        }
        let c = parse(VALID, "rt", &[]).unwrap();
        let j = c.to_json();
        assert_eq!(j["bodies"][0]["disc"]["radius"], serde_json::json!(0.15));
        assert_eq!(j["velocity"]["uniform"], serde_json::json!([0.2, 0.0]));
        assert_eq!(j["petsc"]["-pc_type"], serde_json::json!("lu"));
        assert_eq!(j["petsc"]["-snes_monitor"], serde_json::Value::Null);
    }

    #[test]
    fn round_trip_awkward_strings() {
        let names = [
            "a: b # c",
            "x\ny",
            "- dash",
            "null",
            "true",
            "1.5",
            "'q'",
            "\"dq\"",
            "é ü 漢",
            "[x]",
            "{y}",
            "!tag",
            "&anchor",
            "*alias",
            "  padded  ",
            "tab\there",
            "%percent",
            "a long name with many words that a YAML emitter might want to fold over several \
             lines because it is longer than eighty characters",
        ];
        for name in names {
            let mut c = parse(VALID, "t", &[]).unwrap();
            c.name = name.to_string();
            c.output.dir = PathBuf::from(format!("out/{name}"));
            if !name.chars().any(char::is_control) {
                c.petsc.set("options_left", name);
            }
            c.petsc.set("x:y", "");
            c.validate().unwrap();
            let y = c.to_yaml();
            let back = parse(&y, "t", &[]).unwrap_or_else(|e| panic!("{e}\n{y}"));
            assert_eq!(back, c, "{y}");
        }
    }

    #[test]
    fn mechanics_round_trip() {
        for (text, sets) in [
            (MECH, vec![]),
            (MECH_MINIMAL, vec![]),
            (MECH, s(&["phase_field.relaxation.epsilon=1e-4", "phase_field.heaviside.kind=raw"])),
            (MECH, s(&["phase_field.width=0.02", "phase_field.width_cells=null"])),
            (VALID, s(&["phase_field.relaxation={mobility: 3}"])),
        ] {
            let c = parse(text, "rt", &sets).unwrap();
            let y = c.to_yaml();
            let back = parse(&y, "other-name", &[]).unwrap_or_else(|e| panic!("{e}\n{y}"));
            assert_eq!(back, c, "{y}");
            // The resolved case shows every default.
            assert!(y.contains("solid_threshold: 0.001"), "{y}");
            assert!(y.contains("  heaviside:\n    center: 0.5\n    width: 0.1\n    kind: "), "{y}");
            if c.is_mechanics() {
                for key in ["background:", "gravity:", "drives:", "points:", "solver:", "  density: 1"] {
                    assert!(y.contains(key), "{key}\n{y}");
                }
                assert!(!y.contains("velocity:\n"), "{y}");
            } else {
                for key in ["material", "background", "gravity", "drives", "points", "solver"] {
                    assert!(!y.contains(key), "{key}\n{y}");
                }
            }
            let j = c.to_json();
            assert_eq!(j["phase_field"]["solid_threshold"], serde_json::json!(1e-3));
        }
        let c = parse(MECH_MINIMAL, "rt", &[]).unwrap();
        let y = c.to_yaml();
        assert!(y.contains("\ngravity: null\n"), "{y}");
        assert!(y.contains("\ndrives: []\n"), "{y}");
        assert!(y.contains("  relaxation: null\n"), "{y}");
        assert!(y.contains("solver:\n  volumetric: reduced\n  convection: true\n  density: pointwise\n  background_map: transport\n  background_map_diffusion: 1.0\n"), "{y}");
        let c = parse(MECH, "rt", &[]).unwrap();
        let y = c.to_yaml();
        assert!(y.contains("drives:\n  - region:\n      lower: [0.8, 0.4]\n"), "{y}");
        assert!(y.contains("    epsilon: auto\n"), "{y}");
        let j = c.to_json();
        assert_eq!(j["phase_field"]["relaxation"]["epsilon"], serde_json::json!("auto"));
        assert_eq!(j["material"]["bulk"], serde_json::json!(1e6));
        assert_eq!(j["background"]["density"], serde_json::json!(1.0));
        assert_eq!(j["gravity"], serde_json::json!([0.0, -9.81]));
        assert_eq!(j["drives"][0]["release"], serde_json::json!(0.5));
        assert_eq!(j["drives"][1]["release"], serde_json::Value::Null);
        assert_eq!(j["points"][0]["name"], serde_json::json!("tip"));
        assert_eq!(j["solver"]["volumetric"], serde_json::json!("full"));
        assert!(j.get("velocity").is_none());
        // Point names that look like other YAML scalars.
        for name in
            ["1_000", "0x1F", "0o17", "1e5", "true", "null", "NaN", "inf", "_", "0", "Yes", "off", "y"]
        {
            let mut c = parse(MECH, "rt", &[]).unwrap();
            c.points[0].name = name.to_string();
            c.validate().unwrap();
            let y = c.to_yaml();
            let back = parse(&y, "rt", &[]).unwrap_or_else(|e| panic!("{e}\n{y}"));
            assert_eq!(back, c, "{y}");
        }
    }
}
