//! The client against a scripted HTTP server (`support::Scripted`): 429 retries with
//! `Retry-After`, `cancel` on servers with and without the cancel route, `delete` and its 409.

mod support;

use std::time::Duration;
use support::{Answer, Scripted, bin, text};

/// A job resource as the server sends it (the optional fields left out).
fn job_json(id: &str, status: &str) -> String {
    let link = |p: &str| format!("/v1/jobs/{id}{p}");
    serde_json::json!({
        "id": id, "name": "cavity-re100", "status": status,
        "created_at": "2026-12-16T19:00:00Z",
        "progress": {"step": 0, "t": 0.0, "t_end": 0.5, "fraction": 0.0},
        "cancel_requested": false, "restarts": 0,
        "links": {"self": link(""), "events": link("/events"), "fields": link("/fields"),
            "particles": link("/particles"), "result": link("/result"),
            "probes": link("/probes"), "files": link("/files")}
    })
    .to_string()
}

fn answer(status: &'static str, headers: &[&str], body: String) -> Answer {
    Answer {
        status,
        headers: headers.iter().map(|h| h.to_string()).collect(),
        body,
    }
}

const BUSY: &str = r#"{"type":"urn:mlemp:problem:queue_full","title":"Too Many Requests","status":429,"detail":"64 jobs are queued (the limit); retry later","code":"queue_full"}"#;

#[test]
fn submit_retries_429_honouring_retry_after_then_succeeds() {
    let srv = Scripted::start(vec![
        answer("429 Too Many Requests", &["Retry-After: 1"], BUSY.into()),
        answer("429 Too Many Requests", &["Retry-After: 1"], BUSY.into()),
        answer("202 Accepted", &[], job_json("j1", "queued")),
    ]);
    let o = bin()
        .args(["submit", "cases/cavity-re100.json", "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "j1");
    let seen = srv.requests();
    assert_eq!(seen.len(), 3, "{seen:?}");
    assert!(
        seen.iter()
            .all(|r| r.method == "POST" && r.path == "/v1/jobs")
    );
    // each retry waited the Retry-After second (not the 0.5 s default)
    for w in seen.windows(2) {
        let gap = w[1].at.duration_since(w[0].at);
        assert!(gap >= Duration::from_millis(950), "retried after {gap:?}");
        assert!(gap < Duration::from_secs(5), "retried after {gap:?}");
    }
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("server busy (429)").count(), 2, "{}", text(&o));
}

#[test]
fn a_429_that_persists_gives_up_after_five_retries_with_exit_6() {
    let srv = Scripted::start(vec![answer(
        "429 Too Many Requests",
        &["Retry-After: 0"],
        BUSY.into(),
    )]);
    let o = bin()
        .args(["submit", "cases/cavity-re100.json", "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(6), "{}", text(&o));
    assert_eq!(srv.requests().len(), 6, "one try and five retries");
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("429 queue_full"),
        "{}",
        text(&o)
    );
}

#[test]
fn cancel_posts_to_the_cancel_route_and_falls_back_to_delete_on_404() {
    // a server with the route: one POST, no DELETE
    let srv = Scripted::start(vec![answer("200 OK", &[], job_json("j1", "cancelled"))]);
    let o = bin()
        .args(["cancel", "j1", "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).trim(),
        "job j1 cancelled: cancelled"
    );
    let seen: Vec<(String, String)> = srv
        .requests()
        .into_iter()
        .map(|r| (r.method, r.path))
        .collect();
    assert_eq!(
        seen,
        [("POST".to_string(), "/v1/jobs/j1/cancel".to_string())]
    );
    // an older server: 404 for the route, then DELETE cancels
    let not_found = r#"{"type":"urn:mlemp:problem:not_found","title":"Not Found","status":404,"detail":"route not found","code":"not_found"}"#;
    let srv = Scripted::start(vec![
        answer("404 Not Found", &[], not_found.into()),
        answer("202 Accepted", &[], job_json("j2", "running")),
    ]);
    let o = bin()
        .args(["cancel", "j2", "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("job j2 running: cancel requested"));
    let methods: Vec<String> = srv.requests().into_iter().map(|r| r.method).collect();
    assert_eq!(methods, ["POST", "DELETE"]);
}

#[test]
fn delete_removes_a_finished_job_and_explains_a_409() {
    let gone = r#"{"type":"urn:mlemp:problem:not_found","title":"Not Found","status":404,"detail":"job not found","code":"not_found"}"#;
    let srv = Scripted::start(vec![
        answer("204 No Content", &[], String::new()),
        answer("404 Not Found", &[], gone.into()),
    ]);
    let o = bin()
        .args(["delete", "j1", "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "job j1 deleted");
    let seen: Vec<(String, String)> = srv
        .requests()
        .into_iter()
        .map(|r| (r.method, r.path))
        .collect();
    assert_eq!(
        seen,
        [
            ("DELETE".to_string(), "/v1/jobs/j1".to_string()),
            ("GET".to_string(), "/v1/jobs/j1".to_string())
        ]
    );
    let running = r#"{"type":"urn:mlemp:problem:job_not_finished","title":"Conflict","status":409,"detail":"job j2 is running","code":"job_not_finished"}"#;
    let srv = Scripted::start(vec![answer("409 Conflict", &[], running.into())]);
    let o = bin()
        .args(["delete", "j2", "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(6), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("409 job_not_finished: job j2 is running"),
        "{err}"
    );
    assert!(err.contains("mlemp-client cancel j2"), "{err}");
}
