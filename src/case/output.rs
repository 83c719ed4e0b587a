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
}

impl Default for Output {
    /// Placeholders for `dir` and `interval` (resolved while parsing), `fields: true`.
    fn default() -> Self {
        Output { dir: PathBuf::new(), interval: 0.0, fields: true }
    }
}

impl Output {
    /// Checks the output interval and directory. `key` is `output`.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        if self.dir.as_os_str().is_empty() {
            return Err(CaseError::new(
                format!("{key}.dir"),
                "an empty path is not allowed; must name a directory",
            ));
        }
        check_positive(&format!("{key}.interval"), self.interval)
    }
}
