//! Records build provenance for `summary.json` (the PETSc link itself lives in `petsc-sys`):
//! `RMT_GIT_VERSION` is `git describe --always --abbrev=12`, with `-dirty` appended when a
//! tracked file differs from HEAD (`git status --porcelain --untracked-files=no`, the same
//! meaning as `git describe --dirty`), or `unknown` outside a git checkout.
//!
//! A build with nothing changed must compile nothing, so this script never watches a file that
//! it or git writes. (`git describe --dirty` refreshes and rewrites `.git/index`; this script used
//! to watch `.git/index`, so every build reran it and recompiled the crate.) Git runs with
//! `GIT_OPTIONAL_LOCKS=0`, under which `git status` does not write the index, and the script
//! reruns only when
//! - HEAD, the branch ref it points to or `packed-refs` changes (a commit, a checkout, a reset),
//!   found through `git rev-parse --git-path`, so a linked worktree works too; or
//! - a file that goes into the binary changes (`src/`, `petsc-sys/`, `Cargo.toml`, `Cargo.lock`,
//!   this file): an edit that can make the tree dirty, after which the crate recompiles anyway.
//!
//! So `-dirty` describes the tracked files as they were at the last such change: an uncommitted
//! edit to a file that is not compiled (README.md, tests/, cases/) alone does not mark the version
//! dirty; one to a compiled file does, from the build that compiles it.
use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `git args...` in the package directory; its trimmed stdout if it succeeded.
fn git(args: &[&str]) -> Option<String> {
    Command::new("git")
        .args(args)
        .env("GIT_OPTIONAL_LOCKS", "0")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// Tells cargo to rerun this script when `path` changes. A path that does not exist would make
/// cargo rerun it on every build, so a missing file is not watched.
fn watch(path: &Path) {
    if path.exists() {
        println!("cargo:rerun-if-changed={}", path.display());
    }
}

fn main() {
    let root = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    for f in ["build.rs", "Cargo.toml", "Cargo.lock", "src", "petsc-sys"] {
        watch(&root.join(f));
    }

    let Some(describe) = git(&["describe", "--always", "--abbrev=12"]) else {
        println!("cargo:rustc-env=RMT_GIT_VERSION=unknown");
        return;
    };
    let dirty = match git(&["status", "--porcelain", "--untracked-files=no"]) {
        Some(changes) if !changes.is_empty() => "-dirty",
        _ => "",
    };
    println!("cargo:rustc-env=RMT_GIT_VERSION={describe}{dirty}");

    // `--git-path` gives the file's path in this checkout (a linked worktree keeps its HEAD in
    // its own git dir, the refs in the common one); relative paths are relative to `root`.
    let mut watched = vec!["HEAD".to_string(), "packed-refs".to_string()];
    if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
        watched.push(branch); // e.g. refs/heads/main; a detached HEAD has none
    }
    for name in watched {
        let Some(p) = git(&["rev-parse", "--git-path", &name]) else { continue };
        let p = root.join(p);
        match p.parent() {
            // a branch ref that is only in packed-refs (after `git pack-refs`): watch its
            // directory, where a commit writes it as a loose file
            Some(dir) if !p.exists() && name.starts_with("refs/") => watch(dir),
            _ => watch(&p),
        }
    }
}
