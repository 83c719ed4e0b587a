//! A diagnostics.csv: its header and rows.
use std::path::Path;

/// A diagnostics.csv.
#[derive(Debug, Clone)]
pub struct Diagnostics {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Diagnostics {
    pub fn read(path: &Path) -> Result<Diagnostics, String> {
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .ok_or_else(|| format!("{} is empty", path.display()))?
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let mut rows = Vec::new();
        for (i, l) in lines.enumerate() {
            if l.trim().is_empty() {
                continue;
            }
            let r: Vec<f64> = l.split(',').map(|x| x.trim().parse::<f64>().unwrap_or(f64::NAN)).collect();
            if r.len() != header.len() {
                return Err(format!(
                    "{} line {}: {} columns, the header has {}",
                    path.display(),
                    i + 2,
                    r.len(),
                    header.len()
                ));
            }
            rows.push(r);
        }
        Ok(Diagnostics { header, rows })
    }
}
