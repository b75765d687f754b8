//! `mlemp-client result ID`: a finished job's result.json (status, metrics, probes).

use super::{IdArgs, block, clean_lines, print_json_text};
use crate::http::{ApiError, job_path, wire_name};
use crate::wire;
use mlemp_api::RunResult;
use std::process::ExitCode;

/// Human-readable result.json.
pub fn describe_result(r: &RunResult) -> String {
    let mut out = format!(
        "status {}{}\nsteps {} t {:.4} wall {:.2} s\n",
        wire_name(&r.status),
        r.reason
            .map(|x| format!(" ({})", wire_name(&x)))
            .unwrap_or_default(),
        r.steps,
        r.t,
        r.wall_s,
    );
    if !r.message.is_empty() {
        out.push_str(&format!("{}\n", r.message));
    }
    if !r.metrics.is_empty() {
        out.push_str("metrics:\n");
        for (k, x) in &r.metrics {
            if x.is_finite() {
                out.push_str(&format!("  {k:<36} {x:.6}\n"));
            } else {
                out.push_str(&format!("  {k:<36} null\n"));
            }
        }
    }
    if !r.probes.is_empty() {
        let names: Vec<&str> = r.probes.keys().map(String::as_str).collect();
        out.push_str(&format!("probes: {}\n", names.join(", ")));
    }
    clean_lines(&out)
}

/// Print a finished job's result.json (as it came with `--json`).
pub fn result(a: &IdArgs) -> ExitCode {
    block(&a.srv, |api| async move {
        let text = api.get_text(&format!("{}/result", job_path(&a.id))).await?;
        if a.json {
            print_json_text(&text);
        } else {
            let r: RunResult = wire::from_str(&text)
                .map_err(|e| ApiError::Other(format!("bad result.json from the server: {e}")))?;
            print!("{}", describe_result(&r));
        }
        Ok(ExitCode::SUCCESS)
    })
}
