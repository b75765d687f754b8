//! `--set path=value` overrides applied to a scene's JSON value before parsing.

use serde_json::Value;

/// Apply `--set path=value` overrides (dotted path, e.g. `grid.nx=32`, `boundaries.top.velocity=[1,0]`)
/// to a scene's JSON value before parsing. `value` is parsed as JSON, else taken as a string.
///
/// # Errors
/// A message naming the override when the path cannot be followed (a non-object on the way).
pub fn apply_override(scene: &mut Value, assignment: &str) -> Result<(), String> {
    let (path, raw) = assignment
        .split_once('=')
        .ok_or_else(|| format!("override `{assignment}` must look like path=value"))?;
    let new: Value = serde_json::from_str(raw).unwrap_or_else(|_| Value::String(raw.to_string()));
    let keys: Vec<&str> = path.split('.').filter(|k| !k.is_empty()).collect();
    if keys.is_empty() {
        return Err(format!("override `{assignment}` has an empty path"));
    }
    let mut cur = scene;
    for (n, key) in keys.iter().enumerate() {
        let obj = cur.as_object_mut().ok_or_else(|| {
            format!(
                "override `{assignment}`: `{}` is not an object",
                keys[..n].join(".")
            )
        })?;
        if n + 1 == keys.len() {
            obj.insert((*key).to_string(), new);
            return Ok(());
        }
        cur = obj
            .entry((*key).to_string())
            .or_insert_with(|| Value::Object(serde_json::Map::new()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Boundary, G2pScheme, Scene};

    #[test]
    fn overrides_follow_dotted_paths() {
        let mut v = serde_json::json!({"grid": {"nx": 64}});
        apply_override(&mut v, "grid.nx=32").unwrap();
        apply_override(&mut v, "schemes.g2p=bicubic").unwrap();
        apply_override(&mut v, "schemes.transfer=flip").unwrap();
        apply_override(
            &mut v,
            "boundaries.top={\"type\":\"wall\",\"velocity\":[2,0]}",
        )
        .unwrap();
        let s = Scene::from_value(&v).unwrap();
        assert_eq!(s.grid.nx, 32);
        assert_eq!(s.schemes.g2p, G2pScheme::Bicubic);
        assert_eq!(
            s.boundaries.top,
            Boundary::Wall {
                velocity: [2.0, 0.0]
            }
        );
        assert!(apply_override(&mut v, "grid.nx.deep=1").is_err());
        assert!(apply_override(&mut v, "novalue").is_err());
    }
}
