//! Issue 17 point 5: every error the server sends is `application/problem+json` with a stable
//! `code` from `mlemp_api::ErrorCode`: bad path encodings, wrong methods, unknown docs paths,
//! path/query/JSON rejections. Point 8: the bearer scheme is case-insensitive.

use mlemp_tests::{TestServer, cavity};
use serde_json::Value;

/// Send `method path` (raw, unencoded by the client) and return (status, content type, body).
async fn raw(
    srv: &TestServer,
    method: &str,
    path: &str,
    body: Option<&str>,
) -> (u16, String, Value) {
    let url = format!("{}{path}", srv.base);
    let mut req = srv.http.request(method.parse().unwrap(), url);
    if let Some(b) = body {
        req = req
            .header("content-type", "application/json")
            .body(b.to_string());
    }
    let r = req.send().await.unwrap();
    let s = r.status().as_u16();
    let ct = r
        .headers()
        .get("content-type")
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .to_string();
    let text = r.text().await.unwrap();
    let v = serde_json::from_str(&text)
        .unwrap_or_else(|_| panic!("{method} {path}: {s} body is not JSON: {text:?}"));
    (s, ct, v)
}

fn assert_problem(what: &str, got: (u16, String, Value), status: u16, code: &str) {
    let (s, ct, p) = got;
    assert_eq!(s, status, "{what}: {p}");
    assert_eq!(ct, "application/problem+json", "{what}");
    assert_eq!(p["status"], status, "{what}: {p}");
    assert_eq!(p["code"], code, "{what}: {p}");
    assert_eq!(p["type"], format!("urn:mlemp:problem:{code}"), "{what}");
    assert!(
        p["detail"].as_str().is_some_and(|d| !d.is_empty()),
        "{what}: {p}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_rejection_is_problem_json_with_a_code() {
    let srv = TestServer::start().await;
    // a path segment that is not UTF-8 once decoded
    assert_problem(
        "GET /v1/jobs/%ff",
        raw(&srv, "GET", "/v1/jobs/%ff", None).await,
        400,
        "invalid_path",
    );
    assert_problem(
        "GET /v1/jobs/%ff/files/x",
        raw(&srv, "GET", "/v1/jobs/%ff/files/result.json", None).await,
        400,
        "invalid_path",
    );
    // wrong method on a known route
    assert_problem(
        "PUT /v1/jobs",
        raw(&srv, "PUT", "/v1/jobs", None).await,
        405,
        "method_not_allowed",
    );
    assert_problem(
        "PATCH /healthz",
        raw(&srv, "PATCH", "/healthz", None).await,
        405,
        "method_not_allowed",
    );
    // unknown paths, under the docs too
    assert_problem(
        "GET /docs/x",
        raw(&srv, "GET", "/docs/x", None).await,
        404,
        "not_found",
    );
    assert_problem(
        "GET /nope",
        raw(&srv, "GET", "/nope", None).await,
        404,
        "not_found",
    );
    // query rejections
    assert_problem(
        "limit=abc",
        raw(&srv, "GET", "/v1/jobs?limit=abc", None).await,
        400,
        "invalid_query",
    );
    assert_problem(
        "limit=0",
        raw(&srv, "GET", "/v1/jobs?limit=0", None).await,
        400,
        "invalid_query",
    );
    // JSON bodies
    assert_problem(
        "truncated JSON",
        raw(&srv, "POST", "/v1/jobs", Some("{\"name\": ")).await,
        400,
        "malformed_json",
    );
    assert_problem(
        "not an object",
        raw(&srv, "POST", "/v1/jobs", Some("[1, 2]")).await,
        422,
        "invalid_scene",
    );
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bearer_scheme_is_case_insensitive() {
    let srv = TestServer::start_with(|c| c.token = Some("t0k".into())).await;
    for scheme in ["Bearer", "bearer", "BEARER", "bEaReR"] {
        let r = srv
            .http
            .get(srv.url("/v1/version"))
            .header("authorization", format!("{scheme} t0k"))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), 200, "{scheme}");
    }
    for bad in [
        "Bearer  ",
        "Bearer",
        "Bearert0k",
        "Basic t0k",
        "BEARER t0kk",
    ] {
        let r = srv
            .http
            .get(srv.url("/v1/version"))
            .header("authorization", bad)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), 401, "{bad:?}");
    }
    // the job routes too
    let r = srv
        .http
        .post(srv.url("/v1/jobs"))
        .header("authorization", "BEARER t0k")
        .json(&cavity(8, 0.01))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 202);
    srv.stop().await;
}
