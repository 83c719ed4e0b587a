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
        super::write_json(&self.path, &v)
    }

    /// The final reason of a run that ended without its summary (an error, a panic).
    pub fn finish(&mut self, complete: bool, reason: &str) -> Result<(), Error> {
        let mut v = self.base.clone();
        if let Value::Object(m) = &mut v {
            m.insert("complete".into(), complete.into());
            m.insert("reason".into(), reason.into());
            m.insert("updated_at".into(), now_utc().into());
        }
        super::write_json(&self.path, &v)
    }

    /// Whether a heartbeat is due.
    pub fn due(&self) -> bool {
        self.last.elapsed() >= Duration::from_secs(HEARTBEAT_S)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn utc_time_has_the_iso_form() {
        let t = super::now_utc();
        assert_eq!(t.len(), 20, "{t}");
        assert!(t.starts_with("20") && t.ends_with('Z') && &t[10..11] == "T", "{t}");
    }
}
