//! The server-facing side of the CLI: connection options, the HTTP client (reqwest on rustls
//! with the ring provider), API errors mapped to exit codes, and the websocket connection.

use clap::Args;
use serde_json::Value;
use std::process::ExitCode;

/// Exit codes of the server-facing commands (documented in `--help`).
pub mod code {
    /// The job succeeded (or the command did what it was asked).
    pub const OK: u8 = 0;
    /// The job failed (diverged, deadline exceeded, unsupported, internal).
    pub const FAILED: u8 = 1;
    /// The scene is invalid (locally, or 422 from the server).
    pub const INVALID: u8 = 2;
    /// The job was cancelled.
    pub const CANCELLED: u8 = 3;
    /// The server could not be reached.
    pub const UNREACHABLE: u8 = 4;
    /// 401 / 403: missing or wrong token.
    pub const AUTH: u8 = 5;
    /// Any other error (no such job, not finished, queue full, bad response, I/O).
    pub const OTHER: u8 = 6;
    /// Interrupted with Ctrl-C; the job was left running.
    pub const INTERRUPTED: u8 = 130;
}

/// The exit-code table for `--help`.
pub const EXIT_CODES_HELP: &str = "Exit codes:
  0    the job succeeded (or the request did what was asked)
  1    the job failed (diverged, deadline exceeded, unsupported, internal)
  2    invalid scene (checked locally, or 422 from the server)
  3    the job was cancelled
  4    the server could not be reached
  5    401/403: missing or wrong token (--token / MLEMP_TOKEN)
  6    other errors: no such job, not finished yet, queue full, bad response, I/O
  130  interrupted (Ctrl-C); the job keeps running on the server";

/// Where the server is and how to authenticate.
#[derive(Args, Clone, Debug)]
pub struct ServerArgs {
    /// Server base URL.
    #[arg(
        long,
        env = "MLEMP_SERVER",
        default_value = "http://127.0.0.1:8080",
        global = true
    )]
    pub server: String,
    /// Bearer token (when the server was started with one).
    #[arg(long, env = "MLEMP_TOKEN", hide_env_values = true, global = true)]
    pub token: Option<String>,
}

/// Why a request did not give the expected answer.
#[derive(Debug)]
pub enum ApiError {
    /// Connection refused, DNS failure, timeout.
    Unreachable(String),
    /// 401 or 403.
    Auth(u16, String),
    /// 422: the scene's errors as (pointer, message, value).
    Invalid(String, Vec<(String, String, Value)>),
    /// Any other non-success status, with the problem's code and detail.
    Status(u16, String, String),
    /// A malformed response, a websocket failure, a local I/O error.
    Other(String),
}

impl ApiError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            ApiError::Unreachable(_) => code::UNREACHABLE,
            ApiError::Auth(..) => code::AUTH,
            ApiError::Invalid(..) => code::INVALID,
            ApiError::Status(..) | ApiError::Other(_) => code::OTHER,
        }
    }

    /// One line for messages.
    pub fn message(&self) -> String {
        match self {
            ApiError::Unreachable(e) => format!("server unreachable: {e}"),
            ApiError::Auth(s, d) => format!("{s}: {d}"),
            ApiError::Invalid(d, _) => format!("422: {d}"),
            ApiError::Status(s, c, d) => format!("{s} {c}: {d}"),
            ApiError::Other(e) => e.clone(),
        }
    }

    /// Print the error to stderr and return its exit code.
    pub fn report(&self, server: &str) -> ExitCode {
        match self {
            ApiError::Unreachable(e) => {
                eprintln!("error: cannot reach the server at {server}: {e}");
                eprintln!("  (start one with `mlemp-server`, or pass --server / MLEMP_SERVER)");
            }
            ApiError::Auth(s, d) => {
                eprintln!("error: {s} from {server}: {d}");
                eprintln!("  (pass the server's token with --token or MLEMP_TOKEN)");
            }
            ApiError::Invalid(d, errs) => {
                eprintln!("error: the server refused the scene: {d}");
                for (p, m, v) in errs {
                    eprintln!("  {p}: {m} (got {v})");
                }
            }
            ApiError::Status(s, c, d) => eprintln!("error: {s} {c}: {d}"),
            ApiError::Other(e) => eprintln!("error: {e}"),
        }
        ExitCode::from(self.exit_code())
    }
}

fn from_reqwest(e: reqwest::Error) -> ApiError {
    if e.is_connect() || e.is_timeout() {
        // the innermost cause is the useful part ("Connection refused")
        let mut src: &dyn std::error::Error = &e;
        while let Some(s) = src.source() {
            src = s;
        }
        ApiError::Unreachable(src.to_string())
    } else if e.is_builder() {
        ApiError::Other(format!("bad server URL: {e}"))
    } else {
        ApiError::Unreachable(e.to_string())
    }
}

/// A connection to one server.
pub struct Api {
    pub base: String,
    token: Option<String>,
    http: reqwest::Client,
}

#[allow(deprecated)]
fn init_tls() {
    let _ = rustls::crypto::ring::default_provider().install_default();
}

impl Api {
    /// A client for `args` (no request is made yet).
    pub fn new(args: &ServerArgs) -> Result<Api, ApiError> {
        init_tls();
        let base = args.server.trim_end_matches('/').to_string();
        if !(base.starts_with("http://") || base.starts_with("https://")) {
            return Err(ApiError::Other(format!(
                "--server `{base}` must start with http:// or https://"
            )));
        }
        let http = reqwest::Client::builder()
            .connect_timeout(std::time::Duration::from_secs(10))
            .build()
            .map_err(|e| ApiError::Other(format!("cannot build the HTTP client: {e}")))?;
        Ok(Api {
            base,
            token: args.token.clone().filter(|t| !t.is_empty()),
            http,
        })
    }

    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    fn auth(&self, rb: reqwest::RequestBuilder) -> reqwest::RequestBuilder {
        match &self.token {
            Some(t) => rb.bearer_auth(t),
            None => rb,
        }
    }

    async fn check(resp: reqwest::Response) -> Result<reqwest::Response, ApiError> {
        let status = resp.status();
        if status.is_success() {
            return Ok(resp);
        }
        let s = status.as_u16();
        let text = resp.text().await.unwrap_or_default();
        let problem: Value = serde_json::from_str(&text).unwrap_or(Value::Null);
        let detail = problem
            .get("detail")
            .and_then(Value::as_str)
            .map(str::to_string)
            .unwrap_or_else(|| text.chars().take(300).collect());
        let pcode = problem
            .get("code")
            .and_then(Value::as_str)
            .unwrap_or(status.canonical_reason().unwrap_or("error"))
            .to_string();
        Err(match s {
            401 | 403 => ApiError::Auth(s, detail),
            422 => {
                let errs = problem
                    .get("errors")
                    .and_then(Value::as_array)
                    .map(|a| {
                        a.iter()
                            .map(|e| {
                                (
                                    e.get("pointer")
                                        .and_then(Value::as_str)
                                        .unwrap_or("")
                                        .to_string(),
                                    e.get("message")
                                        .and_then(Value::as_str)
                                        .unwrap_or("")
                                        .to_string(),
                                    e.get("value").cloned().unwrap_or(Value::Null),
                                )
                            })
                            .collect()
                    })
                    .unwrap_or_default();
                ApiError::Invalid(detail, errs)
            }
            _ => ApiError::Status(s, pcode, detail),
        })
    }

    async fn send(&self, rb: reqwest::RequestBuilder) -> Result<reqwest::Response, ApiError> {
        let resp = self.auth(rb).send().await.map_err(from_reqwest)?;
        Self::check(resp).await
    }

    /// GET `path` as JSON.
    pub async fn get_json(&self, path: &str) -> Result<Value, ApiError> {
        let r = self.send(self.http.get(self.url(path))).await?;
        r.json()
            .await
            .map_err(|e| ApiError::Other(format!("bad JSON from GET {path}: {e}")))
    }

    /// GET `path` as bytes.
    pub async fn get_bytes(&self, path: &str) -> Result<Vec<u8>, ApiError> {
        let r = self.send(self.http.get(self.url(path))).await?;
        r.bytes()
            .await
            .map(|b| b.to_vec())
            .map_err(|e| ApiError::Other(format!("reading GET {path}: {e}")))
    }

    /// POST a scene; the job.
    pub async fn submit(&self, scene: &Value) -> Result<Value, ApiError> {
        let r = self
            .send(self.http.post(self.url("/v1/jobs")).json(scene))
            .await?;
        r.json()
            .await
            .map_err(|e| ApiError::Other(format!("bad JSON from POST /v1/jobs: {e}")))
    }

    /// DELETE the job (cancel); the job.
    pub async fn cancel(&self, id: &str) -> Result<Value, ApiError> {
        let path = job_path(id);
        let r = self.send(self.http.delete(self.url(&path))).await?;
        r.json()
            .await
            .map_err(|e| ApiError::Other(format!("bad JSON from DELETE {path}: {e}")))
    }

    /// Open the job's event websocket.
    pub async fn events(
        &self,
        id: &str,
    ) -> Result<
        tokio_tungstenite::WebSocketStream<
            tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>,
        >,
        ApiError,
    > {
        use tokio_tungstenite::tungstenite::client::IntoClientRequest;
        use tokio_tungstenite::tungstenite::http::HeaderValue;
        let ws_base = if let Some(rest) = self.base.strip_prefix("https://") {
            format!("wss://{rest}")
        } else if let Some(rest) = self.base.strip_prefix("http://") {
            format!("ws://{rest}")
        } else {
            self.base.clone()
        };
        let url = format!("{ws_base}{}/events", job_path(id));
        let mut req = url
            .as_str()
            .into_client_request()
            .map_err(|e| ApiError::Other(format!("bad websocket URL {url}: {e}")))?;
        if let Some(t) = &self.token {
            let v = HeaderValue::from_str(&format!("Bearer {t}"))
                .map_err(|_| ApiError::Other("the token is not a valid header value".into()))?;
            req.headers_mut().insert("authorization", v);
        }
        use tokio_tungstenite::tungstenite::Error as WsError;
        match tokio_tungstenite::connect_async(req).await {
            Ok((ws, _)) => Ok(ws),
            Err(WsError::Http(resp)) => {
                let s = resp.status().as_u16();
                let body = resp
                    .body()
                    .as_ref()
                    .map(|b| String::from_utf8_lossy(b).to_string())
                    .unwrap_or_default();
                let problem: Value = serde_json::from_str(&body).unwrap_or(Value::Null);
                let detail = problem
                    .get("detail")
                    .and_then(Value::as_str)
                    .unwrap_or(&body)
                    .to_string();
                let pcode = problem
                    .get("code")
                    .and_then(Value::as_str)
                    .unwrap_or("error")
                    .to_string();
                Err(match s {
                    401 | 403 => ApiError::Auth(s, detail),
                    _ => ApiError::Status(s, pcode, detail),
                })
            }
            Err(WsError::Io(e)) => Err(ApiError::Unreachable(e.to_string())),
            Err(e) => Err(ApiError::Other(format!("websocket {url}: {e}"))),
        }
    }
}

/// `/v1/jobs/{id}` with the id percent-encoded where needed.
pub fn job_path(id: &str) -> String {
    let enc: String = id
        .bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b == b'-' || b == b'_' || b == b'.' || b == b'~' {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect();
    format!("/v1/jobs/{enc}")
}

/// A tokio runtime for one command.
pub fn runtime() -> Result<tokio::runtime::Runtime, ApiError> {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| ApiError::Other(format!("cannot start the async runtime: {e}")))
}

/// A string field of a job.
pub fn s<'a>(job: &'a Value, key: &str) -> &'a str {
    job.get(key).and_then(Value::as_str).unwrap_or("")
}

/// The exit code for a job's final status.
pub fn status_code(job: &Value) -> u8 {
    match s(job, "status") {
        "succeeded" => code::OK,
        "cancelled" => code::CANCELLED,
        _ => code::FAILED,
    }
}

/// Remove control characters (terminal escapes) from text that came from the server.
pub fn clean(text: &str) -> String {
    text.chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}
