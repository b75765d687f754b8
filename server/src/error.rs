//! The one error type of the HTTP API, rendered as RFC 9457 `application/problem+json` with a
//! stable code from [`ErrorCode`] (the table in `mlemp-api`). Internal errors are logged,
//! never echoed.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
pub use mlemp_api::{ErrorCode, FieldError, Problem};

/// The media type of every error answer.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// An API error.
#[derive(Debug, Clone)]
pub struct ApiError {
    /// HTTP status of the response.
    pub status: StatusCode,
    /// Stable machine-readable error code.
    pub code: ErrorCode,
    /// Human-readable explanation.
    pub detail: String,
    /// Per-field validation errors (empty when none).
    pub errors: Vec<FieldError>,
    /// Seconds for a `Retry-After` header.
    pub retry_after: Option<u64>,
}

impl ApiError {
    /// An error with no field errors and no `Retry-After`.
    pub fn new(status: StatusCode, code: ErrorCode, detail: impl Into<String>) -> Self {
        ApiError {
            status,
            code,
            detail: detail.into(),
            errors: Vec::new(),
            retry_after: None,
        }
    }

    /// 404: `what` not found.
    pub fn not_found(what: &str) -> Self {
        Self::new(
            StatusCode::NOT_FOUND,
            ErrorCode::NotFound,
            format!("{what} not found"),
        )
    }

    /// 400 with `code`.
    pub fn bad_request(code: ErrorCode, detail: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, code, detail)
    }

    /// 409 with `code`.
    pub fn conflict(code: ErrorCode, detail: impl Into<String>) -> Self {
        Self::new(StatusCode::CONFLICT, code, detail)
    }

    /// 401: a valid bearer token is required.
    pub fn unauthorized() -> Self {
        Self::new(
            StatusCode::UNAUTHORIZED,
            ErrorCode::Unauthorized,
            "a valid bearer token is required",
        )
    }

    /// A stored file or record failed its checksum (410: the good bytes are gone).
    pub fn corrupt(what: &str) -> Self {
        Self::new(
            StatusCode::GONE,
            ErrorCode::CorruptResult,
            format!("{what} failed its checksum in the store: the job is marked damaged"),
        )
    }

    /// A scene that fails validation: 422 with every error.
    pub fn invalid_scene(errors: Vec<FieldError>) -> Self {
        let mut e = Self::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            ErrorCode::InvalidScene,
            format!("the scene has {} error(s)", errors.len()),
        );
        e.errors = errors;
        e
    }

    /// The store cannot be reached (database down or cut off): log the cause, answer 503
    /// `store_unavailable` with `Retry-After: 2`.
    pub fn store_unavailable(cause: &str) -> Self {
        tracing::warn!(error = %cause, "store unavailable");
        let mut e = Self::new(
            StatusCode::SERVICE_UNAVAILABLE,
            ErrorCode::StoreUnavailable,
            "the job store cannot be reached right now; nothing was changed: retry later",
        );
        e.retry_after = Some(2);
        e
    }

    /// Log the cause, answer a generic 500.
    pub fn internal(cause: impl std::fmt::Display) -> Self {
        tracing::error!(error = %cause, "internal error");
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            ErrorCode::Internal,
            "internal server error (see the server log)",
        )
    }

    /// The problem+json body of this error.
    pub fn problem(&self) -> Problem {
        Problem {
            type_: format!("urn:mlemp:problem:{}", self.code),
            title: self
                .status
                .canonical_reason()
                .unwrap_or("error")
                .to_string(),
            status: self.status.as_u16(),
            detail: self.detail.clone(),
            code: self.code,
            errors: self.errors.clone(),
        }
    }
}

impl From<crate::store::StoreError> for ApiError {
    fn from(e: crate::store::StoreError) -> Self {
        match e {
            crate::store::StoreError::Corrupt(what) => ApiError::corrupt(&what),
            crate::store::StoreError::Unavailable(cause) => ApiError::store_unavailable(&cause),
            other => ApiError::internal(other),
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = serde_json::to_vec(&self.problem()).unwrap_or_default();
        let mut resp = (self.status, body).into_response();
        resp.headers_mut()
            .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if let Some(s) = self.retry_after {
            resp.headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        if self.status == StatusCode::UNAUTHORIZED {
            resp.headers_mut()
                .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        }
        resp
    }
}

/// Result alias for handlers.
pub type ApiResult<T> = Result<T, ApiError>;
