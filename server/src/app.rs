//! The application: the router (API routes + auth + docs + CORS + tracing + problem
//! fallback) and the OpenAPI document generated from the handlers. Depends on `routes` and
//! `state`; nothing under `routes` depends on this module.

use crate::error::ApiError;
pub use crate::state::AppState;
use axum::Router;
use axum::extract::{Request, State};
use axum::http::{HeaderName, HeaderValue, Method, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use std::time::Duration;
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::timeout::RequestBodyTimeoutLayer;
use tower_http::trace::TraceLayer;
use utoipa::openapi::content::ContentBuilder;
use utoipa::openapi::response::{Response as ApiResponse, ResponseBuilder};
use utoipa::openapi::schema::{Schema, SchemaType, Type};
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::openapi::{Ref, RefOr};
use utoipa::{Modify, OpenApi};
use utoipa_swagger_ui::SwaggerUi;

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
    components(schemas(crate::error::Problem, crate::error::FieldError, crate::error::ErrorCode, crate::jobs::model::Event, crate::routes::outputs::FieldFormat, mlemp_core::fields::FieldKind, crate::routes::outputs::ParticleFormat)),
    modifiers(&BearerScheme),
    tags(
        (name = "jobs", description = "Submit, list, watch and cancel jobs"),
        (name = "outputs", description = "Fields, particles, results and run-directory files"),
        (name = "meta", description = "Health, versions and metrics"),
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
    describe_what_is_sent(&mut api);
    api
}

/// A problem+json response object.
fn problem_response(description: &str) -> RefOr<ApiResponse> {
    RefOr::T(
        ResponseBuilder::new()
            .description(description)
            .content(
                "application/problem+json",
                ContentBuilder::new()
                    .schema(Some(Ref::from_schema_name("Problem")))
                    .build(),
            )
            .build(),
    )
}

/// The answers every handler can give without writing them in its own `responses`: 401 on
/// the protected operations, 400 `invalid_path` where the path has parameters, 410
/// `corrupt_result` on stored outputs, 503 `store_unavailable` on every job operation (a shared
/// database that cannot be reached); and diagnostics numbers declared nullable (a NaN or
/// infinite value is sent as null).
fn describe_what_is_sent(api: &mut utoipa::openapi::OpenApi) {
    for (path, item) in api.paths.paths.iter_mut() {
        let stored = path.starts_with("/v1/jobs/{id}") && !path.ends_with("/events");
        let ops = [
            (false, item.post.as_mut()),
            (false, item.delete.as_mut()),
            (stored, item.get.as_mut()),
        ];
        for (is_stored_get, op) in ops {
            let Some(op) = op else { continue };
            let r = &mut op.responses.responses;
            if op.security.is_some() {
                r.entry("401".into()).or_insert_with(|| {
                    problem_response("Missing or wrong bearer token (`unauthorized`)")
                });
            }
            if path.contains('{') {
                r.entry("400".into()).or_insert_with(|| {
                    problem_response("A path parameter is not valid (`invalid_path`)")
                });
            }
            if path.starts_with("/v1/jobs") {
                r.entry("503".into()).or_insert_with(|| {
                    problem_response(
                        "The shared database cannot be reached right now (`store_unavailable`, see Retry-After)",
                    )
                });
            }
            if is_stored_get {
                r.entry("410".into()).or_insert_with(|| {
                    problem_response(
                        "A stored value of the job failed its checksum (`corrupt_result`)",
                    )
                });
            }
        }
    }
    let diag = api
        .components
        .as_mut()
        .and_then(|c| c.schemas.get_mut("Diagnostics"));
    if let Some(RefOr::T(Schema::Object(obj))) = diag {
        for prop in obj.properties.values_mut() {
            if let RefOr::T(Schema::Object(p)) = prop
                && p.schema_type == SchemaType::Type(Type::Number)
            {
                p.schema_type = SchemaType::from_iter([Type::Number, Type::Null]);
            }
        }
    }
}

/// Constant-time comparison of two byte strings.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// The token of an `Authorization: Bearer <token>` value; the scheme is case-insensitive
/// (RFC 9110 section 11.1).
fn bearer_token(value: &str) -> Option<&str> {
    let (scheme, rest) = value.split_once(' ')?;
    let token = rest.trim();
    (scheme.eq_ignore_ascii_case("bearer") && !token.is_empty()).then_some(token)
}

async fn auth(State(state): State<AppState>, req: Request, next: Next) -> Response {
    if let Some(token) = &state.cfg.token {
        let ok = req
            .headers()
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(bearer_token)
            .is_some_and(|t| same(t.as_bytes(), token.as_bytes()))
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
            .expose_headers([header::LOCATION, header::RETRY_AFTER, header::ETAG]),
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
        .layer(RequestBodyTimeoutLayer::new(Duration::from_millis(
            state.cfg.body_timeout_ms.max(1),
        )))
        .layer(middleware::from_fn(crate::extract::problem_fallback))
        .layer(TraceLayer::new_for_http().make_span_with(|req: &Request| {
            tracing::info_span!("request", method = %req.method(), path = %req.uri().path())
        }));
    if let Some(c) = cors(&state.cfg.cors_origins) {
        app = app.layer(c);
    }
    app
}
