//! The study file as serde types (`deny_unknown_fields`, named string enums, newtypes that
//! check their own values), read with `serde_path_to_error` so every error carries the JSON
//! pointer of the field it is about. Format: `cases/studies/README.md`.
//!
//! serde stops at the first error within one value; [`read_fields`] therefore reads an object
//! one key at a time (as `mlemp_core::Scene::from_value` reads a scene one section at a time),
//! and [`Each`] reads a list one element at a time, so independent mistakes are all reported.
//!
//! Must not depend on: the runners, the scene's validation (that is [`super::plan`]'s).

use serde::de::{DeserializeOwned, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::fmt;

/// A problem in the study file, at a JSON pointer into it (empty: the file as a whole;
/// `--only`: the command-line filter).
#[derive(Debug, Clone, PartialEq)]
pub struct StudyError {
    /// RFC 6901 pointer into the study file, e.g. `/axes/1/values/0`.
    pub pointer: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for StudyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.pointer, self.message)
    }
}

/// A [`StudyError`].
pub fn serr(pointer: impl Into<String>, message: impl Into<String>) -> StudyError {
    StudyError {
        pointer: pointer.into(),
        message: message.into(),
    }
}

/// JSON pointer escape of one key.
pub fn esc(key: &str) -> String {
    key.replace('~', "~0").replace('/', "~1")
}

/// How the axes combine.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Every combination of the axes' values.
    #[default]
    Product,
    /// The k-th variant takes every axis's k-th value (equal lengths).
    Zip,
}

/// Whether an axis changes the resolution or the scheme (one plot series per scheme).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// A grid size: the variants of one scheme at several resolutions.
    Resolution,
    /// A scheme choice: one series in the Pareto plot.
    Scheme,
}

/// The study's name: letters, digits, `-`, `_` and `.` (it names the output directory).
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(try_from = "String")]
pub struct StudyName(pub String);

impl TryFrom<String> for StudyName {
    type Error = String;

    fn try_from(s: String) -> Result<Self, String> {
        if s.trim().is_empty() {
            Err("must be a non-empty string".into())
        } else if !s
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            Err(format!(
                "`{s}`: use letters, digits, `-`, `_` and `.` only (it names the output directory)"
            ))
        } else {
            Ok(StudyName(s))
        }
    }
}

/// A dotted scene path as for `--set` (`grid.nx`, `schemes.eps.policy`).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Deserialize)]
#[serde(try_from = "String")]
pub struct DottedPath(pub String);

impl TryFrom<String> for DottedPath {
    type Error = String;

    fn try_from(p: String) -> Result<Self, String> {
        check_path(&p).map(|()| DottedPath(p))
    }
}

/// Whether `p` is a dotted scene path.
///
/// # Errors
/// An empty segment, or a `=` (which `--set` would split on).
pub fn check_path(p: &str) -> Result<(), String> {
    if p.is_empty() || p.split('.').any(str::is_empty) {
        Err(format!("`{p}` is not a dotted scene path (like `grid.nx`)"))
    } else if p.contains('=') {
        Err(format!("`{p}`: a path cannot contain `=`"))
    } else {
        Ok(())
    }
}

/// An axis's `path`: one dotted path, or a non-empty list of paths that take the same value.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PathSpec {
    /// `"grid.nx"`.
    One(DottedPath),
    /// `["grid.nx", "grid.ny"]`.
    Many(Vec<DottedPath>),
}

impl PathSpec {
    /// The paths in order.
    pub fn paths(&self) -> Vec<String> {
        match self {
            PathSpec::One(p) => vec![p.0.clone()],
            PathSpec::Many(ps) => ps.iter().map(|p| p.0.clone()).collect(),
        }
    }
}

impl<'de> Deserialize<'de> for PathSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = PathSpec;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a dotted scene path or a non-empty list of them")
            }

            fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<PathSpec, E> {
                DottedPath::try_from(s.to_string())
                    .map(PathSpec::One)
                    .map_err(E::custom)
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PathSpec, A::Error> {
                let mut out = Vec::new();
                while let Some(p) = seq.next_element::<DottedPath>()? {
                    out.push(p);
                }
                if out.is_empty() {
                    return Err(serde::de::Error::custom(
                        "must be a dotted scene path or a non-empty list of them",
                    ));
                }
                Ok(PathSpec::Many(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// An axis's values (any JSON), at least one.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "Vec<Value>")]
pub struct Values(pub Vec<Value>);

impl TryFrom<Vec<Value>> for Values {
    type Error = &'static str;

    fn try_from(v: Vec<Value>) -> Result<Self, &'static str> {
        if v.is_empty() {
            Err("needs at least one value")
        } else {
            Ok(Values(v))
        }
    }
}

/// A column header: a non-empty string.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(try_from = "String")]
pub struct Label(pub String);

impl TryFrom<String> for Label {
    type Error = &'static str;

    fn try_from(s: String) -> Result<Self, &'static str> {
        if s.trim().is_empty() {
            Err("must be a non-empty string")
        } else {
            Ok(Label(s))
        }
    }
}

/// One `exclude` entry `{"axis path": value, ...}`, non-empty.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "Map<String, Value>")]
pub struct Exclusion(pub Map<String, Value>);

impl TryFrom<Map<String, Value>> for Exclusion {
    type Error = &'static str;

    fn try_from(m: Map<String, Value>) -> Result<Self, &'static str> {
        if m.is_empty() {
            Err("must be a non-empty object {\"axis path\": value}")
        } else {
            Ok(Exclusion(m))
        }
    }
}

/// `base`: a scene file path relative to the study file, or an inline scene object.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged, expecting = "a scene file path or a scene object")]
pub enum BaseSpec {
    /// A path relative to the study file.
    Path(String),
    /// The scene itself.
    Inline(Map<String, Value>),
}

/// One axis as written. `path` and `values` are required ([`super::plan`] says so when they
/// are missing, beside any other error of the axis).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AxisSpec {
    /// The scene path(s) the axis sets.
    pub path: Option<PathSpec>,
    /// The values it takes.
    pub values: Option<Values>,
    /// Column header and label key. Default: the paths joined with `+`.
    pub name: Option<Label>,
    /// Default: `resolution` when every path is under `grid.`, else `scheme`.
    pub role: Option<Role>,
}

/// A study file as written. `base` and `axes` are required (see [`AxisSpec`]).
#[derive(Debug, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StudySpec {
    /// Default: the file name without `.json`.
    pub name: Option<StudyName>,
    /// Free text. Default: empty.
    pub description: String,
    /// The scene every variant starts from.
    pub base: Option<BaseSpec>,
    /// Default: product.
    pub mode: Mode,
    /// The axes, each read on its own.
    pub axes: Option<Each<AxisSpec>>,
    /// Fixed overrides `{"dotted.path": value}` applied before the axes.
    pub set: Map<String, Value>,
    /// Variants to drop.
    pub exclude: Vec<Exclusion>,
}

/// One element of an [`Each`]: what could be read, and the element's errors (pointers
/// relative to the element).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Read<T> {
    /// The element from its valid keys (None when it is not an object).
    pub value: Option<T>,
    /// Its errors.
    pub errors: Vec<StudyError>,
}

/// A list whose elements are read one by one with [`read_fields`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Each<T>(pub Vec<Read<T>>);

impl<'de, T: DeserializeOwned + Default> Deserialize<'de> for Each<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let items = Vec::<Value>::deserialize(d)?;
        Ok(Each(
            items
                .iter()
                .map(|v| {
                    let mut errors = Vec::new();
                    let value = read_fields(v, "", &mut errors);
                    Read { value, errors }
                })
                .collect(),
        ))
    }
}

/// A serde path (`axes[1].values`) as a JSON pointer (`/axes/1/values`).
fn pointer_of_path(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut s = String::new();
    for seg in path.iter() {
        match seg {
            Segment::Seq { index } => s.push_str(&format!("/{index}")),
            Segment::Map { key } | Segment::Enum { variant: key } => {
                s.push('/');
                s.push_str(&esc(key));
            }
            Segment::Unknown => {}
        }
    }
    s
}

/// Read object `v` into `T` one key at a time (`T` has `#[serde(default)]`), pushing every
/// key's error at `at` + its pointer; `T` from the keys that read. (The errors of a nested
/// [`Each`] stay in its elements.)
pub fn read_fields<T: DeserializeOwned>(
    v: &Value,
    at: &str,
    errs: &mut Vec<StudyError>,
) -> Option<T> {
    let Some(obj) = v.as_object() else {
        errs.push(serr(at, format!("must be an object (got {v})")));
        return None;
    };
    let mut good = Map::new();
    for (k, val) in obj {
        let single = Value::Object(Map::from_iter([(k.clone(), val.clone())]));
        match serde_path_to_error::deserialize::<_, T>(single) {
            Ok(_) => {
                good.insert(k.clone(), val.clone());
            }
            Err(e) => {
                // an error of the object itself (an unknown key) is about that key
                let p = pointer_of_path(e.path());
                let p = if p.is_empty() {
                    format!("/{}", esc(k))
                } else {
                    p
                };
                errs.push(serr(format!("{at}{p}"), e.into_inner().to_string()));
            }
        }
    }
    serde_path_to_error::deserialize::<_, T>(Value::Object(good))
        .map_err(|e| {
            errs.push(serr(
                format!("{at}{}", pointer_of_path(e.path())),
                e.into_inner().to_string(),
            ));
        })
        .ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn every_key_error_is_reported_at_its_pointer() {
        let mut e = Vec::new();
        let spec: StudySpec = read_fields(
            &json!({
                "name": "bad name!",
                "mode": "cartesian",
                "axes": [
                    {"path": "grid..nx", "values": [], "role": "colour"},
                    {"path": ["grid.nx", 3], "values": [1]},
                    "not an axis"
                ],
                "exclude": [{}],
                "extra": 1
            }),
            "",
            &mut e,
        )
        .expect("an object");
        e.sort_by(|a, b| a.pointer.cmp(&b.pointer));
        let ptrs: Vec<&str> = e.iter().map(|e| e.pointer.as_str()).collect();
        assert_eq!(ptrs, ["/exclude/0", "/extra", "/mode", "/name"], "{e:#?}");
        assert!(e[1].message.starts_with("unknown field `extra`"), "{e:#?}");
        assert!(
            e[2].message.contains("unknown variant `cartesian`"),
            "{e:#?}"
        );
        assert!(e[3].message.contains("letters, digits"), "{e:#?}");
        // the axes read on their own, each with all its errors
        let axes = spec.axes.expect("axes").0;
        assert_eq!(axes.len(), 3);
        let mut a0: Vec<&str> = axes[0].errors.iter().map(|e| e.pointer.as_str()).collect();
        a0.sort_unstable();
        assert_eq!(a0, ["/path", "/role", "/values"], "{:#?}", axes[0].errors);
        assert_eq!(axes[1].errors.len(), 1);
        assert_eq!(axes[1].errors[0].pointer, "/path/1");
        assert_eq!(axes[2].errors[0].pointer, "");
        assert!(axes[2].value.is_none());
    }
}
