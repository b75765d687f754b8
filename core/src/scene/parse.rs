//! Parsing that collects every problem: type errors and value errors together.
//!
//! `serde` stops at the first error of a value. To report them all, the scene is deserialised
//! again and again: each type error is recorded with its pointer and the offending field is
//! taken out of the JSON, so that its default stands in, until the rest deserialises. The
//! value rules ([`Scene::validate`]) then run on that scene; their errors about a field that
//! was taken out (or inside it) are dropped, since they would describe the stand-in.

use super::Scene;
use super::error::{SceneError, err, lookup, path_to_pointer};
use super::text::{self, SceneText};
use serde_json::Value;

/// Most type errors reported for one scene (a guard: each round removes one field).
const MAX_TYPE_ERRORS: usize = 256;

/// True when `p` is `q` or inside it.
fn within(p: &str, q: &str) -> bool {
    q == "/" || p == q || p.strip_prefix(q).is_some_and(|r| r.starts_with('/'))
}

/// Take the field at `pointer` out of `v` (the key from its object, the element from its
/// array). Returns the pointer actually removed: `pointer` itself, or the nearest ancestor
/// present in `v`; None when only the root is left.
fn remove(v: &mut Value, pointer: &str) -> Option<String> {
    let mut p = pointer.to_string();
    loop {
        let (parent, key) = p.rsplit_once('/')?;
        if parent.is_empty() && key.is_empty() {
            return None;
        }
        let key = key.replace("~1", "/").replace("~0", "~");
        let removed = match v.pointer_mut(parent) {
            Some(Value::Object(m)) => m.remove(&key).is_some(),
            Some(Value::Array(a)) => match key.parse::<usize>() {
                Ok(i) if i < a.len() => {
                    a.remove(i);
                    true
                }
                _ => false,
            },
            _ => false,
        };
        if removed {
            return Some(p);
        }
        if parent.is_empty() {
            return None;
        }
        p = parent.to_string();
    }
}

/// Deserialise `value`, taking out each field with a type error (see the module docs).
/// Returns the scene (None when even the emptied value does not deserialise), the type
/// errors, and the pointers taken out. Errors at a pointer in `known` (already reported) or
/// at an ancestor of the field just taken out (the hole it left) are not reported again.
fn collect(value: &Value, known: &[String]) -> (Option<Scene>, Vec<SceneError>, Vec<String>) {
    if !value.is_object() {
        return (
            None,
            vec![err("/", "a scene must be a JSON object", value)],
            Vec::new(),
        );
    }
    let mut v = value.clone();
    let mut errors = Vec::new();
    let mut removed: Vec<String> = Vec::new();
    for _ in 0..MAX_TYPE_ERRORS {
        let e = match serde_path_to_error::deserialize::<_, Scene>(&v) {
            Ok(scene) => return (Some(scene), errors, removed),
            Err(e) => e,
        };
        let pointer = path_to_pointer("", e.path());
        let hole = removed.last().is_some_and(|last| within(last, &pointer));
        if !hole && !known.contains(&pointer) {
            errors.push(SceneError {
                pointer: pointer.clone(),
                message: e.inner().to_string(),
                value: lookup(value, &pointer).cloned().unwrap_or(Value::Null),
            });
        }
        match remove(&mut v, &pointer) {
            Some(p) => removed.push(p),
            None => return (None, errors, removed),
        }
    }
    (None, errors, removed)
}

impl Scene {
    /// Parse and validate a scene from JSON text.
    ///
    /// # Errors
    /// Every problem found: JSON syntax (pointer `/`, with line and column), non-JSON number
    /// literals and repeated keys (their pointers, [`text::read`]), type errors and unknown
    /// fields, and the errors of [`Scene::validate`] on the rest.
    pub fn from_json(text: &str) -> Result<Scene, Vec<SceneError>> {
        Scene::from_text(text::read(text)?)
    }

    /// Parse and validate a scene from a JSON value; see [`Scene::from_json`].
    ///
    /// # Errors
    /// As [`Scene::from_json`] after the text scan.
    pub fn from_value(value: &Value) -> Result<Scene, Vec<SceneError>> {
        Scene::from_text(SceneText {
            value: value.clone(),
            errors: Vec::new(),
            replaced: Vec::new(),
        })
    }

    /// Parse and validate a scanned text ([`text::read`]); a caller that edits the value in
    /// between (overrides) keeps the text's problems this way.
    ///
    /// # Errors
    /// As [`Scene::from_json`].
    pub fn from_text(text: SceneText) -> Result<Scene, Vec<SceneError>> {
        let (scene, type_errors, mut removed) = collect(&text.value, &text.replaced);
        let mut errors = text.errors;
        errors.extend(type_errors);
        removed.extend(text.replaced);
        if let Some(scene) = scene {
            errors.extend(
                scene
                    .validate()
                    .into_iter()
                    .filter(|e| !removed.iter().any(|r| within(&e.pointer, r))),
            );
            if errors.is_empty() {
                return Ok(scene);
            }
        }
        Err(errors)
    }

    /// Deserialize without the semantic checks of [`Scene::validate`].
    ///
    /// # Errors
    /// Every type error and unknown field, each with its pointer.
    pub fn parse_value(value: &Value) -> Result<Scene, Vec<SceneError>> {
        match collect(value, &[]) {
            (Some(scene), errors, _) if errors.is_empty() => Ok(scene),
            (_, errors, _) => Err(errors),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn remove_takes_the_nearest_present_ancestor() {
        let mut v = serde_json::json!({"a": {"b": [1, 2]}, "c~/d": 1});
        assert_eq!(remove(&mut v, "/a/b/1").as_deref(), Some("/a/b/1"));
        assert_eq!(v, serde_json::json!({"a": {"b": [1]}, "c~/d": 1}));
        assert_eq!(remove(&mut v, "/a/x/y").as_deref(), Some("/a"));
        assert_eq!(remove(&mut v, "/c~0~1d").as_deref(), Some("/c~0~1d"));
        assert_eq!(v, serde_json::json!({}));
        assert_eq!(remove(&mut v, "/z"), None);
        assert!(within("/a/b", "/a") && within("/a", "/a") && !within("/ab", "/a"));
    }

    #[test]
    fn a_type_error_does_not_hide_the_value_errors() {
        let text = r#"{"particles": {"per_cell": -3, "jitter": 1.5}, "grid": {"nx": 0}}"#;
        let errs = Scene::from_json(text).unwrap_err();
        let p: Vec<&str> = errs.iter().map(|e| e.pointer.as_str()).collect();
        assert_eq!(p, ["/particles/per_cell", "/grid/nx", "/particles/jitter"]);
        assert_eq!(errs[0].value, serde_json::json!(-3));
    }

    #[test]
    fn a_nan_literal_is_reported_once_and_the_rest_is_checked() {
        let errs =
            Scene::from_json(r#"{"fluid": {"viscosity": NaN}, "grid": {"nx": 1}}"#).unwrap_err();
        let p: Vec<&str> = errs.iter().map(|e| e.pointer.as_str()).collect();
        assert_eq!(p, ["/fluid/viscosity", "/grid/nx"]);
    }
}
