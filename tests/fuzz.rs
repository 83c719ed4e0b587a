//! Bad input never panics or hangs (issue 5): a few hundred mutated copies of the shipped and
//! test cases go through `rmt-petsc check`; each is either accepted or refused with exit code 2
//! and one `error:` line. Some of the accepted ones are then run for a few steps: they end with
//! exit 0, 1 (an incomplete run, so summary.json says so) or 2, never with a panic or a NaN.
mod common;
use common::*;
use rmt_petsc::fuzz::{mutate, Rng};

fn cases() -> Vec<(String, String)> {
    let mut v = Vec::new();
    for dir in ["cases", "tests/cases"] {
        let mut names: Vec<_> =
            std::fs::read_dir(repo().join(dir)).unwrap().map(|e| e.unwrap().path()).collect();
        names.sort();
        for p in names.into_iter().filter(|p| p.extension().is_some_and(|e| e == "yaml")) {
            v.push((
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read_to_string(&p).unwrap(),
            ));
        }
    }
    v
}

/// The rounds are split over two tests (two streams of mutations), which cargo runs side by side.
#[test]
fn mutated_cases_are_refused_cleanly_or_run() {
    mutate_and_check("fuzz", Rng(0x2545_F491_4F6C_DD1D), 0..150);
}

#[test]
fn more_mutated_cases_are_refused_cleanly_or_run() {
    mutate_and_check("fuzz-2", Rng(0x9E37_79B9_7F4A_7C15), 150..300);
}

/// Mutates the cases `rounds.len()` times, checks every mutation and runs up to 10 of the
/// accepted ones, in the scratch directory `label`.
fn mutate_and_check(label: &str, mut rng: Rng, rounds: std::ops::Range<usize>) {
    let base = cases();
    let dir = scratch(label);
    let (mut accepted, mut refused, mut ran) = (0, 0, 0);
    for round in rounds {
        let (name, text) = &base[round % base.len()];
        let mut t = text.clone();
        for _ in 0..1 + round % 3 {
            t = mutate(&t, &mut rng);
        }
        let path = dir.join(format!("m{round:03}.yaml"));
        std::fs::write(&path, &t).unwrap();
        let p = run_direct(&["check", path.to_str().unwrap()], &dir);
        let what = format!("mutation {round} of {name}:\n{t}\n{}", p.dump());
        assert!(!p.stderr.contains("panicked") && !p.stderr.contains("RUST_BACKTRACE"), "{what}");
        match p.code {
            Some(0) => accepted += 1,
            Some(2) => {
                refused += 1;
                let lines: Vec<&str> = p.stderr.lines().collect();
                assert!(lines.len() == 1 && lines[0].starts_with("error: ") && lines[0].len() > 20, "{what}");
            }
            other => panic!("exit {other:?} from check, {what}"),
        }
        // Run accepted cases for a few steps on a small mesh (the mutations are elsewhere).
        if p.code == Some(0) && ran < 10 {
            let out = dir.join(format!("run{round:03}"));
            let r = run_direct(
                &[
                    path.to_str().unwrap(),
                    "--out",
                    out.to_str().unwrap(),
                    "-q",
                    "--set",
                    "time.max_steps=3",
                    "--set",
                    "output.fields=false",
                    "--set",
                    "mesh.refine=0",
                    "--set",
                    "mesh.cells=[12, 12]",
                ],
                &dir,
            );
            let what = format!("run of mutation {round} of {name}:\n{t}\n{}", r.dump());
            assert!(!r.stderr.contains("panicked"), "{what}");
            match r.code {
                Some(0) | Some(1) => {
                    ran += 1;
                    let s = read_json(&out.join("summary.json"));
                    assert_eq!(s["complete"].as_bool(), Some(r.code == Some(0)), "{what}");
                    let d = Diagnostics::read(&out.join("diagnostics.csv"));
                    for c in &d.header {
                        assert!(d.finite_or_not_found(c), "column {c} not finite: {what}");
                    }
                }
                Some(2) => assert!(r.error_lines().len() == 1, "{what}"),
                other => panic!("exit {other:?}, {what}"),
            }
        }
    }
    eprintln!("{label}: {accepted} accepted, {refused} refused, {ran} run");
    assert!(accepted > 5 && refused > 50, "accepted {accepted}, refused {refused}");
    assert!(ran >= 5, "only {ran} accepted cases were run");
}
