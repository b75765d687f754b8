//! One gate, three doors: `mlemp-client validate`, `mlemp-client run` and `POST /v1/jobs`
//! refuse the same scenes with the same JSON pointers (the ones `Scene::from_value` gives).
//!
//! The client is the built binary `target/<profile>/mlemp-client`, found next to this test's
//! own executable (`target/<profile>/deps/`); build it first (`cargo build -p mlemp-client`,
//! or `cargo test --workspace`, which builds it for the client's own tests).

use mlemp_core::Scene;
use mlemp_tests::TestServer;
use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

/// The scene of issue 13: one type error and three value errors in four sections.
const FOUR_MISTAKES: &str = r#"{
    "fluid": {"viscosity": -0.01},
    "grid": {"nx": 0},
    "particles": {"per_cell": -3},
    "boundaries": {"left": {"type": "periodic"}, "right": {"type": "wall"}}
}"#;

/// `mps` with a solid (validated once, then refused at setup as `unsupported`).
const MPS_SOLID: &str = r#"{
    "grid": {"nx": 16, "ny": 16},
    "schemes": {"viscous": "mps", "transfer": "flip", "pressure_split": "end"},
    "solids": [{"x0": 0.0, "y0": 0.0, "x1": 0.25, "y1": 0.25}],
    "stop": {"t_end": 0.01}
}"#;

/// Time-dependent inflows (issue 14 item 4): a table that dips below zero at its row 1 within
/// [0, t_end], and a ramp of zero duration.
const BAD_INFLOWS: &str = r#"{
    "grid": {"nx": 16, "ny": 16},
    "boundaries": {
        "left": {"type": "inflow", "velocity": {"table": [[0.0, 1.0], [0.5, -0.2], [1.0, 1.0]]}},
        "bottom": {"type": "inflow", "velocity": {"ramp": {"to": 1.0, "over": 0.0}}},
        "right": {"type": "outflow"}
    },
    "stop": {"t_end": 1.0}
}"#;

/// The `mlemp-client` binary ([`mlemp_tests::scenes::binary`]).
fn client_binary() -> PathBuf {
    mlemp_tests::scenes::binary("mlemp-client")
}

fn sorted(mut v: Vec<String>) -> Vec<String> {
    v.sort();
    v
}

/// The pointers `Scene::from_value` reports (the gate).
fn gate(text: &str) -> Vec<String> {
    let v: Value = serde_json::from_str(text).unwrap();
    sorted(
        Scene::from_value(&v)
            .unwrap_err()
            .into_iter()
            .map(|e| e.pointer)
            .collect(),
    )
}

/// Run the client with `args` + the scene file; returns (exit code, pointers on stderr).
fn client(args: &[&str], text: &str) -> (Option<i32>, Vec<String>) {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.json");
    std::fs::write(&scene, text).unwrap();
    let out = Command::new(client_binary())
        .args(args)
        .arg(&scene)
        .current_dir(dir.path())
        .output()
        .expect("mlemp-client runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    // one error per line: "  /pointer: message (got value)"
    let pointers = stderr
        .lines()
        .filter_map(|l| l.strip_prefix("  /"))
        .filter_map(|l| l.split_once(": ").map(|(p, _)| format!("/{p}")))
        .collect();
    (out.status.code(), sorted(pointers))
}

async fn server_pointers(srv: &TestServer, text: &str) -> Vec<String> {
    let v: Value = serde_json::from_str(text).unwrap();
    let (status, headers, body) = srv.submit(&v).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(headers["content-type"], "application/problem+json");
    sorted(
        body["errors"]
            .as_array()
            .expect("errors")
            .iter()
            .map(|e| e["pointer"].as_str().expect("pointer").to_string())
            .collect(),
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn validate_run_and_post_report_the_same_pointers() {
    let srv = TestServer::start().await;
    let cases = [
        (
            FOUR_MISTAKES,
            vec![
                "/boundaries/left/type",
                "/fluid/viscosity",
                "/grid/nx",
                "/particles/per_cell",
            ],
        ),
        (MPS_SOLID, vec!["/schemes/viscous"]),
        (
            BAD_INFLOWS,
            vec![
                "/boundaries/bottom/velocity/ramp/over",
                "/boundaries/left/velocity/table/1",
            ],
        ),
    ];
    for (text, want) in cases {
        let want: Vec<String> = want.into_iter().map(String::from).collect();
        assert_eq!(gate(text), want, "the gate");
        let (code, got) = client(&["validate"], text);
        assert_eq!((code, &got), (Some(2), &want), "mlemp-client validate");
        let (code, got) = client(&["run", "--quiet", "--out", "run-dir"], text);
        assert_eq!((code, &got), (Some(2), &want), "mlemp-client run");
        assert_eq!(server_pointers(&srv, text).await, want, "POST /v1/jobs");
    }
}
