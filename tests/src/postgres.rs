//! Helpers for the PostgreSQL tests (`tests/tests/postgres_*.rs`): a fresh database per test on
//! the server at 127.0.0.1:5432 (dropped at the end), and `mlemp-server` API nodes and workers
//! as separate processes whose output is collected line by line.
//!
//! The tests never skip: an unreachable database fails them (`.ci/run` starts PostgreSQL when
//! it is installed but not running). Needs `psql` and a built `mlemp-server` binary beside the
//! test executable (`cargo build -p mlemp-server`; `cargo test --workspace` builds it).

use crate::{csv_sans_timing, local_run, result_sans_timing};
use futures_util::StreamExt;
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Host and port of the test database server.
pub const PG_HOST: &str = "127.0.0.1";
/// Port of the test database server.
pub const PG_PORT: u16 = 5432;
/// Role the tests connect as (trust authentication).
pub const PG_USER: &str = "postgres";

/// Run one SQL statement with `psql` on database `db`; its stdout (unaligned, tuples only).
///
/// # Panics
/// psql is missing, or the statement fails (the message says how to get a database).
pub fn psql(db: &str, sql: &str) -> String {
    let out = Command::new("psql")
        .args(["-h", PG_HOST, "-p", &PG_PORT.to_string(), "-U", PG_USER])
        .args([
            "-d",
            db,
            "-v",
            "ON_ERROR_STOP=1",
            "-X",
            "-q",
            "-A",
            "-t",
            "-c",
            sql,
        ])
        .output()
        .unwrap_or_else(|e| panic!("psql not runnable ({e}): the PostgreSQL tests need psql"));
    assert!(
        out.status.success(),
        "psql -d {db} -c {sql:?} failed: {}\n(the PostgreSQL tests need a server on {PG_HOST}:{PG_PORT} with trust auth for {PG_USER}; .ci/run starts it)",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

/// A database created for one test and dropped (with its connections) when this goes away.
pub struct TestDb {
    /// Database name.
    pub name: String,
    /// `postgres://USER@HOST:PORT/NAME`.
    pub url: String,
}

impl TestDb {
    /// Create `mlemp_test_<tag>_<pid>_<ms>`.
    pub fn create(tag: &str) -> TestDb {
        let ms = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_millis());
        let name = format!("mlemp_test_{tag}_{}_{ms}", std::process::id());
        psql("postgres", &format!("CREATE DATABASE {name}"));
        let url = format!("postgres://{PG_USER}@{PG_HOST}:{PG_PORT}/{name}");
        TestDb { name, url }
    }

    /// One SQL statement on this database.
    pub fn sql(&self, sql: &str) -> String {
        psql(&self.name, sql)
    }
}

impl Drop for TestDb {
    fn drop(&mut self) {
        let _ = Command::new("psql")
            .args(["-h", PG_HOST, "-p", &PG_PORT.to_string(), "-U", PG_USER])
            .args(["-d", "postgres", "-X", "-q", "-c"])
            .arg(format!(
                "DROP DATABASE IF EXISTS {} WITH (FORCE)",
                self.name
            ))
            .output();
    }
}

/// The `mlemp-server` binary beside the test executable, or in `$MLEMP_TEST_BIN_DIR` when set
/// ([`crate::scenes::binary`]).
///
/// # Panics
/// It is not built.
pub fn server_binary() -> PathBuf {
    crate::scenes::binary("mlemp-server")
}

/// An `mlemp-server` process (API node or worker); killed (SIGKILL) when dropped.
pub struct Proc {
    /// The child process.
    pub child: Child,
    /// `http://127.0.0.1:PORT` of an API node (None for a worker).
    pub base: Option<String>,
    /// Every line it printed so far (stdout: the log and the ready line).
    pub lines: Arc<Mutex<Vec<String>>>,
    /// Name for messages.
    pub name: String,
}

impl Proc {
    fn spawn(name: &str, args: &[String], ready: &str) -> Proc {
        let mut child = Command::new(server_binary())
            .args(args)
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn mlemp-server");
        let lines = Arc::new(Mutex::new(Vec::new()));
        for stream in [
            child
                .stdout
                .take()
                .map(|s| Box::new(s) as Box<dyn std::io::Read + Send>),
            child
                .stderr
                .take()
                .map(|s| Box::new(s) as Box<dyn std::io::Read + Send>),
        ]
        .into_iter()
        .flatten()
        {
            let sink = lines.clone();
            std::thread::spawn(move || {
                for line in BufReader::new(stream).lines().map_while(Result::ok) {
                    sink.lock().unwrap_or_else(|p| p.into_inner()).push(line);
                }
            });
        }
        let mut p = Proc {
            child,
            base: None,
            lines,
            name: name.into(),
        };
        let t0 = Instant::now();
        loop {
            if let Some(l) = p.find(ready) {
                if let Some(at) = l.find("http://") {
                    p.base = Some(l[at..].trim().to_string());
                }
                return p;
            }
            if let Ok(Some(status)) = p.child.try_wait() {
                panic!("{name} exited ({status}) before it was ready:\n{}", p.log());
            }
            assert!(
                t0.elapsed() < Duration::from_secs(30),
                "{name} not ready after 30 s:\n{}",
                p.log()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// An API node on `url` with `workers` in-process workers, on 127.0.0.1:0.
    pub fn api_node(name: &str, url: &str, workers: usize, extra: &[&str]) -> Proc {
        let mut args: Vec<String> = ["--bind", "127.0.0.1:0", "--store", url, "--workers"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        args.push(workers.to_string());
        args.extend(extra.iter().map(|s| s.to_string()));
        Proc::spawn(name, &args, "mlemp-server listening on http://")
    }

    /// A worker (no HTTP) on `url` with `threads` solver threads.
    pub fn worker(name: &str, url: &str, threads: usize, extra: &[&str]) -> Proc {
        let mut args: Vec<String> = ["worker", "--store", url, "--threads"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        args.push(threads.to_string());
        args.extend(extra.iter().map(|s| s.to_string()));
        Proc::spawn(name, &args, "mlemp-server worker ")
    }

    /// The first line containing `needle`.
    pub fn find(&self, needle: &str) -> Option<String> {
        self.lines
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .iter()
            .find(|l| l.contains(needle))
            .cloned()
    }

    /// Lines containing every one of `needles`.
    pub fn count(&self, needles: &[&str]) -> usize {
        self.lines
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .iter()
            .filter(|l| needles.iter().all(|n| l.contains(n)))
            .count()
    }

    /// Everything it printed.
    pub fn log(&self) -> String {
        self.lines
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .join("\n")
    }

    /// `kill -9`.
    pub fn kill9(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// The API base URL (panics for a worker).
    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base.as_deref().expect("an API node"))
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.kill9();
    }
}

/// An HTTP client (rustls provider installed once).
#[allow(deprecated)]
pub fn http() -> reqwest::Client {
    let _ = rustls::crypto::ring::default_provider().install_default();
    reqwest::Client::new()
}

/// GET `url`: status and JSON body (null when not JSON).
pub async fn get_json(http: &reqwest::Client, url: &str) -> (u16, Value) {
    let r = http.get(url).send().await.expect("GET");
    let s = r.status().as_u16();
    (s, r.json().await.unwrap_or(Value::Null))
}

/// GET `url`, which must answer 200: its body.
pub async fn get_bytes(http: &reqwest::Client, url: &str) -> Vec<u8> {
    let r = http.get(url).send().await.expect("GET");
    assert_eq!(r.status().as_u16(), 200, "{url}");
    r.bytes().await.expect("body").to_vec()
}

/// Submit `scene` to `node`, which must accept it (202): the job id.
pub async fn submit(http: &reqwest::Client, node: &Proc, scene: &Value) -> String {
    let r = http
        .post(node.url("/v1/jobs"))
        .json(scene)
        .send()
        .await
        .expect("POST");
    let s = r.status().as_u16();
    let v: Value = r.json().await.expect("job");
    assert_eq!(s, 202, "{v}");
    v["id"].as_str().expect("id").to_string()
}

/// Poll `node` until job `id` is final (at most `secs`): its record.
pub async fn wait_final(http: &reqwest::Client, node: &Proc, id: &str, secs: u64) -> Value {
    let t0 = Instant::now();
    loop {
        let (s, j) = get_json(http, &node.url(&format!("/v1/jobs/{id}"))).await;
        assert_eq!(s, 200, "{j}");
        if ["succeeded", "failed", "cancelled"].contains(&j["status"].as_str().unwrap_or("")) {
            return j;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(secs),
            "{id} not finished after {secs} s: {j}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// The run-directory files and binary outputs of a finished job on `node` equal the local run
/// (timing fields aside).
pub async fn assert_matches_local(http: &reqwest::Client, node: &Proc, id: &str, scene: &Value) {
    let (local, particles) = local_run(scene);
    for (name, bytes) in &local {
        let got = get_bytes(http, &node.url(&format!("/v1/jobs/{id}/files/{name}"))).await;
        match *name {
            "result.json" => assert_eq!(result_sans_timing(&got), result_sans_timing(bytes)),
            "diagnostics.csv" => assert_eq!(csv_sans_timing(&got), csv_sans_timing(bytes)),
            _ => assert!(got == *bytes, "{id}: {name} differs from the local run"),
        }
    }
    let npy = get_bytes(
        http,
        &node.url(&format!("/v1/jobs/{id}/particles?format=npy")),
    )
    .await;
    let mut local_npy = Vec::new();
    for i in 0..particles.len() {
        for v in [
            particles.x[i],
            particles.y[i],
            particles.u[i],
            particles.v[i],
        ] {
            local_npy.push(v.to_bits());
        }
    }
    let hlen = u16::from_le_bytes([npy[8], npy[9]]) as usize;
    let got: Vec<u64> = npy[10 + hlen..]
        .chunks_exact(8)
        .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect();
    assert!(
        got == local_npy,
        "{id}: particles differ from the local run"
    );
}

/// Stop every connection to `db` and refuse new ones: the database is down for its clients
/// (other databases on the server are untouched, so tests running beside this one go on).
pub fn cut(db: &TestDb) {
    psql(
        "postgres",
        &format!("ALTER DATABASE {} WITH ALLOW_CONNECTIONS false", db.name),
    );
    psql(
        "postgres",
        &format!(
            "SELECT count(pg_terminate_backend(pid)) FROM pg_stat_activity WHERE datname = '{}'",
            db.name
        ),
    );
}

/// Let clients connect to `db` again (after [`cut`]).
pub fn restore(db: &TestDb) {
    psql(
        "postgres",
        &format!("ALTER DATABASE {} WITH ALLOW_CONNECTIONS true", db.name),
    );
}

/// A job's websocket on an API node.
pub type Socket =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// Open the websocket of job `id` on `node`.
pub async fn open_events(node: &Proc, id: &str) -> Socket {
    let url = node
        .url(&format!("/v1/jobs/{id}/events"))
        .replacen("http://", "ws://", 1);
    tokio_tungstenite::connect_async(url)
        .await
        .expect("websocket connects")
        .0
}

/// What a websocket delivered: the events (JSON) and the close code (None: the connection
/// ended without a close frame).
pub struct Stream {
    /// Every text event, in order.
    pub events: Vec<Value>,
    /// The close frame's code.
    pub close: Option<u16>,
}

impl Stream {
    /// The events of type `ty`.
    pub fn of(&self, ty: &str) -> Vec<&Value> {
        self.events.iter().filter(|e| e["type"] == ty).collect()
    }
}

/// Read `ws` until it closes or ends, or (when `stop` says so for an event) right after that
/// event; at most `secs`.
pub async fn read_events(
    ws: &mut Socket,
    secs: u64,
    mut stop: impl FnMut(&Value) -> bool,
) -> Stream {
    use tokio_tungstenite::tungstenite::Message;
    let deadline = Instant::now() + Duration::from_secs(secs);
    let mut out = Stream {
        events: Vec::new(),
        close: None,
    };
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let m = tokio::time::timeout(left, ws.next())
            .await
            .unwrap_or_else(|_| {
                panic!("websocket not done after {secs} s: {:?}", out.events.last())
            });
        match m {
            None | Some(Err(_)) => return out,
            Some(Ok(Message::Text(t))) => {
                let v: Value = serde_json::from_str(t.as_str()).expect("event JSON");
                let done = stop(&v);
                out.events.push(v);
                if done {
                    return out;
                }
            }
            Some(Ok(Message::Close(f))) => {
                out.close = f.map(|f| u16::from(f.code));
                return out;
            }
            Some(Ok(_)) => {}
        }
    }
}
