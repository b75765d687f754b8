//! Helpers for the end-to-end tests in `tests/tests/`: start a server on 127.0.0.1:0 with its
//! own data directory, small scenes, a local in-process reference run, and a websocket reader.

pub mod postgres;

use futures_util::StreamExt;
use mlemp_core::{Diagnostics, Monitor, Scene, Simulation};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::time::Duration;

/// Root of the workspace (for `cases/`).
pub fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `cases/cavity-re100.json` on an `n` x `n` grid, stopping at `t_end`, reporting every step.
pub fn cavity(n: usize, t_end: f64) -> Value {
    let text = std::fs::read_to_string(workspace().join("cases/cavity-re100.json"))
        .expect("cases/cavity-re100.json");
    let mut v: Value = serde_json::from_str(&text).expect("case JSON");
    v["grid"] = json!({ "nx": n, "ny": n });
    v["stop"]["t_end"] = json!(t_end);
    v["output"]["every"] = json!(1);
    // short test runs: no time averaging (it must be shorter than t_end), no steady stop
    v["output"]
        .as_object_mut()
        .expect("output")
        .remove("average_over");
    v["stop"]["steady_tol"] = Value::Null;
    v
}

/// A cavity whose fixed step is far beyond the explicit viscous limit (nu dt / h^2 = 128):
/// fails with reason `diverged` within a few steps.
pub fn diverging() -> Value {
    let mut v = cavity(16, 50.0);
    v["fluid"]["viscosity"] = json!(1.0);
    v["schemes"]["viscous"] = json!("grid");
    v["time"] = json!({ "dt": 0.5 });
    v
}

/// Threads per job in the tests (the server and the local reference runs use the same).
pub const THREADS: usize = 2;

/// A server on 127.0.0.1:0 with a temporary data directory.
pub struct TestServer {
    pub base: String,
    pub ws_base: String,
    pub http: reqwest::Client,
    pub server: Option<mlemp_server::Server>,
    pub dir: tempfile::TempDir,
}

/// Install the rustls provider once (reqwest is built without one; the tests only speak plain
/// HTTP to 127.0.0.1, so ring's classical suites are fine).
#[allow(deprecated)]
fn init_tls() {
    let _ = rustls::crypto::ring::default_provider().install_default();
}

impl TestServer {
    /// Start with defaults changed by `f`.
    pub async fn start_with(f: impl FnOnce(&mut mlemp_server::Config)) -> TestServer {
        let dir = tempfile::tempdir().expect("tempdir");
        Self::start_in(dir, f).await
    }

    /// Start on an existing data directory.
    pub async fn start_in(
        dir: tempfile::TempDir,
        f: impl FnOnce(&mut mlemp_server::Config),
    ) -> TestServer {
        init_tls();
        let mut cfg = mlemp_server::Config::with_data_dir(dir.path());
        cfg.threads = Some(THREADS);
        f(&mut cfg);
        let server = mlemp_server::start(cfg).await.expect("server starts");
        let addr = server.addr;
        TestServer {
            base: format!("http://{addr}"),
            ws_base: format!("ws://{addr}"),
            http: reqwest::Client::builder()
                .timeout(Duration::from_secs(60))
                .build()
                .expect("client"),
            server: Some(server),
            dir,
        }
    }

    pub async fn start() -> TestServer {
        Self::start_with(|_| {}).await
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// POST a scene; returns (status, headers, body JSON).
    pub async fn submit(&self, scene: &Value) -> (u16, reqwest::header::HeaderMap, Value) {
        let r = self
            .http
            .post(self.url("/v1/jobs"))
            .json(scene)
            .send()
            .await
            .expect("POST /v1/jobs");
        let status = r.status().as_u16();
        let headers = r.headers().clone();
        let body = r.json::<Value>().await.unwrap_or(Value::Null);
        (status, headers, body)
    }

    /// Submit and return the job id (asserting 202).
    pub async fn submit_ok(&self, scene: &Value) -> String {
        let (s, _, b) = self.submit(scene).await;
        assert_eq!(s, 202, "submit: {b}");
        b["id"].as_str().expect("job id").to_string()
    }

    pub async fn get_json(&self, path: &str) -> (u16, Value) {
        let r = self.http.get(self.url(path)).send().await.expect("GET");
        let s = r.status().as_u16();
        (s, r.json::<Value>().await.unwrap_or(Value::Null))
    }

    pub async fn get_bytes(&self, path: &str) -> (u16, String, Vec<u8>) {
        let r = self.http.get(self.url(path)).send().await.expect("GET");
        let s = r.status().as_u16();
        let ct = r
            .headers()
            .get("content-type")
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
            .to_string();
        (s, ct, r.bytes().await.expect("body").to_vec())
    }

    pub async fn job(&self, id: &str) -> Value {
        let (s, b) = self.get_json(&format!("/v1/jobs/{id}")).await;
        assert_eq!(s, 200, "{b}");
        b
    }

    /// Poll until the job's status is one of `states` (panics after `secs`).
    pub async fn wait_for(&self, id: &str, states: &[&str], secs: u64) -> Value {
        let t0 = std::time::Instant::now();
        loop {
            let j = self.job(id).await;
            if states.contains(&j["status"].as_str().unwrap_or("")) {
                return j;
            }
            assert!(
                t0.elapsed().as_secs() < secs,
                "job {id} still {} after {secs} s",
                j["status"]
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    /// Read a job's websocket to the end: every event, and the close code.
    pub async fn events(&self, id: &str) -> (Vec<Value>, Option<u16>) {
        let (mut ws, _) =
            tokio_tungstenite::connect_async(format!("{}/v1/jobs/{id}/events", self.ws_base))
                .await
                .expect("websocket connects");
        let mut out = Vec::new();
        let mut code = None;
        while let Some(m) = tokio::time::timeout(Duration::from_secs(60), ws.next())
            .await
            .expect("event within 60 s")
        {
            match m.expect("websocket frame") {
                tokio_tungstenite::tungstenite::Message::Text(t) => {
                    out.push(serde_json::from_str(t.as_str()).expect("event JSON"))
                }
                tokio_tungstenite::tungstenite::Message::Close(f) => {
                    code = f.map(|f| u16::from(f.code));
                    break;
                }
                _ => {}
            }
        }
        (out, code)
    }

    /// Graceful stop.
    pub async fn stop(mut self) -> tempfile::TempDir {
        if let Some(s) = self.server.take() {
            s.stop().await.expect("clean stop");
        }
        self.dir
    }
}

struct Records(Vec<Diagnostics>);
impl Monitor for Records {
    fn on_record(&mut self, d: &Diagnostics) {
        self.0.push(*d);
    }
}

/// Run `scene` in-process on a pool of [`THREADS`] threads; the run directory as (name, bytes).
pub fn local_run(
    scene: &Value,
) -> (
    Vec<(&'static str, Vec<u8>)>,
    mlemp_core::particles::Particles,
) {
    let scene = Scene::from_value(scene).expect("valid scene");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .build()
        .expect("pool");
    pool.install(|| {
        let mut sim = Simulation::new(&scene).expect("setup");
        let mut rec = Records(Vec::new());
        let summary = sim.run(&mut rec);
        let result = sim.result(&summary, None);
        let files =
            mlemp_core::output::run_directory(sim.scene(), &result, &rec.0, &sim.output_fields());
        (files, sim.particles().clone())
    })
}

/// result.json without what measures the machine (wall_s, cpu_s, the `ms_*` of `last`).
pub fn result_sans_timing(bytes: &[u8]) -> Value {
    let mut v: Value = serde_json::from_slice(bytes).expect("result.json");
    if let Some(o) = v.as_object_mut() {
        o.remove("wall_s");
        o.remove("cpu_s");
        if let Some(last) = o.get_mut("last").and_then(Value::as_object_mut) {
            last.retain(|k, _| !k.starts_with("ms_"));
        }
    }
    v
}

/// diagnostics.csv without the wall-clock `ms_*` columns.
pub fn csv_sans_timing(bytes: &[u8]) -> Vec<String> {
    let text = String::from_utf8_lossy(bytes);
    let header: Vec<&str> = text.lines().next().unwrap_or("").split(',').collect();
    text.lines()
        .map(|l| {
            l.split(',')
                .zip(&header)
                .filter(|(_, h)| !h.starts_with("ms_"))
                .map(|(c, _)| c)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}
