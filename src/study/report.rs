//! The study's report: study.csv, study.md (tables, observed orders, recommendations).
use super::quantity::Quantity;
use super::runner::RunRecord;
use super::spec::{Ladder, Reference, Study};
use crate::case::Case;
use std::fmt::Write as _;

pub(super) fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map(|x| x.to_string()).unwrap_or_else(|| "?".into())
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn num(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.10e}"),
        _ => String::new(),
    }
}

pub(super) fn write_csv(study: &Study, results: &[Vec<RunRecord>]) -> String {
    let mut s = String::from(
        "ladder,k,key,value,h,status,reason,run_dir,dofs,cells,wall_s,elapsed_s,steps,newton_its",
    );
    for q in &study.quantities {
        let l = q.label();
        let _ = write!(s, ",{l},{l}_ref,{l}_error,{l}_rel_error");
    }
    s.push('\n');
    for (l, recs) in study.ladders.iter().zip(results) {
        for r in recs {
            let _ = write!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{},{:.4},{},{}",
                csv_field(&l.name),
                r.k,
                csv_field(&l.keys.join("+")),
                csv_field(&l.value_label(r.k)),
                num(Some(r.h)),
                if r.ok { "ok" } else { "failed" },
                csv_field(&r.reason),
                csv_field(&r.dir.display().to_string()),
                r.dofs.map(|x| x.to_string()).unwrap_or_default(),
                r.cells.map(|x| x.to_string()).unwrap_or_default(),
                num(Some(r.wall_s)),
                r.elapsed_s,
                r.steps.map(|x| x.to_string()).unwrap_or_default(),
                r.newton.map(|x| x.to_string()).unwrap_or_default()
            );
            for qi in 0..study.quantities.len() {
                let rel = r.errors[qi].zip(r.scales[qi]).map(|(e, sc)| e / sc);
                let _ = write!(
                    s,
                    ",{},{},{},{}",
                    num(r.values[qi].clone().ok()),
                    num(r.refs[qi]),
                    num(r.errors[qi]),
                    num(rel)
                );
            }
            s.push('\n');
        }
    }
    s
}

/// The abscissa of each run for orders: h when the ladder changes the cell size, else the
/// numeric value of the parameter (None if not numeric or not positive).
fn abscissa(l: &Ladder, recs: &[RunRecord]) -> (Option<Vec<f64>>, &'static str) {
    let h0 = recs[0].h;
    if recs.iter().any(|r| (r.h - h0).abs() > 1e-12 * h0) {
        return (Some(recs.iter().map(|r| r.h).collect()), "h");
    }
    let xs: Option<Vec<f64>> = (0..l.values.len())
        .map(|k| l.value_label(k).parse::<f64>().ok().filter(|x| *x > 0.0 && x.is_finite()))
        .collect();
    (xs, "value")
}

/// Least-squares slope of ln y against ln x over the points with both positive.
pub fn loglog_slope(pts: &[(f64, f64)]) -> Option<f64> {
    let p: Vec<(f64, f64)> = pts
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if p.len() < 2 {
        return None;
    }
    let n = p.len() as f64;
    let (mx, my) = (p.iter().map(|q| q.0).sum::<f64>() / n, p.iter().map(|q| q.1).sum::<f64>() / n);
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    Some(p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum::<f64>() / sxx)
}

fn g(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.digits$e}"),
        _ => "–".into(),
    }
}

fn f2(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.2}"),
        _ => "–".into(),
    }
}

/// Below this fitted order a ladder is not extrapolated: its error is dominated by another.
const MIN_ORDER: f64 = 0.5;

/// The cheapest settings that reach a relative error of 1 % and 0.1 % (for each quantity with a
/// scale): the cheapest measured run if one does, else an extrapolation along the fitted
/// error ∝ x^p and error ∝ wall^w from the most accurate measured run, marked as not run.
fn recommend(s: &mut String, l: &Ladder, recs: &[RunRecord], qs: &[Quantity], xs: Option<&[f64]>, wrt: &str) {
    for (qi, q) in qs.iter().enumerate() {
        let Some(scale) = recs.iter().find_map(|r| r.scales[qi]) else { continue };
        // runs with a measured error (the reference run itself has none worth the name)
        let runs: Vec<(usize, f64)> = recs
            .iter()
            .enumerate()
            .filter_map(|(i, r)| r.errors[qi].filter(|e| *e > 0.0).map(|e| (i, e / scale)))
            .collect();
        let _ = writeln!(
            s,
            "Cheapest settings of ladder `{}` for `{}` (relative error = error / {}):\n",
            l.name,
            q.label(),
            g(Some(scale), 3)
        );
        let fit = xs.and_then(|x| loglog_slope(&runs.iter().map(|&(i, e)| (x[i], e)).collect::<Vec<_>>()));
        let work = loglog_slope(&runs.iter().map(|&(i, e)| (recs[i].wall_s, e)).collect::<Vec<_>>());
        for target in [1e-2, 1e-3] {
            let pct = if target >= 1e-2 { "1 %" } else { "0.1 %" };
            let hit = runs
                .iter()
                .filter(|(_, e)| *e <= target)
                .min_by(|a, b| recs[a.0].wall_s.total_cmp(&recs[b.0].wall_s));
            let line = if let Some(&(i, e)) = hit {
                format!(
                    "{} = {} (run {}, measured): {:.3} %, {} s",
                    l.keys.join("+"),
                    l.value_label(i),
                    i,
                    100.0 * e,
                    f2(Some(recs[i].wall_s))
                )
            } else if let Some(p) = fit.filter(|p| *p < MIN_ORDER) {
                format!("not reached; the error barely falls along this ladder (p = {p:.2} < {MIN_ORDER}): another error dominates, so refining this parameter alone will not reach it")
            } else if let (Some(&(j, ej)), Some(p), Some(x)) =
                (runs.iter().min_by(|a, b| a.1.total_cmp(&b.1)), fit, xs)
            {
                let xt = x[j] * (target / ej).powf(1.0 / p);
                let wall = work.filter(|w| *w < 0.0).map(|w| recs[j].wall_s * (target / ej).powf(1.0 / w));
                let what = if wrt == "h" {
                    // a mesh.cells ladder: the cells that give that h
                    let cells = (l.keys == ["mesh.cells"])
                        .then(|| serde_yaml::from_str::<[f64; 2]>(&l.value_label(j)).ok())
                        .flatten()
                        .map(|c| {
                            format!(
                                ", mesh.cells ≈ [{:.0}, {:.0}]",
                                (c[0] * x[j] / xt).ceil(),
                                (c[1] * x[j] / xt).ceil()
                            )
                        })
                        .unwrap_or_default();
                    format!("h ≈ {} ({:.1}× finer than run {j}{cells})", g(Some(xt), 2), x[j] / xt)
                } else {
                    format!("{} ≈ {}", l.keys.join("+"), g(Some(xt), 2))
                };
                format!("not reached; extrapolated (not run) from run {j} ({:.3} %) with p = {:.2}: {what}, wall ≈ {} s", 100.0 * ej, p, wall.map(|w| format!("{w:.3e}")).unwrap_or_else(|| "?".into()))
            } else {
                "not reached, and the errors show no convergent trend to extrapolate".to_string()
            };
            let _ = writeln!(s, "- {pct}: {line}");
        }
        s.push('\n');
    }
}

pub(super) fn write_md(study: &Study, base: &Case, results: &[Vec<RunRecord>]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Study of `{}` ({})\n", base.name, study.case.display());
    if !study.sets.is_empty() {
        let _ = writeln!(
            s,
            "Every run: `{}`.",
            study.sets.iter().map(|x| format!("--set {x}")).collect::<Vec<_>>().join(" ")
        );
    }
    let refs: Vec<String> = study
        .quantities
        .iter()
        .map(|q| match (q.exact, &study.reference) {
            (Some(e), _) => format!("`{}` against the exact value {e}", q.label()),
            (None, Reference::Finest) => {
                format!("`{}` against the last (finest) run of each ladder", q.label())
            }
            (None, Reference::Dir(d)) => format!("`{}` against the run in `{}`", q.label(), d.display()),
        })
        .collect();
    let _ = writeln!(
        s,
        "Errors are absolute: {}. {} rank(s) per run; wall time is summary.json `timings.total_s`.\n",
        refs.join("; "),
        study.ranks
    );
    for (l, recs) in study.ladders.iter().zip(results) {
        let (xs, wrt) = abscissa(l, recs);
        let _ = writeln!(s, "## Ladder `{}` ({})\n", l.name, l.keys.join(" + "));
        let mut head = format!("| k | {} | h | dofs | wall s | steps | Newton |", l.keys.join("+"));
        let mut rule = String::from("|---|---|---|---|---|---|---|");
        for q in &study.quantities {
            let _ = write!(head, " {} | error | order |", q.label());
            rule.push_str("---|---|---|");
        }
        let _ = writeln!(s, "{head}\n{rule}");
        for (i, r) in recs.iter().enumerate() {
            let mut row = format!(
                "| {} | {} | {} | {} | {} | {} | {} |",
                r.k,
                l.value_label(r.k),
                g(Some(r.h), 3),
                opt(r.dofs),
                f2(Some(r.wall_s)),
                opt(r.steps),
                opt(r.newton)
            );
            for qi in 0..study.quantities.len() {
                let order = match (&xs, i.checked_sub(1)) {
                    (Some(x), Some(p)) => match (recs[p].errors[qi], r.errors[qi]) {
                        (Some(e0), Some(e1)) if e0 > 0.0 && e1 > 0.0 && x[p] != x[i] => {
                            Some((e0 / e1).ln() / (x[p] / x[i]).ln())
                        }
                        _ => None,
                    },
                    _ => None,
                };
                let val = match &r.values[qi] {
                    Ok(v) => g(Some(*v), 6),
                    Err(_) if !r.ok => "failed".into(),
                    Err(e) => format!("– ({e})"),
                };
                let _ = write!(row, " {val} | {} | {} |", g(r.errors[qi], 3), f2(order));
            }
            let _ = writeln!(s, "{row}");
        }
        s.push('\n');
        for r in recs.iter().filter(|r| !r.ok) {
            let _ = writeln!(s, "- run {} **failed**: {}", r.k, r.reason.replace('|', "\\|"));
        }
        for (qi, q) in study.quantities.iter().enumerate() {
            let fit = xs.as_ref().and_then(|x| {
                loglog_slope(
                    &recs
                        .iter()
                        .zip(x)
                        .filter_map(|(r, x)| r.errors[qi].map(|e| (*x, e)))
                        .collect::<Vec<_>>(),
                )
            });
            let work = loglog_slope(
                &recs.iter().filter_map(|r| r.errors[qi].map(|e| (r.wall_s, e))).collect::<Vec<_>>(),
            );
            let _ = writeln!(
                s,
                "- `{}`: observed order (least squares, error ∝ {wrt}^p): p = {}; error ∝ wall^{}",
                q.label(),
                f2(fit),
                f2(work)
            );
        }
        s.push('\n');
        recommend(&mut s, l, recs, &study.quantities, xs.as_deref(), wrt);
    }
    s.push_str("Order column: log(e_{k-1}/e_k) / log(x_{k-1}/x_k), x = h (the finest cell size) when the ladder changes the mesh, else the ladder's value; the reference run itself has error 0 and no order.\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn record(k: usize, h: f64, wall_s: f64, error: f64) -> RunRecord {
        RunRecord {
            k,
            dir: PathBuf::new(),
            h,
            ok: true,
            reason: String::new(),
            dofs: None,
            cells: None,
            wall_s,
            elapsed_s: wall_s,
            steps: None,
            newton: None,
            values: vec![Ok(0.0)],
            errors: vec![Some(error)],
            refs: vec![Some(0.0)],
            initials: vec![None],
            scales: vec![Some(2.0)],
        }
    }

    /// Second order in h, wall ∝ h^-3 (relative errors 4 %, 1 %, 0.25 %): 1 % is measured at
    /// run 1; 0.1 % is extrapolated from run 2 to h = 0.025 / √2.5 and wall = 64 s · 2.5^{1.5}.
    #[test]
    fn recommendations() {
        let l = Ladder::parse("cells=[10,10],[20,20],[40,40]").unwrap();
        let recs = vec![record(0, 0.1, 1.0, 0.08), record(1, 0.05, 8.0, 0.02), record(2, 0.025, 64.0, 0.005)];
        let q = Quantity::parse("x:final/2").unwrap();
        let mut s = String::new();
        recommend(&mut s, &l, &recs, &[q], Some(&[0.1, 0.05, 0.025]), "h");
        assert!(s.contains("- 1 %: mesh.cells = [20,20] (run 1, measured): 1.000 %"), "{s}");
        let h = 0.025 / (0.0025f64 / 0.001).sqrt();
        let wall = 64.0 * (0.0025f64 / 0.001).powf(1.5);
        assert!(s.contains(&format!("h ≈ {h:.2e}")) && s.contains(&format!("wall ≈ {wall:.3e} s")), "{s}");
        assert!(s.contains("mesh.cells ≈ [64, 64]"), "40 · √2.5 = 63.2 cells: {s}");
        // a ladder along which the error hardly falls is not extrapolated
        let l = Ladder::parse("tol=1e-2,1e-3,1e-4").unwrap();
        let recs = vec![record(0, 0.1, 1.0, 0.08), record(1, 0.1, 2.0, 0.075), record(2, 0.1, 4.0, 0.072)];
        let mut s = String::new();
        recommend(
            &mut s,
            &l,
            &recs,
            &[Quantity::parse("x:final/2").unwrap()],
            Some(&[1e-2, 1e-3, 1e-4]),
            "value",
        );
        assert!(
            s.contains("- 1 %: not reached; the error barely falls along this ladder (p = 0.02 < 0.5)"),
            "{s}"
        );
    }

    #[test]
    fn slopes() {
        let p: Vec<(f64, f64)> = [0.1, 0.05, 0.025].iter().map(|h: &f64| (*h, 3.0 * h * h)).collect();
        assert!((loglog_slope(&p).unwrap() - 2.0).abs() < 1e-12);
    }
}
