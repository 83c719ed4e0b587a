//! The output directory's lock: one run at a time writes into a directory.
//!
//! `DIR/.rmt-petsc.lock` is created exclusively (`O_CREAT | O_EXCL`) by rank 0 and holds the
//! owner's pid, host and start time; it is removed when the run ends (any way the process can
//! observe). A second run into the directory is refused (exit 2) naming the owner. A lock left
//! by a process that died without removing it (SIGKILL, a crash) is taken over when its host is
//! this host and its pid is no longer running an rmt-petsc; a lock from another host is never
//! judged stale (its process cannot be seen from here): remove it by hand.
use std::io::Write;
use std::path::{Path, PathBuf};

/// The lock file's name inside the output directory.
pub const LOCK_FILE: &str = ".rmt-petsc.lock";

/// A held lock; dropping it removes the file.
#[derive(Debug)]
pub struct OutputLock {
    path: PathBuf,
}

/// Who holds a lock, as its file says.
#[derive(Debug, Clone, PartialEq)]
struct Owner {
    pid: i32,
    host: String,
    since: String,
}

fn parse(text: &str) -> Option<Owner> {
    let v: serde_json::Value = serde_json::from_str(text).ok()?;
    Some(Owner {
        pid: v.get("pid")?.as_i64()? as i32,
        host: v.get("host")?.as_str()?.to_string(),
        since: v.get("since").and_then(|s| s.as_str()).unwrap_or("?").to_string(),
    })
}

/// Whether `pid` on this host is an rmt-petsc process (a reused pid is not the owner).
fn runs_rmt_petsc(pid: i32) -> bool {
    if !crate::petsc::signals::process_alive(pid) {
        return false;
    }
    match std::fs::read(format!("/proc/{pid}/cmdline")) {
        Ok(cmd) => String::from_utf8_lossy(&cmd).contains("rmt-petsc") || cmd.is_empty(),
        // no /proc: trust the pid
        Err(_) => true,
    }
}

impl OutputLock {
    /// Takes the lock of `dir` (which exists) for this process.
    pub fn acquire(dir: &Path) -> Result<OutputLock, String> {
        let path = dir.join(LOCK_FILE);
        let me = Owner {
            pid: std::process::id() as i32,
            host: crate::petsc::signals::hostname(),
            since: super::heartbeat::now_utc(),
        };
        let text = serde_json::json!({"pid": me.pid, "host": me.host, "since": me.since}).to_string();
        // two attempts: the second after removing a stale lock
        for _ in 0..2 {
            match std::fs::OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut f) => {
                    f.write_all(text.as_bytes())
                        .and_then(|_| f.sync_all())
                        .map_err(|e| format!("output.dir: cannot write {}: {e}", path.display()))?;
                    return Ok(OutputLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let held = std::fs::read_to_string(&path).ok().and_then(|t| parse(&t));
                    match held {
                        Some(o) if o.host == me.host && !runs_rmt_petsc(o.pid) => {
                            eprintln!(
                                "warning: output.dir: taking over the lock of {} left by pid {} on {} \
                                 (since {}), which is no longer running",
                                dir.display(),
                                o.pid,
                                o.host,
                                o.since
                            );
                            std::fs::remove_file(&path).map_err(|e| {
                                format!("output.dir: cannot remove the stale lock {}: {e}", path.display())
                            })?;
                        }
                        Some(o) => {
                            return Err(format!(
                                "output.dir: {} is in use by another run (pid {} on host {}, since {}); \
                                 wait for it to end or choose another --out (a lock left by a run that \
                                 died on another host must be removed by hand: {})",
                                dir.display(),
                                o.pid,
                                o.host,
                                o.since,
                                path.display()
                            ))
                        }
                        None => {
                            return Err(format!(
                                "output.dir: {} is locked by {}, which cannot be read as a lock \
                                 (pid, host); remove it if no run is using the directory",
                                dir.display(),
                                path.display()
                            ))
                        }
                    }
                }
                Err(e) => return Err(format!("output.dir: cannot create {}: {e}", path.display())),
            }
        }
        Err(format!("output.dir: {} is locked by another run starting at the same time", dir.display()))
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lock_names_its_owner() {
        let o = parse(r#"{"pid": 42, "host": "n1", "since": "2026-01-01T00:00:00Z"}"#).unwrap();
        assert_eq!(o, Owner { pid: 42, host: "n1".into(), since: "2026-01-01T00:00:00Z".into() });
        assert_eq!(parse("garbage"), None);
    }

    #[test]
    fn a_dead_owners_lock_is_taken_over_and_another_hosts_refuses() {
        let dir = std::env::temp_dir().join(format!("rmt-lock-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let held = OutputLock::acquire(&dir).unwrap();
        drop(held);
        assert!(!dir.join(LOCK_FILE).exists(), "dropping the lock removes it");
        // a dead pid on this host: taken over
        let host = crate::petsc::signals::hostname();
        std::fs::write(dir.join(LOCK_FILE), format!(r#"{{"pid": 2147483646, "host": "{host}"}}"#)).unwrap();
        let l = OutputLock::acquire(&dir).unwrap();
        drop(l);
        // another host's lock: refused, naming pid and host
        std::fs::write(dir.join(LOCK_FILE), r#"{"pid": 7, "host": "elsewhere", "since": "x"}"#).unwrap();
        let e = OutputLock::acquire(&dir).unwrap_err();
        assert!(e.contains("pid 7 on host elsewhere"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
