//! The command line: `rmt-petsc case.yaml [--out DIR] [--set key.path=value ...] [PETSc options]`
//! and `rmt-petsc check case.yaml`.
use crate::run::{load_case, run, RunOptions};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

const AFTER_HELP: &str = "\
PETSc options follow the case file and rmt-petsc's own options (or come after `--`); they \
override the case file's `petsc:` section. Examples:
  mpirun -n 2 rmt-petsc cases/translate_disc.yaml
  rmt-petsc cases/rotate_disc.yaml --set mesh.refine=1 --out out/fine -ts_monitor -snes_converged_reason
  rmt-petsc check cases/rotate_disc.yaml --set time.t_end=2

Outputs in the output directory: fields.h5 + fields.xmf (open fields.xmf in ParaView),
diagnostics.csv (one row per accepted step), summary.json (\"complete\": true only for a run
that reached t_end). SIGTERM, SIGINT or SIGUSR1 end a run after its current step with a
checkpoint in DIR/checkpoint; `rmt-petsc CASE.yaml --restart DIR` continues it on any number of
ranks. Exit codes: 0 success, 1 run failure or interrupted by a signal (summary.json says which),
2 bad input (including an output directory in use by another run).";

#[derive(Parser, Debug)]
#[command(name = "rmt-petsc", version, about = "Eulerian finite-strain solids: phase field + reference map on a fixed grid (PETSc)", after_help = AFTER_HELP, args_conflicts_with_subcommands = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Validate a case and print it fully resolved (defaults filled in), without running.
    Check(CaseArgs),
    /// Convergence / work–precision study: ladders of runs, errors, orders (see `study --help`).
    Study(crate::study::StudyArgs),
}

#[derive(Args, Debug, Clone)]
pub struct CaseArgs {
    /// The case file (YAML).
    pub case: PathBuf,
    /// Override a case value: `--set mesh.refine=2`, `--set bodies.0.disc.radius=0.2`,
    /// `--set petsc.pc_type=lu` (the value is YAML). Repeatable.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub sets: Vec<String>,
}

#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// The case file (YAML) to run.
    pub case: Option<PathBuf>,
    /// Output directory (overrides `output.dir`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Override a case value (see `check --help`). Repeatable.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub sets: Vec<String>,
    /// No per-step progress lines.
    #[arg(long, short)]
    pub quiet: bool,
    /// Continue the run whose output directory is DIR from its last checkpoint, on any number
    /// of ranks (README "Checkpoint and restart"); the case may differ only in `time.t_end`,
    /// `output.*`, the Newton control (`solver.reuse_jacobian`, `solver.rebuild_by_cost`) and
    /// PETSc options.
    #[arg(long, value_name = "DIR")]
    pub restart: Option<PathBuf>,
}

/// Splits argv into rmt-petsc's arguments and PETSc's. rmt-petsc's own options (`--out`,
/// `--set`, `-q`/`--quiet`, `-h`/`--help`, `-V`/`--version`) are recognised wherever they stand;
/// PETSc's start at `--` or at the first other single-dash option, and take the values that
/// follow them.
pub fn split_args(args: &[String]) -> (Vec<String>, Vec<String>) {
    let program = args.first().cloned().unwrap_or_else(|| "rmt-petsc".into());
    let (mut mine, mut petsc) = (vec![program.clone()], vec![program]);
    let takes_value = |a: &str| a == "--out" || a == "--set" || a == "--restart";
    let own_flag = |a: &str| matches!(a, "-q" | "--quiet" | "-h" | "--help" | "-V" | "--version");
    let mut in_petsc = false;
    let mut it = args.iter().skip(1).peekable();
    while let Some(a) = it.next() {
        if a == "--" {
            petsc.extend(it.cloned());
            break;
        }
        if takes_value(a) {
            mine.push(a.clone());
            mine.extend(it.next().cloned());
            continue;
        }
        if own_flag(a) || a.starts_with("--out=") || a.starts_with("--set=") || a.starts_with("--restart=") {
            mine.push(a.clone());
            continue;
        }
        let petsc_style = a.starts_with('-')
            && !a.starts_with("--")
            && a.len() > 1
            && a.as_bytes()[1].is_ascii_alphabetic();
        in_petsc |= petsc_style;
        if in_petsc {
            petsc.push(a.clone());
        } else {
            mine.push(a.clone());
        }
    }
    (mine, petsc)
}

/// One BLAS thread (and one OpenMP thread) per MPI rank, unless the user set
/// `OPENBLAS_NUM_THREADS` (or `OMP_NUM_THREADS`): the ranks already fill the cores, and BLAS
/// threads on top of them (OpenBLAS starts one per core it may run on, under `mpirun --bind-to
/// none` or without mpirun) only compete with the other ranks. The variables are set for child
/// processes (`study` runs); this process's libraries read them before `main`, so their setters
/// are called as well.
fn one_thread_per_rank() {
    if std::env::var_os("OPENBLAS_NUM_THREADS").is_none() {
        std::env::set_var("OPENBLAS_NUM_THREADS", "1");
        crate::petsc::threads::set_openblas_threads(1);
    }
    // The OpenMP runtime (of CHOLMOD and SuperLU_DIST, and of an OpenMP build of OpenBLAS).
    if std::env::var_os("OMP_NUM_THREADS").is_none() {
        std::env::set_var("OMP_NUM_THREADS", "1");
        crate::petsc::threads::set_omp_threads(1);
    }
}

/// The whole program; returns the process exit code.
pub fn main(args: Vec<String>) -> i32 {
    if std::env::var_os("SCOTCH_PTHREAD_NUMBER").is_none() {
        // PT-Scotch can deadlock in DMPlexDistribute with its own threads.
        std::env::set_var("SCOTCH_PTHREAD_NUMBER", "1");
    }
    one_thread_per_rank();
    if args.get(1).map(String::as_str) == Some("study") {
        return crate::study::main(&args);
    }
    let (mine, petsc_args) = split_args(&args);
    let cli = match Cli::try_parse_from(&mine) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    if let Some(Command::Study(_)) = cli.command {
        unreachable!("`study` is dispatched before the argument split");
    }
    if let Some(Command::Check(c)) = cli.command {
        let opts = RunOptions { case_path: c.case, sets: c.sets, ..Default::default() };
        // PETSc reads the options as the run would, so that check refuses the values it refuses
        // (MPI and PETSc start only when there are options to read)
        let checked = load_case(&opts).and_then(|case| {
            let any = !case.petsc.0.is_empty()
                || petsc_args.len() > 1
                || std::env::var_os("PETSC_OPTIONS").is_some();
            if !any {
                return Ok(case);
            }
            let rt = crate::petsc::Runtime::init(&petsc_args).map_err(crate::error::Error::Run)?;
            let r = crate::run::check_petsc_options(&case);
            drop(rt);
            r.map(|_| case)
        });
        return match checked {
            Ok(case) => {
                print!("{}{}", case.to_yaml(), case.estimate().report());
                0
            }
            Err(e) => {
                eprintln!("error: {e}");
                e.exit_code()
            }
        };
    }
    let Some(case_path) = cli.run.case else {
        eprintln!("error: no case file given; usage: rmt-petsc CASE.yaml [--out DIR] [--set KEY=VALUE ...] [PETSc options] (see --help)");
        return 2;
    };
    let opts = RunOptions {
        case_path,
        out: cli.run.out,
        sets: cli.run.sets,
        progress: !cli.run.quiet,
        restart: cli.run.restart,
    };
    // MPI first, PETSc second (the runtime drops them in reverse order).
    let rt = match crate::petsc::Runtime::init(&petsc_args) {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("error: {e}");
            return 1;
        }
    };
    // after PETSc's own handlers, which these replace for SIGTERM, SIGINT and SIGUSR1
    if let Err(e) = crate::petsc::signals::install() {
        eprintln!("error: cannot install the signal handlers: {e}");
        return 1;
    }
    let world = rt.world();
    use mpi::topology::Communicator;
    let rank = world.rank();
    let result = load_case(&opts).and_then(|case| run(&world, &case, opts.progress, opts.restart.as_deref()));
    let code = match result {
        Ok(r) if r.complete => {
            if rank == 0 && opts.progress {
                println!("done: {} (results in {})", r.reason, r.out_dir.display());
            }
            0
        }
        Ok(r) => {
            if rank == 0 {
                eprintln!(
                    "error: run incomplete: {} (last good state and diagnostics in {})",
                    r.reason,
                    r.out_dir.display()
                );
            }
            1
        }
        Err(e) => {
            if rank == 0 {
                eprintln!("error: {e}");
            }
            e.exit_code()
        }
    };
    if code != 0 {
        // A failed run ends without PetscFinalize and MPI_Finalize: a field file that HDF5
        // could not write (a full disk, `ulimit -f`) stays open in HDF5, whose own cleanup in
        // MPI_Finalize then crashes (SIGSEGV, exit 139 instead of 1). Its results are written.
        use std::io::Write;
        let _ = std::io::stdout().flush();
        let _ = std::io::stderr().flush();
        std::process::exit(code);
    }
    drop(world);
    drop(rt);
    code
}

#[cfg(test)]
mod tests {
    use super::split_args;

    fn split(s: &str) -> (Vec<String>, Vec<String>) {
        split_args(&s.split_whitespace().map(String::from).collect::<Vec<_>>())
    }

    #[test]
    fn own_options_are_found_anywhere() {
        let (m, p) =
            split("rmt case.yaml -ts_type beuler --out dir -snes_monitor -q --set a.b=1 -pc_type lu");
        assert_eq!(m, ["rmt", "case.yaml", "--out", "dir", "-q", "--set", "a.b=1"]);
        assert_eq!(p, ["rmt", "-ts_type", "beuler", "-snes_monitor", "-pc_type", "lu"]);
    }

    #[test]
    fn double_dash_hands_the_rest_to_petsc() {
        let (m, p) = split("rmt case.yaml -- -q -x 1");
        assert_eq!(m, ["rmt", "case.yaml"]);
        assert_eq!(p, ["rmt", "-q", "-x", "1"]);
    }

    #[test]
    fn check_subcommand_is_ours() {
        let (m, p) = split("rmt check case.yaml --set time.dt=-1");
        assert_eq!(m, ["rmt", "check", "case.yaml", "--set", "time.dt=-1"]);
        assert_eq!(p, ["rmt"]);
    }
}
