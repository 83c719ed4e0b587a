//! Per-step diagnostics (formulation §8): named columns, reduced over ranks.
use mpi::collective::{CommunicatorCollectives, SystemOperation};
use mpi::topology::SimpleCommunicator;

/// How a column combines over ranks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reduce {
    Sum,
    Min,
    Max,
    /// Already global (time, dt, iteration counts, wall time).
    None,
}

/// One row of `diagnostics.csv`: ordered, named values. NaN is a missing value (a material
/// point that is not found): an empty field in the CSV and `null` in JSON, never `NaN`.
#[derive(Debug, Clone, Default)]
pub struct Row {
    pub columns: Vec<(String, f64)>,
}

impl Row {
    pub fn push(&mut self, name: impl Into<String>, v: f64) {
        self.columns.push((name.into(), v));
    }
    pub fn get(&self, name: &str) -> Option<f64> {
        self.columns.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
    }
    pub fn header(&self) -> String {
        self.columns.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(",")
    }
    pub fn line(&self) -> String {
        self.columns.iter().map(|(_, v)| format_value(*v)).collect::<Vec<_>>().join(",")
    }
    pub fn to_json(&self) -> serde_json::Value {
        let map = self.columns.iter().map(|(n, v)| (n.clone(), json_number(*v))).collect();
        serde_json::Value::Object(map)
    }
}

/// Integers (step, iteration counts) as integers, everything else with 12 significant digits;
/// a missing value (NaN) as an empty field.
fn format_value(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v:.12e}")
    }
}

/// JSON has no NaN or infinity: write them as null rather than an invalid file.
pub fn json_number(v: f64) -> serde_json::Value {
    serde_json::Number::from_f64(v).map(serde_json::Value::Number).unwrap_or(serde_json::Value::Null)
}

/// Local partial values being reduced into a [`Row`].
pub struct Partial {
    values: Vec<(String, f64, Reduce)>,
    /// The denominators of the [`Partial::add_mean`] columns, by their index in `values`.
    denominators: Vec<(usize, f64)>,
}

impl Partial {
    pub fn new() -> Self {
        Partial { values: Vec::new(), denominators: Vec::new() }
    }
    pub fn add(&mut self, name: impl Into<String>, v: f64, how: Reduce) {
        self.values.push((name.into(), v, how));
    }
    /// A weighted mean over the ranks, `Σ num / Σ den`; missing (NaN) where `Σ den = 0`.
    pub fn add_mean(&mut self, name: impl Into<String>, num: f64, den: f64) {
        self.denominators.push((self.values.len(), den));
        self.add(name, num, Reduce::Sum);
    }
    /// Reduces every column over the communicator (one collective per kind of reduction).
    pub fn reduce(self, world: &SimpleCommunicator) -> Row {
        let pick = |r: Reduce| {
            let mut v = self.values.iter().filter(|c| c.2 == r).map(|c| c.1).collect::<Vec<f64>>();
            if r == Reduce::Sum {
                v.extend(self.denominators.iter().map(|d| d.1));
            }
            v
        };
        let mut out = std::collections::HashMap::new();
        for (how, op) in [
            (Reduce::Sum, SystemOperation::sum()),
            (Reduce::Min, SystemOperation::min()),
            (Reduce::Max, SystemOperation::max()),
        ] {
            let local = pick(how);
            if local.is_empty() {
                continue;
            }
            let mut global = vec![0.0; local.len()];
            world.all_reduce_into(&local[..], &mut global[..], op);
            out.insert(how as u8, global);
        }
        let mut idx = [0usize; 4];
        let mut row = Row::default();
        for (name, v, how) in &self.values {
            let value = match out.get(&(*how as u8)) {
                Some(g) => {
                    let i = &mut idx[*how as usize];
                    *i += 1;
                    g[*i - 1]
                }
                None => *v,
            };
            row.push(name.clone(), value);
        }
        if let Some(sums) = out.get(&(Reduce::Sum as u8)) {
            // the denominators follow the sums, in the order the means were added
            let first = sums.len() - self.denominators.len();
            for (k, (at, _)) in self.denominators.iter().enumerate() {
                let den = sums[first + k];
                row.columns[*at].1 = if den != 0.0 { row.columns[*at].1 / den } else { f64::NAN };
            }
        }
        row
    }
}

/// Per drive, `∫ w` and `∫ w v` over its material (`w` the drive's weight at a point: `H χ_R(ξ)`
/// Eulerian, `χ_R(X)` Lagrangian), reduced into the columns `drive<i>_vx`, `drive<i>_vy`: the
/// material's mean velocity (formulation §8). Both methods' diagnostics use it.
pub struct DrivenMotion(Vec<[f64; 3]>);

impl DrivenMotion {
    pub fn new(drives: usize) -> Self {
        DrivenMotion(vec![[0.0; 3]; drives])
    }
    /// The columns of `drives` drives, in the order [`DrivenMotion::add_to`] adds them.
    pub fn columns(drives: usize) -> impl Iterator<Item = String> {
        (0..drives).flat_map(|i| [format!("drive{i}_vx"), format!("drive{i}_vy")])
    }
    /// Adds a quadrature point of drive `i`: its weight times `jxw`, and the velocity there.
    pub fn add(&mut self, i: usize, w: f64, v: [f64; 2]) {
        let s = &mut self.0[i];
        *s = [s[0] + w, s[1] + w * v[0], s[2] + w * v[1]];
    }
    pub fn add_to(self, p: &mut Partial) {
        let names: Vec<String> = Self::columns(self.0.len()).collect();
        for (pair, [w, mx, my]) in names.chunks(2).zip(self.0) {
            p.add_mean(pair[0].clone(), mx, w);
            p.add_mean(pair[1].clone(), my, w);
        }
    }
}

impl Default for Partial {
    fn default() -> Self {
        Self::new()
    }
}

/// The end of a step's monitor, shared by the Eulerian and the Lagrangian drivers: append `row`
/// to diagnostics.csv (with the header before the first row; rank 0 only has the file), and
/// print the progress line when asked. `field` names the column shown as a range (`phi` or
/// `J`). Stops the run on a non-finite state, before anything non-finite is written.
pub fn record_step(
    csv: Option<&mut std::fs::File>,
    first: bool,
    row: &Row,
    progress: Option<(&str, i32, i32, f64)>,
) -> Result<(), String> {
    use std::io::Write;
    let (step, t, dt, wall) = (
        row.get("step").unwrap_or(0.0),
        row.get("t").unwrap_or(0.0),
        row.get("dt").unwrap_or(0.0),
        row.get("wall_s").unwrap_or(0.0),
    );
    if row.get("nonfinite") == Some(1.0) {
        return Err(format!("non-finite values in the state at t = {t:.6e}, step {step}"));
    }
    if let Some(f) = csv {
        // A row is whole or absent: one write of the whole line; a failed write (a full disk,
        // `ulimit -f`) is cut off again, so the file ends with the last whole row.
        use std::io::Seek;
        let io = |e: std::io::Error| format!("diagnostics.csv: {e}");
        let mut text = String::new();
        if first {
            text.push_str(&row.header());
            text.push('\n');
        }
        text.push_str(&row.line());
        text.push('\n');
        let end = f.seek(std::io::SeekFrom::End(0)).map_err(io)?;
        if let Err(e) = f.write_all(text.as_bytes()) {
            let _ = f.set_len(end);
            return Err(io(e));
        }
    }
    if let Some((field, newton, linear, t_end)) = progress {
        let eta = if t > 0.0 { wall / t * (t_end - t).max(0.0) } else { f64::NAN };
        let (lo, hi) = (
            row.get(&format!("{field}_min")).unwrap_or(f64::NAN),
            row.get(&format!("{field}_max")).unwrap_or(f64::NAN),
        );
        println!(
            "step {:6}  t {t:.4e}  dt {dt:.3e}  newton {newton:3}  ksp {linear:5}  {field} [{lo:+.4}, {hi:.4}]  wall {wall:7.2}s  eta {eta:7.1}s",
            step as i64
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_values_are_empty_fields_and_null() {
        let mut row = Row::default();
        row.push("step", 3.0);
        row.push("tip_x", f64::NAN);
        row.push("tip_found", 0.0);
        row.push("t", 0.25);
        assert_eq!(row.header(), "step,tip_x,tip_found,t");
        assert_eq!(row.line(), "3,,0,2.500000000000e-1");
        assert_eq!(row.to_json()["tip_x"], serde_json::Value::Null);
    }
}
