//! Helpers shared by the client's integration tests: the binary, the workspace root, a
//! readable dump of a child's output, small file helpers, and a scripted HTTP server for the
//! retry tests. (Each test crate uses a part of it.)
#![allow(dead_code)]

use serde_json::Value;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::{Arc, Mutex};

/// The repository root (cases/ lives there).
pub fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `mlemp-client` run in the workspace root, without the server environment variables.
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mlemp-client"));
    c.current_dir(workspace());
    c.env_remove("MLEMP_SERVER").env_remove("MLEMP_TOKEN");
    c
}

/// Exit status, stdout and stderr of a finished child, for assertion messages.
pub fn text(o: &Output) -> String {
    format!(
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// True when the bytes hold no control characters but newlines (plain, non-terminal output).
pub fn no_control(bytes: &[u8]) -> bool {
    String::from_utf8_lossy(bytes)
        .chars()
        .all(|c| c == '\n' || !c.is_control())
}

/// A JSON file's value.
pub fn read_json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).expect("read")).expect("json")
}

/// Write `v` as pretty JSON to `dir/name`; the path.
pub fn write_json(dir: &Path, name: &str, v: &Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string_pretty(v).expect("json")).expect("write");
    p
}

/// One answer of a [`Scripted`] server.
#[derive(Clone, Debug)]
pub struct Answer {
    /// Status line, e.g. `429 Too Many Requests`.
    pub status: &'static str,
    /// Extra header lines, e.g. `Retry-After: 1`.
    pub headers: Vec<String>,
    /// JSON body.
    pub body: String,
}

/// A request a [`Scripted`] server received: method, path and the time it arrived.
#[derive(Clone, Debug)]
pub struct Seen {
    pub method: String,
    pub path: String,
    pub at: std::time::Instant,
}

/// A tiny HTTP/1.1 server on 127.0.0.1 that answers the requests it gets with `answers` in
/// order (the last one again when they run out), one connection per request.
pub struct Scripted {
    /// `http://127.0.0.1:PORT`.
    pub url: String,
    /// What it received.
    pub seen: Arc<Mutex<Vec<Seen>>>,
}

impl Scripted {
    pub fn start(answers: Vec<Answer>) -> Scripted {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
        let url = format!("http://{}", listener.local_addr().expect("addr"));
        let seen = Arc::new(Mutex::new(Vec::new()));
        let log = seen.clone();
        std::thread::spawn(move || {
            let mut k = 0usize;
            for stream in listener.incoming() {
                let Ok(mut stream) = stream else { continue };
                let mut reader = BufReader::new(stream.try_clone().expect("clone"));
                let mut line = String::new();
                if reader.read_line(&mut line).is_err() {
                    continue;
                }
                let mut parts = line.split_whitespace();
                let method = parts.next().unwrap_or("").to_string();
                let path = parts.next().unwrap_or("").to_string();
                let mut len = 0usize;
                loop {
                    let mut h = String::new();
                    if reader.read_line(&mut h).is_err() || h.trim().is_empty() {
                        break;
                    }
                    if let Some((name, v)) = h.split_once(':')
                        && name.eq_ignore_ascii_case("content-length")
                    {
                        len = v.trim().parse().unwrap_or(0);
                    }
                }
                let mut body = vec![0u8; len];
                let _ = reader.read_exact(&mut body);
                log.lock().expect("log").push(Seen {
                    method,
                    path,
                    at: std::time::Instant::now(),
                });
                let a = &answers[k.min(answers.len() - 1)];
                k += 1;
                let mut resp = format!(
                    "HTTP/1.1 {}\r\ncontent-type: application/json\r\ncontent-length: {}\r\nconnection: close\r\n",
                    a.status,
                    a.body.len()
                );
                for h in &a.headers {
                    resp.push_str(h);
                    resp.push_str("\r\n");
                }
                resp.push_str("\r\n");
                resp.push_str(&a.body);
                let _ = stream.write_all(resp.as_bytes());
                let _ = stream.flush();
            }
        });
        Scripted { url, seen }
    }

    /// The requests so far.
    pub fn requests(&self) -> Vec<Seen> {
        self.seen.lock().expect("log").clone()
    }
}
