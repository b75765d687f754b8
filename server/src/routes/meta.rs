//! `/healthz` (public) and `/v1/version`.

use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use axum::http::StatusCode;
use serde::Serialize;
use utoipa::ToSchema;

/// Health of the server.
#[derive(Debug, Serialize, ToSchema)]
pub struct Health {
    /// `ok`, or `degraded` when the shared database is unreachable.
    pub status: String,
    /// Jobs waiting to run.
    pub queued: usize,
    /// The shared database (`--store postgres://...`): `ok`, or `unreachable` (then the status
    /// is 503). Absent with the embedded store.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub database: Option<String>,
}

/// Liveness (no token needed), and with a shared store whether its database answers.
#[utoipa::path(get, path = "/healthz", tag = "meta", responses(
    (status = 200, description = "Alive", body = Health),
    (status = 503, description = "The shared database is unreachable", body = Health),
))]
pub async fn healthz(State(state): State<AppState>) -> (StatusCode, Json<Health>) {
    let jobs = state.jobs.clone();
    let probe = tokio::task::spawn_blocking(move || {
        let db = jobs.store().shared().map(|q| q.ping());
        (db, jobs.queued())
    })
    .await;
    let (db, queued) = probe.unwrap_or_default();
    let (code, database) = match db {
        None => (StatusCode::OK, None),
        Some(Ok(())) => (StatusCode::OK, Some("ok".to_string())),
        Some(Err(e)) => {
            tracing::warn!(error = %e, "healthz: database unreachable");
            (
                StatusCode::SERVICE_UNAVAILABLE,
                Some("unreachable".to_string()),
            )
        }
    };
    (
        code,
        Json(Health {
            status: if code == StatusCode::OK {
                "ok"
            } else {
                "degraded"
            }
            .into(),
            queued,
            database,
        }),
    )
}

/// Versions of this server and its solver.
#[derive(Debug, Serialize, ToSchema)]
pub struct Version {
    /// mlemp-server version.
    pub server: String,
    /// mlemp-core version (recorded in every result.json).
    pub core: String,
    /// Version of this HTTP API.
    pub api: String,
}

/// Server and solver versions.
#[utoipa::path(
    get, path = "/v1/version", tag = "meta",
    responses((status = 200, description = "Versions", body = Version)),
    security(("bearer" = []))
)]
pub async fn version() -> Json<Version> {
    Json(Version {
        server: env!("CARGO_PKG_VERSION").into(),
        core: mlemp_core::simulation::VERSION.into(),
        api: "v1".into(),
    })
}
