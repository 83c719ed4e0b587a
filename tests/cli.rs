//! The command line: bad input is rejected with exit code 2, one clear `error: ...` line on
//! stderr naming the key path and the value, and no output directory; `check` prints the
//! resolved case; `--help` documents PETSc options. These run the binary directly (MPI starts
//! as a singleton), except one that checks the same under `mpirun -n 2`.
mod common;

use common::*;
use std::path::{Path, PathBuf};

/// A valid case (tests/cases/translate.yaml) with `from` replaced by `to`, written into a fresh
/// scratch directory; returns (dir, case path). The case's default `output.dir` is relative
/// (`out/test-translate`), so a run started in `dir` would create `dir/out`.
fn edited_case(test: &str, from: &str, to: &str) -> (PathBuf, PathBuf) {
    let text = std::fs::read_to_string(test_case("translate.yaml")).unwrap();
    assert!(text.contains(from), "`{from}` not in translate.yaml");
    let dir = scratch(test);
    let p = dir.join("case.yaml");
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    (dir, p)
}

/// The files in `dir` (names), sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Runs `rmt-petsc case.yaml` (once with the default output dir, once with `--out`) and checks
/// the bad-input contract: exit code 2, nothing on stdout, exactly one stderr line, which starts
/// with `error: ` and contains every string in `wants`; no output directory is created.
/// Returns the error line.
fn bad_input(test: &str, from: &str, to: &str, extra: &[&str], wants: &[&str]) -> String {
    let (dir, case) = edited_case(test, from, to);
    let case_s = case.to_str().unwrap().to_string();
    let out = dir.join("explicit-out");
    let out_s = out.to_str().unwrap().to_string();
    let mut line = String::new();
    for with_out in [false, true] {
        let mut args: Vec<&str> = vec![&case_s];
        if with_out {
            args.extend(["--out", &out_s]);
        }
        args.extend_from_slice(extra);
        let p = run_direct(&args, &dir);
        check_bad_input(&p, wants);
        assert_eq!(listing(&dir), ["case.yaml"], "bad input created files: {}", p.dump());
        line = p.stderr.trim_end().to_string();
    }
    line
}

fn check_bad_input(p: &Proc, wants: &[&str]) {
    assert_eq!(p.code, Some(2), "{}", p.dump());
    assert_eq!(p.stdout, "", "nothing on stdout for bad input: {}", p.dump());
    let lines: Vec<&str> = p.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "exactly one stderr line: {}", p.dump());
    assert!(lines[0].starts_with("error: "), "{}", lines[0]);
    for w in wants {
        assert!(lines[0].contains(w), "error line lacks `{w}`: {}", lines[0]);
    }
}

#[test]
fn unknown_key_names_path_and_suggests() {
    let e = bad_input(
        "unknown-key",
        "time: {t_end: 0.5, dt: 0.01}",
        "time: {t_end: 0.5, dtt: 0.01}",
        &[],
        &["time.dtt", "unknown key `dtt`", "did you mean `dt`?"],
    );
    eprintln!("{e}");
}

#[test]
fn unknown_key_nested_and_top_level() {
    bad_input(
        "unknown-key-nested",
        "mesh: {cells: [24, 24]}",
        "mesh: {cells: [24, 24], refien: 1}",
        &[],
        &["mesh.refien", "did you mean `refine`?"],
    );
    bad_input(
        "unknown-key-top",
        "phase_field:",
        "phase_feild:",
        &[],
        &["phase_feild", "did you mean `phase_field`?"],
    );
    bad_input(
        "unknown-body-kind",
        "- disc:",
        "- dsic:",
        &[],
        &["bodies[0]", "`dsic`", "did you mean `disc`?"],
    );
}

#[test]
fn unknown_key_from_set() {
    bad_input(
        "unknown-key-set",
        "name:",
        "name:",
        &["--set", "output.intervall=0.1"],
        &["output.intervall", "did you mean `interval`?"],
    );
}

#[test]
fn wrong_type_names_path_and_value() {
    bad_input(
        "wrong-type-str",
        "t_end: 0.5",
        "t_end: \"half\"",
        &[],
        &["time.t_end", "\"half\"", "invalid type"],
    );
    bad_input("wrong-type-list", "cells: [24, 24]", "cells: [24, x]", &[], &["mesh.cells[1]", "\"x\""]);
    bad_input(
        "wrong-type-bool",
        "output: {interval: 0.15}",
        "output: {interval: 0.15, fields: 3}",
        &[],
        &["output.fields", "3"],
    );
}

#[test]
fn negative_time_step_names_key_and_value() {
    let e = bad_input("negative-dt", "dt: 0.01", "dt: -0.01", &[], &["time.dt", "-0.01", "> 0"]);
    assert_eq!(e, "error: time.dt: -0.01 is not allowed; must be > 0");
}

#[test]
fn negative_time_step_from_set() {
    bad_input("negative-dt-set", "name:", "name:", &["--set", "time.dt=-1e-3"], &["time.dt", "-0.001"]);
}

#[test]
fn missing_case_file_names_the_path() {
    let dir = scratch("missing-case");
    let missing = dir.join("no-such-case.yaml");
    let m = missing.to_str().unwrap();
    for args in [vec![m], vec![m, "--out", "o"], vec!["check", m]] {
        let p = run_direct(&args, &dir);
        check_bad_input(&p, &["cannot read case file", m]);
        assert!(listing(&dir).is_empty(), "{:?}", listing(&dir));
    }
}

#[test]
fn malformed_yaml_names_file_and_line() {
    let (dir, case) = edited_case("malformed-yaml", "cells: [24, 24]}", "cells: [24, 24}");
    let p = run_direct(&[case.to_str().unwrap()], &dir);
    check_bad_input(&p, &[case.to_str().unwrap(), "malformed YAML at line", "column"]);
}

#[test]
fn no_case_and_unknown_option_exit_2() {
    let dir = scratch("no-case");
    let p = run_direct(&[], &dir);
    check_bad_input(&p, &["no case file given"]);
    let case = test_case("translate.yaml");
    let p = run_direct(&[case.to_str().unwrap(), "--bogus"], &dir);
    assert_eq!(p.code, Some(2), "{}", p.dump());
    assert_eq!(p.error_lines().len(), 1, "{}", p.dump());
    assert!(p.stderr.contains("--bogus"), "{}", p.dump());
    assert!(listing(&dir).is_empty());
}

/// Under `mpirun -n 2` bad input still exits with 2 (mpirun passes the code on) and is reported
/// once, by rank 0, not once per rank; no output directory.
#[test]
fn bad_input_under_mpirun_reported_once() {
    let (dir, case) = edited_case("bad-input-mpi", "dt: 0.01", "dt: -0.01");
    let p = run_mpi(2, &[case.to_str().unwrap(), "--out", "o"], &dir);
    assert_eq!(p.code, Some(2), "{}", p.dump());
    let errs = p.error_lines();
    assert_eq!(errs, ["error: time.dt: -0.01 is not allowed; must be > 0"], "{}", p.dump());
    assert_eq!(listing(&dir), ["case.yaml"]);
}

/// `check` prints the resolved case (every default filled in) as YAML and exits 0 without
/// creating anything; its output is itself a valid case that resolves to the same text.
#[test]
fn check_prints_resolved_yaml() {
    let dir = scratch("check");
    let case = test_case("translate.yaml");
    let p = run_direct(&["check", case.to_str().unwrap(), "--set", "mesh.refine=1"], &dir);
    assert_eq!(p.code, Some(0), "{}", p.dump());
    assert_eq!(p.stderr, "", "{}", p.dump());
    let y: serde_yaml::Value = serde_yaml::from_str(&p.stdout)
        .unwrap_or_else(|e| panic!("check output is not YAML: {e}\n{}", p.stdout));
    assert_eq!(y["name"].as_str(), Some("test-translate"));
    assert_eq!(y["mesh"]["refine"].as_u64(), Some(1), "--set applied");
    assert_eq!(y["mesh"]["element"].as_str(), Some("quad"), "default filled in");
    assert_eq!(y["time"]["adaptive"].as_bool(), Some(true));
    assert_eq!(y["time"]["max_steps"].as_u64(), Some(1_000_000));
    assert_eq!(y["time"]["rtol"].as_f64(), Some(1e-4));
    assert_eq!(y["output"]["dir"].as_str(), Some("out/test-translate"));
    assert_eq!(y["output"]["fields"].as_bool(), Some(true));
    for k in ["domain", "bodies", "phase_field", "velocity", "petsc"] {
        assert!(!y[k].is_null(), "section {k} missing:\n{}", p.stdout);
    }
    assert!(listing(&dir).is_empty(), "check wrote {:?}", listing(&dir));
    // round trip
    let again = dir.join("resolved.yaml");
    std::fs::write(&again, &p.stdout).unwrap();
    let q = run_direct(&["check", again.to_str().unwrap()], &dir);
    assert_eq!(q.code, Some(0), "{}", q.dump());
    // (the memory limit line follows MemAvailable, which changes from one run to the next)
    let stable =
        |s: &str| s.lines().filter(|l| !l.starts_with("# memory limit:")).collect::<Vec<_>>().join("\n");
    assert_eq!(stable(&q.stdout), stable(&p.stdout), "check of check's output differs");
}

/// Every shipped case validates.
#[test]
fn check_shipped_cases() {
    let dir = scratch("check-shipped");
    let mut n = 0;
    for e in std::fs::read_dir(repo().join("cases")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "yaml") {
            let r = run_direct(&["check", p.to_str().unwrap()], &dir);
            assert_eq!(r.code, Some(0), "{}: {}", p.display(), r.dump());
            n += 1;
        }
    }
    assert!(n >= 2, "found {n} shipped cases");
}

#[test]
fn help_mentions_petsc_options() {
    let dir = scratch("help");
    for flag in ["--help", "-h"] {
        let p = run_direct(&[flag], &dir);
        assert_eq!(p.code, Some(0), "{}", p.dump());
        for w in ["PETSc options", "check", "--set", "--out", "Exit codes"] {
            assert!(p.stdout.contains(w), "{flag} lacks `{w}`:\n{}", p.stdout);
        }
    }
    let p = run_direct(&["check", "--help"], &dir);
    assert_eq!(p.code, Some(0), "{}", p.dump());
    let p = run_direct(&["--version"], &dir);
    assert_eq!(p.code, Some(0), "{}", p.dump());
    assert!(p.stdout.starts_with("rmt-petsc "), "{}", p.stdout);
    assert!(listing(&dir).is_empty());
}

/// An output directory that cannot be created (here: a path below a regular file) is bad input:
/// exit code 2 and one `error:` line naming `output.dir` and the path.
#[test]
fn uncreatable_output_dir_one_error_line() {
    let dir = scratch("uncreatable-out");
    std::fs::write(dir.join("afile"), b"").unwrap();
    let case = test_case("translate.yaml");
    let p = run_direct(&[case.to_str().unwrap(), "--out", "afile/sub", "-q"], &dir);
    check_bad_input(&p, &["output.dir", "afile/sub"]);
}

/// The same, checked for what works today: exit code 2, every stderr line is an `error:` line
/// naming `output.dir`, nothing is created.
#[test]
fn uncreatable_output_dir_exits_2() {
    let dir = scratch("uncreatable-out-2");
    std::fs::write(dir.join("afile"), b"").unwrap();
    let case = test_case("translate.yaml");
    let p = run_direct(&[case.to_str().unwrap(), "--out", "afile/sub", "-q"], &dir);
    assert_eq!(p.code, Some(2), "{}", p.dump());
    assert!(!p.error_lines().is_empty(), "{}", p.dump());
    for l in p.stderr.lines() {
        assert!(l.starts_with("error: output.dir: ") && l.contains("afile/sub"), "{}", p.dump());
    }
    assert_eq!(listing(&dir), ["afile"]);
}

/// A case is either the transport problem (`velocity:`) or the solid-mechanics problem
/// (`material:`): both, neither, or a mechanics-only section in a transport case is bad input.
#[test]
fn problem_selection_errors() {
    bad_input(
        "both-problems",
        "name:",
        "name:",
        &["--set", "material={shear: 1, bulk: 100, density: 1}"],
        &["velocity", "`material`", "give exactly one"],
    );
    bad_input(
        "no-problem",
        "name:",
        "name:",
        &["--set", "velocity=null"],
        &["neither `velocity` nor `material`"],
    );
    bad_input(
        "mechanics-section-in-transport",
        "name:",
        "name:",
        &["--set", "gravity=[0, -9.81]"],
        &["gravity", "only for the solid-mechanics problem"],
    );
}

/// rmt-petsc's own options after a PETSc option must not be lost: `case.yaml -ts_monitor
/// --out DIR -q` must either write to DIR or be rejected as bad input (exit 2), never run and
/// write the results to the default `output.dir` instead.
#[test]
fn own_options_after_petsc_options_not_lost() {
    let dir = scratch("options-after-petsc");
    let case = test_case("translate.yaml");
    let p = run_direct(&[case.to_str().unwrap(), "-ts_max_snes_failures", "5", "--out", "mine", "-q"], &dir);
    match p.code {
        Some(0) => {
            assert!(
                dir.join("mine").join("summary.json").exists(),
                "--out ignored: {:?}\n{}",
                listing(&dir),
                p.dump()
            );
            assert!(!dir.join("out").exists(), "wrote the default output.dir: {}", p.dump());
        }
        Some(2) => assert!(p.stderr.contains("--out"), "{}", p.dump()),
        _ => panic!("{}", p.dump()),
    }
}

/// A PETSc option on the command line that no solver object reads (a typo, or an option of a
/// solver this run does not use) is bad input, refused before anything is written, also when
/// the case file gives the same option (the command line's value is the one PETSc has). Options
/// PETSc reads only later (viewers and converged reasons at the end of a solve, monitors,
/// solver packages at the factorization, Jacobian tests) are accepted; one of those families
/// that nothing read by the end of the run is a warning (`-ts_converged_reason`: PETSc 3.18 has
/// no such option).
#[test]
fn unused_petsc_option_is_bad_input() {
    bad_input(
        "unused-petsc-cli",
        "name:",
        "name:",
        &["-snes_rtoll", "1e-3"],
        &["-snes_rtoll 1e-3 on the command line", "no solver object"],
    );
    bad_input(
        "unused-petsc-cli-and-case",
        "name:",
        "name:",
        &["--set", "petsc.foo_bar=1", "-foo_bar", "2"],
        &[
            "-foo_bar 2 on the command line (overriding petsc.foo_bar = 1 in the case file)",
            "no solver object",
        ],
    );
    let dir = scratch("late-petsc-options");
    let case = test_case("translate.yaml");
    let p = run_direct(
        &[
            case.to_str().unwrap(),
            "--out",
            "o",
            "-q",
            "--set",
            "time.t_end=0.03",
            "-ts_view",
            "-pc_type",
            "lu",
            "-pc_factor_mat_solver_type",
            "mumps",
            "-mat_mumps_icntl_14",
            "40",
            "-snes_rtol",
            "1e-9",
            "-snes_test_jacobian",
        ],
        &dir,
    );
    assert_eq!(p.code, Some(0), "{}", p.dump());
    assert!(!p.stderr.contains("warning:"), "{}", p.dump());
    let dir = scratch("late-petsc-option-unread");
    let p = run_direct(
        &[case.to_str().unwrap(), "--out", "o", "-q", "--set", "time.t_end=0.02", "-ts_converged_reason"],
        &dir,
    );
    assert_eq!(p.code, Some(0), "{}", p.dump());
    let warnings: Vec<&str> = p.stderr.lines().filter(|l| l.starts_with("warning:")).collect();
    assert_eq!(
        warnings,
        ["warning: -ts_converged_reason on the command line was not read during the run, so it had no \
          effect: nothing in this run reads it (check its spelling; it may belong to a solver or object \
          this run does not use)"],
        "{}",
        p.dump()
    );
}

/// An option of the case file's `petsc:` section that no solver object reads is a warning (one
/// line, naming the entry and why it may be unused), not an error: a command-line choice may
/// have made it irrelevant. The run goes on and completes.
#[test]
fn unused_case_file_option_is_a_warning() {
    let (dir, case) =
        edited_case("unused-petsc-case", "snes_atol: 1.0e-12", "snes_atol: 1.0e-12\n  ksp_tpye: gmres");
    let p = run_direct(&[case.to_str().unwrap(), "--out", "o", "-q", "--set", "time.t_end=0.02"], &dir);
    assert_eq!(p.code, Some(0), "{}", p.dump());
    assert_eq!(
        p.stderr.trim_end(),
        "warning: petsc.ksp_tpye in the case file (-ksp_tpye gmres) is not read by any solver object of \
         this run, so it has no effect: it is misspelt or belongs to a solver this run does not use \
         (rmt-petsc CASE -help lists the options each object reads); the run goes on",
        "{}",
        p.dump()
    );
    assert_eq!(read_json(&dir.join("o").join("summary.json"))["complete"], true);
}

/// Every PETSc option README.md and cases/README.md name as an example of what to give runs on
/// a small case (a few steps of tests/cases/translate.yaml) and exits 0, and the ones that print
/// something print it. `-ksp_type preonly -pc_type lu` makes the case's `ksp_rtol` irrelevant:
/// one warning, the run goes on. The list is checked against the READMEs, so that an example
/// added there without a run here fails.
#[test]
fn readme_petsc_options_run() {
    // (arguments, what stdout must contain, the warnings stderr must have)
    let examples: &[(&[&str], &str, &[&str])] = &[
        (&["-ts_monitor"], "TS dt ", &[]),
        (&["-snes_converged_reason"], "Nonlinear solve converged due to", &[]),
        (&["-ksp_converged_reason"], "Linear solve converged due to", &[]),
        (&["-ts_adapt_monitor"], "TSAdapt basic", &[]),
        (&["-log_view"], "PETSc Performance Summary", &[]),
        (&["-ts_monitor", "-snes_converged_reason"], "Nonlinear solve converged due to", &[]),
        (
            &["-ksp_type", "preonly", "-pc_type", "lu"],
            "",
            &["warning: petsc.ksp_rtol in the case file (-ksp_rtol 1e-12) is not read by any solver \
               object of this run, so it has no effect: the command line's -ksp_type preonly -pc_type \
               lu may have made it irrelevant"],
        ),
        (&["--set", "petsc.pc_type=lu"], "", &[]),
        (&["-snes_test_jacobian"], "||J - Jfd||_F/||J||_F = ", &[]),
        (&["-ts_bdf_order", "1"], "", &[]),
        (&["-sub_pc_type", "lu"], "", &[]),
        (&["-sub_pc_factor_mat_solver_type", "mumps"], "", &[]),
        (&["-ts_view"], "TS Object", &[]),
        (&["-ksp_view"], "KSP Object", &[]),
        (&["-pc_type", "lu", "-pc_factor_mat_solver_type", "mumps", "-mat_mumps_icntl_14", "40"], "", &[]),
        // the default LU's block low-rank options from 150,000 unknowns (README "Solvers")
        (
            &["-pc_type", "lu", "-pc_factor_mat_solver_type", "mumps", "-mat_mumps_icntl_35", "2"],
            "",
            &[],
        ),
        (&["-pc_type", "lu", "-pc_factor_mat_solver_type", "mumps", "-mat_mumps_cntl_7", "1e-6"], "", &[]),
        // MUMPS's ordering (README "Solvers": SCOTCH, asked for, falls back to PORD in this build)
        (&["-pc_type", "lu", "-pc_factor_mat_solver_type", "mumps", "-mat_mumps_icntl_7", "3"], "", &[]),
        (&["-ksp_rtol", "1e-8"], "", &[]),
        (&["-snes_rtol", "1e-9"], "", &[]),
        (&["-pc_type", "lu", "-pc_factor_mat_solver_type", "superlu_dist"], "", &[]),
        (&["-ts_adapt_wnormtype", "infinity"], "", &[]),
        (&["-ts_adapt_safety", "0.84"], "", &[]),
        // the families read late: one member each
        (&["-options_left"], "There are no unused options.", &[]),
        (&["-malloc_dump"], "", &[]),
        (&["-draw_pause", "0"], "", &[]),
        (&["-viewer_binary_skip_info"], "", &[]),
        (&["-pc_type", "fieldsplit", "-fieldsplit_phi_ksp_type", "preonly"], "", &[]),
        (
            &["-mg_levels_ksp_type", "richardson"],
            "",
            &["warning: -mg_levels_ksp_type richardson on the command line was not read during the run"],
        ),
        // an option of a sub-solver the run does not have had no effect: a warning at the end
        (
            &["-fieldsplit_1_pc_type", "gamg"],
            "",
            &["warning: -fieldsplit_1_pc_type gamg on the command line was not read during the run, so it had no effect"],
        ),
        (&["-snes_lag_preconditioner", "2"], "", &[]),
        (&["-snes_lag_jacobian", "1"], "", &[]),
        (&["-snes_linesearch_type", "basic"], "", &[]),
    ];
    // the READMEs' examples of options refused or warned of, tested elsewhere in this file:
    // `-snes_rtoll` and `-ts_converged_reason` in unused_petsc_option_is_bad_input, `-ts_type foo`,
    // `-snes_rtol gmres` and `-ksp_gmres_restart -5` in
    // refused_option_value_names_the_option_and_its_source, `-mat_mumps_icntl_14 abc` in
    // a_value_refused_at_the_first_solve_names_its_option
    let refused = ["snes_rtoll", "ts_converged_reason", "ts_type", "ksp_gmres_restart", "mat_mumps_icntl_14"];
    let tested: Vec<&str> = examples
        .iter()
        .flat_map(|(a, _, _)| a.iter())
        .filter_map(|a| a.strip_prefix('-'))
        .chain(refused)
        .chain(field_split_recipe().into_iter().filter_map(|a| a.strip_prefix('-')))
        .collect();
    for readme in ["README.md", "cases/README.md"] {
        let text = std::fs::read_to_string(repo().join(readme)).unwrap();
        for name in readme_options(&text) {
            // `-mat_mumps_*` is a family: one of it (`-nox`, `-help`: no `_`, not looked for)
            let covered = tested.iter().any(|t| *t == name || (name.ends_with('_') && t.starts_with(&name)));
            assert!(covered, "{readme} names -{name}*, which this test does not run");
        }
    }
    let case = test_case("translate.yaml");
    for (i, (extra, stdout, warnings)) in examples.iter().enumerate() {
        let dir = scratch(&format!("readme-petsc-option-{i}"));
        let mut a = vec![case.to_str().unwrap(), "--out", "o", "-q", "--set", "time.t_end=0.02"];
        a.extend_from_slice(extra);
        let p = run_direct(&a, &dir);
        assert_eq!(p.code, Some(0), "{extra:?}: {}", p.dump());
        assert!(p.stdout.contains(stdout), "{extra:?}: stdout lacks `{stdout}`: {}", p.dump());
        let got: Vec<&str> = p.stderr.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(got.len(), warnings.len(), "{extra:?}: stderr: {}", p.dump());
        for (g, w) in got.iter().zip(warnings.iter()) {
            assert!(g.starts_with(w), "{extra:?}: `{g}` is not `{w}…`");
        }
    }
}

/// The PETSc option names (without `-`) a README names: `-word_word…` after a space, a
/// backtick, a bracket or a comma.
fn readme_options(text: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let b = text.as_bytes();
    for i in 0..b.len() {
        let after_gap = i == 0 || matches!(b[i - 1], b' ' | b'`' | b'(' | b'[' | b'{' | b',' | b'\n');
        if b[i] != b'-' || !after_gap || !b.get(i + 1).is_some_and(|c| c.is_ascii_lowercase()) {
            continue;
        }
        let name: String = text[i + 1..]
            .chars()
            .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
            .collect();
        if name.contains('_') && !out.contains(&name) {
            out.push(name);
        }
    }
    out
}

/// An option value PETSc refuses is bad input (exit 2, one line, nothing written) that names the
/// option PETSc refused and where it came from, never another option with a similar value: the
/// case's `ksp_type: gmres` is not blamed for `-snes_rtol gmres`, nor `sub_pc_type: lu` for
/// an integer's "value". Given on the command line and in the case file, the command line's
/// value is the one refused. A message that names no option and quotes no value gets the
/// generic line.
#[test]
fn refused_option_value_names_the_option_and_its_source() {
    for (test, from, to, extra, wants, not) in [
        (
            "refused-cli-real",
            "name:",
            "name:",
            &["-snes_rtol", "gmres"][..],
            "error: -snes_rtol gmres on the command line (overriding petsc.snes_rtol = 1e-10 in the case \
             file): PETSc refused it: Argument out of range: Input string gmres has no numeric value; see \
             rmt-petsc CASE -help for each option's allowed values",
            "ksp_type",
        ),
        (
            "refused-case-int",
            "snes_atol: 1.0e-12",
            "snes_atol: 1.0e-12\n  snes_max_it: abc",
            &[][..],
            "error: petsc.snes_max_it = abc in the case file: PETSc refused it: Argument out of range: \
             Input string abc has no integer value (do not include . in it); see rmt-petsc CASE -help for \
             each option's allowed values",
            "pc_type",
        ),
        (
            "refused-set-int",
            "name:",
            "name:",
            &["--set", "petsc.snes_max_it=abc"][..],
            "error: petsc.snes_max_it = abc in the case file: PETSc refused it",
            "pc_type",
        ),
        (
            "refused-case-real",
            "name:",
            "name:",
            &["--set", "petsc.snes_rtol=gmres"][..],
            "error: petsc.snes_rtol = gmres in the case file: PETSc refused it",
            "ksp_type",
        ),
        (
            "refused-cli-int",
            "name:",
            "name:",
            &["-snes_max_it", "1.5"][..],
            "error: -snes_max_it 1.5 on the command line: PETSc refused it",
            "pc_type",
        ),
        (
            "refused-cli-over-case",
            "name:",
            "name:",
            &["--set", "petsc.snes_max_it=5", "-snes_max_it", "abc"][..],
            "error: -snes_max_it abc on the command line (overriding petsc.snes_max_it = 5 in the case \
             file): PETSc refused it",
            "pc_type",
        ),
        (
            "refused-cli-type",
            "name:",
            "name:",
            &["-ts_type", "foo"][..],
            "error: -ts_type foo on the command line: PETSc refused it: Unknown type",
            "in the case file",
        ),
        (
            "refused-unidentified",
            "name:",
            "name:",
            &["-ksp_gmres_restart", "-5"][..],
            "error: the PETSc options (case file `petsc:` section or command line): PETSc refused it: \
             Argument out of range: Restart must be positive",
            "in the case file",
        ),
        (
            "refused-cli-named",
            "name:",
            "name:",
            &["-ksp_norm_type", "foo"][..],
            "error: -ksp_norm_type foo on the command line: PETSc refused it: Unknown option foo for \
             -ksp_norm_type",
            "in the case file",
        ),
    ] {
        let line = bad_input(test, from, to, extra, &[]);
        assert!(line.starts_with(wants), "{extra:?}: `{line}` is not `{wants}…`");
        assert!(!line.contains(not), "{extra:?}: blames `{not}`: {line}");
    }
}

/// A bad `contact` section is refused like any other key, before any output: exit 2, one line
/// with the key, the value and the range.
#[test]
fn bad_contact_names_key_and_value() {
    let dir = scratch("bad-contact");
    let case = test_case("hard_ball_high.yaml");
    for (set, line) in [
        ("contact.stiffness=0", "error: contact.stiffness: 0 is not allowed; must be > 0"),
        (
            "contact.walls=[bottom, floor]",
            "error: contact.walls[1]: unknown value `floor`; allowed: left, right, bottom, top",
        ),
    ] {
        let p = run_direct(&[case.to_str().unwrap(), "--out", "o", "--set", set], &dir);
        check_bad_input(&p, &[]);
        assert_eq!(p.stderr.trim_end(), line, "{}", p.dump());
        assert!(listing(&dir).is_empty(), "{:?}", listing(&dir));
    }
}

/// Set in the child of [`time_limit_fails_with_its_own_message`] only.
const TIME_LIMIT_CHILD: &str = "RMT_TEST_TIME_LIMIT_CHILD";

/// Not a check by itself: with [`TIME_LIMIT_CHILD`] set (by
/// [`time_limit_fails_with_its_own_message`], in a child process of this test binary) it runs
/// `sleep 5` through the harness's [`run_limited`], which reads `RMT_TEST_TIMEOUT_S`; otherwise
/// it does nothing.
#[test]
fn time_limit_child() {
    if std::env::var_os(TIME_LIMIT_CHILD).is_none() {
        return;
    }
    let p = run_limited(&["sleep", "5"], &scratch("time-limit-child"));
    // not reached when the limit works: run_limited panics first
    println!("sleep 5 returned to its caller: {}", p.dump());
}

/// A run that reaches the harness's time limit fails with a message that says so (names the
/// limit, `RMT_TEST_TIMEOUT_S` and the command) before a caller could inspect its results; a
/// bad value of the variable fails naming it. Runs this test binary again as the child, with the
/// variable set.
#[test]
fn time_limit_fails_with_its_own_message() {
    let child = |limit: &str| {
        let t0 = std::time::Instant::now();
        let o = std::process::Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "time_limit_child", "--nocapture", "--test-threads=1"])
            .env(TIME_LIMIT_CHILD, "1")
            .env(TIMEOUT_VAR, limit)
            .output()
            .expect("run this test binary again");
        let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        (o.status.code(), text, t0.elapsed().as_secs_f64())
    };

    let (code, text, wall) = child("1");
    assert_eq!(code, Some(101), "the child test must fail:\n{text}");
    assert!(text.contains("TIME LIMIT: `sleep 5` did not finish within 1 s"), "{text}");
    assert!(text.contains("not a wrong result"), "{text}");
    assert!(text.contains("RMT_TEST_TIMEOUT_S=<seconds> (now 1; default 1800)"), "{text}");
    assert!(!text.contains("returned to its caller"), "the caller saw the timed-out run:\n{text}");
    assert!(wall < 4.5, "stopped after 1 s, not after sleep 5 ended: {wall:.1} s\n{text}");

    for bad in ["0", "ten", "-5", "1.5", ""] {
        let (code, text, _) = child(bad);
        assert_eq!(code, Some(101), "{TIMEOUT_VAR}=`{bad}` must fail:\n{text}");
        assert!(
            text.contains(&format!("RMT_TEST_TIMEOUT_S=`{bad}` is not allowed: it must be a whole number")),
            "{text}"
        );
    }

    assert_eq!(parse_timeout(None), Ok(DEFAULT_TIMEOUT_S));
    assert_eq!(parse_timeout(Some("3600")), Ok(3600));
    // `timeout` itself dies by SIGKILL when the command ignored SIGTERM for --kill-after seconds
    let killed =
        Proc { code: None, signal: Some(9), stdout: String::new(), stderr: String::new(), wall_s: 11.0 };
    assert!(timed_out(&killed, 1));
    let quick = Proc { wall_s: 0.5, ..killed };
    assert!(!timed_out(&quick, 1), "killed before the limit: not the limit");
}

/// The run names its BLAS in the banner and in `summary.json` (`blas`), and that BLAS is
/// OpenBLAS with one thread per rank: the set-up of README.md and `.ci/run` installs
/// `libopenblas0-pthread`, which Debian's alternatives put in place of the reference BLAS, and
/// rmt-petsc sets one OpenBLAS thread unless `OPENBLAS_NUM_THREADS` says otherwise. Under
/// `mpirun --bind-to none` OpenBLAS would otherwise start one thread per core.
#[test]
fn run_names_its_blas() {
    let run = Run::new("blas", 2, &test_case("translate.yaml"), &[]);
    run.assert_success();
    let blas = run.summary()["blas"].as_str().expect("summary.json: `blas` is a string").to_string();
    assert!(!blas.is_empty() && !blas.starts_with("unknown"), "blas: {blas:?}");
    assert!(
        run.proc.stdout.contains(&format!("\n  BLAS: {blas}\n")),
        "banner lacks `BLAS: {blas}`:\n{}",
        run.proc.dump()
    );
    assert!(
        blas.starts_with("openblas"),
        "the run used `{blas}`, not OpenBLAS: install libopenblas0-pthread as README.md's set-up says \
         (`update-alternatives --display libblas.so.3-x86_64-linux-gnu` shows the choice; \
         `update-alternatives --auto libblas.so.3-x86_64-linux-gnu` and the same for \
         liblapack.so.3-x86_64-linux-gnu restore the default)"
    );
    if std::env::var_os("OPENBLAS_NUM_THREADS").is_none() {
        assert!(blas.contains(", 1 thread ("), "one BLAS thread per rank by default: {blas}");
    }
}

/// Whatever the run refuses of a case, `check` refuses too, with the same one `error:` line
/// and exit 2 (issue 16, item 6): the Lagrangian method's refusals (wall contact, several
/// bodies, a free body under gravity, a disc crossing a wall) come from the case's validation,
/// which both use, before anything is written; so are PETSc's refusals of an option's value.
#[test]
fn check_refuses_what_the_run_refuses() {
    let dir = scratch("check-like-run");
    let lag = "solver.method=lagrangian";
    let cases: &[(&str, &[&str], &str)] = &[
        (
            "cases/ball_bounce.yaml",
            &[lag],
            "error: contact: not modelled by solver.method: lagrangian (its mesh is the body, which \
             it does not bring near a wall, so a bouncing ball is not supported); remove `contact` \
             or use the eulerian method",
        ),
        (
            "cases/ball_bounce.yaml",
            &[lag, "contact=null"],
            "error: solver.method: lagrangian: bodies[0] touches no wall and gravity is on, so it \
             falls until it meets a wall, and contact with the walls is not modelled by the \
             Lagrangian solver (the bouncing-ball scene is not supported); use the eulerian \
             method, or clamp the body by letting it extend past a wall",
        ),
        (
            "cases/bar_clamped.yaml",
            &[lag, "bodies=[{rectangle: {lower: [-0.1, 0.2], upper: [1.0, 0.4]}}, {disc: {center: [1.5, 0.3], radius: 0.05}}]"],
            "error: bodies: 2 bodies given; solver.method: lagrangian meshes exactly one body (use \
             the eulerian method for several)",
        ),
        (
            "cases/disc_release.yaml",
            &[lag, "bodies.0.disc.radius=0.6", "points=[]", "drives=[]"],
            "error: bodies[0].disc: the disc (centre (0.5, 0.5), radius 0.6) crosses a wall; \
             solver.method: lagrangian meshes a disc only when it lies inside the domain",
        ),
    ];
    for (case, sets, line) in cases {
        let case = repo().join(case);
        let mut sets_args: Vec<&str> = Vec::new();
        for s in *sets {
            sets_args.extend(["--set", s]);
        }
        let mut check = vec!["check", case.to_str().unwrap()];
        check.extend(&sets_args);
        let mut run = vec![case.to_str().unwrap(), "--out", "o"];
        run.extend(&sets_args);
        for argv in [check, run] {
            let p = run_direct(&argv, &dir);
            check_bad_input(&p, &[]);
            assert_eq!(p.stderr.trim_end(), *line, "{argv:?}: {}", p.dump());
            assert!(listing(&dir).is_empty(), "{:?}", listing(&dir));
        }
    }
    // a PETSc option's value that PETSc refuses, from the case file and from the command line:
    // `check` lets the solver objects read the options as the run does
    let translate = test_case("translate.yaml");
    let t = translate.to_str().unwrap();
    let petsc: &[(&[&str], &str)] = &[
        (
            &["--set", "petsc.snes_rtol=abc"],
            "error: petsc.snes_rtol = abc in the case file: PETSc refused it: Argument out of \
             range: Input string abc has no numeric value; see rmt-petsc CASE -help for each \
             option's allowed values",
        ),
        (
            &["-ksp_type", "foo"],
            "error: -ksp_type foo on the command line (overriding petsc.ksp_type = gmres in the \
             case file): PETSc refused it: Unknown type. Check for miss-spelling or missing \
             package: https://petsc.org/release/install/install/#external-packages: Unable to \
             find requested KSP type foo; see rmt-petsc CASE -help for each option's allowed \
             values",
        ),
    ];
    for (extra, line) in petsc {
        for argv in [[&["check", t][..], extra].concat(), [&[t, "--out", "o"][..], extra].concat()] {
            let p = run_direct(&argv, &dir);
            check_bad_input(&p, &[]);
            assert_eq!(p.stderr.trim_end(), *line, "{argv:?}: {}", p.dump());
            assert!(listing(&dir).is_empty(), "{:?}", listing(&dir));
        }
    }
}

/// `check` prints the case's `petsc:` section among the resolved values (issue 16, item 6).
#[test]
fn check_prints_the_case_petsc_options() {
    let dir = scratch("check-petsc");
    let case = repo().join("cases/mms.yaml");
    let p = run_direct(&["check", case.to_str().unwrap(), "--set", "petsc.ksp_type=gmres"], &dir);
    assert_eq!(p.code, Some(0), "{}", p.dump());
    let y: serde_yaml::Value = serde_yaml::from_str(&p.stdout).unwrap();
    assert_eq!(y["petsc"]["-pc_type"].as_str(), Some("lu"), "{}", p.stdout);
    assert_eq!(y["petsc"]["-pc_factor_mat_solver_type"].as_str(), Some("mumps"));
    assert_eq!(y["petsc"]["-ksp_type"].as_str(), Some("gmres"), "--set petsc.* applied");
}

/// A case file is data (issue 14, item 6): its `petsc:` section may write files only inside
/// the output directory. Outside it (or into another directory given by `--out`) the run and
/// `check` refuse it with the key and the reason, exit 2, before writing anything; the same
/// option from the command line writes where it says; a `name` with `../` is refused.
#[test]
fn case_file_petsc_options_write_only_into_the_output_dir() {
    let (dir, _) = edited_case("petsc-targets", "x", "x");
    let outside = dir.join("stolen.txt");
    let line = bad_input(
        "petsc-targets",
        "  snes_atol: 1.0e-12",
        &format!("  snes_atol: 1.0e-12\n  snes_view: ascii:{}", outside.display()),
        &[],
        &[],
    );
    assert_eq!(
        line,
        format!(
            "error: petsc.-snes_view: \"ascii:{0}\" is not allowed in a case file: it writes {0}, \
             which is outside output.dir; a case file's PETSc options may write only inside \
             output.dir (out/test-translate); give it on the command line instead",
            outside.display()
        )
    );
    // inside the case's output.dir: accepted by check; with --out elsewhere, the run refuses it
    let (dir, case) = edited_case(
        "petsc-targets-inside",
        "  snes_atol: 1.0e-12",
        "  snes_atol: 1.0e-12\n  snes_view: ascii:out/test-translate/snes.txt",
    );
    let case_s = case.to_str().unwrap();
    let p = run_direct(&["check", case_s], &dir);
    assert_eq!(p.code, Some(0), "{}", p.dump());
    let p = run_direct(&[case_s, "--out", "other", "-q"], &dir);
    check_bad_input(&p, &["petsc.-snes_view", "outside output.dir", "(other)"]);
    assert_eq!(listing(&dir), ["case.yaml"]);
    // the same option on the command line is the user's own: it writes where it says (once the
    // case file's own snes_view, which still refers to out/test-translate, is gone)
    let mine = dir.join("mine.txt");
    let target = format!("ascii:{}", mine.display());
    let edited = std::fs::read_to_string(&case).unwrap();
    std::fs::write(&case, edited.replace("  snes_view: ascii:out/test-translate/snes.txt\n", "")).unwrap();
    let argv = [case_s, "--out", "o", "-q", "--set", "time.t_end=0.02", "-snes_view", &target];
    let p = run_direct(&argv, &dir);
    assert_eq!(p.code, Some(0), "{}", p.dump());
    let text = std::fs::read_to_string(&mine).unwrap_or_default();
    assert!(text.contains("SNES Object"), "-snes_view wrote nothing to {}: {}", mine.display(), p.dump());
    // a name that leaves out/
    let line = bad_input("petsc-name", "name: test-translate", "name: ../escape", &[], &[]);
    assert_eq!(
        line,
        "error: name: \"../escape\" is not allowed; must not contain a path separator (/ or \\) or \
         `..` (the default output.dir is out/<name>)"
    );
}

/// Limits before allocation (issue 14, item 5): `check` prints the estimate of cells, dofs and
/// memory; a mesh whose dofs or matrix nonzeros pass 32-bit PetscInt, one that needs more memory
/// than the run may use (`RMT_MEMORY_LIMIT_GB`, else MemAvailable), and an output interval that
/// asks for more than 100000 frames are refused by `check` and by the run alike, exit 2, before
/// anything is written.
#[test]
fn limits_before_allocation() {
    let dir = scratch("limits");
    let case = repo().join("cases/translate_disc.yaml");
    let case = case.to_str().unwrap();
    let p = run_direct(&["check", case], &dir);
    assert_eq!(p.code, Some(0), "{}", p.dump());
    let tail: Vec<&str> = p.stdout.lines().rev().take(2).collect();
    assert_eq!(
        tail[1],
        "# estimate: 1600 cells, 8405 dofs, 378225 matrix nonzeros, peak memory about 82 MB on 1 \
         rank (+ 48 MB per further rank), 11 output frames"
    );
    assert!(tail[0].starts_with("# memory limit: ") && tail[0].contains("MemAvailable"), "{}", tail[0]);
    let refusals: &[(&[&str], &[&str], &str)] = &[
        (
            &["mesh.cells=[4096, 4096]"],
            &[],
            "error: mesh.cells: [4096, 4096] is not allowed; it gives 3.777e9 matrix nonzeros, more \
             than the 32-bit indices (PetscInt) of this PETSc build count (2147483647); use fewer \
             cells",
        ),
        (
            &["mesh.cells=[2048, 2048]", "mesh.refine=6"],
            &[],
            "error: mesh.cells: [2048, 2048] with mesh.refine = 6 is not allowed; it gives \
             1.718e10 cells, more than the 32-bit indices (PetscInt) of this PETSc build count \
             (2147483647); use fewer cells",
        ),
        (
            &["output.interval=1e-300"],
            &[],
            "error: output.interval: 1e-300 is not allowed; with time.t_end = 1 it asks for 1e300 \
             field frames, at most 100000 are allowed: give output.interval >= 1e-5 (or \
             output.fields: false)",
        ),
        (
            &["mesh.refine=2"],
            &["RMT_MEMORY_LIMIT_GB=0.1"],
            "error: mesh.cells: [40, 40] with mesh.refine = 2 is not allowed; it gives 129605 dofs, \
             which need about 579 MB of memory (rmt-petsc check prints the estimate), more than \
             the 100 MB the run may use (RMT_MEMORY_LIMIT_GB = 0.1); use fewer cells, or set \
             RMT_MEMORY_LIMIT_GB for ranks that span several machines",
        ),
    ];
    for (sets, env, line) in refusals {
        let mut tail: Vec<&str> = Vec::new();
        for s in *sets {
            tail.extend(["--set", s]);
        }
        for check in [true, false] {
            let mut argv: Vec<&str> = vec!["env"];
            argv.extend(*env);
            argv.push(BIN);
            if check {
                argv.extend(["check", case]);
            } else {
                argv.extend([case, "--out", "o"]);
            }
            argv.extend(&tail);
            let p = run_limited(&argv, &dir);
            check_bad_input(&p, &[]);
            assert_eq!(p.stderr.trim_end(), *line, "{argv:?}");
            assert!(listing(&dir).is_empty(), "{:?}", listing(&dir));
        }
    }
}

/// A case's `expect:` entries are measured at the end of the run and reported in summary.json
/// (`expectations`: the entry, `measured`, `pass`); a quantity naming a column the run does not
/// write is bad input for `check` and the run alike (issue 16, item 8).
#[test]
fn expectations_are_reported_in_the_summary() {
    let dir = scratch("expect");
    let case = test_case("translate.yaml");
    let case = case.to_str().unwrap();
    let expect = "expect=[{quantity: t_final, value: 0.5, tolerance: 1.0e-9}, \
                  {quantity: max(xi_error_max), max: 1.0e-9}, {quantity: steps, max: 1}, \
                  {quantity: 'max(phi_max - phi_min)', min: 0.9, max: 1.2}]";
    let p = run_direct(&[case, "--out", "o", "-q", "--set", expect], &dir);
    assert_eq!(p.code, Some(0), "a failed expectation does not fail the run: {}", p.dump());
    let s = read_json(&dir.join("o/summary.json"));
    let e = s["expectations"].as_array().unwrap_or_else(|| panic!("no expectations: {s}"));
    let pass: Vec<bool> = e.iter().map(|x| x["pass"].as_bool().unwrap()).collect();
    assert_eq!(pass, [true, true, false, true], "{e:?}");
    assert_eq!(e[0]["measured"].as_f64(), Some(0.5));
    assert_eq!(e[2]["measured"].as_f64(), s["steps"].as_f64());
    assert!(e[1]["measured"].as_f64().is_some_and(|x| x < 1e-9), "{e:?}");
    // a misspelt column: refused before the run, by check too
    let bad = "expect=[{quantity: max(xi_eror_max), max: 1}]";
    for argv in [vec!["check", case, "--set", bad], vec![case, "--out", "o2", "--set", bad]] {
        let p = run_direct(&argv, &dir);
        check_bad_input(
            &p,
            &["expect[0].quantity", "has no column `xi_eror_max` (did you mean `xi_error_max`?)"],
        );
    }
    assert!(!dir.join("o2").exists());
}

/// An option value that PETSc reads only at the first solve (MUMPS's, at the first
/// factorisation) is named in the run's reason when PETSc refuses it (`check` cannot see it).
#[test]
fn a_value_refused_at_the_first_solve_names_its_option() {
    let dir = scratch("late-value");
    let case = test_case("bar.yaml");
    let args = [
        case.to_str().unwrap(),
        "--out",
        "o",
        "-q",
        "--set",
        "time.t_end=0.002",
        "-mat_mumps_icntl_14",
        "abc",
    ];
    let p = run_mpi(1, &args, &dir);
    assert_eq!(p.code, Some(1), "{}", p.dump());
    let want = "-mat_mumps_icntl_14 abc on the command line: PETSc refused it when the solve first read it: PETSc error 63: Argument out of range: Input string abc has no integer value";
    assert!(p.error_lines().iter().any(|l| l.contains(want)), "{}", p.dump());
    let s = read_json(&dir.join("o/summary.json"));
    assert_eq!(s["complete"], false);
    assert!(s["reason"].as_str().unwrap().contains(want), "{}", s["reason"]);
}

/// `docs/accuracy.md` is generated by `scripts/accuracy.sh`: its header, then
/// `docs/accuracy/notes.md` verbatim, then the studies' tables. An edit made to the generated
/// page alone is lost at the next regeneration, so the page must carry the notes as they are.
#[test]
fn the_accuracy_page_carries_its_notes_verbatim() {
    let page = std::fs::read_to_string(repo().join("docs/accuracy.md")).unwrap();
    let notes = std::fs::read_to_string(repo().join("docs/accuracy/notes.md")).unwrap();
    let start = page.find("\n\n## ").expect("docs/accuracy.md has no section after its header") + 2;
    let first_study = page.find("\n\n## beam-cells\n").unwrap_or(page.len());
    assert_eq!(
        &page[start..=first_study],
        notes,
        "docs/accuracy.md differs from docs/accuracy/notes.md between its header and its first study: \
         edit the notes and copy them in (scripts/accuracy.sh would drop the page's own edits)"
    );
}
