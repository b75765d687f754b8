//! The study's results: study.csv, study.json, the table printed, and the Pareto front
//! (error against cost) they share.

use super::plan::Study;
use super::row::{Outcome, Row};
use super::spec::{Mode, Role};
use super::variants::value_text;
use serde_json::{Map, Value, json};
use std::collections::BTreeSet;
use std::path::PathBuf;

/// Ids of the Pareto-optimal rows: succeeded, finite positive cost and error, and no other row
/// both cheaper (or as cheap) and more accurate. Sorted by cost.
pub fn pareto_front(points: &[(String, f64, f64)]) -> Vec<String> {
    let mut p: Vec<&(String, f64, f64)> = points
        .iter()
        .filter(|(_, c, e)| c.is_finite() && *c > 0.0 && e.is_finite() && *e > 0.0)
        .collect();
    p.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.2.total_cmp(&b.2)));
    let mut best = f64::INFINITY;
    let mut out = Vec::new();
    for (id, _, e) in p {
        if *e < best {
            best = *e;
            out.push(id.clone());
        }
    }
    out
}

/// The cost the Pareto analysis uses: CPU seconds where every succeeded row has them, else wall
/// seconds. Returns (label, cost per row).
pub fn costs(rows: &[Row]) -> (&'static str, Vec<f64>) {
    let ok: Vec<&Row> = rows
        .iter()
        .filter(|r| r.status == Outcome::Succeeded)
        .collect();
    if !ok.is_empty() && ok.iter().all(|r| r.cpu_s.is_some()) {
        (
            "CPU time [s]",
            rows.iter().map(|r| r.cpu_s.unwrap_or(f64::NAN)).collect(),
        )
    } else {
        (
            "wall time [s] (CPU time not available)",
            rows.iter().map(|r| r.wall_s.unwrap_or(f64::NAN)).collect(),
        )
    }
}

/// A number for the table: 5 decimals, or 3 significant digits in exponent form when small or
/// large; `-` when not finite.
pub fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        "-".into()
    } else if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) {
        format!("{x:.3e}")
    } else {
        format!("{x:.5}")
    }
}

/// The cost label and the ids of the Pareto front of the succeeded rows.
pub fn pareto_of(rows: &[Row]) -> (&'static str, Vec<String>) {
    let (cost_label, cost) = costs(rows);
    let pts: Vec<(String, f64, f64)> = rows
        .iter()
        .zip(&cost)
        .filter(|(r, _)| r.status == Outcome::Succeeded)
        .map(|(r, c)| (r.id.clone(), *c, r.error))
        .collect();
    (cost_label, pareto_front(&pts))
}

fn num_json(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

fn opt_json(x: Option<f64>) -> Value {
    x.map_or(Value::Null, num_json)
}

fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Every metric name over the rows, sorted.
fn metric_names(rows: &[Row]) -> Vec<String> {
    rows.iter()
        .flat_map(|r| r.metrics.keys().cloned())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect()
}

/// study.csv text.
pub fn csv(study: &Study, rows: &[Row]) -> String {
    let metrics = metric_names(rows);
    let mut head: Vec<String> = vec!["id".into()];
    head.extend(study.axes.iter().map(|a| a.name.clone()));
    head.extend(
        [
            "scheme",
            "resolution",
            "status",
            "reason",
            "error",
            "cpu_s",
            "wall_s",
            "steps",
            "t",
            "peak_rss_mib",
        ]
        .map(String::from),
    );
    head.extend(metrics.iter().cloned());
    head.push("message".into());
    let mut out = head
        .iter()
        .map(|h| csv_cell(h))
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    let f = |x: Option<f64>| {
        x.filter(|v| v.is_finite())
            .map(|v| v.to_string())
            .unwrap_or_default()
    };
    for r in rows {
        let mut cells: Vec<String> = vec![r.id.clone()];
        cells.extend(
            study
                .axes
                .iter()
                .zip(&r.picks)
                .map(|(a, &k)| value_text(&a.values[k])),
        );
        cells.push(r.scheme.clone());
        cells.push(r.resolution.clone());
        cells.push(r.status.as_str().into());
        cells.push(r.reason.clone().unwrap_or_default());
        cells.push(f(Some(r.error)));
        cells.push(f(r.cpu_s));
        cells.push(f(r.wall_s));
        cells.push(r.steps.map(|s| s.to_string()).unwrap_or_default());
        cells.push(f(r.t));
        cells.push(f(r.peak_rss_mib));
        for m in &metrics {
            cells.push(f(r.metrics.get(m).copied()));
        }
        cells.push(r.message.clone());
        out.push_str(
            &cells
                .iter()
                .map(|c| csv_cell(c))
                .collect::<Vec<_>>()
                .join(","),
        );
        out.push('\n');
    }
    out
}

/// Where and how a study ran.
pub struct RunInfo {
    /// `local` or `server URL`.
    pub runner: String,
    /// Variants at a time.
    pub jobs: usize,
    /// Solver threads per local variant.
    pub threads: Option<usize>,
    /// The output directory.
    pub out: PathBuf,
}

/// study.json value.
pub fn json_doc(study: &Study, rows: &[Row], info: &RunInfo) -> Value {
    let (cost_label, front) = pareto_of(rows);
    let axes: Vec<Value> = study
        .axes
        .iter()
        .map(|a| {
            json!({
                "name": a.name,
                "path": a.paths,
                "values": a.values,
                "role": match a.role { Role::Resolution => "resolution", Role::Scheme => "scheme" },
            })
        })
        .collect();
    let rows_v: Vec<Value> = rows
        .iter()
        .map(|r| {
            let values: Map<String, Value> = study
                .axes
                .iter()
                .zip(&r.picks)
                .map(|(a, &k)| (a.name.clone(), a.values[k].clone()))
                .collect();
            let metrics: Map<String, Value> = r
                .metrics
                .iter()
                .map(|(k, v)| (k.clone(), num_json(*v)))
                .collect();
            json!({
                "id": r.id,
                "values": values,
                "label": r.label,
                "scheme": r.scheme,
                "resolution": r.resolution,
                "status": r.status.as_str(),
                "reason": r.reason,
                "message": r.message,
                "error": num_json(r.error),
                "metrics": metrics,
                "cpu_s": opt_json(r.cpu_s),
                "wall_s": opt_json(r.wall_s),
                "steps": r.steps,
                "t": opt_json(r.t),
                "peak_rss_mib": opt_json(r.peak_rss_mib),
                "job": r.job,
                "run_dir": format!("runs/{}", r.id),
            })
        })
        .collect();
    json!({
        "name": study.name,
        "description": study.description,
        "base": study.base_source,
        "mode": match study.mode { Mode::Product => "product", Mode::Zip => "zip" },
        "axes": axes,
        "set": study.set.iter().map(|(k, v)| (k.clone(), v.clone())).collect::<Map<String, Value>>(),
        "runner": info.runner,
        "jobs": info.jobs,
        "threads_per_variant": info.threads,
        "error_definition": "max over the primary metrics (names containing max_abs or max_err, not ending in _instantaneous)",
        "cost": cost_label,
        "rows": rows_v,
        "pareto": front,
    })
}

/// The table printed to stdout.
pub fn table(study: &Study, rows: &[Row], info: &RunInfo) -> String {
    let mut out = String::new();
    let ok = rows
        .iter()
        .filter(|r| r.status == Outcome::Succeeded)
        .count();
    out.push_str(&format!(
        "study {}: {} variant(s), {} succeeded; {}, {} at a time{}\n",
        study.name,
        rows.len(),
        ok,
        info.runner,
        info.jobs,
        info.threads
            .map(|t| format!(", {t} thread(s) each"))
            .unwrap_or_default()
    ));
    let mut head: Vec<String> = vec!["ID".into()];
    head.extend(study.axes.iter().map(|a| a.name.clone()));
    head.extend(["STATUS", "ERROR", "CPU_S", "WALL_S", "STEPS", "RSS_MIB"].map(String::from));
    let mut cells: Vec<Vec<String>> = vec![head];
    for r in rows {
        let mut c = vec![r.id.clone()];
        c.extend(
            study
                .axes
                .iter()
                .zip(&r.picks)
                .map(|(a, &k)| value_text(&a.values[k])),
        );
        c.push(r.status.as_str().into());
        c.push(fmt_num(r.error));
        c.push(r.cpu_s.map_or("-".into(), |x| format!("{x:.2}")));
        c.push(r.wall_s.map_or("-".into(), |x| format!("{x:.2}")));
        c.push(r.steps.map_or("-".into(), |x| x.to_string()));
        c.push(r.peak_rss_mib.map_or("-".into(), |x| format!("{x:.1}")));
        cells.push(c);
    }
    let ncol = cells[0].len();
    let widths: Vec<usize> = (0..ncol)
        .map(|j| {
            cells
                .iter()
                .map(|r| r[j].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    for r in &cells {
        let line: Vec<String> = r
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:<w$}"))
            .collect();
        out.push_str(line.join("  ").trim_end());
        out.push('\n');
    }
    let bad: Vec<&Row> = rows
        .iter()
        .filter(|r| r.status != Outcome::Succeeded)
        .collect();
    if !bad.is_empty() {
        out.push_str("not succeeded:\n");
        for r in bad {
            out.push_str(&format!(
                "  {} ({}): {}: {}\n",
                r.id,
                r.label,
                r.reason.as_deref().unwrap_or(r.status.as_str()),
                r.message
            ));
        }
    }
    let (cost_label, front) = pareto_of(rows);
    out.push_str(&format!(
        "Pareto front (error vs {cost_label}): {}\n",
        if front.is_empty() {
            "-".into()
        } else {
            front.join(", ")
        }
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pareto_front_keeps_the_non_dominated_points() {
        let p = |id: &str, c: f64, e: f64| (id.to_string(), c, e);
        let pts = vec![
            p("a", 1.0, 0.5),
            p("b", 2.0, 0.6), // dominated by a
            p("c", 3.0, 0.1),
            p("d", 3.0, 0.2), // as costly as c, worse
            p("e", 10.0, 0.05),
            p("f", 0.5, f64::NAN), // not finite: ignored
            p("g", 20.0, 0.05),    // not better than e
        ];
        assert_eq!(pareto_front(&pts), ["a", "c", "e"]);
    }

    #[test]
    fn csv_cells_are_quoted_when_needed() {
        assert_eq!(csv_cell("plain"), "plain");
        assert_eq!(csv_cell("a,b"), "\"a,b\"");
        assert_eq!(csv_cell("say \"x\""), "\"say \"\"x\"\"\"");
    }
}
