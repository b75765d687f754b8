//! Locating a scene's problems: serde paths and lookups as JSON pointers (the error type
//! itself is [`crate::input_error::SceneError`], shared with the geometry's validation).

pub use crate::input_error::SceneError;
pub(crate) use crate::input_error::err;
use serde_json::Value;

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
