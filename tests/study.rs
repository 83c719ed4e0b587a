//! `rmt-petsc study` on the real binary: a 3-level refinement ladder of the translated disc
//! converges at second order to the exact disc area; a study file with a results directory as
//! reference and a failing run records the failure and exits 1; bad input exits 2 with one
//! clear `error:` line and creates nothing. Each study's runs are child processes of the
//! binary (1 rank, no mpirun).
mod common;

use common::*;
use std::path::Path;

/// The study's CSV as (header, rows of fields).
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    // no field of these studies contains a comma or a quote
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(String::from).collect()).collect();
    for r in &rows {
        assert_eq!(r.len(), header.len(), "{}: {r:?}", path.display());
    }
    (header, rows)
}

fn field<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    let i =
        header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column `{name}` in {header:?}"));
    &row[i]
}

fn num(header: &[String], row: &[String], name: &str) -> f64 {
    let s = field(header, row, name);
    s.parse().unwrap_or_else(|_| panic!("`{name}` = `{s}` is not a number"))
}

fn translate_disc() -> String {
    repo().join("cases").join("translate_disc.yaml").to_str().unwrap().to_string()
}

/// The small translated disc every study here uses: 16² cells, t_end 0.2, no field output.
const SMALL: [&str; 6] =
    ["--set", "mesh.cells=[16,16]", "--set", "time.t_end=0.2", "--set", "output.fields=false"];

/// Refinement ladder mesh.refine = 0, 1, 2 (h = 1/16, 1/32, 1/64). `phase_volume` at t_end
/// against the exact disc area π r² (r = 0.15): the error is that of the diffuse initial profile
/// on the grid, O(w²) with w = 1.5 h, plus the O(h²) transport error, so order 2 (measured 1.85
/// and 1.98); the band [1.6, 2.4] is asserted. Also a quantity against the finest run (its own
/// error is 0).
#[test]
fn refinement_ladder_converges_at_second_order() {
    let dir = scratch("study-refine");
    let out = dir.join("study");
    let area = std::f64::consts::PI * 0.15 * 0.15;
    let case = translate_disc();
    // relative to the area itself: the recommendation section must follow from the errors
    let (q_exact, out_s) = (format!("phase_volume:final={area}/{area}"), out.to_str().unwrap().to_string());
    let mut args = vec![
        "study",
        "--case",
        &case,
        "--ladder",
        "refine=0,1,2",
        "--quantity",
        &q_exact,
        "--quantity",
        "phase_volume:max",
        "--out",
        &out_s,
    ];
    args.extend_from_slice(&SMALL);
    let p = run_direct(&args, &dir);
    eprintln!("{}", p.stdout);
    assert_eq!(p.code, Some(0), "{}", p.dump());
    assert!(!p.stderr.contains("warning:"), "no warnings (a column list out of date?): {}", p.dump());
    for f in ["study.csv", "study.md", "study.png"] {
        assert!(out.join(f).is_file(), "no {f}: {}", p.dump());
    }
    let png = std::fs::read(out.join("study.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "study.png is not a PNG");

    let (h, rows) = read_csv(&out.join("study.csv"));
    assert_eq!(rows.len(), 3);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(field(&h, r, "ladder"), "refine");
        assert_eq!(field(&h, r, "status"), "ok", "{r:?}");
        assert_eq!(num(&h, r, "k") as usize, k);
        assert!(Path::new(field(&h, r, "run_dir")).join("summary.json").is_file());
        assert!(num(&h, r, "wall_s") > 0.0 && num(&h, r, "steps") > 0.0 && num(&h, r, "newton_its") > 0.0);
        assert!(close(num(&h, r, "h"), 1.0 / (16.0 * 2f64.powi(k as i32)), 1e-12, 0.0));
        assert!(close(num(&h, r, "phase_volume_final_ref"), area, 1e-9, 0.0));
    }
    let dofs: Vec<f64> = rows.iter().map(|r| num(&h, r, "dofs")).collect();
    assert!(dofs[0] < dofs[1] && dofs[1] < dofs[2], "{dofs:?}");
    let e: Vec<f64> = rows.iter().map(|r| num(&h, r, "phase_volume_final_error")).collect();
    assert!(e[0] > e[1] && e[1] > e[2] && e[2] > 0.0, "errors must decrease with refinement: {e:?}");
    for k in 0..2 {
        let order = (e[k] / e[k + 1]).log2();
        assert!(
            (1.6..=2.4).contains(&order),
            "observed order {order} between refine {k} and {} not in [1.6, 2.4]: {e:?}",
            k + 1
        );
    }
    // against the finest run: its own error is 0, the others decrease
    let ef: Vec<f64> = rows.iter().map(|r| num(&h, r, "phase_volume_max_error")).collect();
    assert!(ef[0] > ef[1] && ef[2] == 0.0, "{ef:?}");

    let md = std::fs::read_to_string(out.join("study.md")).unwrap();
    assert!(md.contains("## Ladder `refine` (mesh.refine)"), "{md}");
    let fit_line = md
        .lines()
        .find(|l| l.starts_with("- `phase_volume_final`: observed order"))
        .unwrap_or_else(|| panic!("{md}"));
    let p_fit: f64 = fit_line.split("p = ").nth(1).unwrap().split(';').next().unwrap().parse().unwrap();
    assert!((1.6..=2.4).contains(&p_fit), "{fit_line}");
    assert!(fit_line.contains("error ∝ wall^-"), "error must fall with wall time: {fit_line}");
    // the 1 % / 0.1 % recommendation names the cheapest run whose relative error is below
    let rel: Vec<f64> = rows.iter().map(|r| num(&h, r, "phase_volume_final_rel_error")).collect();
    for (k, r) in rel.iter().enumerate() {
        assert!(close(*r, e[k] / area, 1e-9, 0.0), "{rel:?}");
    }
    for (target, label) in [(1e-2, "- 1 %: "), (1e-3, "- 0.1 %: ")] {
        let line =
            md.lines().find(|l| l.starts_with(label)).unwrap_or_else(|| panic!("no `{label}` line: {md}"));
        match rel.iter().position(|r| *r <= target) {
            Some(k) => assert!(line.contains(&format!("(run {k}, measured)")), "{line} vs {rel:?}"),
            None => assert!(line.contains("extrapolated (not run)"), "{line} vs {rel:?}"),
        }
    }

    // --reuse: the same command lines are not run again; the values are those of the runs
    let mut again = args.clone();
    again.push("--reuse");
    let p2 = run_direct(&again, &dir);
    assert_eq!(p2.code, Some(0), "{}", p2.dump());
    let (h2, rows2) = read_csv(&out.join("study.csv"));
    for (r, r2) in rows.iter().zip(&rows2) {
        assert!(field(&h2, r2, "reason").starts_with("reused"), "{r2:?}");
        assert_eq!(field(&h, r, "phase_volume_final"), field(&h2, r2, "phase_volume_final"));
        assert_eq!(field(&h, r, "wall_s"), field(&h2, r2, "wall_s"));
    }
}

/// A study file: a results directory as reference, quantities in both forms, a ladder whose
/// first run fails (time.max_steps = 2 stops it before t_end): recorded with its reason, the
/// study still writes its files and exits 1.
#[test]
fn study_file_with_reference_dir_and_a_failed_run() {
    let dir = scratch("study-file");
    let reference = dir.join("reference");
    let case = translate_disc();
    let mut args = vec![case.as_str(), "--out", reference.to_str().unwrap(), "-q", "--set", "mesh.refine=1"];
    args.extend_from_slice(&SMALL);
    let p = run_direct(&args, &dir);
    assert_eq!(p.code, Some(0), "{}", p.dump());

    let study = format!(
        "case: {case}\n\
         set: {{mesh.cells: [16, 16], time.t_end: 0.2, output.fields: false}}\n\
         ladders:\n  - {{name: steps, key: time.max_steps, values: [2, 1000]}}\n\
         quantities:\n  - phase_volume\n  - {{column: phase_volume, at: 0.1}}\n\
         reference: {}\n\
         out: out-study\n",
        reference.display()
    );
    std::fs::write(dir.join("study.yaml"), study).unwrap();
    let p = run_direct(&["study", "study.yaml"], &dir);
    eprintln!("{}", p.stdout);
    assert_eq!(p.code, Some(1), "a failed run makes the study exit 1: {}", p.dump());
    assert!(p.stderr.contains("1 of 2 runs failed"), "{}", p.dump());
    let out = dir.join("out-study");
    for f in ["study.csv", "study.md", "study.png"] {
        assert!(out.join(f).is_file(), "no {f}: {}", p.dump());
    }
    let (h, rows) = read_csv(&out.join("study.csv"));
    assert_eq!(rows.len(), 2);
    assert_eq!(field(&h, &rows[0], "status"), "failed");
    let reason = field(&h, &rows[0], "reason");
    assert!(reason.contains("exit code 1") && reason.contains("TS stopped"), "reason: {reason}");
    assert_eq!(field(&h, &rows[0], "phase_volume_final_error"), "");
    assert_eq!(field(&h, &rows[1], "status"), "ok");
    let refd = Diagnostics::read(&reference.join("diagnostics.csv"));
    assert!(close(num(&h, &rows[1], "phase_volume_final_ref"), refd.last("phase_volume"), 1e-9, 0.0));
    let e = num(&h, &rows[1], "phase_volume_final_error");
    assert!(
        close(e, (num(&h, &rows[1], "phase_volume_final") - refd.last("phase_volume")).abs(), 1e-9, 1e-15)
            && e > 0.0
    );
    assert!(num(&h, &rows[1], "phase_volume_at0.1_error") > 0.0);
    let md = std::fs::read_to_string(out.join("study.md")).unwrap();
    assert!(md.contains("run 0 **failed**"), "{md}");
}

/// Bad input: exit 2, nothing on stdout, one `error:` line naming the culprit, no study dir.
fn bad(test: &str, args: &[&str], study_file: Option<&str>, wants: &[&str]) {
    let dir = scratch(test);
    if let Some(text) = study_file {
        std::fs::write(dir.join("study.yaml"), text).unwrap();
    }
    let mut all = vec!["study"];
    all.extend_from_slice(args);
    all.extend(["--out", "study-out"]);
    let p = run_direct(&all, &dir);
    assert_eq!(p.code, Some(2), "{}", p.dump());
    assert_eq!(p.stdout, "", "{}", p.dump());
    let lines: Vec<&str> = p.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "exactly one stderr line: {}", p.dump());
    assert!(lines[0].starts_with("error: "), "{}", lines[0]);
    for w in wants {
        assert!(lines[0].contains(w), "error line lacks `{w}`: {}", lines[0]);
    }
    assert!(!dir.join("study-out").exists(), "bad input created the study dir");
    eprintln!("{}", lines[0]);
}

#[test]
fn bad_input_is_rejected_before_any_run() {
    let case = translate_disc();
    let c = case.as_str();
    bad(
        "study-bad-ladder-key",
        &["--case", c, "--ladder", "mesh.refien=0,1", "--quantity", "phase_volume"],
        None,
        &["ladder `refien`", "mesh.refien", "did you mean `refine`?"],
    );
    bad(
        "study-bad-ladder-value",
        &["--case", c, "--ladder", "refine=0,9", "--quantity", "phase_volume"],
        None,
        &["mesh.refine", "9"],
    );
    bad(
        "study-bad-cells-factor",
        &["--case", c, "--ladder", "cells=x1,xq", "--quantity", "phase_volume"],
        None,
        &["ladder `cells`", "`xq`", "factor"],
    );
    bad(
        "study-one-value",
        &["--case", c, "--ladder", "refine=1", "--quantity", "phase_volume"],
        None,
        &["at least 2"],
    );
    bad(
        "study-bad-column",
        &["--case", c, "--ladder", "refine=0,1", "--quantity", "phase_volum"],
        None,
        &["quantity `phase_volum`:", "did you mean `phase_volume`?", "xi_error_max"],
    );
    bad(
        "study-bad-stat",
        &["--case", c, "--ladder", "refine=0,1", "--quantity", "phase_volume:maxx"],
        None,
        &["`maxx`", "did you mean `max`?", "first_max"],
    );
    bad(
        "study-bad-reference",
        &["--case", c, "--ladder", "refine=0,1", "--quantity", "phase_volume", "--reference", "no-such-dir"],
        None,
        &["reference", "no-such-dir"],
    );
    bad("study-no-ladder", &["--case", c, "--quantity", "phase_volume"], None, &["no ladder"]);
    let file = format!("case: {c}\nladderz: [refine=0,1]\nquantities: [phase_volume]\n");
    bad(
        "study-file-unknown-key",
        &["study.yaml"],
        Some(&file),
        &["study.yaml", "ladderz", "did you mean `ladders`?", "allowed:"],
    );
    let file =
        format!("case: {c}\nladders: [{{key: mesh.refine, valuez: [0, 1]}}]\nquantities: [phase_volume]\n");
    bad(
        "study-file-unknown-ladder-key",
        &["study.yaml"],
        Some(&file),
        &["ladders[0].valuez", "did you mean `values`?"],
    );
    let file =
        format!("case: {c}\nladders: [\"refine=0,1\"]\nquantities: [{{column: phase_volume, stat: last}}]\n");
    bad(
        "study-file-bad-stat",
        &["study.yaml"],
        Some(&file),
        &["quantities[0].stat", "`last`", "allowed: final"],
    );
    let file = format!(
        "case: {c}\nladders: [\"refine=0,1\"]\nquantities: [{{column: phase_volume, scal: change}}]\n"
    );
    bad(
        "study-file-unknown-quantity-key",
        &["study.yaml"],
        Some(&file),
        &[
            "study.yaml: quantities[0].scal:",
            "did you mean `scale`?",
            "allowed: column, stat, at, exact, scale",
        ],
    );
    let file = format!("case: {c}\nladders: [\"refine=0,1\"]\nquantities: [phase_volume]\nranks: two\n");
    bad("study-file-bad-ranks", &["study.yaml"], Some(&file), &["study.yaml: ranks:", "`two`", ">= 1"]);
}
