//! Unit tests of the study-file reader.
use super::*;

fn read_str(text: &str) -> Result<StudyFile, String> {
    parse(serde_yaml::from_str(text).unwrap())
}

fn err(text: &str) -> String {
    read_str(text).unwrap_err()
}

#[test]
fn the_readme_study_file() {
    let f = read_str(
        "case: cases/translate_disc.yaml\n\
         set: {mesh.cells: [16, 16], time.t_end: 0.2, output.fields: false}\n\
         ladders:\n\
         \x20 - {key: mesh.refine, values: [0, 1, 2]}\n\
         \x20 - {name: tol, key: [time.rtol, time.atol], values: [1.0e-3, 1.0e-4, 1.0e-5]}\n\
         \x20 - \"width_cells=1,1.5,2\"\n\
         \x20 - {key: cells, values: [x1, \"[32, 32]\"]}\n\
         quantities:\n\
         \x20 - phase_volume=0.0706858347\n\
         \x20 - {column: xi_error_max, stat: max}\n\
         \x20 - {column: phase_volume, at: 0.1, exact: 0.0706858347, scale: change}\n\
         \x20 - {column: mid_y, scale: 0.5}\n\
         reference: finest\n\
         out: out/study-disc\n\
         ranks: 2\n\
         mpirun: mpirun --oversubscribe\n\
         timeout_s: 600\n\
         petsc: [-ksp_type, preonly, -pc_type, lu]\n",
    )
    .unwrap();
    assert_eq!(f.case.as_deref(), Some("cases/translate_disc.yaml"));
    assert_eq!(f.set.unwrap(), ["mesh.cells=[16,16]", "time.t_end=0.2", "output.fields=false"]);
    let l: Vec<Ladder> = f.ladders.unwrap().into_iter().map(|i| i.0).collect();
    assert_eq!(
        (l[0].name.as_str(), &l[0].keys[..], &l[0].values[..]),
        ("refine", &["mesh.refine".to_string()][..], &["0".to_string(), "1".into(), "2".into()][..])
    );
    assert_eq!(
        (l[1].name.as_str(), &l[1].keys[..]),
        ("tol", &["time.rtol".to_string(), "time.atol".into()][..])
    );
    assert_eq!(l[1].values, ["0.001", "0.0001", "0.00001"]);
    assert_eq!(l[2], Ladder::parse("width_cells=1,1.5,2").unwrap());
    assert_eq!((l[3].name.as_str(), &l[3].values[..]), ("cells", &["x1".to_string(), "[32, 32]".into()][..]));
    let q: Vec<Quantity> = f.quantities.unwrap().into_iter().map(|i| i.0).collect();
    assert_eq!(q[0], Quantity::parse("phase_volume=0.0706858347").unwrap());
    assert_eq!(q[1], Quantity::parse("xi_error_max:max").unwrap());
    assert_eq!(q[2], Quantity::parse("phase_volume@0.1=0.0706858347/change").unwrap());
    assert_eq!(q[3], Quantity::parse("mid_y/0.5").unwrap());
    assert_eq!((f.ranks, f.timeout_s), (Some(2), Some(600.0)));
    assert_eq!(f.petsc.unwrap(), ["-ksp_type", "preonly", "-pc_type", "lu"]);
    // the other forms: `set` as a list or one string, `petsc` as one string, `key` with `+`
    let f = read_str(
        "set: [\"mesh.cells=[8,8]\", time.dt=0.1]\npetsc: -ksp_type preonly\n\
         ladders: [{key: time.rtol+time.atol, values: [1e-3, 1e-4]}]\n",
    )
    .unwrap();
    assert_eq!(f.set.unwrap(), ["mesh.cells=[8,8]", "time.dt=0.1"]);
    assert_eq!(f.petsc.unwrap(), ["-ksp_type", "preonly"]);
    assert_eq!(f.ladders.unwrap()[0].0, Ladder::parse("time.rtol+time.atol=0.001,0.0001").unwrap());
    assert_eq!(read_str("set: time.dt=0.1\n").unwrap().set.unwrap(), ["time.dt=0.1"]);
}

#[test]
fn unknown_keys_are_refused_with_a_suggestion() {
    let e = err("case: c.yaml\nladderz: [\"refine=0,1\"]\n");
    assert!(e.starts_with("ladderz: unknown key `ladderz`; did you mean `ladders`? allowed: case, set, ladders, quantities, reference, out, ranks, mpirun, timeout_s, petsc"), "{e}");
    assert_eq!(e.split("allowed: ").nth(1).unwrap(), STUDY_KEYS.join(", "), "STUDY_KEYS is StudyFile's keys");
    let e = err("foo: 1\n");
    assert_eq!(e, format!("foo: unknown key `foo`; allowed: {}", STUDY_KEYS.join(", ")));
    let e = err("ladders: [{key: mesh.refine, valuez: [0, 1]}]\n");
    assert_eq!(
        e,
        "ladders[0].valuez: unknown key `valuez`; did you mean `values`? allowed: name, key, values"
    );
    let e = err("ladders: [\"refine=0,1\"]\nquantities: [phase_volume, {colum: phase_volume}]\n");
    assert_eq!(e, "quantities[1].colum: unknown key `colum`; did you mean `column`? allowed: column, stat, at, exact, scale");
}

#[test]
fn wrong_values_name_the_key_and_the_value() {
    let e = err("ranks: two\n");
    assert_eq!(e, "ranks: `two` is not allowed; must be a whole number >= 1");
    assert_eq!(err("ranks: 0\n"), "ranks: `0` is not allowed; must be a whole number >= 1");
    assert_eq!(err("timeout_s: -1\n"), "timeout_s: `-1` is not allowed; must be a number of seconds > 0");
    assert_eq!(err("case: 5\n"), "case: expected a string, found integer `5`");
    assert_eq!(err("case: ~\n"), "case: expected a string, found null");
    assert_eq!(err("1: x\n"), "expected a key (a string), found integer `1`");
    let e = err("ladders: refine=0,1\n");
    assert!(e.starts_with("ladders: ") && e.contains("refine=0,1") && e.contains("a list of ladders"), "{e}");
    assert!(err("ladders:\n").starts_with("ladders: "), "null is not an empty list");
    let e = err("ladders: [{key: mesh.refine, values: 0}]\n");
    assert!(
        e.starts_with("ladders[0].values: ") && e.contains("`0`") && e.contains("a list of values"),
        "{e}"
    );
    let e = err("ladders: [{key: [a, 5], values: [0, 1]}]\n");
    assert!(e.starts_with("ladders[0].key[1]: ") && e.contains("`5`"), "{e}");
    let e = err("ladders: [\"refine=0\"]\n");
    assert_eq!(e, "ladders[0]: ladder `refine=0`: 1 value(s) given; a ladder needs at least 2");
    let e = err("ladders: [{values: [0, 1]}]\n");
    assert!(e.starts_with("ladders[0]: `key` is missing"), "{e}");
    let e = err("quantities: [{column: phase_volume, stat: last}]\n");
    assert_eq!(e, "quantities[0].stat: `last` is not allowed; allowed: final, initial, max, min, max_abs, first_max (or `at: T`)");
    let e = err("quantities: [{column: phase_volume, stat: maxx}]\n");
    assert!(e.contains("`maxx` is not allowed; did you mean `max`?"), "{e}");
    let e = err("quantities: [{column: phase_volume, at: soon}]\n");
    assert_eq!(e, "quantities[0].at: `soon` is not allowed; must be a finite number");
    let e = err("quantities: [{column: q, scale: -1}]\n");
    assert_eq!(e, "quantities[0].scale: scale `-1` is not allowed; give a finite number > 0 or `change`");
    let e = err("quantities: [{column: \"a b\"}]\n");
    assert!(e.starts_with("quantities[0].column: quantity `a b`: `a b` is not a column name"), "{e}");
    let e = err("quantities: [{column: q, stat: max, at: 0.1}]\n");
    assert_eq!(e, "quantities[0]: give `stat` or `at`, not both");
    let e = err("quantities: [~]\n");
    assert!(e.starts_with("quantities[0]: ") && e.contains("a quantity"), "{e}");
    let e = err("petsc: [-ksp_rtol, 1e-8]\n");
    assert!(e.starts_with("petsc[1]: ") && e.contains("floating point"), "{e}");
    let e = err("set: 5\n");
    assert!(e.starts_with("set: ") && e.contains("`5`"), "{e}");
    let e = err("- a\n- b\n");
    assert!(e.starts_with("expected a mapping with keys case, set,") && e.contains("[\"a\",\"b\"]"), "{e}");
}
