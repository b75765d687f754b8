//! Extractors whose rejections are [`ApiError`] problems, and the safety net that turns any
//! other error answer (405 from the router, 404 from the docs, ...) into problem+json, so every
//! error the server sends has the one shape (issue 17 point 5).

use crate::error::{ApiError, ErrorCode, PROBLEM_JSON};
use axum::extract::{FromRequestParts, Path, Query, Request};
use axum::http::request::Parts;
use axum::http::{StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use serde::de::DeserializeOwned;

/// `axum::extract::Path` with a 400 `invalid_path` problem as its rejection.
#[derive(Debug)]
pub struct ApiPath<T>(pub T);

impl<T, S> FromRequestParts<S> for ApiPath<T>
where
    T: DeserializeOwned + Send,
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        match Path::<T>::from_request_parts(parts, state).await {
            Ok(Path(v)) => Ok(ApiPath(v)),
            Err(e) => Err(ApiError::bad_request(ErrorCode::InvalidPath, e.body_text())),
        }
    }
}

/// `axum::extract::Query` with a 400 `invalid_query` problem as its rejection.
#[derive(Debug)]
pub struct ApiQuery<T>(pub T);

impl<T, S> FromRequestParts<S> for ApiQuery<T>
where
    T: DeserializeOwned + Send,
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        match Query::<T>::from_request_parts(parts, state).await {
            Ok(Query(v)) => Ok(ApiQuery(v)),
            Err(e) => Err(ApiError::bad_request(
                ErrorCode::InvalidQuery,
                e.body_text(),
            )),
        }
    }
}

/// The problem for an error status that reached the client without one.
fn problem_for(status: StatusCode) -> ApiError {
    let (code, detail) = match status {
        StatusCode::NOT_FOUND => (ErrorCode::NotFound, "route not found"),
        StatusCode::METHOD_NOT_ALLOWED => (
            ErrorCode::MethodNotAllowed,
            "this method is not allowed on this route (see the Allow header)",
        ),
        StatusCode::PAYLOAD_TOO_LARGE => (ErrorCode::BodyTooLarge, "the body is too large"),
        StatusCode::UNSUPPORTED_MEDIA_TYPE => (
            ErrorCode::UnsupportedMediaType,
            "the body must be application/json",
        ),
        StatusCode::REQUEST_TIMEOUT => (
            ErrorCode::BodyUnreadable,
            "the request body was not received in time",
        ),
        StatusCode::UNAUTHORIZED => return ApiError::unauthorized(),
        s if s.is_server_error() => (ErrorCode::Internal, "internal server error"),
        _ => (
            ErrorCode::InvalidPath,
            "the request could not be understood",
        ),
    };
    ApiError::new(status, code, detail)
}

/// Middleware: an error answer (4xx/5xx) that is not problem+json becomes one, keeping its
/// status and its `Allow` / `Retry-After` headers. A JSON body a handler chose to send with an
/// error status (`/healthz`'s 503 with its `Health`) is kept.
pub async fn problem_fallback(req: Request, next: Next) -> Response {
    let resp = next.run(req).await;
    let status = resp.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return resp;
    }
    let is_problem = resp
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|ct| ct.starts_with(PROBLEM_JSON) || ct.starts_with("application/json"));
    if is_problem {
        return resp;
    }
    let kept: Vec<_> = [header::ALLOW, header::RETRY_AFTER]
        .into_iter()
        .filter_map(|h| resp.headers().get(&h).cloned().map(|v| (h, v)))
        .collect();
    let mut out = problem_for(status).into_response();
    for (h, v) in kept {
        out.headers_mut().insert(h, v);
    }
    out
}
