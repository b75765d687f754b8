//! `/healthz` (public) and `/v1/version`.

use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use serde::Serialize;
use utoipa::ToSchema;

/// Health of the server.
#[derive(Debug, Serialize, ToSchema)]
pub struct Health {
    /// Always `ok` when the server answers.
    pub status: String,
    /// Jobs waiting to run.
    pub queued: usize,
}

/// Liveness (no token needed).
#[utoipa::path(get, path = "/healthz", tag = "meta", responses((status = 200, description = "Alive", body = Health)))]
pub async fn healthz(State(state): State<AppState>) -> Json<Health> {
    Json(Health {
        status: "ok".into(),
        queued: state.jobs.queued(),
    })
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
