//! RFC 9457 problem details (`application/problem+json`), the one error shape of the API.

use serde::{Deserialize, Serialize};

/// One problem with a submitted scene, by JSON pointer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct FieldError {
    /// RFC 6901 JSON pointer of the offending field, e.g. `/grid/nx`.
    pub pointer: String,
    /// What is wrong, for a human.
    pub message: String,
    /// The offending value (null when missing).
    #[cfg_attr(feature = "openapi", schema(value_type = Object))]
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
    pub code: String,
    /// Every scene error (validation failures).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldError>,
}
