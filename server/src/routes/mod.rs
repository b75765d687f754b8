//! HTTP handlers, one file per resource. Every handler is registered with utoipa-axum's
//! `routes!`, so the OpenAPI document and the router cannot drift.

pub mod events;
pub mod jobs;
pub mod meta;
pub mod outputs;

use crate::app::AppState;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// Routes that need the bearer token (when one is configured).
pub fn protected() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(jobs::submit, jobs::list))
        .routes(routes!(jobs::get_job, jobs::cancel))
        .routes(routes!(events::events))
        .routes(routes!(outputs::fields))
        .routes(routes!(outputs::particles))
        .routes(routes!(outputs::result))
        .routes(routes!(outputs::probes))
        .routes(routes!(outputs::files))
        .routes(routes!(outputs::file))
        .routes(routes!(meta::version))
}

/// Routes open to everyone (health; the docs are added in `app`).
pub fn public() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(meta::healthz))
}
