//! The PETSc options of a run: where each came from (the command line, `PETSC_OPTIONS`, the
//! case file's `petsc:` section), the check for options that no solver object read, and the
//! diagnosis of an option value PETSc refused.
//!
//! The command line and `PETSC_OPTIONS` reach PETSc's options database at `PetscInitialize`;
//! the case file's options are then set only where the database has no value yet
//! ([`petsc::options_set_default`]), so an option given in several places has the command
//! line's value, else `PETSC_OPTIONS`', else the case file's.
use crate::case::PetscOptions;
use crate::error::Error;
use crate::petsc;

/// Where an option in PETSc's database came from (the first that has it wins, as in PETSc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    CommandLine,
    /// The `PETSC_OPTIONS` environment variable.
    Environment,
    CaseFile,
    /// None of the above: a `.petscrc`, an options file, `PETSC_OPTIONS_YAML`.
    Other,
}

/// One option: its name without the leading `-`, and its value (`None` for a flag).
type Opt = (String, Option<String>);

/// The PETSc options of a run, by where they were given.
#[derive(Debug, Clone, Default)]
pub struct OptionSources {
    command_line: Vec<Opt>,
    environment: Vec<Opt>,
    case: Vec<Opt>,
}

/// Splits PETSc-style arguments into options and their values, as PETSc does: a key is `-` (or
/// `--`) followed by a letter; the argument after a key is its value unless it is a key itself
/// (so `-ksp_gmres_restart -5` has the value `-5`).
pub fn parse_args(args: &[String]) -> Vec<Opt> {
    let key = |a: &str| {
        let body = a.strip_prefix("--").or_else(|| a.strip_prefix('-'))?;
        body.starts_with(|c: char| c.is_ascii_alphabetic()).then(|| body.to_string())
    };
    let mut out: Vec<Opt> = Vec::new();
    let mut it = args.iter().peekable();
    while let Some(a) = it.next() {
        let Some(name) = key(a) else { continue };
        let value = match it.peek() {
            Some(v) if key(v).is_none() => it.next().cloned(),
            _ => None,
        };
        out.push((name, value));
    }
    out
}

fn find<'a>(list: &'a [Opt], name: &str) -> Option<&'a Opt> {
    list.iter().find(|(n, _)| n.eq_ignore_ascii_case(name))
}

/// `-name value` (or `-name` for a flag).
fn shown(name: &str, value: Option<&str>) -> String {
    match value {
        Some(v) if !v.is_empty() => format!("-{name} {v}"),
        _ => format!("-{name}"),
    }
}

impl OptionSources {
    /// From the arguments PETSc got (`argv[1..]`), the value of `PETSC_OPTIONS`, and the case.
    pub fn new(command_line: &[String], environment: Option<&str>, case: &PetscOptions) -> OptionSources {
        let env: Vec<String> = environment.unwrap_or("").split_whitespace().map(String::from).collect();
        OptionSources {
            command_line: parse_args(command_line),
            environment: parse_args(&env),
            case: case
                .0
                .iter()
                .map(|(k, v)| (k.trim_start_matches('-').to_string(), (!v.is_empty()).then(|| v.clone())))
                .collect(),
        }
    }

    /// The sources of this process: PETSc's own copy of its arguments and `PETSC_OPTIONS`.
    pub fn of_process(case: &PetscOptions) -> Result<OptionSources, Error> {
        let args = petsc::initial_args()?;
        let env = std::env::var("PETSC_OPTIONS").ok();
        Ok(OptionSources::new(&args, env.as_deref(), case))
    }

    /// Where option `name` (without `-`) has its value from.
    pub fn source(&self, name: &str) -> Source {
        if find(&self.command_line, name).is_some() {
            Source::CommandLine
        } else if find(&self.environment, name).is_some() {
            Source::Environment
        } else if find(&self.case, name).is_some() {
            Source::CaseFile
        } else {
            Source::Other
        }
    }

    /// Every option of the command line, `PETSC_OPTIONS` and the case file once, with the value
    /// it has in PETSc's database.
    fn known(&self) -> Vec<Opt> {
        let mut out: Vec<Opt> = Vec::new();
        for o in self.command_line.iter().chain(&self.environment).chain(&self.case) {
            if find(&out, &o.0).is_none() {
                out.push(o.clone());
            }
        }
        out
    }

    /// The options given by the user for this run (command line, then `PETSC_OPTIONS`), as typed.
    fn user_options(&self) -> String {
        let mut parts = Vec::new();
        if !self.command_line.is_empty() {
            let o: Vec<String> = self.command_line.iter().map(|(n, v)| shown(n, v.as_deref())).collect();
            parts.push(format!("the command line's {}", o.join(" ")));
        }
        if !self.environment.is_empty() {
            let o: Vec<String> = self.environment.iter().map(|(n, v)| shown(n, v.as_deref())).collect();
            parts.push(format!("PETSC_OPTIONS' {}", o.join(" ")));
        }
        parts.join(" and ")
    }

    /// The option(s) PETSc's message `msg` refuses ([`refused_options`]; `read_since`: those
    /// read just before the error), each with its value and where it came from, or `None`.
    fn refused(&self, msg: &str, read_since: &[String]) -> Option<String> {
        let known = self.known();
        let culprits = refused_options(msg, &known, read_since);
        (!culprits.is_empty()).then(|| {
            culprits
                .iter()
                .map(|n| self.describe(n, find(&known, n).and_then(|(_, v)| v.as_deref())))
                .collect::<Vec<_>>()
                .join(" or ")
        })
    }

    /// Option `name` with `value`, and where it came from: `-snes_rtol gmres on the command
    /// line`, `petsc.snes_max_it = abc in the case file`. A command-line or `PETSC_OPTIONS`
    /// value that replaced the case file's says so.
    pub fn describe(&self, name: &str, value: Option<&str>) -> String {
        let overriding = match find(&self.case, name) {
            Some((k, v)) => format!(
                " (overriding petsc.{k}{} in the case file)",
                v.as_deref().map(|v| format!(" = {v}")).unwrap_or_default()
            ),
            None => String::new(),
        };
        match self.source(name) {
            Source::CommandLine => format!("{} on the command line{overriding}", shown(name, value)),
            Source::Environment => {
                format!("{} in the PETSC_OPTIONS environment variable{overriding}", shown(name, value))
            }
            Source::CaseFile => match value {
                Some(v) if !v.is_empty() => format!("petsc.{name} = {v} in the case file"),
                _ => format!("petsc.{name} in the case file"),
            },
            Source::Other => format!(
                "{} (not from the command line or the case file: from a .petscrc, an options file or PETSC_OPTIONS_YAML)",
                shown(name, value)
            ),
        }
    }
}

/// Options PETSc reads after the solver objects are set up, so that "unused" right after
/// set-up says nothing about them: viewers and converged-reason reports at the end of a solve
/// (`-ts_view`, `-snes_converged_reason`, `-ksp_view_mat`), monitors (`-ts_monitor`,
/// `-ksp_monitor_true_residual`) and the viewers and drawing windows they open, solver
/// packages' options at the factorization (`-mat_mumps_*`), sub-solvers at `PCSetUp`
/// (`-sub_*`, `-fieldsplit_*`, `-mg_levels_*`) and the field split's splits there
/// (`-pc_fieldsplit_0_fields`, `-pc_fieldsplit_1_fields_col`), Jacobian tests and colorings at the first
/// Jacobian, and PETSc's own at `PetscFinalize` (`-log_view`, `-options_left`).
pub fn read_late(name: &str) -> bool {
    const LATE_PREFIXES: [&str; 18] = [
        "mat_mumps_",
        "mat_superlu",
        "mat_umfpack_",
        "mat_cholmod_",
        "mat_klu_",
        "mat_strumpack_",
        "sub_",
        "fieldsplit_",
        "mg_levels_",
        "mg_coarse_",
        "redundant_",
        "options_",
        "snes_test_",
        "mat_fd_",
        "mat_coloring_",
        "ksp_compute_",
        "viewer_",
        "draw_",
    ];
    const LATE_NAMES: [&str; 7] =
        ["malloc_dump", "malloc_view", "objects_dump", "log_view", "memory_view", "help", "nox"];
    let name = name.to_ascii_lowercase();
    let split_fields = name.strip_prefix("pc_fieldsplit_").is_some_and(|rest| {
        let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
        digits > 0 && matches!(&rest[digits..], "_fields" | "_fields_col")
    });
    split_fields
        || LATE_PREFIXES.iter().any(|p| name.starts_with(p))
        || LATE_NAMES.contains(&name.as_str())
        || name.contains("_converged_reason")
        || name.contains("_monitor")
        || name.contains("_view")
}

/// What the unused-option check found: refusals (exit 2) and warnings (the run goes on).
#[derive(Debug, Default)]
pub struct Unused {
    pub refused: Vec<String>,
    pub warnings: Vec<String>,
}

/// Judges `unused`, the options no solver object has read once the stepper exists. One from
/// the command line (or `PETSC_OPTIONS`, or a file of PETSc's) is refused: a typo there must
/// not go unnoticed. One from the case file is a warning: a command-line choice (`-ksp_type
/// preonly` makes the case's `ksp_rtol` irrelevant) may be why nothing read it. Options read
/// later in a run ([`read_late`]) are not judged.
pub fn judge_unused(sources: &OptionSources, unused: &[Opt]) -> Unused {
    let mut found = Unused::default();
    for (name, value) in unused {
        if read_late(name) {
            continue;
        }
        let given = shown(name, value.as_deref());
        if sources.source(name) == Source::CaseFile {
            let why = match sources.user_options() {
                u if u.is_empty() => "it is misspelt or belongs to a solver this run does not use".to_string(),
                u => format!(
                    "{u} may have made it irrelevant, or it is misspelt or belongs to a solver this run does not use"
                ),
            };
            found.warnings.push(format!(
                "petsc.{name} in the case file ({given}) is not read by any solver object of this run, so it has no effect: {why} (rmt-petsc CASE -help lists the options each object reads); the run goes on"
            ));
        } else {
            found.refused.push(format!(
                "{}: no solver object of this run reads this PETSc option; check its spelling (rmt-petsc CASE -help lists the options each object reads) or remove it",
                sources.describe(name, value.as_deref())
            ));
        }
    }
    found
}

/// The options [`read_late`] exempts because PETSc reads them during the solves that are still
/// unread when the solves are over: converged reasons, monitors and viewers PETSc lacks
/// (`-snes_monitor_shrt`, or `-ts_converged_reason`, which PETSc 3.18 lacks), and the options of
/// sub-solvers, splits and solver packages that no object of the run had (`-fieldsplit_1_pc_type`
/// where the split is `fieldsplit_v_`, `-sub_pc_type` without block Jacobi, `-mat_mumps_*`
/// without MUMPS; given on the command line or in `PETSC_OPTIONS`: a case file's belong to its
/// solver, which the command line may have replaced): each had no effect. One warning each; the
/// options PETSc reads at `PetscFinalize` (`-log_view`, `-memory_view`, `-malloc_*`,
/// `-options_*`) and those of viewers' files and windows (`-viewer_*`, `-draw_*`) are not judged.
pub fn unread_at_end(sources: &OptionSources, unused: &[Opt]) -> Vec<String> {
    const NOT_JUDGED: [&str; 10] =
        ["log_", "memory_", "malloc_", "objects_", "options_", "saws_", "viewer_", "draw_", "help", "nox"];
    unused
        .iter()
        .filter(|(n, _)| {
            let n = n.to_ascii_lowercase();
            let reported = n.contains("_converged_reason") || n.contains("_monitor") || n.contains("_view");
            // a case file's sub-solver options belong to its solver, which the command line may
            // have replaced (`-pc_type lu` leaves its `sub_pc_type` unread): not judged
            let chosen = !matches!(sources.source(&n), Source::CaseFile);
            read_late(&n)
                && (reported || chosen)
                && !NOT_JUDGED.iter().any(|p| n.starts_with(p))
        })
        .map(|(n, v)| {
            format!(
                "{} was not read during the run, so it had no effect: nothing in this run reads it (check its spelling; it may belong to a solver or object this run does not use)",
                sources.describe(n, v.as_deref())
            )
        })
        .collect()
}

/// Whether `word` stands in `text` on its own: not inside a longer name or number (`lu` is not
/// in `value`; `1.5` is one word, and a sentence's final `.` ends one).
fn has_word(text: &str, word: &str) -> bool {
    if word.is_empty() {
        return false;
    }
    let inner = |c: char| c.is_alphanumeric() || matches!(c, '_' | '-' | '+' | '.');
    text.match_indices(word).any(|(i, _)| {
        let before = text[..i].chars().next_back();
        let mut after = text[i + word.len()..].chars();
        let next = after.next();
        let start = before.is_none_or(|c| !inner(c));
        let end = match next {
            None => true,
            Some('.') => !after.next().is_some_and(|c| c.is_alphanumeric()),
            Some(c) => !inner(c),
        };
        start && end
    })
}

/// The option names (`-name`, without the `-`) that `msg` mentions and that are among `known`.
fn named_in(msg: &str, known: &[Opt]) -> Vec<String> {
    let mut out = Vec::new();
    let chars: Vec<(usize, char)> = msg.char_indices().collect();
    for (j, &(i, c)) in chars.iter().enumerate() {
        let starts = c == '-'
            && chars.get(j + 1).is_some_and(|&(_, n)| n.is_ascii_alphabetic())
            && (j == 0 || !matches!(chars[j - 1].1, c if c.is_alphanumeric() || c == '_' || c == '-'));
        if !starts {
            continue;
        }
        let body: String =
            msg[i + 1..].chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
        if let Some((n, _)) = find(known, &body) {
            if !out.contains(n) {
                out.push(n.clone());
            }
        }
    }
    out
}

/// The options PETSc's message `msg` is about. Those it names (`Unknown option foo for
/// -ksp_norm_type`); else those whose value it quotes as a whole word (`Input string gmres has
/// no numeric value`), preferring the options read since `read_before` was taken (the one PETSc
/// refused was read just before the error; another option with the same value, such as the
/// case's `ksp_type: gmres`, usually was not yet) and, when the message is about a number or a
/// boolean, leaving out `*_type` options. Empty when no option can be identified.
pub fn refused_options(msg: &str, known: &[Opt], read_since: &[String]) -> Vec<String> {
    let named = named_in(msg, known);
    if !named.is_empty() {
        return named;
    }
    let mut by_value: Vec<String> = known
        .iter()
        .filter(|(_, v)| v.as_deref().is_some_and(|v| has_word(msg, v)))
        .map(|(n, _)| n.clone())
        .collect();
    let just_read: Vec<String> =
        by_value.iter().filter(|n| read_since.iter().any(|r| r.eq_ignore_ascii_case(n))).cloned().collect();
    if !just_read.is_empty() {
        by_value = just_read;
    }
    let lower = msg.to_ascii_lowercase();
    let scalar = ["numeric value", "integer value", "logical value", "real number", "not a number"]
        .iter()
        .any(|p| lower.contains(p));
    if scalar && by_value.len() > 1 {
        let not_types: Vec<String> = by_value.iter().filter(|n| !n.ends_with("_type")).cloned().collect();
        if !not_types.is_empty() {
            by_value = not_types;
        }
    }
    by_value
}

/// A PETSc error while the solver objects are created from their options is bad input (nothing
/// else happens there): a value of the wrong type or out of range, an unknown solver type, a
/// solver package that cannot do what was asked. Names the option PETSc refused and where it
/// came from; `unused_before` is the unused-option list taken just before the objects were
/// created.
pub fn option_error(sources: &OptionSources, unused_before: &[Opt], e: petsc::PetscError) -> Error {
    let msg = e.message.trim().trim_end_matches('.').to_string();
    let unused_now = petsc::options_unused().unwrap_or_default();
    let read_since: Vec<String> = unused_before
        .iter()
        .filter(|(n, _)| find(&unused_now, n).is_none())
        .map(|(n, _)| n.clone())
        .collect();
    let source = sources
        .refused(&msg, &read_since)
        .unwrap_or_else(|| "the PETSc options (case file `petsc:` section or command line)".to_string());
    Error::Input(format!(
        "{source}: PETSc refused it: {msg}; see rmt-petsc CASE -help for each option's allowed values"
    ))
}

/// A PETSc error during the run that is a refused option value, read only when the solve first
/// needed it (`mat_mumps_icntl_14 abc`, read at the first factorisation, after the output was
/// started): the option PETSc refused and where it came from, else `None` (the error is not an
/// option's, or names none the run was given).
pub fn refused_at_run(sources: &OptionSources, msg: &str) -> Option<String> {
    let lower = msg.to_ascii_lowercase();
    let about_a_value =
        ["input string", "unknown type", "unable to find requested"].iter().any(|p| lower.contains(p));
    if !about_a_value {
        return None;
    }
    sources.refused(msg, &[])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    fn case(pairs: &[(&str, &str)]) -> PetscOptions {
        PetscOptions(pairs.iter().map(|(k, v)| (format!("-{k}"), v.to_string())).collect())
    }

    /// tests/cases/translate.yaml's `petsc:` section.
    fn translate() -> PetscOptions {
        case(&[
            ("ksp_type", "gmres"),
            ("pc_type", "bjacobi"),
            ("sub_pc_type", "lu"),
            ("ksp_rtol", "1.0e-12"),
            ("snes_rtol", "1.0e-10"),
        ])
    }

    fn opt(n: &str, v: Option<&str>) -> Opt {
        (n.to_string(), v.map(String::from))
    }

    #[test]
    fn arguments_split_as_petsc_does() {
        let o = parse_args(&args("-ts_monitor -ksp_gmres_restart -5 --snes_rtol 1e-3 stray -x"));
        assert_eq!(
            o,
            [
                opt("ts_monitor", None),
                opt("ksp_gmres_restart", Some("-5")),
                opt("snes_rtol", Some("1e-3")),
                opt("x", None)
            ]
        );
    }

    #[test]
    fn the_command_line_wins_over_the_case_file() {
        let s = OptionSources::new(&args("-snes_rtol gmres"), Some("-ksp_rtol 1"), &translate());
        assert_eq!(s.source("snes_rtol"), Source::CommandLine);
        assert_eq!(s.source("ksp_rtol"), Source::Environment);
        assert_eq!(s.source("pc_type"), Source::CaseFile);
        assert_eq!(s.source("foo"), Source::Other);
        assert_eq!(
            s.describe("snes_rtol", Some("gmres")),
            "-snes_rtol gmres on the command line (overriding petsc.snes_rtol = 1.0e-10 in the case file)"
        );
        assert_eq!(s.describe("pc_type", Some("bjacobi")), "petsc.pc_type = bjacobi in the case file");
    }

    #[test]
    fn a_value_refused_at_the_first_solve_is_named() {
        let s = OptionSources::new(&args("-mat_mumps_icntl_14 abc"), None, &translate());
        let msg = "PETSc error 63: Argument out of range: Input string abc has no integer value (do not include . in it)";
        assert_eq!(refused_at_run(&s, msg).as_deref(), Some("-mat_mumps_icntl_14 abc on the command line"));
        // not an option's value, or no option with it
        assert_eq!(refused_at_run(&s, "PETSc error 76: Error in external library"), None);
        assert_eq!(refused_at_run(&s, "Input string xyz has no integer value"), None);
    }

    #[test]
    fn late_families_are_not_judged() {
        for n in [
            "snes_converged_reason",
            "ksp_converged_reason",
            "ts_converged_reason",
            "ts_monitor",
            "ts_adapt_monitor",
            "ksp_monitor_true_residual",
            "snes_linesearch_monitor",
            "log_view",
            "ts_view",
            "ksp_view_mat",
            "mat_mumps_icntl_14",
            "sub_ksp_converged_reason",
            "draw_pause",
            "pc_fieldsplit_0_fields",
            "pc_fieldsplit_12_fields_col",
            "fieldsplit_1_pc_gamg_threshold",
        ] {
            assert!(read_late(n), "{n}");
        }
        for n in [
            "snes_rtoll",
            "ksp_rtol",
            "ts_trajectory_type",
            "pc_type",
            "pc_fieldsplit_x_fields",
            "pc_fieldsplit_type",
        ] {
            assert!(!read_late(n), "{n}");
        }
    }

    #[test]
    fn an_unused_case_option_is_a_warning_a_command_line_one_is_refused() {
        let s =
            OptionSources::new(&args("-ksp_type preonly -pc_type lu -snes_rtoll 1e-3"), None, &translate());
        let u = judge_unused(
            &s,
            &[
                opt("ksp_rtol", Some("1.0e-12")),
                opt("snes_rtoll", Some("1e-3")),
                opt("snes_converged_reason", None),
            ],
        );
        assert_eq!(u.refused.len(), 1, "{u:?}");
        assert!(
            u.refused[0].starts_with("-snes_rtoll 1e-3 on the command line: no solver object"),
            "{}",
            u.refused[0]
        );
        assert_eq!(u.warnings.len(), 1, "{u:?}");
        let w = &u.warnings[0];
        assert!(w.starts_with("petsc.ksp_rtol in the case file (-ksp_rtol 1.0e-12) is not read"), "{w}");
        assert!(w.contains("-ksp_type preonly -pc_type lu"), "{w}");
        assert!(w.ends_with("the run goes on"), "{w}");
        // with nothing on the command line, the warning does not blame it
        let s = OptionSources::new(&[], None, &case(&[("ksp_tpye", "gmres")]));
        let u = judge_unused(&s, &[opt("ksp_tpye", Some("gmres"))]);
        assert!(u.refused.is_empty());
        assert!(u.warnings[0].contains("no effect: it is misspelt"), "{}", u.warnings[0]);
        // given in both places: the command line's, refused
        let s = OptionSources::new(&args("-foo_bar 2"), None, &case(&[("foo_bar", "1")]));
        let u = judge_unused(&s, &[opt("foo_bar", Some("2"))]);
        assert!(u.warnings.is_empty());
        assert!(
            u.refused[0].starts_with(
                "-foo_bar 2 on the command line (overriding petsc.foo_bar = 1 in the case file): no solver object"
            ),
            "{}",
            u.refused[0]
        );
    }

    #[test]
    fn late_options_still_unread_at_the_end_are_warned_of() {
        let s = OptionSources::new(
            &args(
                "-ts_converged_reason -snes_monitor_shrt -log_view -fieldsplit_1_pc_type gamg -draw_pause 0",
            ),
            None,
            &translate(),
        );
        let w = unread_at_end(
            &s,
            &[
                opt("ts_converged_reason", None),
                opt("snes_monitor_shrt", None),
                opt("log_view", None),
                opt("fieldsplit_1_pc_type", Some("gamg")),
                opt("draw_pause", Some("0")),
            ],
        );
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(w[2].starts_with("-fieldsplit_1_pc_type gamg on the command line was not read"), "{}", w[2]);
        assert!(
            w[0].starts_with("-ts_converged_reason on the command line was not read during the run"),
            "{}",
            w[0]
        );
        assert!(w[1].starts_with("-snes_monitor_shrt on the command line"), "{}", w[1]);
    }

    #[test]
    fn words_stand_alone() {
        assert!(has_word("Input string gmres has no numeric value", "gmres"));
        assert!(!has_word("Input string abc has no integer value", "lu"));
        assert!(has_word("Input string 1.5 has no integer value", "1.5"));
        assert!(!has_word("Input string 1.5 has no integer value", "1"));
        assert!(has_word("Unknown TSAdapt type \"foo\" given", "foo"));
        assert!(has_word("Unknown TS type: foo", "foo"));
        assert!(has_word("Unknown type foo.", "foo"));
        assert!(!has_word("Input string 1e-8x has no numeric value", "1e-8"));
    }

    /// PETSc 3.18's messages, as the runs print them.
    #[test]
    fn the_refused_option_is_found_from_petscs_message() {
        let known = |s: &OptionSources| s.known();
        // -snes_rtol gmres: the value is also the case's ksp_type, which was not read yet
        let s = OptionSources::new(&args("-snes_rtol gmres"), None, &translate());
        let m = "Argument out of range: Input string gmres has no numeric value";
        let read = vec!["ts_type".to_string(), "snes_rtol".to_string()];
        assert_eq!(refused_options(m, &known(&s), &read), ["snes_rtol"]);
        // and were it read already, the message is about a number: not a `*_type`
        let read = vec!["ksp_type".to_string(), "snes_rtol".to_string()];
        assert_eq!(refused_options(m, &known(&s), &read), ["snes_rtol"]);
        assert_eq!(refused_options(m, &known(&s), &[]), ["snes_rtol"]);
        // an integer from the case file; `lu` is not the `lu` in "value"
        let s = OptionSources::new(&[], None, &case(&[("pc_type", "lu"), ("snes_max_it", "abc")]));
        let m = "Argument out of range: Input string abc has no integer value (do not include . in it)";
        assert_eq!(refused_options(m, &known(&s), &[]), ["snes_max_it"]);
        let s = OptionSources::new(&args("-ts_max_snes_failures x"), None, &translate());
        let m = "Argument out of range: Input string x has no integer value (do not include . in it)";
        assert_eq!(refused_options(m, &known(&s), &[]), ["ts_max_snes_failures"]);
        // the message names the option
        let s = OptionSources::new(&args("-ksp_gmres_cgs_refinement_type foo"), None, &translate());
        let m = "Unknown option foo for -ksp_gmres_cgs_refinement_type. Available options: refine_never refine_ifneeded refine_always";
        assert_eq!(refused_options(m, &known(&s), &[]), ["ksp_gmres_cgs_refinement_type"]);
        // an unknown type
        let s = OptionSources::new(&args("-ts_type foo"), None, &translate());
        let m = "Unknown type. Check for miss-spelling or missing package: https://petsc.org/release/install/install/#external-packages: Unknown TS type: foo";
        assert_eq!(refused_options(m, &known(&s), &[]), ["ts_type"]);
        // nothing to go by
        let s = OptionSources::new(&args("-ksp_gmres_restart -5"), None, &translate());
        assert!(
            refused_options("Argument out of range: Restart must be positive", &known(&s), &[]).is_empty()
        );
    }
}
