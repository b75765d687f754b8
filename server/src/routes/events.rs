//! `GET /v1/jobs/{id}/events`: the websocket of a job. First a snapshot (job + recent records),
//! then live records and state changes; a subscriber that falls behind the job's bounded event
//! ring gets a fresh snapshot (`resync: true`) instead of unbounded buffering; the final state
//! event is always sent, then the server closes the socket with code 1000.

use crate::error::{ApiError, ApiResult, Problem};
use crate::jobs::model::{Event, JobRecord};
use crate::jobs::{Live, Subscription};
use crate::state::AppState;
use crate::time::now_ms;
use axum::extract::ws::{
    CloseFrame, Message, WebSocket, WebSocketUpgrade, rejection::WebSocketUpgradeRejection,
};
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::Response;
use futures_util::{SinkExt, StreamExt};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::broadcast::error::RecvError;

/// Stream a job's events.
///
/// Text frames, each one JSON [`Event`] with a `type` tag: `snapshot` (first, and after a
/// resync), `record` (one diagnostics record), `state` (a state change; the last one is final).
#[utoipa::path(
    get, path = "/v1/jobs/{id}/events", tag = "jobs", params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 101, description = "Switching to the websocket protocol; frames are Event JSON", body = Event),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 426, description = "Not a websocket upgrade request", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = []))
)]
pub async fn events(
    State(state): State<AppState>,
    Path(id): Path<String>,
    ws: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> ApiResult<Response> {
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
    Ok(ws.on_upgrade(move |socket| async move {
        let span = tracing::info_span!("events");
        let _ = tracing::Instrument::instrument(stream(socket, sub, jobs, shutdown), span).await;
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
        Subscription::Live(l) => l,
    };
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
            incoming = rx_ws.next() => match incoming {
                None | Some(Err(_)) | Some(Ok(Message::Close(_))) => return Ok(()),
                Some(Ok(_)) => {}
            },
            _ = shutdown.changed() => {
                return close(tx, rx_ws, 1001, "server shutting down").await;
            }
        }
    }
}

/// Send a close frame and wait (briefly) for the peer's close reply.
async fn close(
    mut tx: futures_util::stream::SplitSink<WebSocket, Message>,
    mut rx: futures_util::stream::SplitStream<WebSocket>,
    code: u16,
    reason: &'static str,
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
