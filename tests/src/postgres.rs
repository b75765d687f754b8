//! Helpers for the PostgreSQL tests (`tests/tests/postgres_*.rs`): a fresh database per test on
//! the server at 127.0.0.1:5432 (dropped at the end), and `mlemp-server` API nodes and workers
//! as separate processes whose output is collected line by line.
//!
//! The tests never skip: an unreachable database fails them (`.ci/run` starts PostgreSQL when
//! it is installed but not running). Needs `psql` and a built `mlemp-server` binary beside the
//! test executable (`cargo build -p mlemp-server`; `cargo test --workspace` builds it).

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

/// The `mlemp-server` binary beside the test executable.
///
/// # Panics
/// It is not built.
pub fn server_binary() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable");
    let dir = exe
        .parent()
        .and_then(|deps| deps.parent())
        .expect("target/<profile>");
    let bin = dir.join(format!("mlemp-server{}", std::env::consts::EXE_SUFFIX));
    assert!(
        bin.is_file(),
        "{} not built: run `cargo build -p mlemp-server` first",
        bin.display()
    );
    bin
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
