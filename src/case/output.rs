//! `output:`: output directory, interval and fields.

use super::*;
use std::path::PathBuf;

/// Default `output.interval` as a fraction of `time.t_end`.
pub const DEFAULT_OUTPUT_FRACTION: f64 = 0.1;

/// Output of fields and reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Output directory (relative paths are relative to the working directory).
    /// Default: `out/<name>`; non-empty. (Resolved while parsing.)
    #[serde(default)]
    pub dir: PathBuf,
    /// Time between field outputs, in s. Default: `t_end` / 10; finite and > 0. The final
    /// state is always written. (Resolved while parsing; the serde default 0 is a placeholder.)
    #[serde(default)]
    pub interval: f64,
    /// Whether to write the fields (`fields.h5` / `fields.xmf`). Default: true.
    #[serde(default = "default_true")]
    pub fields: bool,
    /// Simulated time between checkpoints (s) that `--restart` continues from. Optional; > 0
    /// and at least `time.t_end` / [`MAX_CHECKPOINTS`]. Each holds BDF2's history, so that a
    /// restart from it repeats the uninterrupted run (README "Checkpoint and restart").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_interval: Option<f64>,
    /// Wall-clock seconds between checkpoints (taken after the step that passes the mark, all
    /// ranks at the same step). Optional; at least [`MIN_CHECKPOINT_WALL_S`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_wall_s: Option<f64>,
}

/// The most checkpoints `output.checkpoint_interval` may ask for over `time.t_end`.
pub const MAX_CHECKPOINTS: f64 = 10_000.0;
/// The shortest `output.checkpoint_wall_s` (s): a checkpoint gathers the state on rank 0.
pub const MIN_CHECKPOINT_WALL_S: f64 = 1.0;

impl Default for Output {
    /// Placeholders for `dir` and `interval` (resolved while parsing), `fields: true`.
    fn default() -> Self {
        Output {
            dir: PathBuf::new(),
            interval: 0.0,
            fields: true,
            checkpoint_interval: None,
            checkpoint_wall_s: None,
        }
    }
}

impl Output {
    /// Checks the output interval, the checkpoint intervals and the directory. `key` is
    /// `output`.
    pub fn validate(&self, key: &str, t_end: f64) -> Result<(), CaseError> {
        if self.dir.as_os_str().is_empty() {
            return Err(CaseError::new(
                format!("{key}.dir"),
                "an empty path is not allowed; must name a directory",
            ));
        }
        check_positive(&format!("{key}.interval"), self.interval)?;
        if let Some(dt) = self.checkpoint_interval {
            let k = format!("{key}.checkpoint_interval");
            check_positive(&k, dt)?;
            if dt < t_end / MAX_CHECKPOINTS {
                return Err(CaseError::new(
                    k,
                    format!(
                        "{} is not allowed; must be at least time.t_end / {MAX_CHECKPOINTS} = {} \
                         (at most {MAX_CHECKPOINTS} checkpoints)",
                        fmt_num(dt),
                        fmt_num(t_end / MAX_CHECKPOINTS)
                    ),
                ));
            }
        }
        if let Some(w) = self.checkpoint_wall_s {
            let k = format!("{key}.checkpoint_wall_s");
            check_finite(&k, w)?;
            if w < MIN_CHECKPOINT_WALL_S {
                return Err(CaseError::new(
                    k,
                    format!(
                        "{} is not allowed; must be at least {MIN_CHECKPOINT_WALL_S} (seconds)",
                        fmt_num(w)
                    ),
                ));
            }
        }
        Ok(())
    }
}
