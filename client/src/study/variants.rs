//! The study's variants: the combinations of the axes' values (product or zip), exclusions
//! and `--only` filters, each variant's scene (base, then `set`, then the axes, with the
//! semantics of `--set`) validated by the core, and its errors attributed to the axis value,
//! `set` entry or base field of the study file that caused them.

use super::plan::Study;
use super::spec::{Mode, Role, StudyError, esc, serr};
use mlemp_api::Scene;
use mlemp_core::scene::apply_override;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};

/// One variant: a value index per axis and the resolved scene.
#[derive(Debug, Clone)]
pub struct Variant {
    /// Position in the full expansion (stable under --only / exclude).
    pub index: usize,
    /// `003`, the directory name under runs/.
    pub id: String,
    pub picks: Vec<usize>,
    /// The scene as JSON, overrides applied, every default filled in.
    pub scene: Value,
}

/// `grid.nx` -> `/grid/nx`.
fn pointer_of(path: &str) -> String {
    path.split('.')
        .map(|k| format!("/{}", k.replace('~', "~0").replace('/', "~1")))
        .collect()
}

/// Set `path` to `value` with the semantics of `--set` (core's [`apply_override`]).
fn set_path(scene: &mut Value, path: &str, value: &Value) -> Result<(), String> {
    apply_override(scene, &format!("{path}={value}"))
}

/// Two JSON values equal as study values (numbers compared as numbers: 32 == 32.0).
fn same(a: &Value, b: &Value) -> bool {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// A value as table text: strings bare, everything else compact JSON.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Value index per axis for every variant of the study (before exclusions), in order.
pub fn combinations(study: &Study) -> Vec<Vec<usize>> {
    match study.mode {
        Mode::Zip => {
            let n = study.axes.first().map_or(0, |a| a.values.len());
            (0..n).map(|k| vec![k; study.axes.len()]).collect()
        }
        Mode::Product => {
            let mut out = vec![Vec::new()];
            for a in &study.axes {
                let mut next = Vec::with_capacity(out.len() * a.values.len());
                for prefix in &out {
                    for k in 0..a.values.len() {
                        let mut p = prefix.clone();
                        p.push(k);
                        next.push(p);
                    }
                }
                out = next;
            }
            out
        }
    }
}

impl Study {
    /// `n=32 g2p=divfree` style label of one variant.
    pub fn label(&self, picks: &[usize]) -> String {
        self.axes
            .iter()
            .zip(picks)
            .map(|(a, &k)| format!("{}={}", a.key, value_text(&a.values[k])))
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// The scheme of a variant: its scheme axes' values (`base` when there are none).
    pub fn scheme(&self, picks: &[usize]) -> String {
        let parts: Vec<String> = self
            .axes
            .iter()
            .zip(picks)
            .filter(|(a, _)| a.role == Role::Scheme)
            .map(|(a, &k)| format!("{}={}", a.key, value_text(&a.values[k])))
            .collect();
        if parts.is_empty() {
            "base".into()
        } else {
            parts.join(" ")
        }
    }

    /// The resolution of a variant: its resolution axes' values joined with `x`.
    pub fn resolution(&self, picks: &[usize]) -> String {
        self.axes
            .iter()
            .zip(picks)
            .filter(|(a, _)| a.role == Role::Resolution)
            .map(|(a, &k)| value_text(&a.values[k]))
            .collect::<Vec<_>>()
            .join("x")
    }

    /// The value variant `picks` gives to `path` (an axis path), if any.
    fn value_at(&self, picks: &[usize], path: &str) -> Option<&Value> {
        self.axes
            .iter()
            .zip(picks)
            .find(|(a, _)| a.paths.iter().any(|p| p == path))
            .map(|(a, &k)| &a.values[k])
    }

    /// Whether one of the `exclude` entries matches the variant.
    fn excluded(&self, picks: &[usize]) -> bool {
        self.exclude.iter().any(|m| {
            m.iter()
                .all(|(p, v)| self.value_at(picks, p).is_some_and(|x| same(x, v)))
        })
    }
}

/// A source of scene values besides the base: an axis or a `set` entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Source {
    Axis(usize),
    Set(usize),
}

/// The variant's scene, without `skip` (to test which source an error comes from).
fn variant_scene(
    study: &Study,
    picks: &[usize],
    skip: Option<Source>,
) -> Result<Value, (Source, String)> {
    let mut scene = study.base.clone();
    for (k, (path, v)) in study.set.iter().enumerate() {
        if skip != Some(Source::Set(k)) {
            set_path(&mut scene, path, v).map_err(|m| (Source::Set(k), m))?;
        }
    }
    for (i, a) in study.axes.iter().enumerate() {
        if skip == Some(Source::Axis(i)) {
            continue;
        }
        for p in &a.paths {
            set_path(&mut scene, p, &a.values[picks[i]]).map_err(|m| (Source::Axis(i), m))?;
        }
    }
    Ok(scene)
}

/// Where in the study file a scene error of a variant comes from: the axis value or `set`
/// entry whose path is the error's field or inside it (e.g. `/schemes/eps` for the axis
/// `schemes.eps.policy`), else the base. Where several sources fit, the one whose removal
/// makes the error go away.
fn attribute(study: &Study, picks: &[usize], error: &mlemp_core::SceneError) -> String {
    let sp = error.pointer.as_str();
    let within = |p: &str, q: &str| p == q || p.starts_with(&format!("{q}/"));
    let sources: Vec<(Source, Vec<String>)> = study
        .axes
        .iter()
        .enumerate()
        .map(|(i, a)| {
            (
                Source::Axis(i),
                a.paths.iter().map(|p| pointer_of(p)).collect(),
            )
        })
        .chain(
            study
                .set
                .iter()
                .enumerate()
                .map(|(k, (p, _))| (Source::Set(k), vec![pointer_of(p)])),
        )
        .collect();
    // the error is at the source's field (or below it), or on a section containing it
    let direct: Vec<Source> = sources
        .iter()
        .filter(|(_, ps)| ps.iter().any(|p| within(sp, p)))
        .map(|(s, _)| *s)
        .collect();
    let candidates = if direct.is_empty() {
        sources
            .iter()
            .filter(|(_, ps)| sp != "/" && ps.iter().any(|p| within(p, sp)))
            .map(|(s, _)| *s)
            .collect()
    } else {
        direct
    };
    let name = |s: Source| match s {
        Source::Axis(i) => format!("/axes/{i}/values/{}", picks[i]),
        Source::Set(k) => format!("/set/{}", esc(&study.set[k].0)),
    };
    match candidates.as_slice() {
        [] => format!("/base{}", if sp == "/" { "" } else { sp }),
        [one] => name(*one),
        many => {
            let persists = |skip: Source| {
                variant_scene(study, picks, Some(skip))
                    .ok()
                    .and_then(|v| Scene::from_value(&v).err())
                    .is_some_and(|errs| {
                        errs.iter()
                            .any(|e| e.pointer == error.pointer && e.message == error.message)
                    })
            };
            let culprit = many
                .iter()
                .copied()
                .find(|&c| !persists(c))
                .unwrap_or(many[0]);
            name(culprit)
        }
    }
}

/// The study's variants (exclusions and `only` filters applied), each validated.
///
/// # Errors
/// Every invalid variant's problems, deduplicated, at pointers into the study file, plus
/// problems with `exclude` and `only`.
pub fn expand(study: &Study, only: &[(String, Value)]) -> Result<Vec<Variant>, Vec<StudyError>> {
    let mut e: Vec<StudyError> = Vec::new();
    let mut seen: BTreeSet<(String, String)> = BTreeSet::new();
    let mut out = Vec::new();
    let mut invalid = 0usize;
    for (index, picks) in combinations(study).into_iter().enumerate() {
        if study.excluded(&picks) {
            continue;
        }
        // --only: every path named must take one of its values
        let mut paths: BTreeMap<&str, Vec<&Value>> = BTreeMap::new();
        for (p, v) in only {
            paths.entry(p.as_str()).or_default().push(v);
        }
        if !paths.iter().all(|(p, vs)| {
            study
                .value_at(&picks, p)
                .is_some_and(|x| vs.iter().any(|v| same(x, v)))
        }) {
            continue;
        }
        let scene = match variant_scene(study, &picks, None) {
            Ok(v) => v,
            Err((src, msg)) => {
                invalid += 1;
                let at = match src {
                    Source::Axis(i) => format!("/axes/{i}/path"),
                    Source::Set(k) => format!("/set/{}", esc(&study.set[k].0)),
                };
                if seen.insert((at.clone(), msg.clone())) {
                    e.push(serr(at, msg));
                }
                continue;
            }
        };
        match Scene::from_value(&scene) {
            Ok(sc) => out.push(Variant {
                index,
                id: format!("{index:03}"),
                picks,
                scene: serde_json::to_value(&sc).unwrap_or(scene),
            }),
            Err(errs) => {
                invalid += 1;
                for er in errs {
                    let at = attribute(study, &picks, &er);
                    let msg = format!("{}: {} (got {})", er.pointer, er.message, er.value);
                    if seen.insert((at.clone(), msg.clone())) {
                        e.push(serr(at, msg));
                    }
                }
            }
        }
    }
    if invalid > 0 {
        e.push(serr(
            "",
            format!(
                "{invalid} of {} variant(s) have an invalid scene; nothing was run",
                invalid + out.len()
            ),
        ));
    }
    if e.is_empty() && out.is_empty() {
        e.push(serr(
            "/axes",
            "no variant is left (after exclude and --only)",
        ));
    }
    if e.is_empty() { Ok(out) } else { Err(e) }
}

/// `--only PATH=VALUE` arguments, checked against the axes.
pub fn parse_only(study: &Study, only: &[String]) -> Result<Vec<(String, Value)>, Vec<StudyError>> {
    let mut e = Vec::new();
    let mut out = Vec::new();
    for o in only {
        let Some((p, raw)) = o.split_once('=') else {
            e.push(serr("--only", format!("`{o}` must look like path=value")));
            continue;
        };
        if study.axes.iter().all(|a| a.paths.iter().all(|q| q != p)) {
            let all: Vec<&str> = study
                .axes
                .iter()
                .flat_map(|a| a.paths.iter().map(String::as_str))
                .collect();
            e.push(serr(
                "--only",
                format!("`{p}` is not an axis path (axes: {})", all.join(", ")),
            ));
            continue;
        }
        let v = serde_json::from_str(raw).unwrap_or_else(|_| Value::String(raw.to_string()));
        out.push((p.to_string(), v));
    }
    if e.is_empty() { Ok(out) } else { Err(e) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::plan::parse;
    use serde_json::json;
    use std::path::Path;

    fn study_of(v: Value) -> Result<Study, Vec<StudyError>> {
        parse(&v, Path::new("."), "t")
    }

    fn base() -> Value {
        json!({"grid": {"nx": 8, "ny": 8}, "stop": {"t_end": 0.1}, "schemes": {"transfer": "flip", "pressure_split": "end"}})
    }

    #[test]
    fn product_and_zip_expand_to_the_expected_combinations() {
        let axes = json!([
            {"path": ["grid.nx", "grid.ny"], "values": [8, 16, 32]},
            {"path": "schemes.g2p", "values": ["bilinear", "divfree", "bicubic"]}
        ]);
        let p = study_of(json!({"base": base(), "axes": axes})).expect("valid");
        let c = combinations(&p);
        assert_eq!(c.len(), 9);
        assert_eq!(c[0], vec![0, 0]);
        assert_eq!(c[1], vec![0, 1]);
        assert_eq!(c[8], vec![2, 2]);
        let z = study_of(json!({"base": base(), "axes": axes, "mode": "zip"})).expect("valid");
        assert_eq!(combinations(&z), vec![vec![0, 0], vec![1, 1], vec![2, 2]]);
        // both paths of the first axis are set; roles and labels follow the paths

        let v = expand(&p, &[]).expect("valid variants");
        assert_eq!(v.len(), 9);
        assert_eq!(v[5].scene["grid"]["nx"], 16);
        assert_eq!(v[5].scene["grid"]["ny"], 16);
        assert_eq!(v[5].scene["schemes"]["g2p"], "bicubic");
        assert_eq!(p.scheme(&v[5].picks), "g2p=bicubic");
        assert_eq!(p.resolution(&v[5].picks), "16");
        assert_eq!(p.label(&v[5].picks), "nx=16 g2p=bicubic");
        assert_eq!(p.axes[0].name, "grid.nx+grid.ny");
    }

    #[test]
    fn exclude_and_only_drop_variants() {
        let raw = json!({
            "base": base(),
            "axes": [
                {"path": ["grid.nx", "grid.ny"], "values": [8, 16]},
                {"path": "schemes.viscous", "values": ["grid_implicit", "mps"]}
            ],
            "exclude": [{"grid.nx": 16, "schemes.viscous": "mps"}]
        });
        let st = study_of(raw.clone()).expect("valid");
        let v = expand(&st, &[]).expect("valid");
        let ids: Vec<&str> = v.iter().map(|v| v.id.as_str()).collect();
        assert_eq!(ids, ["000", "001", "002"]);
        let only = parse_only(&st, &["grid.nx=16".into()]).expect("axis path");
        let v = expand(&st, &only).expect("valid");
        assert_eq!(v.len(), 1);
        assert_eq!(v[0].id, "002");
        assert!(parse_only(&st, &["fluid.viscosity=1".into()]).is_err());
    }

    #[test]
    fn structural_errors_all_have_pointers() {
        let errs = study_of(json!({
            "name": 3,
            "bogus": true,
            "mode": "cartesian",
            "axes": [
                {"path": "", "values": [1]},
                {"path": "grid.nx", "values": []},
                {"values": [1], "colour": "red"},
                {"path": ["grid.nx"], "values": [2]}
            ],
            "set": {"a..b": 1},
            "exclude": [{"nope": 1}]
        }))
        .expect_err("invalid");
        let ptrs: BTreeSet<&str> = errs.iter().map(|e| e.pointer.as_str()).collect();
        for p in [
            "/name",
            "/bogus",
            "/base",
            "/mode",
            "/axes/0/path",
            "/axes/1/values",
            "/axes/2/path",
            "/axes/2/colour",
            "/set/a..b",
            "/exclude/0/nope",
        ] {
            assert!(ptrs.contains(p), "no error at {p}: {errs:#?}");
        }
    }

    #[test]
    fn invalid_variants_are_reported_at_the_axis_value_set_or_base() {
        let raw = json!({
            "base": {"grid": {"nx": 8, "ny": 8}, "fluid": {"density": -1}},
            "axes": [
                {"path": ["grid.nx", "grid.ny"], "values": [8, 0]},
                {"path": "schemes.g2p", "values": ["bilinear", "nope"]}
            ],
            "set": {"schemes.flip": 2}
        });
        let st = study_of(raw.clone()).expect("structurally valid");
        let errs = expand(&st, &[]).expect_err("invalid variants");
        let ptrs: BTreeSet<&str> = errs.iter().map(|e| e.pointer.as_str()).collect();
        for p in [
            "/axes/0/values/1",
            "/axes/1/values/1",
            "/set/schemes.flip",
            "/base/fluid/density",
        ] {
            assert!(ptrs.contains(p), "no error at {p}: {errs:#?}");
        }
        // not the valid values
        assert!(!ptrs.contains("/axes/0/values/0") && !ptrs.contains("/axes/1/values/0"));
        let g2p = errs
            .iter()
            .find(|e| e.pointer == "/axes/1/values/1")
            .expect("g2p");
        assert!(g2p.message.starts_with("/schemes/g2p"), "{g2p}");
        // deduplicated: the base and set errors once each, though every variant has them
        for p in ["/base/fluid/density", "/set/schemes.flip"] {
            assert_eq!(
                errs.iter().filter(|e| e.pointer == p).count(),
                1,
                "{errs:#?}"
            );
        }
        assert!(errs.iter().any(|e| e.message.contains("4 of 4 variant(s)")));
    }

    #[test]
    fn zip_needs_equal_lengths() {
        let errs = study_of(json!({
            "base": base(), "mode": "zip",
            "axes": [{"path": "grid.nx", "values": [8, 16]}, {"path": "grid.ny", "values": [8]}]
        }))
        .expect_err("invalid");
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert_eq!(errs[0].pointer, "/axes/1/values");
    }
}
