//! Quantities: a diagnostics.csv column reduced to one number (`COLUMN[:STAT|@T][=EXACT][/SCALE]`).
use super::diagnostics::Diagnostics;
use crate::case;

/// How a column is reduced to one number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stat {
    Final,
    Initial,
    Max,
    Min,
    MaxAbs,
    /// The value at a time, by linear interpolation in `t`.
    At(f64),
    /// The first local maximum (interior), refined by a parabola through the three rows.
    FirstMax,
}

pub(super) const STATS: &[&str] = &["final", "initial", "max", "min", "max_abs", "first_max"];

impl Stat {
    pub(super) fn parse(s: &str) -> Option<Stat> {
        Some(match s {
            "final" => Stat::Final,
            "initial" => Stat::Initial,
            "max" => Stat::Max,
            "min" => Stat::Min,
            "max_abs" => Stat::MaxAbs,
            "first_max" => Stat::FirstMax,
            _ => return None,
        })
    }
    fn label(&self) -> String {
        match self {
            Stat::Final => "final".into(),
            Stat::Initial => "initial".into(),
            Stat::Max => "max".into(),
            Stat::Min => "min".into(),
            Stat::MaxAbs => "max_abs".into(),
            Stat::FirstMax => "first_max".into(),
            Stat::At(t) => format!("at{t}"),
        }
    }
}

/// What a quantity's error is made relative to, for the 1 % / 0.1 % recommendations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scale {
    /// A fixed positive number, in the column's unit (`/0.15`; `/1` for a column that is
    /// already a fraction, like `mass_drift`).
    Value(f64),
    /// `|reference − the column's initial value|`: the change the quantity measures (a beam's
    /// deflection, a bar's elongation), from the reference run (or the finest run).
    Change,
}

/// One measured quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct Quantity {
    pub column: String,
    pub stat: Stat,
    pub exact: Option<f64>,
    /// Relative errors (and the recommendation) are reported only when set.
    pub scale: Option<Scale>,
}

pub(super) fn parse_scale(s: &str) -> Result<Scale, String> {
    let s = s.trim();
    if s == "change" {
        return Ok(Scale::Change);
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(Scale::Value(v)),
        _ => Err(format!("scale `{s}` is not allowed; give a finite number > 0 or `change`")),
    }
}

impl Quantity {
    /// `COLUMN[:STAT|@T][=EXACT][/SCALE]`, SCALE a number > 0 or `change`.
    pub fn parse(spec: &str) -> Result<Quantity, String> {
        let bad = |what: String| {
            format!("quantity `{spec}`: {what}; expected COLUMN[:STAT|@T][=EXACT][/SCALE] with STAT one of {} and SCALE a number > 0 or `change`", STATS.join(", "))
        };
        let (spec_body, scale) = match spec.rsplit_once('/') {
            Some((b, sc)) => (b, Some(parse_scale(sc).map_err(bad)?)),
            None => (spec, None),
        };
        let (body, exact) = match spec_body.split_once('=') {
            Some((b, e)) => {
                let v: f64 =
                    e.trim().parse().map_err(|_| bad(format!("exact value `{e}` is not a number")))?;
                if !v.is_finite() {
                    return Err(bad(format!("exact value `{e}` is not finite")));
                }
                (b, Some(v))
            }
            None => (spec_body, None),
        };
        let (column, stat) = if let Some((c, s)) = body.split_once(':') {
            let stat = Stat::parse(s.trim()).ok_or_else(|| {
                let hint = case::suggest(s.trim(), STATS)
                    .map(|h| format!(" (did you mean `{h}`?)"))
                    .unwrap_or_default();
                bad(format!("unknown statistic `{s}`{hint}"))
            })?;
            (c, stat)
        } else if let Some((c, t)) = body.split_once('@') {
            let t: f64 =
                t.trim().parse().map_err(|_| bad(format!("time `{t}` after `@` is not a number")))?;
            if !t.is_finite() {
                return Err(bad("the time after `@` is not finite".into()));
            }
            (c, Stat::At(t))
        } else {
            (body, Stat::Final)
        };
        let column = column.trim();
        if column.is_empty() || !column.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(bad(format!("`{column}` is not a column name")));
        }
        Ok(Quantity { column: column.to_string(), stat, exact, scale })
    }

    /// The quantity's name in study.csv and study.md, e.g. `phase_volume_final`.
    pub fn label(&self) -> String {
        format!("{}_{}", self.column, self.stat.label())
    }

    /// The column's first value (what `Scale::Change` measures the change from).
    pub(super) fn initial(&self, d: &Diagnostics) -> Option<f64> {
        Quantity { stat: Stat::Initial, ..self.clone() }.eval(d).ok()
    }

    /// The quantity from a diagnostics table, or why it cannot be had. Missing values (empty
    /// fields: a material point not found) are skipped by `max`, `min`, `max_abs` and
    /// `first_max`; `final`, `initial` and `@T` need the value at their time and are an error
    /// where it is missing, as is a column without any value.
    pub fn eval(&self, d: &Diagnostics) -> Result<f64, String> {
        let i = d
            .header
            .iter()
            .position(|h| *h == self.column)
            .ok_or_else(|| format!("no column `{}` in diagnostics.csv", self.column))?;
        let it = d.header.iter().position(|h| h == "t").ok_or("no column `t` in diagnostics.csv")?;
        if d.rows.is_empty() {
            return Err("diagnostics.csv has no rows".into());
        }
        let v: Vec<f64> = d.rows.iter().map(|r| r[i]).collect();
        let t: Vec<f64> = d.rows.iter().map(|r| r[it]).collect();
        let n = v.len();
        if v.iter().all(|x| x.is_nan()) {
            return Err(format!("column `{}` has no values", self.column));
        }
        let missing = |k: usize| format!("no value of `{}` at t = {} (row {k})", self.column, t[k]);
        let at = |k: usize| if v[k].is_nan() { Err(missing(k)) } else { Ok(v[k]) };
        let present = || v.iter().copied().filter(|x| !x.is_nan());
        let value = match self.stat {
            Stat::Final => at(n - 1)?,
            Stat::Initial => at(0)?,
            Stat::Max => present().fold(f64::NEG_INFINITY, f64::max),
            Stat::Min => present().fold(f64::INFINITY, f64::min),
            Stat::MaxAbs => present().map(|x| x.abs()).fold(0.0, f64::max),
            Stat::At(ta) => {
                if ta < t[0] - 1e-12 * t[n - 1].abs() || ta > t[n - 1] * (1.0 + 1e-12) + 1e-300 {
                    return Err(format!("t = {ta} is outside the run's times [{}, {}]", t[0], t[n - 1]));
                }
                let k = (1..n).find(|&k| t[k] >= ta).unwrap_or(n - 1);
                if k == 0 || t[k] == t[k - 1] {
                    at(k)?
                } else {
                    let s = ((ta - t[k - 1]) / (t[k] - t[k - 1])).clamp(0.0, 1.0);
                    // a row's own time needs only that row's value
                    if s >= 1.0 {
                        at(k)?
                    } else if s <= 0.0 {
                        at(k - 1)?
                    } else {
                        let (a, b) = (at(k - 1)?, at(k)?);
                        a + s * (b - a)
                    }
                }
            }
            Stat::FirstMax => {
                let (t, v): (Vec<f64>, Vec<f64>) =
                    t.iter().zip(&v).filter(|(_, x)| !x.is_nan()).map(|(a, b)| (*a, *b)).unzip();
                let n = v.len();
                let k = (1..n.saturating_sub(1))
                    .find(|&k| v[k] >= v[k - 1] && v[k] > v[k + 1])
                    .ok_or("no interior local maximum")?;
                parabola_peak([t[k - 1], t[k], t[k + 1]], [v[k - 1], v[k], v[k + 1]])
            }
        };
        Ok(value)
    }
}

/// The maximum of the parabola through three points (non-uniform abscissae); the middle value
/// if the parabola is degenerate or its vertex falls outside the bracket.
fn parabola_peak(t: [f64; 3], v: [f64; 3]) -> f64 {
    let (d1, d2) = (t[1] - t[0], t[2] - t[1]);
    if d1 <= 0.0 || d2 <= 0.0 {
        return v[1];
    }
    let s1 = (v[1] - v[0]) / d1;
    let s2 = (v[2] - v[1]) / d2;
    let a = (s2 - s1) / (t[2] - t[0]);
    if a >= 0.0 {
        return v[1];
    }
    // p(x) = v1 + b (x - t1) + a (x - t1)², b the slope at t1
    let b = s1 + a * d1;
    let x = -b / (2.0 * a);
    if x < -d1 || x > d2 {
        return v[1];
    }
    v[1] + b * x + a * x * x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantity_specs() {
        assert_eq!(
            Quantity::parse("phase_volume").unwrap(),
            Quantity { column: "phase_volume".into(), stat: Stat::Final, exact: None, scale: None }
        );
        assert_eq!(
            Quantity::parse("tip_y:first_max=-0.2").unwrap(),
            Quantity { column: "tip_y".into(), stat: Stat::FirstMax, exact: Some(-0.2), scale: None }
        );
        assert_eq!(Quantity::parse("xi_error_max@0.5").unwrap().stat, Stat::At(0.5));
        let e = Quantity::parse("phase_volume:maxx").unwrap_err();
        assert!(e.contains("`maxx`") && e.contains("did you mean `max`?"), "{e}");
        assert!(Quantity::parse("a:max=x").unwrap_err().contains("not a number"));
    }

    #[test]
    fn scales() {
        assert_eq!(Quantity::parse("mid_y:min/change").unwrap().scale, Some(Scale::Change));
        let q = Quantity::parse("mass_drift:max=0/1").unwrap();
        assert_eq!((q.exact, q.scale), (Some(0.0), Some(Scale::Value(1.0))));
        assert_eq!(Quantity::parse("right_x@0.3/0.5").unwrap().stat, Stat::At(0.3));
        assert!(Quantity::parse("a:max/-1").unwrap_err().contains("scale `-1` is not allowed"));
    }

    fn diag(t: &[f64], v: &[f64]) -> Diagnostics {
        Diagnostics {
            header: vec!["t".into(), "q".into()],
            rows: t.iter().zip(v).map(|(a, b)| vec![*a, *b]).collect(),
        }
    }

    #[test]
    fn statistics() {
        let d = diag(&[0.0, 1.0, 2.0, 3.0, 4.0], &[0.0, 3.0, 4.0, 3.0, 5.0]);
        let q = |s: &str| Quantity::parse(s).unwrap().eval(&d).unwrap();
        assert_eq!(q("q"), 5.0);
        assert_eq!(q("q:initial"), 0.0);
        assert_eq!(q("q:min"), 0.0);
        assert_eq!(q("q:max"), 5.0);
        assert_eq!(q("q@1.5"), 3.5);
        assert!((q("q:first_max") - 4.0).abs() < 1e-12);
        // a parabola sampled off its vertex: the peak is recovered exactly
        let t = [0.0, 0.3, 0.7, 1.0];
        let v: Vec<f64> = t.iter().map(|x| 2.0 - (x - 0.4f64).powi(2)).collect();
        let d = diag(&t, &v);
        assert!((Quantity::parse("q:first_max").unwrap().eval(&d).unwrap() - 2.0).abs() < 1e-12);
        assert!(Quantity::parse("q@2").unwrap().eval(&d).is_err());
    }

    #[test]
    fn missing_values_are_skipped_or_an_error_where_needed() {
        let nan = f64::NAN;
        let d = diag(&[0.0, 1.0, 2.0, 3.0, 4.0, 5.0], &[1.0, 3.0, nan, -6.0, 2.0, nan]);
        let q = |s: &str| Quantity::parse(s).unwrap().eval(&d);
        assert_eq!(q("q:max"), Ok(3.0));
        assert_eq!(q("q:min"), Ok(-6.0));
        assert_eq!(q("q:max_abs"), Ok(6.0));
        assert_eq!(q("q:initial"), Ok(1.0));
        assert_eq!(q("q@0.5"), Ok(2.0));
        assert_eq!(q("q@4"), Ok(2.0));
        // the value at the time is missing (never the last value found before it)
        assert_eq!(q("q").unwrap_err(), "no value of `q` at t = 5 (row 5)");
        assert_eq!(q("q@1.5").unwrap_err(), "no value of `q` at t = 2 (row 2)");
        assert_eq!(q("q@2").unwrap_err(), "no value of `q` at t = 2 (row 2)");
        assert_eq!(q("q@3"), Ok(-6.0));
        // over the rows with values: 1, 3, −6, 2
        let peak = q("q:first_max").unwrap();
        assert!((3.0..3.01).contains(&peak), "{peak}");
        let empty = diag(&[0.0, 1.0], &[nan, nan]);
        assert_eq!(Quantity::parse("q:max").unwrap().eval(&empty).unwrap_err(), "column `q` has no values");
    }
}
