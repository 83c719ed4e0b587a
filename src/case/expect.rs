//! `expect:`: the results a case states it gives (issue 16, item 8). Each entry names a
//! quantity of the run's `summary.json` or `diagnostics.csv` and either a value with a
//! tolerance or a range; the run measures each at its end and reports it in `summary.json`
//! (`expectations`), and `scripts/check_cases.sh` runs every shipped case and fails on any
//! expectation that does not hold. So the numbers `cases/README.md` quotes are checked by a
//! command.

use super::*;
use std::path::Path;

/// One expected result of a run. Give `value` and `tolerance`, or `min` and/or `max`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expectation {
    /// What is measured. Required. One of: a number of `summary.json` (`steps`,
    /// `rejected_steps`, `snes_failures`, `newton_iterations`, `linear_iterations`, `t_final`,
    /// `cells`, `dofs`); a column of its `final` or `initial` row (`final.phase_volume`); a
    /// manufactured solution's error (`mms.phi.l2`, `mms.v.h1`, ...); an adaptive run's
    /// `adaptations.count` or `adaptations.mass_change`; or a column of `diagnostics.csv`
    /// reduced over the run's rows, `max(C)`, `min(C)`, `first(C)` or `last(C)`, where `C` is a
    /// column or the difference of two (`max(total_energy - external_work)`).
    pub quantity: String,
    /// Expected value (the quantity's unit). With `tolerance`; finite.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    /// Largest allowed |measured − value|. With `value`; finite and >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// Smallest allowed measured value. Without `value`; finite; <= `max`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Largest allowed measured value. Without `value`; finite.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// The method whose runs the expectation is about: `eulerian` or `lagrangian` (a run with
    /// the other method, `--set solver.method=...`, neither checks nor reports it). Default:
    /// `eulerian`.
    #[serde(default, skip_serializing_if = "is_eulerian")]
    pub method: Method,
}

fn is_eulerian(m: &Method) -> bool {
    *m == Method::Eulerian
}

impl Case {
    /// The expectations a run of this case checks: those of its `solver.method`.
    pub fn run_expectations(&self) -> Vec<Expectation> {
        let method = if self.material.is_some() { self.solver.method } else { Method::Eulerian };
        self.expect.iter().filter(|e| e.method == method).cloned().collect()
    }
}

/// The summary numbers an expectation may name by themselves.
pub const SUMMARY_NUMBERS: &[&str] = &[
    "steps",
    "rejected_steps",
    "snes_failures",
    "newton_iterations",
    "linear_iterations",
    "t_final",
    "cells",
    "dofs",
];

/// The reductions of a diagnostics column over the rows.
pub const REDUCTIONS: &[&str] = &["max", "min", "first", "last"];

/// A parsed quantity.
#[derive(Debug, Clone, PartialEq)]
enum Quantity {
    /// A dotted path into summary.json.
    Summary(Vec<String>),
    /// `reduction(a)` or `reduction(a - b)` over diagnostics.csv.
    Rows { reduction: String, a: String, b: Option<String> },
}

fn parse_quantity(q: &str) -> Option<Quantity> {
    let q = q.trim();
    if let Some((reduction, rest)) = q.split_once('(') {
        let inner = rest.strip_suffix(')')?;
        let reduction = reduction.trim().to_string();
        let (a, b) = match inner.split_once(" - ") {
            Some((a, b)) => (a.trim().to_string(), Some(b.trim().to_string())),
            None => (inner.trim().to_string(), None),
        };
        let name = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        return (REDUCTIONS.contains(&reduction.as_str()) && name(&a) && b.as_deref().is_none_or(name))
            .then_some(Quantity::Rows { reduction, a, b });
    }
    let path: Vec<String> = q.split('.').map(str::to_string).collect();
    path.iter().all(|p| !p.is_empty()).then_some(Quantity::Summary(path))
}

impl Expectation {
    /// Checks the form of the quantity and the bounds. `key` is e.g. `expect[0]`; `mms` and
    /// `adaptive` tell whether the run has those summary entries.
    pub fn validate(&self, key: &str, mms: bool, adaptive: bool) -> Result<(), CaseError> {
        let form = || {
            CaseError::new(
                format!("{key}.quantity"),
                format!(
                    "{:?} is not allowed; give a summary number ({}), final.COLUMN, \
                     initial.COLUMN, mms.FIELD.NORM, adaptations.count, adaptations.mass_change, \
                     or REDUCTION(COLUMN) / REDUCTION(COLUMN - COLUMN) with REDUCTION one of {}",
                    self.quantity,
                    SUMMARY_NUMBERS.join(", "),
                    REDUCTIONS.join(", ")
                ),
            )
        };
        match parse_quantity(&self.quantity).ok_or_else(form)? {
            Quantity::Summary(p) => {
                let ok = match p[0].as_str() {
                    "final" | "initial" => p.len() == 2,
                    "mms" => p.len() == 3,
                    "adaptations" => p.len() == 2 && matches!(p[1].as_str(), "count" | "mass_change"),
                    n => p.len() == 1 && SUMMARY_NUMBERS.contains(&n),
                };
                if !ok {
                    return Err(form());
                }
                let missing = match p[0].as_str() {
                    "mms" if !mms => Some("the case has no `mms:`"),
                    "adaptations" if !adaptive => Some("the mesh does not adapt (no `mesh.adapt`)"),
                    _ => None,
                };
                if let Some(why) = missing {
                    return Err(CaseError::new(
                        format!("{key}.quantity"),
                        format!("{:?} is not allowed; {why}", self.quantity),
                    ));
                }
            }
            Quantity::Rows { .. } => {}
        }
        let k = |n: &str| format!("{key}.{n}");
        for (n, v) in
            [("value", self.value), ("tolerance", self.tolerance), ("min", self.min), ("max", self.max)]
        {
            if let Some(v) = v {
                check_finite(&k(n), v)?;
            }
        }
        match (self.value, self.tolerance, self.min, self.max) {
            (Some(_), Some(t), None, None) => check_non_negative(&k("tolerance"), t),
            (None, None, Some(lo), Some(hi)) if lo > hi => Err(CaseError::new(
                k("min"),
                format!("{} is not allowed; must be <= {} = {}", fmt_num(lo), k("max"), fmt_num(hi)),
            )),
            (None, None, lo, hi) if lo.is_some() || hi.is_some() => Ok(()),
            _ => Err(CaseError::new(
                key,
                "give `value` and `tolerance`, or `min` and/or `max` (not both kinds)",
            )),
        }
    }

    /// The diagnostics columns the quantity reads (to be checked against the run's columns).
    fn columns(&self) -> Vec<String> {
        match parse_quantity(&self.quantity) {
            Some(Quantity::Rows { a, b, .. }) => std::iter::once(a).chain(b).collect(),
            Some(Quantity::Summary(p)) if matches!(p[0].as_str(), "final" | "initial") => vec![p[1].clone()],
            _ => vec![],
        }
    }

    /// Whether `measured` meets the expectation (NaN never does).
    pub fn holds(&self, measured: f64) -> bool {
        if !measured.is_finite() {
            return false;
        }
        match (self.value, self.tolerance) {
            (Some(v), Some(t)) => (measured - v).abs() <= t,
            _ => self.min.is_none_or(|lo| measured >= lo) && self.max.is_none_or(|hi| measured <= hi),
        }
    }
}

/// Refuses an expectation that names a diagnostics column the run does not write. `columns` are
/// the run's (`crate::run::diagnostics_columns`).
pub fn check_expect_columns(case: &Case, columns: &[String]) -> Result<(), CaseError> {
    let applies = case.run_expectations();
    for (i, e) in case.expect.iter().enumerate().filter(|(_, e)| applies.contains(e)) {
        if let Some(c) = e.columns().into_iter().find(|c| !columns.contains(c)) {
            let hint = super::describe::suggest(&c, &columns.iter().map(String::as_str).collect::<Vec<_>>())
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
            return Err(CaseError::new(
                format!("expect[{i}].quantity"),
                format!(
                    "{:?} is not allowed; this run's diagnostics.csv has no column `{c}`{hint}; its \
                     columns: {}",
                    e.quantity,
                    columns.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

/// A diagnostics.csv read by [`read_csv`]: its header and rows.
pub type Table = (Vec<String>, Vec<Vec<f64>>);

/// Measures the expectations of a run that has ended: `summary` its summary.json (as written),
/// `rows` its diagnostics.csv ([`read_csv`]; `None` if unreadable). One entry each: the
/// quantity, what was expected, the measured value (`null` when not measurable) and `pass`.
pub fn evaluate(
    expect: &[Expectation],
    summary: &serde_json::Value,
    rows: Option<&Table>,
) -> serde_json::Value {
    let list: Vec<serde_json::Value> = expect
        .iter()
        .map(|e| {
            let measured = measure(e, summary, rows);
            let mut entry = serde_json::to_value(e).unwrap_or_default();
            entry["measured"] = measured.filter(|m| m.is_finite()).into();
            entry["pass"] = measured.is_some_and(|m| e.holds(m)).into();
            entry
        })
        .collect();
    serde_json::Value::Array(list)
}

/// The header and rows of diagnostics.csv (an empty field is NaN).
pub fn read_csv(path: &Path) -> Option<Table> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut lines = text.lines();
    let header: Vec<String> = lines.next()?.split(',').map(str::to_string).collect();
    let rows = lines
        .filter(|l| l.split(',').count() == header.len())
        .map(|l| l.split(',').map(|x| x.trim().parse::<f64>().unwrap_or(f64::NAN)).collect())
        .collect();
    Some((header, rows))
}

fn measure(e: &Expectation, summary: &serde_json::Value, rows: Option<&Table>) -> Option<f64> {
    match parse_quantity(&e.quantity)? {
        Quantity::Summary(p) => p.iter().try_fold(summary, |v, k| v.get(k))?.as_f64(),
        Quantity::Rows { reduction, a, b } => {
            let (header, rows) = rows?;
            let col = |n: &str| header.iter().position(|h| h == n);
            let (ia, ib) = (col(&a)?, b.as_deref().map(col));
            let values: Vec<f64> = rows
                .iter()
                .map(|r| match ib {
                    Some(Some(j)) => r[ia] - r[j],
                    Some(None) => f64::NAN,
                    None => r[ia],
                })
                .collect();
            if values.iter().any(|v| v.is_nan()) {
                return Some(f64::NAN);
            }
            match reduction.as_str() {
                "max" => values.iter().copied().reduce(f64::max),
                "min" => values.iter().copied().reduce(f64::min),
                "first" => values.first().copied(),
                _ => values.last().copied(),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::test_cases::*;

    #[test]
    fn expectations_are_checked_and_measured() {
        let c = parse(VALID, "t", &s(&["expect=[{quantity: max(phi_max), min: 0.9, max: 1.05}]"])).unwrap();
        assert_eq!(c.expect[0].max, Some(1.05));
        let bad: &[(&str, &str)] = &[
            (
                "expect=[{quantity: mean(phi_max), max: 1}]",
                "expect[0].quantity: \"mean(phi_max)\" is not allowed; give a summary number \
                 (steps, rejected_steps, snes_failures, newton_iterations, linear_iterations, \
                 t_final, cells, dofs), final.COLUMN, initial.COLUMN, mms.FIELD.NORM, \
                 adaptations.count, adaptations.mass_change, or REDUCTION(COLUMN) / \
                 REDUCTION(COLUMN - COLUMN) with REDUCTION one of max, min, first, last",
            ),
            ("expect=[{quantity: steps}]", "expect[0]: give `value` and `tolerance`, or `min` and/or `max` (not both kinds)"),
            (
                "expect=[{quantity: steps, value: 3, tolerance: 1, max: 4}]",
                "expect[0]: give `value` and `tolerance`, or `min` and/or `max` (not both kinds)",
            ),
            ("expect=[{quantity: steps, value: 3, tolerance: -1}]", "expect[0].tolerance: -1 is not allowed; must be >= 0"),
            ("expect=[{quantity: steps, min: 3, max: 1}]", "expect[0].min: 3 is not allowed; must be <= expect[0].max = 1"),
            ("expect=[{quantity: mms.phi.l2, max: 1}]", "expect[0].quantity: \"mms.phi.l2\" is not allowed; the case has no `mms:`"),
            ("expect=[{quantity: stpes, max: 1}]", "expect[0].quantity: \"stpes\" is not allowed; give a summary number (steps, rejected_steps, snes_failures, newton_iterations, linear_iterations, t_final, cells, dofs), final.COLUMN, initial.COLUMN, mms.FIELD.NORM, adaptations.count, adaptations.mass_change, or REDUCTION(COLUMN) / REDUCTION(COLUMN - COLUMN) with REDUCTION one of max, min, first, last"),
            ("expect=[{quantity: steps, valeu: 1}]", "expect[0].valeu: unknown key `valeu`; did you mean `value`? allowed: quantity, value, tolerance, min, max, method"),
        ];
        for (set, want) in bad {
            assert_eq!(err(VALID, &[set]), *want, "{set}");
        }
        let cols: Vec<String> = ["step", "t", "phi_max", "phi_min"].iter().map(|s| s.to_string()).collect();
        let c = parse(VALID, "t", &s(&["expect=[{quantity: 'max(phi_mx - phi_min)', max: 1}]"])).unwrap();
        assert_eq!(
            check_expect_columns(&c, &cols).unwrap_err().to_string(),
            "expect[0].quantity: \"max(phi_mx - phi_min)\" is not allowed; this run's \
             diagnostics.csv has no column `phi_mx` (did you mean `phi_max`?); its columns: step, \
             t, phi_max, phi_min"
        );
        // an expectation of the Eulerian run is not the Lagrangian run's
        let m = parse(
            MECH,
            "m",
            &s(&["expect=[{quantity: max(phi_max), max: 1}, {quantity: steps, max: 9, method: lagrangian}]"]),
        )
        .unwrap();
        assert_eq!(m.run_expectations().len(), 1);
        assert_eq!(m.run_expectations()[0].quantity, "max(phi_max)");
        let l = parse(
            MECH,
            "m",
            &s(&[
                "expect=[{quantity: max(phi_max), max: 1}, {quantity: steps, max: 9, method: lagrangian}]",
                "solver.method=lagrangian",
                "bodies=[{rectangle: {lower: [-0.1, 0.4], upper: [1.0, 0.6]}}]",
                "drives=[]",
                "points=[]",
            ]),
        )
        .unwrap();
        assert_eq!(l.run_expectations().len(), 1);
        assert_eq!(l.run_expectations()[0].quantity, "steps");
        let lag_cols: Vec<String> = ["step", "t", "mass"].iter().map(|s| s.to_string()).collect();
        assert!(check_expect_columns(&l, &lag_cols).is_ok(), "phi_max is the Eulerian run's");
        // measured from a summary and a diagnostics.csv
        let dir = std::env::temp_dir().join(format!("rmt-expect-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let csv = dir.join("diagnostics.csv");
        std::fs::write(&csv, "step,t,phi_max,phi_min\n0,0,1.0,0.0\n1,0.5,1.02,-0.01\n2,1,1.01,-0.03\n")
            .unwrap();
        let summary = serde_json::json!({"steps": 2, "final": {"phi_max": 1.01}});
        let e = |q: &str, lo: f64, hi: f64| Expectation {
            quantity: q.into(),
            value: None,
            tolerance: None,
            min: Some(lo),
            max: Some(hi),
            method: Method::Eulerian,
        };
        let list = [
            e("max(phi_max)", 1.0, 1.03),
            e("min(phi_min)", -0.02, 0.0),
            e("max(phi_max - phi_min)", 1.039, 1.041),
            e("last(t)", 1.0, 1.0),
            e("final.phi_max", 1.0, 1.01),
            Expectation {
                quantity: "steps".into(),
                value: Some(3.0),
                tolerance: Some(0.5),
                min: None,
                max: None,
                method: Method::Eulerian,
            },
            e("final.nothing", 0.0, 1.0),
        ];
        let out = evaluate(&list, &summary, read_csv(&csv).as_ref());
        let pass: Vec<bool> = out.as_array().unwrap().iter().map(|x| x["pass"].as_bool().unwrap()).collect();
        assert_eq!(pass, [true, false, true, true, true, false, false]);
        assert_eq!(out[1]["measured"], serde_json::json!(-0.03));
        assert_eq!(out[5]["measured"], serde_json::json!(2.0));
        assert_eq!(out[6]["measured"], serde_json::Value::Null);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
