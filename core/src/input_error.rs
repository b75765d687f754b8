//! One problem with a user's input, located by its JSON pointer (RFC 6901).
//!
//! Its own module so that every validator (the scene's gate, the geometry's shape and inflow
//! checks) reports the same type without importing one another.

use serde::{Deserialize, Serialize};
use serde_json::Value;

/// One problem with a scene: where (RFC 6901 JSON pointer), what, and the offending value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
pub struct SceneError {
    /// JSON pointer of the offending field, e.g. `/boundaries/top/velocity`.
    pub pointer: String,
    /// Human-readable description.
    pub message: String,
    /// The offending value (null when the field is missing).
    pub value: Value,
}

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {} (got {})", self.pointer, self.message, self.value)
    }
}

impl std::error::Error for SceneError {}

/// A [`SceneError`] at `pointer` with `message` and the offending `value`.
pub(crate) fn err(
    pointer: impl Into<String>,
    message: impl Into<String>,
    value: impl Serialize,
) -> SceneError {
    SceneError {
        pointer: pointer.into(),
        message: message.into(),
        value: serde_json::to_value(value).unwrap_or(Value::Null),
    }
}
