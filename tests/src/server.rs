//! A server on 127.0.0.1:0 with a temporary data directory, and the requests the tests make
//! against it: submit, poll until a state or a step, cancel, delete, read a job's events.

use futures_util::StreamExt;
use serde_json::Value;
use std::time::Duration;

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

    /// Poll until the job is `running` and has done at least `step` steps (panics after
    /// `secs`).
    pub async fn wait_for_step(&self, id: &str, step: u64, secs: u64) -> Value {
        let t0 = std::time::Instant::now();
        loop {
            let j = self.job(id).await;
            let done = j["progress"]["step"].as_u64().unwrap_or(0);
            if j["status"] == "running" && done >= step {
                return j;
            }
            assert!(
                t0.elapsed().as_secs() < secs,
                "job {id} {} at step {done} after {secs} s (waiting for step {step})",
                j["status"]
            );
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }

    /// `POST /v1/jobs/{id}/cancel`; returns (status, body JSON or null).
    pub async fn cancel(&self, id: &str) -> (u16, Value) {
        let r = self
            .http
            .post(self.url(&format!("/v1/jobs/{id}/cancel")))
            .send()
            .await
            .expect("POST /v1/jobs/{id}/cancel");
        let s = r.status().as_u16();
        (s, r.json().await.unwrap_or(Value::Null))
    }

    /// Cancel every job of `ids` (each answer a success), then wait until each is `cancelled`
    /// (at most `secs` each).
    pub async fn cancel_all(&self, ids: &[&str], secs: u64) {
        for id in ids {
            let (s, j) = self.cancel(id).await;
            assert!((200..300).contains(&s), "cancel {id}: {s} {j}");
        }
        for id in ids {
            self.wait_for(id, &["cancelled"], secs).await;
        }
    }

    /// `DELETE /v1/jobs/{id}`; returns (status, body JSON or null).
    pub async fn delete(&self, id: &str) -> (u16, Value) {
        let r = self
            .http
            .delete(self.url(&format!("/v1/jobs/{id}")))
            .send()
            .await
            .expect("DELETE /v1/jobs/{id}");
        let s = r.status().as_u16();
        (s, r.json().await.unwrap_or(Value::Null))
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
