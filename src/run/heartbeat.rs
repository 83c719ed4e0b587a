//! `summary.json` while a run is alive: rewritten atomically (rank 0) before the first step,
//! every [`HEARTBEAT_S`] seconds of wall clock after a step, at each checkpoint and at the end,
//! with `updated_at`, `pid` and `host`, so that a run that died (its `updated_at` old, its pid
//! gone) can be told from a live one.
use crate::error::Error;
use serde_json::Value;
use std::path::PathBuf;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Seconds between two heartbeats of a running run.
pub const HEARTBEAT_S: u64 = 10;

/// The current UTC time as `YYYY-MM-DDThh:mm:ssZ`.
pub fn now_utc() -> String {
    let s = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (s.div_euclid(86_400), s.rem_euclid(86_400));
    // civil from days (H. Hinnant's algorithm)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z", rem / 3600, rem % 3600 / 60, rem % 60)
}

/// Rank 0's writer of `summary.json` during the run.
#[derive(Clone)]
pub struct Heartbeat {
    path: PathBuf,
    /// The summary as written before the first step (`complete: false`, `reason: running`).
    base: Value,
    last: Instant,
}

impl Heartbeat {
    pub fn new(path: PathBuf, base: Value) -> Heartbeat {
        Heartbeat { path, base, last: Instant::now() }
    }

    /// Writes the summary with `progress` (`t`, `step`, the last checkpoint) and a fresh
    /// `updated_at`.
    pub fn write(&mut self, progress: Value) -> Result<(), Error> {
        let mut v = self.base.clone();
        if let Value::Object(m) = &mut v {
            m.insert("updated_at".into(), now_utc().into());
            m.insert("progress".into(), progress);
        }
        self.last = Instant::now();
        write_reserving(&self.path, &v)
    }

    /// The final reason of a run that ended without its summary (an error, a panic).
    pub fn finish(&mut self, complete: bool, reason: &str) -> Result<(), Error> {
        let mut v = self.base.clone();
        if let Value::Object(m) = &mut v {
            m.insert("complete".into(), complete.into());
            m.insert("reason".into(), reason.into());
            m.insert("updated_at".into(), now_utc().into());
        }
        write_reserving(&self.path, &v).or_else(|e| overwrite_in_place(&self.path, &v).map_err(|_| e))
    }

    /// Whether a heartbeat is due.
    pub fn due(&self) -> bool {
        self.last.elapsed() >= Duration::from_secs(HEARTBEAT_S)
    }
}

/// Room kept at the end of a running run's `summary.json` (JSON allows trailing white space):
/// on a full disk, the final reason is written over the file in place, into blocks it has.
const RESERVE: usize = 4096;

fn text(v: &Value) -> Result<String, Error> {
    serde_json::to_string_pretty(v).map_err(|e| Error::Io(format!("summary.json: {e}")))
}

/// `summary.json` written atomically, with [`RESERVE`] bytes of white space after it.
fn write_reserving(path: &std::path::Path, v: &Value) -> Result<(), Error> {
    let t = format!("{}\n{}", text(v)?, " ".repeat(RESERVE));
    crate::output::write_atomically(path, t.as_bytes())
        .map_err(|e| Error::Io(format!("{}: {e}", path.display())))
}

/// `v` written over `path` in place, padded to the file's length, when it fits (the atomic
/// write needs new blocks, which a full disk does not have).
fn overwrite_in_place(path: &std::path::Path, v: &Value) -> Result<(), Error> {
    use std::os::unix::fs::FileExt;
    let io = |e: std::io::Error| Error::Io(format!("{}: {e}", path.display()));
    let f = std::fs::OpenOptions::new().write(true).open(path).map_err(io)?;
    let len = f.metadata().map_err(io)?.len() as usize;
    let mut t = text(v)?;
    if t.len() + 1 > len {
        return Err(Error::Io(format!("{}: no room for the final reason", path.display())));
    }
    t.push('\n');
    t.push_str(&" ".repeat(len - t.len()));
    f.write_all_at(t.as_bytes(), 0).map_err(io)
}

#[cfg(test)]
mod tests {
    /// When the atomic write cannot be made (here its temporary name is taken by a directory;
    /// on a full disk it has no blocks), the final reason goes over the file in place.
    #[test]
    fn the_final_reason_fits_in_the_running_summarys_room() {
        let dir = std::env::temp_dir().join(format!("rmt-hb-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("summary.json");
        let mut hb =
            super::Heartbeat::new(path.clone(), serde_json::json!({"complete": false, "reason": "running"}));
        hb.write(serde_json::json!({"t": 0.0})).unwrap();
        std::fs::create_dir_all(dir.join("summary.tmp").join("x")).unwrap();
        hb.finish(false, "error: diagnostics.csv: No space left on device").unwrap();
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(v["reason"], "error: diagnostics.csv: No space left on device");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn utc_time_has_the_iso_form() {
        let t = super::now_utc();
        assert_eq!(t.len(), 20, "{t}");
        assert!(t.starts_with("20") && t.ends_with('Z') && &t[10..11] == "T", "{t}");
    }
}
