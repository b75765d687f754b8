//! A study ready to expand: the [`spec`](super::spec) read, its base scene loaded, and the
//! rules that span several fields checked (one path on one axis only, `set` not on an axis
//! path, `exclude` keys are axis paths, `zip` axes of equal length, at most
//! [`MAX_VARIANTS`]). Every problem is collected with its pointer.

use super::spec::{
    BaseSpec, Mode, Role, StudyError, StudySpec, check_path, esc, read_fields, serr,
};
use serde_json::{Map, Value};
use std::collections::BTreeMap;
use std::path::Path;

/// Most variants a study may expand to.
pub const MAX_VARIANTS: usize = 10_000;

/// One axis of the study.
#[derive(Debug, Clone)]
pub struct Axis {
    /// The dotted scene paths it sets (all to the same value).
    pub paths: Vec<String>,
    /// Its values.
    pub values: Vec<Value>,
    /// Column header.
    pub name: String,
    /// Short key in scheme labels (`g2p` for `schemes.g2p`).
    pub key: String,
    /// Resolution or scheme.
    pub role: Role,
}

/// A checked study.
#[derive(Debug, Clone)]
pub struct Study {
    /// Names the output directory.
    pub name: String,
    /// Free text.
    pub description: String,
    /// The base scene as JSON.
    pub base: Value,
    /// Where the base came from (a path, or "inline").
    pub base_source: String,
    /// Product or zip.
    pub mode: Mode,
    /// The axes in file order.
    pub axes: Vec<Axis>,
    /// Fixed overrides, in key order.
    pub set: Vec<(String, Value)>,
    /// `exclude` entries `{"axis path": value}`.
    pub exclude: Vec<Map<String, Value>>,
}

/// The base scene: inline, or read from a path relative to `dir`; (scene, source).
fn load_base(base: &BaseSpec, dir: &Path, e: &mut Vec<StudyError>) -> (Value, String) {
    match base {
        BaseSpec::Inline(o) => (Value::Object(o.clone()), "inline".into()),
        BaseSpec::Path(p) => {
            let full = dir.join(p);
            match std::fs::read_to_string(&full) {
                Err(err) => {
                    e.push(serr(
                        "/base",
                        format!("cannot read `{p}` (resolved to {}): {err}", full.display()),
                    ));
                    (Value::Null, p.clone())
                }
                Ok(text) => match serde_json::from_str::<Value>(&text) {
                    Ok(v) => (v, full.display().to_string()),
                    Err(err) => {
                        e.push(serr(
                            "/base",
                            format!("{} is not JSON: {err}", full.display()),
                        ));
                        (Value::Null, p.clone())
                    }
                },
            }
        }
    }
}

/// The axes of the spec, each with its errors at `/axes/i/...`.
fn axes(spec: &StudySpec, e: &mut Vec<StudyError>) -> (Vec<Axis>, bool) {
    let Some(list) = &spec.axes else {
        e.push(serr(
            "/axes",
            "missing: a list of {\"path\": \"grid.nx\", \"values\": [...]}",
        ));
        return (Vec::new(), false);
    };
    if list.0.is_empty() {
        e.push(serr("/axes", "needs at least one axis"));
    }
    let mut out = Vec::new();
    for (i, read) in list.0.iter().enumerate() {
        let at = format!("/axes/{i}");
        let n0 = e.len();
        e.extend(
            read.errors
                .iter()
                .map(|x| serr(format!("{at}{}", x.pointer), x.message.clone())),
        );
        let Some(ax) = &read.value else { continue };
        if ax.path.is_none() && !read.errors.iter().any(|x| x.pointer.starts_with("/path")) {
            e.push(serr(
                format!("{at}/path"),
                "missing: a dotted scene path, or a list of them",
            ));
        }
        if ax.values.is_none() && !read.errors.iter().any(|x| x.pointer.starts_with("/values")) {
            e.push(serr(format!("{at}/values"), "missing: a list of values"));
        }
        if e.len() > n0 {
            continue;
        }
        let (Some(path), Some(values)) = (&ax.path, &ax.values) else {
            continue;
        };
        let paths = path.paths();
        let by_path = if paths.iter().all(|p| p.starts_with("grid.")) {
            Role::Resolution
        } else {
            Role::Scheme
        };
        let key = match &ax.name {
            Some(n) => n.0.clone(),
            None => paths[0].rsplit('.').next().unwrap_or("").to_string(),
        };
        out.push(Axis {
            name: ax
                .name
                .as_ref()
                .map_or_else(|| paths.join("+"), |n| n.0.clone()),
            key,
            role: ax.role.unwrap_or(by_path),
            values: values.0.clone(),
            paths,
        });
    }
    let all = out.len() == list.0.len();
    (out, all)
}

/// Read and check a study file's JSON. `dir` is the study file's directory (for `base`),
/// `default_name` the name when the file has none.
///
/// # Errors
/// Every problem, each with its pointer.
pub fn parse(v: &Value, dir: &Path, default_name: &str) -> Result<Study, Vec<StudyError>> {
    let mut e = Vec::new();
    let Some(spec) = read_fields::<StudySpec>(v, "", &mut e) else {
        return Err(vec![serr("", "a study must be a JSON object")]);
    };
    let (base, base_source) = match &spec.base {
        Some(b) => load_base(b, dir, &mut e),
        None => {
            if !e.iter().any(|x| x.pointer == "/base") {
                e.push(serr(
                    "/base",
                    "missing: the path of a scene file (relative to the study file) or a scene object",
                ));
            }
            (Value::Null, String::new())
        }
    };
    let (axes, all_parsed) = axes(&spec, &mut e);
    // one path on one axis only
    let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, a) in axes.iter().enumerate() {
        for (k, p) in a.paths.iter().enumerate() {
            if let Some(j) = seen.insert(p, i) {
                if j != i {
                    e.push(serr(
                        format!("/axes/{i}/path"),
                        format!("`{p}` is already axis {j}'s path"),
                    ));
                } else {
                    e.push(serr(
                        format!("/axes/{i}/path/{k}"),
                        format!("`{p}` appears twice"),
                    ));
                }
            }
        }
    }
    // (only when every axis read: the indices then match the file's)
    if spec.mode == Mode::Zip
        && all_parsed
        && let Some(first) = axes.first()
    {
        let n = first.values.len();
        for (i, a) in axes.iter().enumerate().skip(1) {
            if a.values.len() != n {
                e.push(serr(
                    format!("/axes/{i}/values"),
                    format!(
                        "mode zip needs every axis to have the same number of values: axis 0 has {n}, this one {}",
                        a.values.len()
                    ),
                ));
            }
        }
    }
    if spec.mode == Mode::Product {
        let total = axes
            .iter()
            .try_fold(1usize, |acc, a| acc.checked_mul(a.values.len()));
        if total.is_none_or(|t| t > MAX_VARIANTS) {
            e.push(serr(
                "/axes",
                format!("the product of the axes has more than {MAX_VARIANTS} variants"),
            ));
        }
    }
    let mut set = Vec::new();
    for (k, val) in &spec.set {
        let at = format!("/set/{}", esc(k));
        if let Err(msg) = check_path(k) {
            e.push(serr(at, msg));
        } else if seen.contains_key(k.as_str()) {
            e.push(serr(
                at,
                format!("`{k}` is also an axis path (the axis would override it)"),
            ));
        } else {
            set.push((k.clone(), val.clone()));
        }
    }
    for (i, ex) in spec.exclude.iter().enumerate() {
        for k in ex.0.keys() {
            if !seen.contains_key(k.as_str()) {
                e.push(serr(
                    format!("/exclude/{i}/{}", esc(k)),
                    format!("`{k}` is not an axis path"),
                ));
            }
        }
    }
    if !e.is_empty() {
        return Err(e);
    }
    Ok(Study {
        name: spec.name.map_or_else(|| default_name.to_string(), |n| n.0),
        description: spec.description,
        base,
        base_source,
        mode: spec.mode,
        axes,
        set,
        exclude: spec.exclude.into_iter().map(|x| x.0).collect(),
    })
}
