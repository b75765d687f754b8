//! One problem with a scene, located by its JSON pointer.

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

/// Convert a serde path ("boundaries.top.velocity[1]") into a JSON pointer.
pub(super) fn path_to_pointer(prefix: &str, path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut s = prefix.to_string();
    for seg in path.iter() {
        match seg {
            Segment::Seq { index } => s.push_str(&format!("/{index}")),
            Segment::Map { key } | Segment::Enum { variant: key } => {
                s.push('/');
                s.push_str(&key.replace('~', "~0").replace('/', "~1"));
            }
            Segment::Unknown => {}
        }
    }
    if s.is_empty() { "/".into() } else { s }
}

/// Look up a JSON pointer in `v` (None when absent).
pub(super) fn lookup<'a>(v: &'a Value, pointer: &str) -> Option<&'a Value> {
    if pointer == "/" {
        return Some(v);
    }
    v.pointer(pointer)
}
