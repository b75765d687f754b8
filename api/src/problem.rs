//! RFC 9457 problem details (`application/problem+json`), the one error shape of the API, and
//! [`ErrorCode`], the one table of its stable error codes.

use serde::{Deserialize, Serialize};

/// Every `code` a problem can carry (stable, snake_case; `type` is `urn:mlemp:problem:<code>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// 401: the bearer token is missing or wrong.
    Unauthorized,
    /// 404: no such route, job or file.
    NotFound,
    /// 405: the route exists, the method does not.
    MethodNotAllowed,
    /// 400: a path segment is not valid (e.g. not UTF-8 after percent-decoding).
    InvalidPath,
    /// 400: a query parameter is malformed or out of range.
    InvalidQuery,
    /// 400: `format` is not one of the formats of the route.
    InvalidFormat,
    /// 400: `name` is not a field name.
    InvalidField,
    /// 400: `format=npy` without `name`.
    MissingField,
    /// 400: the `Idempotency-Key` header is not 1-256 visible ASCII characters.
    InvalidIdempotencyKey,
    /// 400: the body is not JSON (or not UTF-8).
    MalformedJson,
    /// 400: the body could not be read (connection error, body read timeout).
    BodyUnreadable,
    /// 413: the body exceeds the server's limit.
    BodyTooLarge,
    /// 415: the body is not `application/json`.
    UnsupportedMediaType,
    /// 422: the scene is invalid; `errors` lists every problem by JSON pointer.
    InvalidScene,
    /// 422: the scene exceeds this server's per-job limits (cells, particles, steps).
    SceneTooLarge,
    /// 409: the `Idempotency-Key` was used before with a different body.
    IdempotencyKeyReused,
    /// 409: the job has not started yet, so it has no fields or particles.
    NotStarted,
    /// 409: the job has not finished yet (results, files, delete).
    JobNotFinished,
    /// 409: the job ended without output fields.
    NoOutput,
    /// 410: a stored file or record of the job failed its checksum; the job is marked damaged.
    CorruptResult,
    /// 426: the events route needs a websocket upgrade.
    WebsocketRequired,
    /// 429: the queue is full (see `Retry-After`).
    QueueFull,
    /// 503: the server is shutting down (see `Retry-After`).
    ShuttingDown,
    /// 503: the server holds its maximum number of connections.
    TooManyConnections,
    /// 503: the job store (the shared database) cannot be reached right now; nothing was
    /// changed (see `Retry-After`).
    StoreUnavailable,
    /// 500: a server bug; details are in the server log, never in the answer.
    Internal,
}

impl ErrorCode {
    /// The snake_case code as sent.
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorCode::Unauthorized => "unauthorized",
            ErrorCode::NotFound => "not_found",
            ErrorCode::MethodNotAllowed => "method_not_allowed",
            ErrorCode::InvalidPath => "invalid_path",
            ErrorCode::InvalidQuery => "invalid_query",
            ErrorCode::InvalidFormat => "invalid_format",
            ErrorCode::InvalidField => "invalid_field",
            ErrorCode::MissingField => "missing_field",
            ErrorCode::InvalidIdempotencyKey => "invalid_idempotency_key",
            ErrorCode::MalformedJson => "malformed_json",
            ErrorCode::BodyUnreadable => "body_unreadable",
            ErrorCode::BodyTooLarge => "body_too_large",
            ErrorCode::UnsupportedMediaType => "unsupported_media_type",
            ErrorCode::InvalidScene => "invalid_scene",
            ErrorCode::SceneTooLarge => "scene_too_large",
            ErrorCode::IdempotencyKeyReused => "idempotency_key_reused",
            ErrorCode::NotStarted => "not_started",
            ErrorCode::JobNotFinished => "job_not_finished",
            ErrorCode::NoOutput => "no_output",
            ErrorCode::CorruptResult => "corrupt_result",
            ErrorCode::WebsocketRequired => "websocket_required",
            ErrorCode::QueueFull => "queue_full",
            ErrorCode::ShuttingDown => "shutting_down",
            ErrorCode::TooManyConnections => "too_many_connections",
            ErrorCode::StoreUnavailable => "store_unavailable",
            ErrorCode::Internal => "internal",
        }
    }
}

impl std::fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One problem with a submitted scene, by JSON pointer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct FieldError {
    /// RFC 6901 JSON pointer of the offending field, e.g. `/grid/nx`.
    pub pointer: String,
    /// What is wrong, for a human.
    pub message: String,
    /// The offending value, any JSON value (null when missing).
    #[cfg_attr(feature = "openapi", schema(value_type = Value))]
    pub value: serde_json::Value,
}

impl From<mlemp_core::SceneError> for FieldError {
    fn from(e: mlemp_core::SceneError) -> Self {
        FieldError {
            pointer: e.pointer,
            message: e.message,
            value: e.value,
        }
    }
}

/// RFC 9457 problem details.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Problem {
    /// `urn:mlemp:problem:<code>`.
    #[serde(rename = "type")]
    pub type_: String,
    /// The HTTP status's reason phrase.
    pub title: String,
    /// The HTTP status code.
    pub status: u16,
    /// What happened, for a human.
    pub detail: String,
    /// Stable snake_case error code.
    pub code: ErrorCode,
    /// Every scene error (validation failures).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldError>,
}

#[cfg(test)]
mod tests {
    use super::ErrorCode;

    #[test]
    fn as_str_is_the_serde_name() {
        for c in [
            ErrorCode::Unauthorized,
            ErrorCode::IdempotencyKeyReused,
            ErrorCode::CorruptResult,
            ErrorCode::TooManyConnections,
            ErrorCode::StoreUnavailable,
        ] {
            assert_eq!(serde_json::to_value(c).unwrap(), c.as_str());
        }
    }
}
