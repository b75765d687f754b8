//! `GET /v1/jobs/{id}/events`: the websocket of a job. First a snapshot (job + recent records),
//! then live records and state changes; a subscriber that falls behind the job's bounded event
//! ring gets a fresh snapshot (`resync: true`) instead of unbounded buffering; the final state
//! event is always sent, then the server closes the socket with code 1000.
//!
//! Live field frames (binary messages, `docs/live-frames.md`): asked for in the query
//! (`?frames=speed&every_ms=1000&encoding=u8`) or by a text message
//! `{"frames": {"field": .., "encoding": .., "every_ms": .., "every_steps": ..}}` (`null` stops
//! them). A browser cannot set headers on a websocket: it offers the subprotocols `mlemp.v1` and
//! `mlemp.bearer.<base64url(token)>`; the server answers `mlemp.v1`, never echoing the token,
//! which stays out of URLs and logs.

use crate::error::{ApiError, ApiResult, ErrorCode, Problem};
use crate::extract::{ApiPath, ApiQuery};
use crate::jobs::frames::{
    DEFAULT_EVERY_MS, EVERY_MS_RANGE, EVERY_STEPS_RANGE, Encoding, FrameRequest, FrameSubscription,
    parse_field,
};
use crate::jobs::model::{Event, JobRecord};
use crate::jobs::{Live, Remote, Subscription};
use crate::state::AppState;
use crate::store::RemoteEvent;
use crate::time::now_ms;
use axum::extract::State;
use axum::extract::ws::{
    CloseFrame, Message, WebSocket, WebSocketUpgrade, rejection::WebSocketUpgradeRejection,
};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::Response;
use futures_util::{SinkExt, StreamExt};
use serde::Deserialize;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::broadcast::error::RecvError;
use utoipa::IntoParams;

/// The websocket subprotocol of this API (a client that offers subprotocols must offer it).
pub const SUBPROTOCOL: &str = "mlemp.v1";
/// Prefix of the subprotocol that carries the bearer token, base64url-encoded (no padding).
pub const BEARER_SUBPROTOCOL: &str = "mlemp.bearer.";

/// Query of the events route: live field frames.
#[derive(Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct EventsQuery {
    /// Send binary field frames of this field: u | v | p | speed | vorticity. Default: none.
    pub frames: Option<String>,
    /// Frame values: `f32` (4 bytes per cell, NaN = solid) or `u8` (levels 0-254 between the
    /// frame's min and max, 255 = solid). Default: u8.
    pub encoding: Option<String>,
    /// At most one frame every this many milliseconds (20-3600000). Default: 1000 when
    /// `every_steps` is not given either.
    pub every_ms: Option<u64>,
    /// At most one frame every this many steps (1-1000000000).
    pub every_steps: Option<u64>,
}

/// A frame request as a client sends it in a text message (`{"frames": {...}}`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FramesMessage {
    field: String,
    #[serde(default)]
    encoding: Option<String>,
    #[serde(default)]
    every_ms: Option<u64>,
    #[serde(default)]
    every_steps: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ClientMessage {
    frames: Option<FramesMessage>,
}

/// Validate a frame request; the error names the offending parameter.
fn frame_request(
    field: &str,
    encoding: Option<&str>,
    every_ms: Option<u64>,
    every_steps: Option<u64>,
) -> Result<FrameRequest, String> {
    let field = parse_field(field).ok_or_else(|| {
        format!("frames: unknown field `{field}` (u | v | p | speed | vorticity)")
    })?;
    let encoding = match encoding {
        None => Encoding::U8,
        Some(e) => Encoding::parse(e)
            .ok_or_else(|| format!("encoding: unknown encoding `{e}` (f32 | u8)"))?,
    };
    if let Some(m) = every_ms
        && !EVERY_MS_RANGE.contains(&m)
    {
        return Err(format!(
            "every_ms: {m} is outside {}-{}",
            EVERY_MS_RANGE.start(),
            EVERY_MS_RANGE.end()
        ));
    }
    if let Some(n) = every_steps
        && !EVERY_STEPS_RANGE.contains(&n)
    {
        return Err(format!(
            "every_steps: {n} is outside {}-{}",
            EVERY_STEPS_RANGE.start(),
            EVERY_STEPS_RANGE.end()
        ));
    }
    let every_ms = match (every_ms, every_steps) {
        (None, None) => Some(DEFAULT_EVERY_MS),
        (m, _) => m,
    };
    Ok(FrameRequest {
        field,
        encoding,
        every_steps,
        every_ms,
    })
}

/// The subprotocols a websocket upgrade request offers.
fn offered_protocols(headers: &HeaderMap) -> impl Iterator<Item = &str> {
    headers
        .get_all(header::SEC_WEBSOCKET_PROTOCOL)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .map(str::trim)
}

/// The bearer token a browser's websocket upgrade carries in its subprotocols
/// (`mlemp.bearer.<base64url(token)>`); None for other requests.
pub fn subprotocol_token(headers: &HeaderMap) -> Option<String> {
    let upgrade = headers
        .get(header::UPGRADE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.eq_ignore_ascii_case("websocket"));
    if !upgrade {
        return None;
    }
    offered_protocols(headers)
        .find_map(|p| p.strip_prefix(BEARER_SUBPROTOCOL))
        .and_then(base64url_decode)
        .and_then(|b| String::from_utf8(b).ok())
}

/// Decode unpadded base64url (RFC 4648 section 5); None on any other character.
fn base64url_decode(s: &str) -> Option<Vec<u8>> {
    let val = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'-' => 62,
            b'_' => 63,
            _ => return None,
        } as u32)
    };
    let bytes = s.as_bytes();
    if bytes.len() % 4 == 1 {
        return None;
    }
    let mut out = Vec::with_capacity(bytes.len() * 3 / 4);
    for chunk in bytes.chunks(4) {
        let mut acc = 0u32;
        for (k, &c) in chunk.iter().enumerate() {
            acc |= val(c)? << (18 - 6 * k);
        }
        let n = chunk.len() - 1;
        out.extend_from_slice(&acc.to_be_bytes()[1..1 + n]);
    }
    Some(out)
}

/// Stream a job's events.
///
/// Text messages, each one JSON [`Event`] with a `type` tag: `snapshot` (first, and after a
/// resync), `record` (one diagnostics record), `state` (a state change; the last one is final).
///
/// **Live field frames.** With `frames=<field>` in the query, or after the client sends the
/// text message `{"frames": {"field": "speed", "encoding": "u8", "every_ms": 1000,
/// "every_steps": null}}` (`{"frames": null}` stops them), a running job also sends binary
/// messages, at most one every `every_steps` steps or `every_ms` ms. Layout (little-endian):
/// bytes 0-3 `MLF1`; 4 u8 encoding (0 f32, 1 u8); 5 u8 name length L; 6-7 zero; 8 u64 step;
/// 16 f64 t; 24 u32 nx; 28 u32 ny; 32 f32 min; 36 f32 max (over fluid cells); 40 f32 dx;
/// 44 f32 dy; 48 the field name, zero-padded to a multiple of 4; then nx*ny row-major values
/// (`value[j*nx+i]`, cell centres): f32 (NaN = solid) or u8 levels
/// `round(254 (v - min) / (max - min))` (255 = solid). Only the latest frame is kept: a slow
/// client skips frames. Rendering is capped at 1.5% of the solver's time, so on large grids
/// frames can come less often than asked. An invalid text message closes the socket with code 1008 and the reason.
///
/// **Authentication from a browser.** Offer the subprotocols `mlemp.v1` and
/// `mlemp.bearer.<base64url(token)>` (no padding); the server selects `mlemp.v1`. A client that
/// can set headers sends `Authorization: Bearer <token>` as on every route.
#[utoipa::path(
    get, path = "/v1/jobs/{id}/events", tag = "jobs",
    params(("id" = String, Path, description = "Job id"), EventsQuery),
    responses(
        (status = 101, description = "Switching to the websocket protocol; text messages are Event JSON, binary messages field frames", body = Event),
        (status = 400, description = "Bad frame query", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 426, description = "Not a websocket upgrade request", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = []))
)]
pub async fn events(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
    ApiQuery(q): ApiQuery<EventsQuery>,
    ws: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> ApiResult<Response> {
    let frames = match &q.frames {
        None => None,
        Some(f) => Some(
            frame_request(f, q.encoding.as_deref(), q.every_ms, q.every_steps)
                .map_err(|m| ApiError::bad_request(ErrorCode::InvalidQuery, m))?,
        ),
    };
    let jobs = state.jobs.clone();
    let sub = tokio::task::spawn_blocking(move || jobs.subscribe(&id))
        .await
        .map_err(ApiError::internal)??;
    let sub = sub.ok_or_else(|| ApiError::not_found("job"))?;
    let ws = ws.map_err(|e| {
        ApiError::new(
            StatusCode::UPGRADE_REQUIRED,
            crate::error::ErrorCode::WebsocketRequired,
            e.body_text(),
        )
    })?;
    let shutdown = state.shutdown.clone();
    let jobs = state.jobs.clone();
    Ok(ws
        .protocols([SUBPROTOCOL])
        .on_upgrade(move |socket| async move {
            let span = tracing::info_span!("events");
            let _ =
                tracing::Instrument::instrument(stream(socket, sub, jobs, shutdown, frames), span)
                    .await;
        }))
}

fn text(e: &Event) -> Message {
    Message::text(serde_json::to_string(e).unwrap_or_default())
}

fn final_state(job: &JobRecord) -> Message {
    text(&Event::State {
        job: job.view(now_ms()),
    })
}

async fn stream(
    socket: WebSocket,
    sub: Subscription,
    jobs: Arc<crate::jobs::JobManager>,
    mut shutdown: tokio::sync::watch::Receiver<bool>,
    frames: Option<FrameRequest>,
) -> Result<(), axum::Error> {
    let (mut tx, mut rx_ws) = socket.split();
    let live: Arc<Live> = match sub {
        Subscription::Finished(job) => {
            tx.send(text(&Event::Snapshot {
                job: job.view(now_ms()),
                recent: job.last.into_iter().collect(),
                resync: false,
            }))
            .await?;
            tx.send(final_state(&job)).await?;
            return close(tx, rx_ws, 1000, "job finished").await;
        }
        Subscription::Remote(r) => return stream_remote(tx, rx_ws, *r, jobs, shutdown).await,
        Subscription::Live(l) => l,
    };
    let mut frame_sub: Option<FrameSubscription> = frames.map(|r| live.frames.subscribe(r));
    let (snap, job, mut rx) = live.subscribe(false);
    tx.send(text(&snap)).await?;
    if job.status.is_final() {
        tx.send(final_state(&job)).await?;
        return close(tx, rx_ws, 1000, "job finished").await;
    }
    loop {
        tokio::select! {
            m = rx.recv() => match m {
                Ok(m) => {
                    tx.send(Message::text(m.text.to_string())).await?;
                    if m.is_final {
                        return close(tx, rx_ws, 1000, "job finished").await;
                    }
                }
                Err(RecvError::Lagged(n)) => {
                    tracing::debug!(skipped = n, "subscriber lagged: resync");
                    let (snap, job, fresh) = live.subscribe(true);
                    rx = fresh;
                    tx.send(text(&snap)).await?;
                    if job.status.is_final() {
                        tx.send(final_state(&job)).await?;
                        return close(tx, rx_ws, 1000, "job finished").await;
                    }
                }
                Err(RecvError::Closed) => {
                    let job = live.job();
                    let job = match jobs.store().get_job(&job.id) { Ok(Some(j)) => j, _ => job };
                    tx.send(final_state(&job)).await?;
                    return close(tx, rx_ws, 1000, "job finished").await;
                }
            },
            frame = next_frame(&mut frame_sub) => match frame {
                Some(bytes) => tx.send(Message::Binary(bytes)).await?,
                None => frame_sub = None,
            },
            incoming = rx_ws.next() => match incoming {
                None | Some(Err(_)) | Some(Ok(Message::Close(_))) => return Ok(()),
                Some(Ok(Message::Text(t))) => {
                    if let Err(reason) = client_message(&t, &live, &mut frame_sub) {
                        return close(tx, rx_ws, 1008, reason).await;
                    }
                }
                Some(Ok(_)) => {}
            },
            _ = shutdown.changed() => {
                return close(tx, rx_ws, 1001, "server shutting down").await;
            }
        }
    }
}

/// How often a subscriber of a job on another node re-reads its stored record, to end the
/// stream even when the final event's notification was lost (the fallback; events are pushed).
const REMOTE_POLL: Duration = Duration::from_secs(2);

/// Stream a job that runs on another node (shared store): the stored snapshot, then the events
/// that node relays; a resync (lost notifications, a lagging subscriber) sends a fresh stored
/// snapshot with `resync: true`. Live field frames are not relayed across nodes: a frame
/// request is validated and then has no effect.
async fn stream_remote(
    mut tx: futures_util::stream::SplitSink<WebSocket, Message>,
    mut rx_ws: futures_util::stream::SplitStream<WebSocket>,
    remote: Remote,
    jobs: Arc<crate::jobs::JobManager>,
    mut shutdown: tokio::sync::watch::Receiver<bool>,
) -> Result<(), axum::Error> {
    let Remote {
        job,
        recent,
        mut rx,
    } = remote;
    let id = job.id.clone();
    tx.send(text(&Event::Snapshot {
        job: job.view(now_ms()),
        recent,
        resync: false,
    }))
    .await?;
    let mut poll = tokio::time::interval(REMOTE_POLL);
    poll.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    poll.tick().await;
    let mut relayed = true;
    loop {
        let resync = tokio::select! {
            m = rx.recv(), if relayed => match m {
                Ok(RemoteEvent::Event { text, is_final }) => {
                    tx.send(Message::text(text.to_string())).await?;
                    if is_final {
                        return close(tx, rx_ws, 1000, "job finished").await;
                    }
                    false
                }
                Ok(RemoteEvent::Resync) | Err(RecvError::Lagged(_)) => true,
                Err(RecvError::Closed) => {
                    // the relay went away (never while the store is open): poll only
                    relayed = false;
                    false
                }
            },
            _ = poll.tick() => {
                let (j, i) = (jobs.clone(), id.clone());
                let stored = tokio::task::spawn_blocking(move || j.store().get_job(&i)).await;
                if let Ok(Ok(Some(job))) = stored
                    && job.status.is_final()
                {
                    tx.send(final_state(&job)).await?;
                    return close(tx, rx_ws, 1000, "job finished").await;
                }
                false
            }
            incoming = rx_ws.next() => match incoming {
                None | Some(Err(_)) | Some(Ok(Message::Close(_))) => return Ok(()),
                Some(Ok(Message::Text(t))) => {
                    if let Err(reason) = remote_client_message(&t) {
                        return close(tx, rx_ws, 1008, reason).await;
                    }
                    false
                }
                Some(Ok(_)) => false,
            },
            _ = shutdown.changed() => {
                return close(tx, rx_ws, 1001, "server shutting down").await;
            }
        };
        if resync {
            let (j, i) = (jobs.clone(), id.clone());
            let stored = tokio::task::spawn_blocking(move || j.stored_snapshot(&i)).await;
            let Ok(Ok(Some((job, recent)))) = stored else {
                continue;
            };
            tx.send(text(&Event::Snapshot {
                job: job.view(now_ms()),
                recent,
                resync: true,
            }))
            .await?;
            if job.status.is_final() {
                tx.send(final_state(&job)).await?;
                return close(tx, rx_ws, 1000, "job finished").await;
            }
        }
    }
}

/// Validate a client's text message on a relayed stream (frames are not relayed).
fn remote_client_message(text: &str) -> Result<(), String> {
    let m: ClientMessage = serde_json::from_str(text).map_err(|e| {
        let mut r = format!("invalid message: {e}");
        r.truncate(120);
        r
    })?;
    if let Some(f) = m.frames {
        frame_request(&f.field, f.encoding.as_deref(), f.every_ms, f.every_steps)?;
    }
    Ok(())
}

/// The next due frame of the subscription; pending forever without one.
async fn next_frame(sub: &mut Option<FrameSubscription>) -> Option<axum::body::Bytes> {
    match sub {
        Some(s) => s.next().await,
        None => std::future::pending().await,
    }
}

/// Apply a client's text message (a frame request); the error is the close reason.
fn client_message(
    text: &str,
    live: &Arc<Live>,
    sub: &mut Option<FrameSubscription>,
) -> Result<(), String> {
    let m: ClientMessage = serde_json::from_str(text).map_err(|e| {
        let mut r = format!("invalid message: {e}");
        r.truncate(120);
        r
    })?;
    match m.frames {
        None => *sub = None,
        Some(f) => {
            let r = frame_request(&f.field, f.encoding.as_deref(), f.every_ms, f.every_steps)?;
            match sub {
                Some(s) => s.set(r),
                None => *sub = Some(live.frames.subscribe(r)),
            }
        }
    }
    Ok(())
}

/// Send a close frame and wait (briefly) for the peer's close reply.
async fn close(
    mut tx: futures_util::stream::SplitSink<WebSocket, Message>,
    mut rx: futures_util::stream::SplitStream<WebSocket>,
    code: u16,
    reason: impl Into<axum::extract::ws::Utf8Bytes>,
) -> Result<(), axum::Error> {
    tx.send(Message::Close(Some(CloseFrame {
        code,
        reason: reason.into(),
    })))
    .await?;
    let _ = tokio::time::timeout(Duration::from_secs(2), async {
        while let Some(Ok(m)) = rx.next().await {
            if matches!(m, Message::Close(_)) {
                break;
            }
        }
    })
    .await;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::jobs::frames::FieldKind;

    #[test]
    fn base64url_round_trips_tokens_of_every_length() {
        // "s3cr3t/+=" in base64url without padding, and the shorter tails
        assert_eq!(base64url_decode("czNjcjN0Lys9").unwrap(), b"s3cr3t/+=");
        assert_eq!(base64url_decode("YQ").unwrap(), b"a");
        assert_eq!(base64url_decode("YWI").unwrap(), b"ab");
        assert_eq!(base64url_decode("").unwrap(), b"");
        assert!(base64url_decode("YQ=").is_none());
        assert!(base64url_decode("Y").is_none());
    }

    #[test]
    fn the_token_subprotocol_is_read_only_from_websocket_upgrades() {
        let mut h = HeaderMap::new();
        h.insert(
            header::SEC_WEBSOCKET_PROTOCOL,
            "mlemp.v1, mlemp.bearer.czNjcjN0Lys9".parse().unwrap(),
        );
        assert_eq!(subprotocol_token(&h), None);
        h.insert(header::UPGRADE, "websocket".parse().unwrap());
        assert_eq!(subprotocol_token(&h).as_deref(), Some("s3cr3t/+="));
    }

    #[test]
    fn frame_requests_name_the_bad_parameter() {
        assert!(
            frame_request("temperature", None, None, None)
                .unwrap_err()
                .starts_with("frames:")
        );
        assert!(
            frame_request("speed", Some("f16"), None, None)
                .unwrap_err()
                .starts_with("encoding:")
        );
        assert!(
            frame_request("speed", None, Some(5), None)
                .unwrap_err()
                .starts_with("every_ms:")
        );
        assert!(
            frame_request("speed", None, None, Some(0))
                .unwrap_err()
                .starts_with("every_steps:")
        );
        let r = frame_request("pressure", None, None, None).unwrap();
        assert_eq!(
            (r.field, r.encoding, r.every_ms, r.every_steps),
            (FieldKind::P, Encoding::U8, Some(DEFAULT_EVERY_MS), None)
        );
    }
}
