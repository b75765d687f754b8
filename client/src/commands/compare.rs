//! `mlemp-client compare DIR [--tolerance X]`: the run's errors against its reference
//! (result.json `metrics`, computed by the core), as a table; non-zero exit beyond tolerance.

use crate::wire;
use clap::Args;
use mlemp_api::{RunResult, Scene};
use serde_json::Value;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub struct CompareArgs {
    /// Run directory (from `run --out` or `submit --wait --out`).
    pub dir: PathBuf,
    /// Largest accepted error (metrics named `*_max_abs*`, `*_max_err*`, `*profile_err*` (in
    /// units of the reference velocity scale) or `*_rel_err*` (relative, by magnitude)).
    #[arg(long, default_value_t = 0.05)]
    pub tolerance: f64,
    /// Print the table as JSON.
    #[arg(long)]
    pub json: bool,
}

/// A metric that is an error against the reference, checked against the tolerance: maximum
/// errors (cavity, channels: `*_max_abs*`, `*_max_err*`, `profile_err_*`) and relative errors
/// (development length, reattachment: `*_rel_err*`).
pub fn is_max_error(name: &str) -> bool {
    name.contains("max_abs")
        || name.contains("max_err")
        || name.contains("profile_err")
        || name.contains("rel_err")
}

/// Rows (name, value, checked, within tolerance); metrics written as null (not finite) are
/// left out.
pub fn rows(result: &RunResult, tol: f64) -> Vec<(String, f64, bool, bool)> {
    result
        .metrics
        .iter()
        .filter_map(|(k, &x)| {
            if x.is_nan() {
                return None;
            }
            let checked = is_max_error(k);
            // NaN is never within tolerance
            let ok = !checked || x.abs() <= tol;
            Some((k.clone(), x, checked, ok))
        })
        .collect()
}

pub fn compare(a: &CompareArgs) -> ExitCode {
    let p = a.dir.join("result.json");
    let text = match std::fs::read_to_string(&p) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read {}: {e}", p.display());
            return ExitCode::from(6);
        }
    };
    let result: RunResult = match wire::from_str(&text) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {} is not a result.json: {e}", p.display());
            return ExitCode::from(6);
        }
    };
    if a.tolerance.is_nan() || a.tolerance < 0.0 {
        eprintln!("error: --tolerance must be a non-negative number");
        return ExitCode::from(6);
    }
    let rows = rows(&result, a.tolerance);
    let checked = rows.iter().filter(|r| r.2).count();
    let bad = rows.iter().filter(|r| !r.3).count();
    if a.json {
        let arr: Vec<Value> = rows
            .iter()
            .map(|(k, v, c, ok)| {
                serde_json::json!({ "metric": k, "value": v, "checked": c, "ok": ok })
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "tolerance": a.tolerance, "metrics": arr, "failed": bad
            }))
            .unwrap_or_default()
        );
    } else {
        let reference = std::fs::read_to_string(a.dir.join("scene.json"))
            .ok()
            .and_then(|t| Scene::from_json(&t).ok())
            .and_then(|s| s.output.reference)
            .and_then(|r| serde_json::to_value(r).ok())
            .map(|r| r.to_string())
            .unwrap_or_else(|| "none".into());
        println!("{}: reference {reference}", a.dir.display());
        if rows.is_empty() {
            println!("  no metrics in result.json (the case has no reference)");
        } else {
            println!("  {:<36} {:>12} {:>10}  CHECK", "METRIC", "VALUE", "TOL");
            for (k, v, c, ok) in &rows {
                let (tol, verdict) = if *c {
                    (
                        format!("{:.4}", a.tolerance),
                        if *ok { "ok" } else { "EXCEEDS" },
                    )
                } else {
                    ("-".into(), "-")
                };
                println!("  {k:<36} {v:>12.6} {tol:>10}  {verdict}");
            }
        }
        println!("{checked} checked, {bad} beyond tolerance {}", a.tolerance);
    }
    if bad > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}

#[cfg(test)]
mod tests {
    use super::is_max_error;

    #[test]
    fn error_metrics_of_every_reference_are_checked() {
        for m in [
            "ghia_u_max_abs",
            "couette_max_err_over_u",
            "profile_err_mid_third",
            "outlet_profile_max_err_over_umax",
            "development_length_rel_err",
            "reattachment_rel_err_instantaneous",
        ] {
            assert!(is_max_error(m), "{m}");
        }
        for m in [
            "flux_in",
            "particle_volume",
            "reattachment_x_over_s",
            "ghia_u_rms",
        ] {
            assert!(!is_max_error(m), "{m}");
        }
    }
}
