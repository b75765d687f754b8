//! `mlemp-client status ID`: show one job.

use super::{IdArgs, block, print_json_text};
use crate::http::{ApiError, clean, job_path, status_name, wire_name};
use crate::wire;
use mlemp_api::Job;
use std::process::ExitCode;

/// Human-readable lines for one job.
pub fn describe(job: &Job) -> String {
    let mut out = String::new();
    let mut kv = |k: &str, v: String| out.push_str(&format!("{k:<10} {}\n", clean(&v)));
    kv("id", job.id.clone());
    kv("name", job.name.clone());
    let mut st = status_name(job.status).to_string();
    if let Some(r) = job.reason {
        st.push_str(&format!(" ({})", wire_name(&r)));
    }
    if let Some(r) = job.stopped_by {
        st.push_str(&format!(" (stopped by {})", wire_name(&r)));
    }
    if job.cancel_requested {
        st.push_str(" (cancel requested)");
    }
    kv("status", st);
    if let Some(m) = &job.message {
        kv("message", m.clone());
    }
    let p = &job.progress;
    let eta = p
        .eta_s
        .map(|e| format!(", eta {e:.0} s"))
        .unwrap_or_default();
    kv(
        "progress",
        format!(
            "step {} t {:.4}/{} ({:.1}%){eta}",
            p.step,
            p.t,
            p.t_end,
            100.0 * p.fraction,
        ),
    );
    for (k, t) in [
        ("created", Some(&job.created_at)),
        ("started", job.started_at.as_ref()),
        ("finished", job.finished_at.as_ref()),
    ] {
        if let Some(t) = t {
            kv(k, t.clone());
        }
    }
    if let Some(l) = &job.last {
        kv(
            "last",
            format!(
                "ke {:.4e} div {:.2e} residual {:.3e} cfl {:.3} particles {}",
                l.kinetic_energy, l.div_grid_max, l.steady_residual, l.cfl, l.particles
            ),
        );
    }
    if let Some(r) = &job.restart {
        kv(
            "restart",
            format!(
                "{} times, last from {} at step {}",
                job.restarts,
                wire_name(&r.from),
                r.step
            ),
        );
    }
    out
}

/// Print job `a.id` (its JSON with `--json`).
pub fn status(a: &IdArgs) -> ExitCode {
    block(&a.srv, |api| async move {
        let text = api.get_text(&job_path(&a.id)).await?;
        if a.json {
            print_json_text(&text);
        } else {
            let job: Job = wire::from_str(&text)
                .map_err(|e| ApiError::Other(format!("bad job JSON from the server: {e}")))?;
            print!("{}", describe(&job));
        }
        Ok(ExitCode::SUCCESS)
    })
}
