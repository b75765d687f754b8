//! The server-facing side of the CLI: connection options, the HTTP client (reqwest on rustls
//! with the ring provider) reading the typed wire of `mlemp_api`, API errors mapped to exit
//! codes, the bounded retry of 429 answers, and the websocket connection.

use crate::wire;
use clap::Args;
use mlemp_api::{FieldError, Job, JobStatus, Problem};
use serde::de::DeserializeOwned;
use serde_json::Value;
use std::process::ExitCode;
use std::time::Duration;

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
    /// 422: the detail and the scene's errors, each at its JSON pointer.
    Invalid(String, Vec<FieldError>),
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
                eprintln!("error: {s} from {server}: {}", clean(d));
                eprintln!("  (pass the server's token with --token or MLEMP_TOKEN)");
            }
            ApiError::Invalid(d, errs) => {
                eprintln!("error: the server refused the scene: {}", clean(d));
                for e in errs {
                    eprintln!(
                        "  {}: {} (got {})",
                        clean(&e.pointer),
                        clean(&e.message),
                        e.value
                    );
                }
            }
            ApiError::Status(s, c, d) => eprintln!("error: {s} {}: {}", clean(c), clean(d)),
            ApiError::Other(e) => eprintln!("error: {}", clean(e)),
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

/// The error for a non-success answer with body `text`: the problem's code and detail when
/// the body is `application/problem+json`, else the first 300 characters of the body.
fn status_error(status: reqwest::StatusCode, text: &str) -> ApiError {
    let s = status.as_u16();
    let problem: Option<Problem> = serde_json::from_str(text).ok();
    let detail = problem
        .as_ref()
        .map(|p| p.detail.clone())
        .unwrap_or_else(|| text.chars().take(300).collect());
    match (s, problem) {
        (401 | 403, _) => ApiError::Auth(s, detail),
        (422, p) => ApiError::Invalid(detail, p.map(|p| p.errors).unwrap_or_default()),
        (_, Some(p)) => ApiError::Status(s, p.code.to_string(), detail),
        (_, None) => ApiError::Status(
            s,
            status.canonical_reason().unwrap_or("error").to_string(),
            detail,
        ),
    }
}

/// How a 429 (too many requests: the queue is full) is retried: at most `retries` more times,
/// waiting the answer's `Retry-After` seconds, else `first` doubled on every retry, never more
/// than `max` per wait.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Backoff {
    /// Retries after the first attempt. Default: 5.
    pub retries: u32,
    /// First wait without a `Retry-After`. Default: 0.5 s.
    pub first: Duration,
    /// Longest single wait. Default: 30 s.
    pub max: Duration,
}

impl Default for Backoff {
    fn default() -> Self {
        Backoff {
            retries: 5,
            first: Duration::from_millis(500),
            max: Duration::from_secs(30),
        }
    }
}

impl Backoff {
    /// The wait before retry number `attempt` (0 for the first retry).
    pub fn delay(&self, attempt: u32, retry_after: Option<Duration>) -> Duration {
        retry_after
            .unwrap_or_else(|| self.first.saturating_mul(1u32 << attempt.min(16)))
            .min(self.max)
    }
}

/// `Retry-After` as delay-seconds (the HTTP-date form is not used by mlemp-server).
fn retry_after(resp: &reqwest::Response) -> Option<Duration> {
    resp.headers()
        .get(reqwest::header::RETRY_AFTER)?
        .to_str()
        .ok()?
        .trim()
        .parse::<u64>()
        .ok()
        .map(Duration::from_secs)
}

/// What `DELETE /v1/jobs/{id}` did.
#[derive(Debug)]
pub enum Deleted {
    /// The job and its files are gone.
    Removed,
    /// The job is still there: an older server, where DELETE cancels (the job as it is now).
    KeptByOldServer(Box<Job>),
}

/// A connection to one server.
pub struct Api {
    pub base: String,
    token: Option<String>,
    http: reqwest::Client,
    backoff: Backoff,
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
            .connect_timeout(Duration::from_secs(10))
            .build()
            .map_err(|e| ApiError::Other(format!("cannot build the HTTP client: {e}")))?;
        Ok(Api {
            base,
            token: args.token.clone().filter(|t| !t.is_empty()),
            http,
            backoff: Backoff::default(),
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

    /// Send, retrying 429 answers as [`Backoff`] says; the response of any status.
    async fn send_raw(&self, rb: reqwest::RequestBuilder) -> Result<reqwest::Response, ApiError> {
        let rb = self.auth(rb);
        let mut attempt = 0;
        loop {
            // a request with a streamed body cannot be cloned: it is sent once, unretried
            let resp = match rb.try_clone() {
                Some(r) => r.send().await.map_err(from_reqwest)?,
                None => return rb.send().await.map_err(from_reqwest),
            };
            if resp.status() != reqwest::StatusCode::TOO_MANY_REQUESTS
                || attempt >= self.backoff.retries
            {
                return Ok(resp);
            }
            let wait = self.backoff.delay(attempt, retry_after(&resp));
            eprintln!(
                "server busy (429): retry {} of {} in {:.1} s",
                attempt + 1,
                self.backoff.retries,
                wait.as_secs_f64()
            );
            tokio::time::sleep(wait).await;
            attempt += 1;
        }
    }

    /// Send; a non-success status is an error.
    async fn send(&self, rb: reqwest::RequestBuilder) -> Result<reqwest::Response, ApiError> {
        let resp = self.send_raw(rb).await?;
        let status = resp.status();
        if status.is_success() {
            return Ok(resp);
        }
        let text = resp.text().await.unwrap_or_default();
        Err(status_error(status, &text))
    }

    async fn text(resp: reqwest::Response, what: &str) -> Result<String, ApiError> {
        resp.text()
            .await
            .map_err(|e| ApiError::Other(format!("reading {what}: {e}")))
    }

    fn typed<T: DeserializeOwned>(text: &str, what: &str) -> Result<T, ApiError> {
        wire::from_str(text).map_err(|e| ApiError::Other(format!("bad JSON from {what}: {e}")))
    }

    /// GET `path` as JSON text.
    pub async fn get_text(&self, path: &str) -> Result<String, ApiError> {
        let r = self.send(self.http.get(self.url(path))).await?;
        Self::text(r, &format!("GET {path}")).await
    }

    /// GET `path` as the wire type `T`.
    pub async fn get<T: DeserializeOwned>(&self, path: &str) -> Result<T, ApiError> {
        let text = self.get_text(path).await?;
        Self::typed(&text, &format!("GET {path}"))
    }

    /// GET job `id`.
    pub async fn job(&self, id: &str) -> Result<Job, ApiError> {
        self.get(&job_path(id)).await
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
    pub async fn submit(&self, scene: &Value) -> Result<Job, ApiError> {
        let r = self
            .send(self.http.post(self.url("/v1/jobs")).json(scene))
            .await?;
        let text = Self::text(r, "POST /v1/jobs").await?;
        Self::typed(&text, "POST /v1/jobs")
    }

    /// Cancel job `id` (`POST /v1/jobs/{id}/cancel`); the job. A server that answers 404 or
    /// 405 (one that predates the cancel route) is asked with `DELETE /v1/jobs/{id}`, which
    /// cancels there.
    pub async fn cancel(&self, id: &str) -> Result<Job, ApiError> {
        let path = format!("{}/cancel", job_path(id));
        let resp = self.send_raw(self.http.post(self.url(&path))).await?;
        let status = resp.status();
        let text = Self::text(resp, &format!("POST {path}")).await?;
        if status.is_success() {
            return Self::typed(&text, &format!("POST {path}"));
        }
        // 404 on a newer server means no such job, and DELETE then answers 404 as well; a job
        // that exists is never 404 there, so DELETE only reaches servers without the route
        let no_route = status == reqwest::StatusCode::METHOD_NOT_ALLOWED
            || status == reqwest::StatusCode::NOT_FOUND;
        if !no_route {
            return Err(status_error(status, &text));
        }
        let path = job_path(id);
        let r = self.send(self.http.delete(self.url(&path))).await?;
        let text = Self::text(r, &format!("DELETE {path}")).await?;
        Self::typed(&text, &format!("DELETE {path}"))
    }

    /// Remove finished job `id` and its files (`DELETE /v1/jobs/{id}`), then check that it is
    /// gone (an older server, where DELETE cancels, still has it).
    ///
    /// # Errors
    /// 409 while the job is queued or running, 404 for no such job, as [`ApiError`].
    pub async fn delete(&self, id: &str) -> Result<Deleted, ApiError> {
        let path = job_path(id);
        self.send(self.http.delete(self.url(&path))).await?;
        match self.job(id).await {
            Err(ApiError::Status(404, ..)) => Ok(Deleted::Removed),
            Ok(job) => Ok(Deleted::KeptByOldServer(Box::new(job))),
            Err(e) => Err(e),
        }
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
                let status = reqwest::StatusCode::from_u16(s)
                    .unwrap_or(reqwest::StatusCode::INTERNAL_SERVER_ERROR);
                Err(status_error(status, &body))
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

/// The exit code for a job's final status.
pub fn status_code(job: &Job) -> u8 {
    match job.status {
        JobStatus::Succeeded => code::OK,
        JobStatus::Cancelled => code::CANCELLED,
        _ => code::FAILED,
    }
}

/// The wire name of a job status (`succeeded`).
pub fn status_name(s: JobStatus) -> &'static str {
    match s {
        JobStatus::Queued => "queued",
        JobStatus::Running => "running",
        JobStatus::Succeeded => "succeeded",
        JobStatus::Failed => "failed",
        JobStatus::Cancelled => "cancelled",
    }
}

/// The wire name of a serde unit enum (`deadline_exceeded`); empty if it is not a string.
pub fn wire_name<T: serde::Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(Value::String(s)) => s,
        _ => String::new(),
    }
}

/// Remove control characters (terminal escapes) from text that came from the server.
pub fn clean(text: &str) -> String {
    text.chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backoff_doubles_from_half_a_second_honours_retry_after_and_is_capped() {
        let b = Backoff::default();
        let waits: Vec<f64> = (0..8).map(|k| b.delay(k, None).as_secs_f64()).collect();
        assert_eq!(waits, [0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 30.0, 30.0]);
        assert_eq!(
            b.delay(0, Some(Duration::from_secs(5))),
            Duration::from_secs(5)
        );
        assert_eq!(b.delay(3, Some(Duration::ZERO)), Duration::ZERO);
        assert_eq!(b.delay(0, Some(Duration::from_secs(3600))), b.max);
        assert_eq!(b.delay(u32::MAX, None), b.max);
    }

    #[test]
    fn problems_map_to_exit_codes_with_their_code_and_pointers() {
        let p = r#"{"type":"urn:mlemp:problem:invalid_scene","title":"Unprocessable Entity",
            "status":422,"detail":"the scene has 1 error(s)","code":"invalid_scene",
            "errors":[{"pointer":"/grid/nx","message":"must be at least 2","value":0}]}"#;
        let e = status_error(reqwest::StatusCode::UNPROCESSABLE_ENTITY, p);
        assert_eq!(e.exit_code(), code::INVALID);
        match e {
            ApiError::Invalid(d, errs) => {
                assert_eq!(d, "the scene has 1 error(s)");
                assert_eq!(errs.len(), 1);
                assert_eq!(errs[0].pointer, "/grid/nx");
                assert_eq!(errs[0].value, serde_json::json!(0));
            }
            other => panic!("{other:?}"),
        }
        let busy = r#"{"type":"urn:mlemp:problem:queue_full","title":"Too Many Requests",
            "status":429,"detail":"full","code":"queue_full"}"#;
        let e = status_error(reqwest::StatusCode::TOO_MANY_REQUESTS, busy);
        assert_eq!(e.message(), "429 queue_full: full");
        assert_eq!(e.exit_code(), code::OTHER);
        let e = status_error(reqwest::StatusCode::FORBIDDEN, "");
        assert_eq!(e.exit_code(), code::AUTH);
        // not a problem body: the status's reason and the text
        let e = status_error(reqwest::StatusCode::BAD_GATEWAY, "upstream down");
        assert_eq!(e.message(), "502 Bad Gateway: upstream down");
    }
}
