//! The application: shared state, the router (API routes + auth + docs + CORS + tracing +
//! fallback) and the OpenAPI document generated from the handlers.

use crate::config::Config;
use crate::error::ApiError;
use crate::jobs::JobManager;
use axum::Router;
use axum::extract::{Request, State};
use axum::http::{HeaderName, HeaderValue, Method, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use std::sync::Arc;
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::trace::TraceLayer;
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::{Modify, OpenApi};
use utoipa_swagger_ui::SwaggerUi;

/// State shared by the handlers.
#[derive(Clone)]
pub struct AppState {
    pub jobs: Arc<JobManager>,
    pub cfg: Arc<Config>,
    /// Flips to true when the server starts shutting down (websockets close with 1001).
    pub shutdown: tokio::sync::watch::Receiver<bool>,
}

struct BearerScheme;

impl Modify for BearerScheme {
    fn modify(&self, api: &mut utoipa::openapi::OpenApi) {
        if let Some(c) = api.components.as_mut() {
            c.add_security_scheme(
                "bearer",
                SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()),
            );
        }
    }
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "mlemp job service",
        description = "Submit 2D incompressible-flow scenes (MLEMP solver), stream their diagnostics, fetch fields, particles and run directories. Errors are RFC 9457 problem+json with a stable `code`.",
        license(name = "MIT OR Apache-2.0")
    ),
    components(schemas(crate::error::Problem, crate::error::FieldError, crate::jobs::model::Event)),
    modifiers(&BearerScheme),
    tags(
        (name = "jobs", description = "Submit, list, watch and cancel jobs"),
        (name = "outputs", description = "Fields, particles, results and run-directory files"),
        (name = "meta", description = "Health and versions"),
    )
)]
struct ApiDoc;

/// The OpenAPI 3.1 document (what `/openapi.json` serves and `openapi/openapi.json` holds).
pub fn openapi() -> utoipa::openapi::OpenApi {
    let mut api = ApiDoc::openapi();
    api.merge(crate::routes::public().into_openapi());
    api.merge(crate::routes::protected().into_openapi());
    // keep the version stable across crate bumps only through the package version
    api.info.version = env!("CARGO_PKG_VERSION").into();
    api
}

/// Constant-time comparison of two byte strings.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

async fn auth(State(state): State<AppState>, req: Request, next: Next) -> Response {
    if let Some(token) = &state.cfg.token {
        let ok = req
            .headers()
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| {
                v.strip_prefix("Bearer ")
                    .or_else(|| v.strip_prefix("bearer "))
            })
            .is_some_and(|t| same(t.trim().as_bytes(), token.as_bytes()))
            // a browser's websocket carries the token in a subprotocol (never in the URL)
            || crate::routes::events::subprotocol_token(req.headers())
                .is_some_and(|t| same(t.as_bytes(), token.as_bytes()));
        if !ok {
            return ApiError::unauthorized().into_response();
        }
    }
    next.run(req).await
}

async fn not_found() -> ApiError {
    ApiError::not_found("route")
}

fn cors(origins: &[String]) -> Option<CorsLayer> {
    if origins.is_empty() {
        return None;
    }
    let allow = if origins.iter().any(|o| o == "*") {
        AllowOrigin::any()
    } else {
        AllowOrigin::list(origins.iter().filter_map(|o| HeaderValue::from_str(o).ok()))
    };
    Some(
        CorsLayer::new()
            .allow_origin(allow)
            .allow_methods([Method::GET, Method::POST, Method::DELETE])
            .allow_headers([
                header::AUTHORIZATION,
                header::CONTENT_TYPE,
                HeaderName::from_static("idempotency-key"),
            ])
            .expose_headers([header::LOCATION, header::RETRY_AFTER]),
    )
}

/// The full router for `state`.
pub fn router(state: AppState) -> Router {
    let (protected, _) = crate::routes::protected().split_for_parts();
    let protected = protected.route_layer(middleware::from_fn_with_state(state.clone(), auth));
    let (public, _) = crate::routes::public().split_for_parts();
    let docs: Router<AppState> = SwaggerUi::new("/docs")
        .url("/openapi.json", openapi())
        .into();
    let mut app = public
        .merge(protected)
        .merge(docs)
        .merge(crate::web::router())
        .fallback(not_found)
        .with_state(state.clone())
        .layer(TraceLayer::new_for_http().make_span_with(|req: &Request| {
            tracing::info_span!("request", method = %req.method(), path = %req.uri().path())
        }));
    if let Some(c) = cors(&state.cfg.cors_origins) {
        app = app.layer(c);
    }
    app
}
