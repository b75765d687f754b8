//! `GET /metrics`: the queue in the Prometheus text exposition format (version 0.0.4).
//!
//! With a shared store every number is cluster-wide, read from the database, so any API node
//! answers for all: jobs by status, queue depth, running jobs, leases held per node, lease
//! expiries (takeovers of jobs whose worker stopped heartbeating) and each node's solver step
//! counter (`rate(mlemp_steps_total[1m])` is the step rate). With the embedded store the node
//! is `local` and there are no lease expiries.

use crate::error::{ApiError, ApiResult};
use crate::state::AppState;
use crate::store::QueueMetrics;
use axum::extract::State;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use std::fmt::Write;

/// The media type of the Prometheus text format.
pub const PROMETHEUS_TEXT: &str = "text/plain; version=0.0.4; charset=utf-8";

/// Job statuses, each always exported (0 when none).
const STATUSES: [&str; 5] = ["queued", "running", "succeeded", "failed", "cancelled"];

/// A label value with `\`, `"` and newlines escaped.
fn label(v: &str) -> String {
    v.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

fn family(out: &mut String, name: &str, kind: &str, help: &str) {
    let _ = writeln!(out, "# HELP {name} {help}");
    let _ = writeln!(out, "# TYPE {name} {kind}");
}

/// Render `m` in the Prometheus text format.
pub fn render(m: &QueueMetrics) -> String {
    let mut out = String::new();
    let count = |s: &str| {
        m.by_status
            .iter()
            .find(|(k, _)| k == s)
            .map_or(0, |(_, n)| *n)
    };
    family(
        &mut out,
        "mlemp_jobs",
        "gauge",
        "Jobs in the store by status.",
    );
    for s in STATUSES {
        let _ = writeln!(out, "mlemp_jobs{{status=\"{s}\"}} {}", count(s));
    }
    family(
        &mut out,
        "mlemp_queue_depth",
        "gauge",
        "Jobs waiting for a worker (status queued).",
    );
    let _ = writeln!(out, "mlemp_queue_depth {}", count("queued"));
    family(&mut out, "mlemp_running", "gauge", "Jobs running.");
    let _ = writeln!(out, "mlemp_running {}", count("running"));
    family(
        &mut out,
        "mlemp_claimed",
        "gauge",
        "Jobs holding an unexpired lease, by the node holding it.",
    );
    for (node, n) in &m.claimed_by {
        let _ = writeln!(out, "mlemp_claimed{{node=\"{}\"}} {n}", label(node));
    }
    family(
        &mut out,
        "mlemp_lease_expiries_total",
        "counter",
        "Claims of a job whose lease had expired (its worker stopped heartbeating).",
    );
    let _ = writeln!(out, "mlemp_lease_expiries_total {}", m.lease_expiries);
    family(
        &mut out,
        "mlemp_steps_total",
        "counter",
        "Solver steps done by a node since it started, as of its last heartbeat.",
    );
    for (node, n) in &m.steps_by_node {
        let _ = writeln!(out, "mlemp_steps_total{{node=\"{}\"}} {n}", label(node));
    }
    out
}

/// Queue metrics in the Prometheus text format (version 0.0.4).
///
/// Families: `mlemp_jobs{status}` (gauge, every status), `mlemp_queue_depth` (gauge),
/// `mlemp_running` (gauge), `mlemp_claimed{node}` (gauge: unexpired leases per node),
/// `mlemp_lease_expiries_total` (counter: takeovers after a lost lease),
/// `mlemp_steps_total{node}` (counter: solver steps per node; its rate is the step rate). With
/// a shared store the numbers are cluster-wide (from the database); with the embedded store
/// the node is `local`.
#[utoipa::path(
    get, path = "/metrics", tag = "meta",
    responses(
        (status = 200, description = "Prometheus text exposition format 0.0.4", body = String, content_type = "text/plain; version=0.0.4; charset=utf-8"),
        (status = 503, description = "The shared database is unreachable (`store_unavailable`)", body = crate::error::Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = []))
)]
pub async fn metrics(State(state): State<AppState>) -> ApiResult<Response> {
    let jobs = state.jobs.clone();
    let m = tokio::task::spawn_blocking(move || jobs.metrics())
        .await
        .map_err(ApiError::internal)??;
    let mut resp = render(&m).into_response();
    resp.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(PROMETHEUS_TEXT),
    );
    Ok(resp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_every_family_with_escaped_labels() {
        let m = QueueMetrics {
            by_status: vec![("queued".into(), 3), ("succeeded".into(), 7)],
            claimed_by: vec![("a\"b".into(), 2)],
            lease_expiries: 1,
            steps_by_node: vec![("n1".into(), 1234)],
        };
        let text = render(&m);
        for line in [
            "mlemp_jobs{status=\"queued\"} 3",
            "mlemp_jobs{status=\"running\"} 0",
            "mlemp_jobs{status=\"succeeded\"} 7",
            "mlemp_queue_depth 3",
            "mlemp_running 0",
            "mlemp_claimed{node=\"a\\\"b\"} 2",
            "# TYPE mlemp_lease_expiries_total counter",
            "mlemp_lease_expiries_total 1",
            "mlemp_steps_total{node=\"n1\"} 1234",
        ] {
            assert!(text.lines().any(|l| l == line), "{line} missing:\n{text}");
        }
    }
}
