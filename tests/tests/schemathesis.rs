//! Issue 17 point 4: the OpenAPI document describes what the server sends. Runs the
//! `schemathesis` CLI (pinned, installed by `.ci/run` into `target/schemathesis-venv`) with
//! `--checks all` against a server with a token, bounded in examples and time. Fails loudly
//! when the CLI is missing: CI must not skip this test.
//!
//! `--checks all` in 3.39.16 is: not_a_server_error, status_code_conformance,
//! content_type_conformance, response_headers_conformance, response_schema_conformance,
//! negative_data_rejection, ignored_auth; none is excluded. (The scene request body is still
//! declared as any object until the scene's own schema is wired into the document.)

use mlemp_tests::{TestServer, workspace};
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

/// The pinned version `.ci/run` installs.
const VERSION: &str = "3.39.16";

fn cli() -> PathBuf {
    if let Some(p) = std::env::var_os("MLEMP_SCHEMATHESIS") {
        return PathBuf::from(p);
    }
    workspace().join("target/schemathesis-venv/bin/schemathesis")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn schemathesis_finds_nothing() {
    let exe = cli();
    assert!(
        exe.exists(),
        "schemathesis CLI not found at {} -- install it (what .ci/run does): \
         python3 -m venv target/schemathesis-venv && \
         target/schemathesis-venv/bin/pip install schemathesis=={VERSION} 'hypothesis<6.120' \
         (or set MLEMP_SCHEMATHESIS to the CLI)",
        exe.display()
    );
    let srv = TestServer::start_with(|c| {
        c.token = Some("st-token".into());
        c.max_cells = 32 * 32;
        c.max_steps = 200;
    })
    .await;
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("openapi.json");
    std::fs::write(
        &spec,
        mlemp_server::openapi().to_pretty_json().expect("document"),
    )
    .unwrap();
    let base = srv.base.clone();
    let t0 = Instant::now();
    let out = tokio::task::spawn_blocking(move || {
        Command::new("timeout")
            .arg("300")
            .arg(&exe)
            .args(["run", spec.to_str().unwrap(), "--base-url", &base])
            .args(["--checks", "all", "--experimental=openapi-3.1"])
            .args(["-H", "Authorization: Bearer st-token"])
            .args(["--hypothesis-max-examples", "40", "--hypothesis-seed", "17"])
            .args([
                "--hypothesis-deadline",
                "None",
                "--request-timeout",
                "20000",
            ])
            .args(["--hypothesis-suppress-health-check", "all"])
            .env("SCHEMATHESIS_TELEMETRY", "false")
            .output()
            .expect("run schemathesis")
    })
    .await
    .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!(
        "schemathesis {VERSION} ({:.0} s):\n{stdout}\n{stderr}",
        t0.elapsed().as_secs_f64()
    );
    assert!(
        out.status.success(),
        "schemathesis found failures (exit {:?}); see its report above",
        out.status.code()
    );
    // the server is still healthy
    let r = srv.http.get(srv.url("/healthz")).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 200);
    srv.stop().await;
}
