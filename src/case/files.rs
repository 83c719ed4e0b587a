//! A case file is data (issue 14, item 6): the PETSc options of its `petsc:` section may write
//! files only inside the run's output directory, and may not open windows or connections or
//! start programs. The same options on the command line are the user's own and pass as given.
//!
//! PETSc writes files through its viewers: `-X_view`, `-X_monitor`, `-log_view` and their kin
//! take a viewer `[type][:file[:format[:mode]]]` (`ascii:snes.txt`, `binary:A.bin`,
//! `:log.txt`); a few take a file name alone (`-info FILE[:classes]`, `-log_trace FILE`,
//! `-ts_monitor_solution_vtk FILE-%03D.vtu`). Without a file a viewer writes to stdout (ascii)
//! or to a file of its own in the working directory (`binary` → `binaryoutput`), or opens a
//! window (`draw`) or a connection (`socket`, `saws`, `glvis`).

use super::*;
use std::path::{Component, Path, PathBuf};

/// Viewer types PETSc 3.18 knows (`PetscViewerType`), as the first field of a viewer option.
const VIEWER_TYPES: &[&str] = &[
    "",
    "ascii",
    "binary",
    "draw",
    "hdf5",
    "vtk",
    "socket",
    "saws",
    "glvis",
    "matlab",
    "mathematica",
    "vu",
    "adios",
    "adios2",
    "exodusii",
    "cgns",
    "pythonviewer",
    "string",
];

/// Viewer types that, without a file, open a window or a network connection.
const NOT_A_FILE: &[&str] = &["draw", "socket", "saws", "glvis", "matlab", "mathematica", "pythonviewer"];

/// Options that start a program (a debugger) or a terminal: never from a case file.
const STARTS_PROGRAMS: &[&str] = &[
    "start_in_debugger",
    "on_error_attach_debugger",
    "debug_terminal",
    "on_error_emacs",
    "stop_for_debugger",
];

/// Whether option `name` (without `-`, lower case) is one of those that take a viewer or a file:
/// viewers and monitors, drawing, PETSc's logs and traces, `-info`, `-history`, the viewers'
/// own file names.
fn takes_target(name: &str) -> bool {
    name.contains("view")
        || name.contains("monitor")
        || name.contains("draw")
        || name.starts_with("log_")
        || matches!(name, "info" | "history")
}

/// `path` made absolute (against the working directory) with `.` and `..` resolved lexically.
fn lexical(path: &Path) -> PathBuf {
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(path)
    };
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// Whether `file` lies inside the directory `dir` (lexically: symbolic links are not followed).
pub fn inside_dir(file: &Path, dir: &Path) -> bool {
    let (f, d) = (lexical(file), lexical(dir));
    f != d && f.starts_with(&d)
}

impl PetscOptions {
    /// Refuses the options that would write outside `out_dir`, open a window or a connection,
    /// or start a program. `key` is `petsc`; the error names the option as `petsc.-name`.
    pub fn validate_targets(&self, key: &str, out_dir: &Path) -> Result<(), CaseError> {
        for (k, v) in &self.0 {
            let name = k.trim_start_matches('-').to_ascii_lowercase();
            let refuse = |why: String| {
                CaseError::new(
                    format!("{key}.{k}"),
                    format!(
                        "{} is not allowed in a case file: {why}; a case file's PETSc options may \
                         write only inside output.dir ({}); give it on the command line instead",
                        if v.is_empty() { "this option".to_string() } else { format!("{v:?}") },
                        out_dir.display()
                    ),
                )
            };
            if STARTS_PROGRAMS.contains(&name.as_str()) {
                return Err(refuse("it starts a debugger or a terminal".into()));
            }
            if !takes_target(&name) {
                continue;
            }
            if name.contains("draw") {
                return Err(refuse(
                    "it opens a drawing window (and `-draw_save` writes images into the working \
                     directory)"
                        .into(),
                ));
            }
            // a flag, a number or a boolean: no target (stdout, or a count)
            if v.is_empty() || v.parse::<f64>().is_ok() || matches!(v.as_str(), "true" | "false") {
                continue;
            }
            let mut fields = v.split(':');
            let first = fields.next().unwrap_or("");
            let (kind, file) = if VIEWER_TYPES.contains(&first.to_ascii_lowercase().as_str()) {
                (first.to_ascii_lowercase(), fields.next().unwrap_or(""))
            } else {
                // a file name alone (`-info FILE:classes`, `-log_trace FILE`)
                (String::new(), first)
            };
            if file.is_empty() || file == "stdout" || file == "stderr" {
                match kind.as_str() {
                    "" | "ascii" | "string" => continue,
                    k if NOT_A_FILE.contains(&k) => {
                        return Err(refuse(format!("the `{k}` viewer opens a window or a connection")))
                    }
                    k => {
                        return Err(refuse(format!(
                            "the `{k}` viewer without a file name writes a file of its own name \
                             into the working directory (give `{k}:PATH` with PATH inside \
                             output.dir)"
                        )))
                    }
                }
            }
            if !inside_dir(Path::new(file), out_dir) {
                return Err(refuse(format!("it writes {file}, which is outside output.dir")));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::case::parse;
    use crate::case::test_cases::*;

    #[test]
    fn case_file_petsc_options_write_only_into_the_output_dir() {
        // VALID's output.dir is out/translate-disc
        let refused = [
            (
                "petsc.snes_view=ascii:/tmp/x.txt",
                "petsc.-snes_view: \"ascii:/tmp/x.txt\" is not allowed in a case file: it writes \
                 /tmp/x.txt, which is outside output.dir; a case file's PETSc options may write only \
                 inside output.dir (out/translate-disc); give it on the command line instead",
            ),
            (
                "petsc.log_view=':../log.txt'",
                "petsc.-log_view: \":../log.txt\" is not allowed in a case file: it writes \
                 ../log.txt, which is outside output.dir; a case file's PETSc options may write \
                 only inside output.dir (out/translate-disc); give it on the command line instead",
            ),
            (
                "petsc.ts_view_solution=binary",
                "petsc.-ts_view_solution: \"binary\" is not allowed in a case file: the `binary` \
                 viewer without a file name writes a file of its own name into the working \
                 directory (give `binary:PATH` with PATH inside output.dir); a case file's PETSc \
                 options may write only inside output.dir (out/translate-disc); give it on the \
                 command line instead",
            ),
            (
                "petsc.ksp_monitor=draw",
                "petsc.-ksp_monitor: \"draw\" is not allowed in a case file: the `draw` viewer \
                 opens a window or a connection; a case file's PETSc options may write only inside \
                 output.dir (out/translate-disc); give it on the command line instead",
            ),
            (
                "petsc.ts_monitor_draw_solution=",
                "petsc.-ts_monitor_draw_solution: this option is not allowed in a case file: it \
                 opens a drawing window (and `-draw_save` writes images into the working \
                 directory); a case file's PETSc options may write only inside output.dir \
                 (out/translate-disc); give it on the command line instead",
            ),
            (
                "petsc.info=/etc/x",
                "petsc.-info: \"/etc/x\" is not allowed in a case file: it writes /etc/x, which is \
                 outside output.dir; a case file's PETSc options may write only inside output.dir \
                 (out/translate-disc); give it on the command line instead",
            ),
            (
                "petsc.start_in_debugger=",
                "petsc.-start_in_debugger: this option is not allowed in a case file: it starts a \
                 debugger or a terminal; a case file's PETSc options may write only inside \
                 output.dir (out/translate-disc); give it on the command line instead",
            ),
        ];
        for (set, want) in refused {
            assert_eq!(err(VALID, &[set]), want, "{set}");
        }
        // the output directory itself is no file; a sibling with the same prefix is outside
        assert!(err(VALID, &["petsc.snes_view=ascii:out/translate-disc"]).contains("outside"));
        assert!(err(VALID, &["petsc.snes_view=ascii:out/translate-disc2/x"]).contains("outside"));
        for ok in [
            "petsc.snes_view=",
            "petsc.log_view=",
            "petsc.snes_view=ascii::ascii_info_detail",
            "petsc.ksp_monitor=ascii",
            "petsc.snes_view=ascii:out/translate-disc/snes.txt",
            "petsc.ksp_view_mat=binary:out/translate-disc/sub/../A.bin",
            "petsc.log_view=':out/translate-disc/log.txt'",
            "petsc.ts_monitor_solution_vtk=out/translate-disc/u-%03D.vtu",
            "petsc.snes_monitor=",
        ] {
            assert!(parse(VALID, "t", &s(&[ok])).is_ok(), "{ok}: {:?}", parse(VALID, "t", &s(&[ok])));
        }
        // with another output.dir, the same target is outside
        assert!(err(VALID, &["output.dir=elsewhere", "petsc.snes_view=ascii:out/translate-disc/s.txt"])
            .contains(
            "outside output.dir; a case file's PETSc options may write only inside output.dir (elsewhere)"
        ));
    }

    #[test]
    fn a_name_stays_inside_out() {
        for name in ["../x", "a/b", "a\\b", ".."] {
            assert_eq!(
                err(VALID, &[&format!("name='{name}'")]),
                format!(
                    "name: {name:?} is not allowed; must not contain a path separator (/ or \\) \
                     or `..` (the default output.dir is out/<name>)"
                )
            );
        }
    }
}
