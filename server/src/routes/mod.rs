//! HTTP handlers, one file per resource. Every handler is registered with utoipa-axum's
//! `routes!`, so the OpenAPI document and the router cannot drift.

pub mod events;
pub mod jobs;
pub mod meta;
pub mod metrics;
pub mod outputs;

use crate::state::AppState;
use axum::middleware;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// Routes that need the bearer token (when one is configured).
pub fn protected() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(jobs::submit, jobs::list))
        .routes(routes!(jobs::get_job, jobs::delete))
        .routes(routes!(jobs::cancel))
        .routes(routes!(events::events))
        .routes(routes!(meta::version))
        .routes(routes!(metrics::metrics))
        .merge(outputs())
}

/// The output routes: stored bytes with an `ETag` and `If-None-Match` -> 304.
fn outputs() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(outputs::fields))
        .routes(routes!(outputs::particles))
        .routes(routes!(outputs::result))
        .routes(routes!(outputs::probes))
        .routes(routes!(outputs::files))
        .routes(routes!(outputs::file))
        .route_layer(middleware::from_fn(outputs::etag))
}

/// Routes open to everyone (health; the docs are added in `app`).
pub fn public() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(meta::healthz))
}
