//! `mlemp-client study STUDY.json [--jobs N] [--out DIR] [--server URL]`: run every variant of a
//! parameter study and tabulate error against cost (issue 7).
//!
//! # The study file
//!
//! ```json
//! {
//!   "name": "cavity-re100",
//!   "description": "free text",
//!   "base": "../cavity-re100.json",
//!   "mode": "product",
//!   "axes": [
//!     {"path": ["grid.nx", "grid.ny"], "values": [32, 64, 128], "name": "n"},
//!     {"path": "schemes.g2p", "values": ["bilinear", "divfree"]}
//!   ],
//!   "set": {"stop.wall_time_s": 600},
//!   "exclude": [{"grid.nx": 128, "schemes.g2p": "divfree"}]
//! }
//! ```
//!
//! - `name` (string): the study's name; default: the file name without `.json`.
//! - `base` (required): the scene every variant starts from, a path relative to the study file
//!   or an inline scene object.
//! - `mode`: `product` (default: every combination of the axes' values) or `zip` (the k-th
//!   variant takes the k-th value of every axis; all axes need the same number of values).
//! - `axes` (required, non-empty): each axis has a `path` (a dotted scene path as for `--set`,
//!   e.g. `schemes.eps.policy`, or a list of paths that all take the same value, e.g.
//!   `["grid.nx", "grid.ny"]`) and non-empty `values` (any JSON). Optional `name` (the column
//!   header; default: the paths joined with `+`) and `role`: `resolution` or `scheme` (default:
//!   `resolution` when every path is under `grid.`, else `scheme`). The *scheme* of a variant is
//!   its scheme axes' values joined (`g2p=divfree`; `base` when there are none): one series per
//!   scheme in the Pareto plot.
//! - `set` (object): fixed overrides `{"dotted.path": value}` applied to every variant before the
//!   axes (the same semantics as `--set`).
//! - `exclude` (array of objects `{"axis path": value, ...}`): variants whose axis values match
//!   every entry of one object are dropped (e.g. an expensive scheme at the finest grid).
//!
//! Every problem is reported before anything runs, each with its JSON pointer into the study
//! file; a variant whose scene is invalid is reported at the axis value that made it so
//! (`/axes/1/values/0: /schemes/g2p: unknown variant ...`), or at `/set/<path>` or
//! `/base/<pointer>`.
//!
//! # Running
//!
//! Locally each variant is a child process `mlemp-client run VARIANT.json --out DIR --threads T`
//! with `RAYON_NUM_THREADS=T` (T = `--threads`, default 1: single-threaded CPU seconds are the
//! honest cost measure), `--jobs N` of them at a time; its CPU seconds (user + system) and peak
//! resident set come from `wait4(2)`'s `rusage` of that child (Unix; null elsewhere), so they
//! include process start-up and writing the run directory (a few ms). With `--server URL` the
//! variants are submitted as jobs (N in flight), their run directories downloaded; CPU seconds
//! are what the server reports in result.json (its solver pool's CPU time: null where it has
//! none), peak RSS is null, wall seconds are the server's solver time.
//!
//! Per variant the study records the axis values, status (`succeeded`, `diverged`, `failed`,
//! `cancelled`) with reason and message, every metric of result.json, `error` = the largest of
//! the primary metrics (maximum errors: `*max_abs*` / `*max_err*`, not the `_instantaneous`
//! copies), CPU s, wall s, steps and peak RSS MiB. A failed variant is a row with its reason; the
//! study carries on.
//!
//! # Output (in `--out`, default `runs/studies/<name>`)
//! `study.csv`, `study.json`, `pareto.png` (log error against log CPU seconds, one series per
//! scheme, the Pareto front as a line), `runs/<id>/` (each variant's run directory),
//! `runs/<id>.scene.json` (the variant's scene) and, locally, `runs/<id>.log` (its output).
//!
//! Owns: the study format, its expansion and the runners. Must not depend on core internals
//! beyond the public scene API (the runs go through `mlemp-client run` or the server).

use crate::compare::is_max_error;
use crate::http::{self, Api, ApiError, ServerArgs, job_path, s};
use clap::Args;
use mlemp_core::Scene;
use mlemp_core::scene::apply_override;
use serde_json::{Map, Value, json};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

#[derive(Args)]
pub struct StudyArgs {
    /// Study file (JSON; format in cases/studies/README.md).
    pub study: PathBuf,
    /// Variants run at the same time (local child processes, or jobs in flight with --server).
    #[arg(long, short, default_value_t = 1)]
    pub jobs: usize,
    /// Output directory. Default: runs/studies/<study name>.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Submit the variants to this job server instead of running them here.
    #[arg(long, value_name = "URL")]
    pub server: Option<String>,
    /// Bearer token for --server.
    #[arg(long, env = "MLEMP_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// Solver threads of each local variant (its RAYON_NUM_THREADS).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Only the variants whose axis PATH takes VALUE (JSON, else a string). Repeatable: the same
    /// path again means "or", different paths "and".
    #[arg(long = "only", value_name = "PATH=VALUE")]
    pub only: Vec<String>,
    /// Validate the study file and list its variants; run nothing.
    #[arg(long)]
    pub check: bool,
    /// Print study.json (or, with --check, the variants) to stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// A problem in the study file, at a JSON pointer into it.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyError {
    pub pointer: String,
    pub message: String,
}

impl std::fmt::Display for StudyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.pointer, self.message)
    }
}

fn serr(pointer: impl Into<String>, message: impl Into<String>) -> StudyError {
    StudyError {
        pointer: pointer.into(),
        message: message.into(),
    }
}

/// How the axes combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Product,
    Zip,
}

/// Whether an axis changes the resolution or the scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Resolution,
    Scheme,
}

/// One axis of the study.
#[derive(Debug, Clone)]
pub struct Axis {
    pub paths: Vec<String>,
    pub values: Vec<Value>,
    /// Column header.
    pub name: String,
    /// Short key in scheme labels (`g2p` for `schemes.g2p`).
    pub key: String,
    pub role: Role,
}

/// A parsed study.
#[derive(Debug, Clone)]
pub struct Study {
    pub name: String,
    pub description: String,
    /// The base scene as JSON.
    pub base: Value,
    /// Where the base came from (a path, or "inline").
    pub base_source: String,
    pub mode: Mode,
    pub axes: Vec<Axis>,
    /// Fixed overrides, in file order.
    pub set: Vec<(String, Value)>,
}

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

/// Most variants a study may expand to.
pub const MAX_VARIANTS: usize = 10_000;

const TOP_KEYS: [&str; 7] = [
    "name",
    "description",
    "base",
    "mode",
    "axes",
    "set",
    "exclude",
];
const AXIS_KEYS: [&str; 4] = ["path", "values", "name", "role"];

/// `grid.nx` -> `/grid/nx`.
fn pointer_of(path: &str) -> String {
    path.split('.')
        .map(|k| format!("/{}", k.replace('~', "~0").replace('/', "~1")))
        .collect()
}

/// JSON pointer escape of one key.
fn esc(key: &str) -> String {
    key.replace('~', "~0").replace('/', "~1")
}

fn check_path(p: &str) -> Result<(), String> {
    if p.is_empty() || p.split('.').any(str::is_empty) {
        Err(format!("`{p}` is not a dotted scene path (like `grid.nx`)"))
    } else if p.contains('=') {
        Err(format!("`{p}`: a path cannot contain `=`"))
    } else {
        Ok(())
    }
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

/// Parse and check a study file's JSON. `dir` is the study file's directory (for `base`).
///
/// # Errors
/// Every structural problem, each with its pointer.
pub fn parse(v: &Value, dir: &Path, default_name: &str) -> Result<Study, Vec<StudyError>> {
    let mut e = Vec::new();
    let Some(obj) = v.as_object() else {
        return Err(vec![serr("", "a study must be a JSON object")]);
    };
    for k in obj.keys() {
        if !TOP_KEYS.contains(&k.as_str()) {
            e.push(serr(
                format!("/{}", esc(k)),
                format!(
                    "unknown field `{k}`, expected one of {}",
                    TOP_KEYS.join(", ")
                ),
            ));
        }
    }
    let name = match obj.get("name") {
        None => default_name.to_string(),
        Some(Value::String(s)) if !s.trim().is_empty() => s.clone(),
        Some(other) => {
            e.push(serr(
                "/name",
                format!("must be a non-empty string (got {other})"),
            ));
            String::new()
        }
    };
    if !name.is_empty()
        && !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    {
        e.push(serr(
            "/name",
            format!("`{name}`: use letters, digits, `-`, `_` and `.` only (it names the output directory)"),
        ));
    }
    let description = match obj.get("description") {
        None => String::new(),
        Some(Value::String(s)) => s.clone(),
        Some(other) => {
            e.push(serr(
                "/description",
                format!("must be a string (got {other})"),
            ));
            String::new()
        }
    };
    let (base, base_source) = match obj.get("base") {
        None => {
            e.push(serr(
                "/base",
                "missing: the path of a scene file (relative to the study file) or a scene object",
            ));
            (Value::Null, String::new())
        }
        Some(Value::Object(o)) => (Value::Object(o.clone()), "inline".to_string()),
        Some(Value::String(p)) => {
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
        Some(other) => {
            e.push(serr(
                "/base",
                format!("must be a scene file path or a scene object (got {other})"),
            ));
            (Value::Null, String::new())
        }
    };
    let mode = match obj.get("mode") {
        None => Mode::Product,
        Some(Value::String(m)) if m == "product" => Mode::Product,
        Some(Value::String(m)) if m == "zip" => Mode::Zip,
        Some(other) => {
            e.push(serr(
                "/mode",
                format!("must be \"product\" or \"zip\" (got {other})"),
            ));
            Mode::Product
        }
    };
    let mut axes = Vec::new();
    match obj.get("axes") {
        Some(Value::Array(a)) if !a.is_empty() => {
            for (i, ax) in a.iter().enumerate() {
                if let Some(axis) = parse_axis(ax, &format!("/axes/{i}"), &mut e) {
                    axes.push(axis);
                }
            }
        }
        Some(Value::Array(_)) => e.push(serr("/axes", "needs at least one axis")),
        None => e.push(serr(
            "/axes",
            "missing: a list of {\"path\": \"grid.nx\", \"values\": [...]}",
        )),
        Some(other) => e.push(serr("/axes", format!("must be an array (got {other})"))),
    }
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
    // (only when every axis parsed: the indices then match the file's)
    let all_parsed = axes.len()
        == obj
            .get("axes")
            .and_then(Value::as_array)
            .map_or(0, Vec::len);
    if mode == Mode::Zip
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
    if mode == Mode::Product {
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
    match obj.get("set") {
        None => {}
        Some(Value::Object(m)) => {
            for (k, v) in m {
                match check_path(k) {
                    Err(msg) => e.push(serr(format!("/set/{}", esc(k)), msg)),
                    Ok(()) => {
                        if seen.contains_key(k.as_str()) {
                            e.push(serr(
                                format!("/set/{}", esc(k)),
                                format!("`{k}` is also an axis path (the axis would override it)"),
                            ));
                        }
                        set.push((k.clone(), v.clone()));
                    }
                }
            }
        }
        Some(other) => e.push(serr(
            "/set",
            format!("must be an object {{\"dotted.path\": value}} (got {other})"),
        )),
    }
    if let Some(x) = obj.get("exclude") {
        match x.as_array() {
            None => e.push(serr(
                "/exclude",
                "must be an array of {\"axis path\": value} objects",
            )),
            Some(list) => {
                for (i, ex) in list.iter().enumerate() {
                    match ex.as_object() {
                        Some(m) if !m.is_empty() => {
                            for k in m.keys() {
                                if !seen.contains_key(k.as_str()) {
                                    e.push(serr(
                                        format!("/exclude/{i}/{}", esc(k)),
                                        format!("`{k}` is not an axis path"),
                                    ));
                                }
                            }
                        }
                        _ => e.push(serr(
                            format!("/exclude/{i}"),
                            "must be a non-empty object {\"axis path\": value}",
                        )),
                    }
                }
            }
        }
    }
    if e.is_empty() {
        Ok(Study {
            name,
            description,
            base,
            base_source,
            mode,
            axes,
            set,
        })
    } else {
        Err(e)
    }
}

fn parse_axis(ax: &Value, at: &str, e: &mut Vec<StudyError>) -> Option<Axis> {
    let Some(o) = ax.as_object() else {
        e.push(serr(
            at,
            "an axis must be an object {\"path\": ..., \"values\": [...]}",
        ));
        return None;
    };
    let n0 = e.len();
    for k in o.keys() {
        if !AXIS_KEYS.contains(&k.as_str()) {
            e.push(serr(
                format!("{at}/{}", esc(k)),
                format!(
                    "unknown field `{k}`, expected one of {}",
                    AXIS_KEYS.join(", ")
                ),
            ));
        }
    }
    let paths: Vec<String> = match o.get("path") {
        Some(Value::String(p)) => vec![p.clone()],
        Some(Value::Array(a)) if !a.is_empty() => a
            .iter()
            .enumerate()
            .filter_map(|(k, p)| match p.as_str() {
                Some(p) => Some(p.to_string()),
                None => {
                    e.push(serr(
                        format!("{at}/path/{k}"),
                        format!("must be a string (got {p})"),
                    ));
                    None
                }
            })
            .collect(),
        None => {
            e.push(serr(
                format!("{at}/path"),
                "missing: a dotted scene path, or a list of them",
            ));
            Vec::new()
        }
        Some(other) => {
            e.push(serr(
                format!("{at}/path"),
                format!("must be a dotted scene path or a non-empty list of them (got {other})"),
            ));
            Vec::new()
        }
    };
    let single = matches!(o.get("path"), Some(Value::String(_)));
    for (k, p) in paths.iter().enumerate() {
        if let Err(msg) = check_path(p) {
            let ptr = if single {
                format!("{at}/path")
            } else {
                format!("{at}/path/{k}")
            };
            e.push(serr(ptr, msg));
        }
    }
    let values = match o.get("values") {
        Some(Value::Array(a)) if !a.is_empty() => a.clone(),
        Some(Value::Array(_)) => {
            e.push(serr(format!("{at}/values"), "needs at least one value"));
            Vec::new()
        }
        None => {
            e.push(serr(format!("{at}/values"), "missing: a list of values"));
            Vec::new()
        }
        Some(other) => {
            e.push(serr(
                format!("{at}/values"),
                format!("must be an array (got {other})"),
            ));
            Vec::new()
        }
    };
    let name = match o.get("name") {
        None => paths.join("+"),
        Some(Value::String(s)) if !s.trim().is_empty() => s.clone(),
        Some(other) => {
            e.push(serr(
                format!("{at}/name"),
                format!("must be a non-empty string (got {other})"),
            ));
            String::new()
        }
    };
    let by_path = if !paths.is_empty() && paths.iter().all(|p| p.starts_with("grid.")) {
        Role::Resolution
    } else {
        Role::Scheme
    };
    let role = match o.get("role") {
        None => by_path,
        Some(Value::String(r)) if r == "resolution" => Role::Resolution,
        Some(Value::String(r)) if r == "scheme" => Role::Scheme,
        Some(other) => {
            e.push(serr(
                format!("{at}/role"),
                format!("must be \"resolution\" or \"scheme\" (got {other})"),
            ));
            by_path
        }
    };
    let key = match o.get("name") {
        Some(Value::String(s)) => s.clone(),
        _ => paths
            .first()
            .and_then(|p| p.rsplit('.').next())
            .unwrap_or("")
            .to_string(),
    };
    (e.len() == n0).then_some(Axis {
        paths,
        values,
        name,
        key,
        role,
    })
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

    /// Whether one of `exclude`'s entries matches the variant.
    fn excluded(&self, picks: &[usize], exclude: &[Map<String, Value>]) -> bool {
        exclude.iter().any(|m| {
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
pub fn expand(
    study: &Study,
    raw: &Value,
    only: &[(String, Value)],
) -> Result<Vec<Variant>, Vec<StudyError>> {
    let mut e: Vec<StudyError> = Vec::new();
    let exclude: Vec<Map<String, Value>> = raw
        .get("exclude")
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(|x| x.as_object().cloned()).collect())
        .unwrap_or_default();
    let mut seen: BTreeSet<(String, String)> = BTreeSet::new();
    let mut out = Vec::new();
    let mut invalid = 0usize;
    for (index, picks) in combinations(study).into_iter().enumerate() {
        if study.excluded(&picks, &exclude) {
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
fn parse_only(study: &Study, only: &[String]) -> Result<Vec<(String, Value)>, Vec<StudyError>> {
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

/// Read, parse and expand a study file.
///
/// # Errors
/// Every problem, with pointers.
pub fn load(path: &Path, only: &[String]) -> Result<(Study, Vec<Variant>), Vec<StudyError>> {
    let text = std::fs::read_to_string(path)
        .map_err(|err| vec![serr("", format!("cannot read {}: {err}", path.display()))])?;
    let raw: Value = serde_json::from_str(&text).map_err(|err| {
        vec![serr(
            "",
            format!(
                "invalid JSON at line {} column {}: {err}",
                err.line(),
                err.column()
            ),
        )]
    })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "study".into());
    let study = parse(&raw, dir, &stem)?;
    let only = parse_only(&study, only)?;
    let variants = expand(&study, &raw, &only)?;
    Ok((study, variants))
}

// ---------------------------------------------------------------------------------------------
// Running

/// How a variant ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Succeeded,
    Diverged,
    Failed,
    Cancelled,
}

impl Outcome {
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Succeeded => "succeeded",
            Outcome::Diverged => "diverged",
            Outcome::Failed => "failed",
            Outcome::Cancelled => "cancelled",
        }
    }
}

/// What one variant measured.
#[derive(Debug, Clone)]
pub struct Row {
    pub id: String,
    pub picks: Vec<usize>,
    pub label: String,
    pub scheme: String,
    pub resolution: String,
    pub status: Outcome,
    /// The typed reason of a failure (`diverged`, `deadline_exceeded`, `crashed`, ...).
    pub reason: Option<String>,
    pub message: String,
    /// Max of the primary metrics (NaN when there is none or the run failed).
    pub error: f64,
    pub metrics: BTreeMap<String, f64>,
    pub cpu_s: Option<f64>,
    pub wall_s: Option<f64>,
    pub steps: Option<u64>,
    pub t: Option<f64>,
    pub peak_rss_mib: Option<f64>,
    /// The server's job id (with --server).
    pub job: Option<String>,
}

/// The study's scalar error: the largest primary metric (maximum errors, not the
/// `_instantaneous` copies); NaN when there is none or one is not finite.
pub fn primary_error(metrics: &BTreeMap<String, f64>) -> f64 {
    let prim: Vec<f64> = metrics
        .iter()
        .filter(|(k, _)| is_max_error(k) && !k.ends_with("_instantaneous"))
        .map(|(_, v)| *v)
        .collect();
    if prim.is_empty() || prim.iter().any(|v| !v.is_finite()) {
        f64::NAN
    } else {
        prim.into_iter().fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Fill a row from a run directory's result.json.
fn from_result(row: &mut Row, result: &Value) {
    let status = s(result, "status");
    let reason = result.get("reason").and_then(Value::as_str);
    row.status = match (status, reason) {
        ("succeeded", _) => Outcome::Succeeded,
        ("cancelled", _) => Outcome::Cancelled,
        (_, Some("diverged")) => Outcome::Diverged,
        _ => Outcome::Failed,
    };
    row.reason = reason.map(str::to_string);
    row.message = http::clean(s(result, "message"));
    row.steps = result.get("steps").and_then(Value::as_u64);
    row.t = result.get("t").and_then(Value::as_f64);
    if let Some(m) = result.get("metrics").and_then(Value::as_object) {
        row.metrics = m
            .iter()
            .map(|(k, v)| (k.clone(), v.as_f64().unwrap_or(f64::NAN)))
            .collect();
    }
    row.error = if row.status == Outcome::Succeeded {
        primary_error(&row.metrics)
    } else {
        f64::NAN
    };
}

fn blank_row(study: &Study, v: &Variant) -> Row {
    Row {
        id: v.id.clone(),
        picks: v.picks.clone(),
        label: study.label(&v.picks),
        scheme: study.scheme(&v.picks),
        resolution: study.resolution(&v.picks),
        status: Outcome::Failed,
        reason: None,
        message: String::new(),
        error: f64::NAN,
        metrics: BTreeMap::new(),
        cpu_s: None,
        wall_s: None,
        steps: None,
        t: None,
        peak_rss_mib: None,
        job: None,
    }
}

/// Exit status, CPU seconds and peak RSS (MiB) of a finished child.
struct ChildUsage {
    /// `Ok(code)` for a normal exit, `Err(signal)` when killed.
    exit: Result<i32, i32>,
    cpu_s: Option<f64>,
    peak_rss_mib: Option<f64>,
}

/// Wait for `child` and read its resource usage (wait4: this child's own rusage).
#[cfg(unix)]
fn wait_usage(child: std::process::Child) -> std::io::Result<ChildUsage> {
    let pid = libc::pid_t::try_from(child.id())
        .map_err(|_| std::io::Error::other("child pid out of range"))?;
    let mut status: libc::c_int = 0;
    // SAFETY: rusage is plain old data; all-zero is a valid value.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        // SAFETY: `pid` is our own unreaped child (std's `Child` has not waited for it), and
        // `status` and `ru` are valid for writes for the duration of the call.
        let r = unsafe { libc::wait4(pid, &mut status, 0, &mut ru) };
        if r == pid {
            break;
        }
        let err = std::io::Error::last_os_error();
        if err.kind() != std::io::ErrorKind::Interrupted {
            return Err(err);
        }
    }
    // the child is reaped: dropping `Child` only closes handles
    drop(child);
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    let exit = if libc::WIFEXITED(status) {
        Ok(libc::WEXITSTATUS(status))
    } else if libc::WIFSIGNALED(status) {
        Err(libc::WTERMSIG(status))
    } else {
        Ok(-1)
    };
    // Linux and the BSDs report ru_maxrss in KiB (macOS in bytes)
    let rss_kib = if cfg!(target_os = "macos") {
        ru.ru_maxrss as f64 / 1024.0
    } else {
        ru.ru_maxrss as f64
    };
    Ok(ChildUsage {
        exit,
        cpu_s: Some(tv(ru.ru_utime) + tv(ru.ru_stime)),
        peak_rss_mib: Some(rss_kib / 1024.0),
    })
}

#[cfg(not(unix))]
fn wait_usage(mut child: std::process::Child) -> std::io::Result<ChildUsage> {
    let st = child.wait()?;
    Ok(ChildUsage {
        exit: st.code().ok_or(-1),
        cpu_s: None,
        peak_rss_mib: None,
    })
}

fn last_line(path: &Path) -> String {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| {
            t.lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .map(|l| http::clean(l.trim()))
        })
        .unwrap_or_default()
}

/// Run one variant as a child `mlemp-client run` process.
fn run_local(study: &Study, v: &Variant, runs: &Path, threads: usize) -> Row {
    let mut row = blank_row(study, v);
    let scene_file = runs.join(format!("{}.scene.json", v.id));
    let dir = runs.join(&v.id);
    let log = runs.join(format!("{}.log", v.id));
    let fail = |row: &mut Row, reason: &str, message: String| {
        row.status = Outcome::Failed;
        row.reason = Some(reason.into());
        row.message = message;
    };
    let text = serde_json::to_string_pretty(&v.scene).unwrap_or_default();
    if let Err(e) = std::fs::write(&scene_file, text) {
        fail(
            &mut row,
            "io",
            format!("writing {}: {e}", scene_file.display()),
        );
        return row;
    }
    let exe = match std::env::current_exe() {
        Ok(p) => p,
        Err(e) => {
            fail(&mut row, "io", format!("cannot find this program: {e}"));
            return row;
        }
    };
    let out = match std::fs::File::create(&log) {
        Ok(f) => f,
        Err(e) => {
            fail(&mut row, "io", format!("creating {}: {e}", log.display()));
            return row;
        }
    };
    let err = match out.try_clone() {
        Ok(f) => f,
        Err(e) => {
            fail(&mut row, "io", format!("{}: {e}", log.display()));
            return row;
        }
    };
    let _ = std::fs::remove_dir_all(&dir);
    let start = Instant::now();
    let child = std::process::Command::new(exe)
        .arg("run")
        .arg(&scene_file)
        .arg("--out")
        .arg(&dir)
        .args(["--threads", &threads.to_string()])
        .env("RAYON_NUM_THREADS", threads.to_string())
        .stdin(std::process::Stdio::null())
        .stdout(out)
        .stderr(err)
        .spawn();
    let usage = match child.and_then(wait_usage) {
        Ok(u) => u,
        Err(e) => {
            fail(&mut row, "io", format!("running the variant: {e}"));
            return row;
        }
    };
    row.wall_s = Some(start.elapsed().as_secs_f64());
    row.cpu_s = usage.cpu_s;
    row.peak_rss_mib = usage.peak_rss_mib;
    let result = std::fs::read_to_string(dir.join("result.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<Value>(&t).ok());
    match (usage.exit, result) {
        (Ok(0 | 1), Some(r)) => from_result(&mut row, &r),
        (Err(sig), _) => fail(
            &mut row,
            "crashed",
            format!("killed by signal {sig}; log: {}", log.display()),
        ),
        (Ok(code), _) => fail(
            &mut row,
            "crashed",
            format!("exit code {code} without a result: {}", last_line(&log)),
        ),
    }
    row
}

fn progress_line(done: usize, total: usize, r: &Row) -> String {
    let what = match r.status {
        Outcome::Succeeded => format!(
            "error {}, {} CPU s, {} steps",
            fmt_num(r.error),
            r.cpu_s.map_or("-".into(), |c| format!("{c:.2}")),
            r.steps.map_or("-".into(), |s| s.to_string())
        ),
        _ => match r.reason.as_deref() {
            Some(reason) if reason != r.status.as_str() => format!("({reason}): {}", r.message),
            _ => format!(": {}", r.message),
        },
    };
    format!(
        "[{done}/{total}] {} {}: {}{}{what}",
        r.id,
        r.label,
        r.status.as_str(),
        if r.status == Outcome::Succeeded {
            " "
        } else {
            ""
        }
    )
}

/// Write to stdout; a closed pipe (`| head`) ends the output quietly.
fn emit(text: &str) {
    use std::io::Write;
    let mut so = std::io::stdout().lock();
    let _ = so.write_all(text.as_bytes()).and_then(|()| so.flush());
}

/// Run the variants locally, `jobs` at a time.
fn run_all_local(
    study: &Study,
    variants: &[Variant],
    runs: &Path,
    jobs: usize,
    threads: usize,
) -> Vec<Row> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let rows: Mutex<Vec<Option<Row>>> = Mutex::new(vec![None; variants.len()]);
    std::thread::scope(|sc| {
        for _ in 0..jobs.clamp(1, variants.len().max(1)) {
            sc.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(v) = variants.get(k) else { break };
                    let row = run_local(study, v, runs, threads);
                    let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                    eprintln!("{}", progress_line(n, variants.len(), &row));
                    if let Ok(mut g) = rows.lock() {
                        g[k] = Some(row);
                    }
                }
            });
        }
    });
    rows.into_inner()
        .unwrap_or_default()
        .into_iter()
        .flatten()
        .collect()
}

/// Submit one variant, follow it to its end (polling), download its run directory.
async fn run_remote(api: &Api, study: &Study, v: &Variant, runs: &Path) -> Row {
    let mut row = blank_row(study, v);
    let _ = std::fs::write(
        runs.join(format!("{}.scene.json", v.id)),
        serde_json::to_string_pretty(&v.scene).unwrap_or_default(),
    );
    let fail = |row: &mut Row, e: &ApiError| {
        row.status = Outcome::Failed;
        row.reason = Some(
            match e {
                ApiError::Unreachable(_) => "unreachable",
                ApiError::Auth(..) => "unauthorized",
                ApiError::Invalid(..) => "invalid",
                ApiError::Status(..) | ApiError::Other(_) => "server_error",
            }
            .into(),
        );
        row.message = http::clean(&e.message());
    };
    let start = Instant::now();
    let job = match api.submit(&v.scene).await {
        Ok(j) => j,
        Err(e) => {
            fail(&mut row, &e);
            return row;
        }
    };
    let id = s(&job, "id").to_string();
    row.job = Some(id.clone());
    let mut job = job;
    let mut delay = Duration::from_millis(100);
    while !matches!(s(&job, "status"), "succeeded" | "failed" | "cancelled") {
        tokio::time::sleep(delay).await;
        delay = (delay * 2).min(Duration::from_secs(2));
        match api.get_json(&job_path(&id)).await {
            Ok(j) => job = j,
            Err(e) => {
                fail(&mut row, &e);
                return row;
            }
        }
    }
    let dir = runs.join(&v.id);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = crate::watch::download(api, &id, &dir).await;
    let result = std::fs::read_to_string(dir.join("result.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<Value>(&t).ok());
    match result {
        Some(r) => {
            from_result(&mut row, &r);
            row.cpu_s = r.get("cpu_s").and_then(Value::as_f64);
            row.wall_s = r.get("wall_s").and_then(Value::as_f64);
        }
        None => {
            row.status = match s(&job, "status") {
                "succeeded" => Outcome::Failed,
                "cancelled" => Outcome::Cancelled,
                _ if job.get("reason").and_then(Value::as_str) == Some("diverged") => {
                    Outcome::Diverged
                }
                _ => Outcome::Failed,
            };
            row.reason = job
                .get("reason")
                .and_then(Value::as_str)
                .map(str::to_string)
                .or_else(|| Some("no_result".into()));
            row.message = http::clean(s(&job, "message"));
            row.wall_s = Some(start.elapsed().as_secs_f64());
        }
    }
    row
}

fn run_all_remote(
    srv: &ServerArgs,
    study: &Study,
    variants: &[Variant],
    runs: &Path,
    jobs: usize,
    make_runs: impl FnOnce() -> Result<(), ApiError>,
) -> Result<Vec<Row>, ApiError> {
    use futures_util::StreamExt;
    let rt = http::runtime()?;
    rt.block_on(async {
        let api = Api::new(srv)?;
        // fail early (and with the right exit code), before creating anything, when the server
        // is not there or refuses the token
        api.get_json("/v1/version").await?;
        make_runs()?;
        let total = variants.len();
        let mut done = 0usize;
        let mut rows: Vec<Option<Row>> = vec![None; total];
        let mut stream = futures_util::stream::iter(variants.iter().enumerate())
            .map(|(k, v)| {
                let api = &api;
                async move { (k, run_remote(api, study, v, runs).await) }
            })
            .buffer_unordered(jobs.max(1));
        while let Some((k, row)) = stream.next().await {
            done += 1;
            eprintln!("{}", progress_line(done, total, &row));
            rows[k] = Some(row);
        }
        Ok(rows.into_iter().flatten().collect())
    })
}

// ---------------------------------------------------------------------------------------------
// Results

/// Ids of the Pareto-optimal rows: succeeded, finite positive cost and error, and no other row
/// both cheaper (or as cheap) and more accurate. Sorted by cost.
pub fn pareto_front(points: &[(String, f64, f64)]) -> Vec<String> {
    let mut p: Vec<&(String, f64, f64)> = points
        .iter()
        .filter(|(_, c, e)| c.is_finite() && *c > 0.0 && e.is_finite() && *e > 0.0)
        .collect();
    p.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.2.total_cmp(&b.2)));
    let mut best = f64::INFINITY;
    let mut out = Vec::new();
    for (id, _, e) in p {
        if *e < best {
            best = *e;
            out.push(id.clone());
        }
    }
    out
}

/// The cost the Pareto analysis uses: CPU seconds where every succeeded row has them, else wall
/// seconds. Returns (label, cost per row).
fn costs(rows: &[Row]) -> (&'static str, Vec<f64>) {
    let ok: Vec<&Row> = rows
        .iter()
        .filter(|r| r.status == Outcome::Succeeded)
        .collect();
    if !ok.is_empty() && ok.iter().all(|r| r.cpu_s.is_some()) {
        (
            "CPU time [s]",
            rows.iter().map(|r| r.cpu_s.unwrap_or(f64::NAN)).collect(),
        )
    } else {
        (
            "wall time [s] (CPU time not available)",
            rows.iter().map(|r| r.wall_s.unwrap_or(f64::NAN)).collect(),
        )
    }
}

fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        "-".into()
    } else if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) {
        format!("{x:.3e}")
    } else {
        format!("{x:.5}")
    }
}

/// Ticks of a log10 axis spanning [lo, hi] (log10 units): (position, is a power of ten,
/// labelled). Every 1..9 x 10^d is a tick; 1, 2 and 5 are labelled (every one when the axis spans
/// less than a decade, only the powers of ten beyond four decades).
fn log_ticks(lo: f64, hi: f64) -> Vec<(f64, bool, bool)> {
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Vec::new();
    }
    let span = hi - lo;
    let mut out = Vec::new();
    for d in (lo.floor() as i32)..=(hi.ceil() as i32) {
        for m in 1..=9 {
            let lv = (f64::from(m) * 10f64.powi(d)).log10();
            if lv < lo || lv > hi {
                continue;
            }
            let labelled = if span < 1.0 {
                true
            } else if span > 4.0 {
                m == 1
            } else {
                matches!(m, 1 | 2 | 5)
            };
            out.push((lv, m == 1, labelled));
        }
    }
    out
}

/// An axis tick label: three significant digits, trailing zeros dropped (`0.005`, `20`).
fn axis_num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let mag = x.abs().log10().floor();
    if !(-4.0..5.0).contains(&mag) {
        return format!("{x:.1e}");
    }
    let decimals = (2.0 - mag).max(0.0) as usize;
    let t = format!("{x:.decimals$}");
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

fn num_json(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

fn opt_json(x: Option<f64>) -> Value {
    x.map_or(Value::Null, num_json)
}

fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Every metric name over the rows, sorted.
fn metric_names(rows: &[Row]) -> Vec<String> {
    rows.iter()
        .flat_map(|r| r.metrics.keys().cloned())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect()
}

/// study.csv text.
pub fn csv(study: &Study, rows: &[Row]) -> String {
    let metrics = metric_names(rows);
    let mut head: Vec<String> = vec!["id".into()];
    head.extend(study.axes.iter().map(|a| a.name.clone()));
    head.extend(
        [
            "scheme",
            "resolution",
            "status",
            "reason",
            "error",
            "cpu_s",
            "wall_s",
            "steps",
            "t",
            "peak_rss_mib",
        ]
        .map(String::from),
    );
    head.extend(metrics.iter().cloned());
    head.push("message".into());
    let mut out = head
        .iter()
        .map(|h| csv_cell(h))
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    let f = |x: Option<f64>| {
        x.filter(|v| v.is_finite())
            .map(|v| v.to_string())
            .unwrap_or_default()
    };
    for r in rows {
        let mut cells: Vec<String> = vec![r.id.clone()];
        cells.extend(
            study
                .axes
                .iter()
                .zip(&r.picks)
                .map(|(a, &k)| value_text(&a.values[k])),
        );
        cells.push(r.scheme.clone());
        cells.push(r.resolution.clone());
        cells.push(r.status.as_str().into());
        cells.push(r.reason.clone().unwrap_or_default());
        cells.push(f(Some(r.error)));
        cells.push(f(r.cpu_s));
        cells.push(f(r.wall_s));
        cells.push(r.steps.map(|s| s.to_string()).unwrap_or_default());
        cells.push(f(r.t));
        cells.push(f(r.peak_rss_mib));
        for m in &metrics {
            cells.push(f(r.metrics.get(m).copied()));
        }
        cells.push(r.message.clone());
        out.push_str(
            &cells
                .iter()
                .map(|c| csv_cell(c))
                .collect::<Vec<_>>()
                .join(","),
        );
        out.push('\n');
    }
    out
}

/// Where and how a study ran.
pub struct RunInfo {
    pub runner: String,
    pub jobs: usize,
    pub threads: Option<usize>,
    pub out: PathBuf,
}

/// study.json value.
pub fn json_doc(study: &Study, rows: &[Row], info: &RunInfo) -> Value {
    let (cost_label, cost) = costs(rows);
    let pts: Vec<(String, f64, f64)> = rows
        .iter()
        .zip(&cost)
        .filter(|(r, _)| r.status == Outcome::Succeeded)
        .map(|(r, c)| (r.id.clone(), *c, r.error))
        .collect();
    let axes: Vec<Value> = study
        .axes
        .iter()
        .map(|a| {
            json!({
                "name": a.name,
                "path": a.paths,
                "values": a.values,
                "role": match a.role { Role::Resolution => "resolution", Role::Scheme => "scheme" },
            })
        })
        .collect();
    let rows_v: Vec<Value> = rows
        .iter()
        .map(|r| {
            let values: Map<String, Value> = study
                .axes
                .iter()
                .zip(&r.picks)
                .map(|(a, &k)| (a.name.clone(), a.values[k].clone()))
                .collect();
            let metrics: Map<String, Value> = r
                .metrics
                .iter()
                .map(|(k, v)| (k.clone(), num_json(*v)))
                .collect();
            json!({
                "id": r.id,
                "values": values,
                "label": r.label,
                "scheme": r.scheme,
                "resolution": r.resolution,
                "status": r.status.as_str(),
                "reason": r.reason,
                "message": r.message,
                "error": num_json(r.error),
                "metrics": metrics,
                "cpu_s": opt_json(r.cpu_s),
                "wall_s": opt_json(r.wall_s),
                "steps": r.steps,
                "t": opt_json(r.t),
                "peak_rss_mib": opt_json(r.peak_rss_mib),
                "job": r.job,
                "run_dir": format!("runs/{}", r.id),
            })
        })
        .collect();
    json!({
        "name": study.name,
        "description": study.description,
        "base": study.base_source,
        "mode": match study.mode { Mode::Product => "product", Mode::Zip => "zip" },
        "axes": axes,
        "set": study.set.iter().map(|(k, v)| (k.clone(), v.clone())).collect::<Map<String, Value>>(),
        "runner": info.runner,
        "jobs": info.jobs,
        "threads_per_variant": info.threads,
        "error_definition": "max over the primary metrics (names containing max_abs or max_err, not ending in _instantaneous)",
        "cost": cost_label,
        "rows": rows_v,
        "pareto": pareto_front(&pts),
    })
}

/// The table printed to stdout.
pub fn table(study: &Study, rows: &[Row], info: &RunInfo) -> String {
    let mut out = String::new();
    let ok = rows
        .iter()
        .filter(|r| r.status == Outcome::Succeeded)
        .count();
    out.push_str(&format!(
        "study {}: {} variant(s), {} succeeded; {}, {} at a time{}\n",
        study.name,
        rows.len(),
        ok,
        info.runner,
        info.jobs,
        info.threads
            .map(|t| format!(", {t} thread(s) each"))
            .unwrap_or_default()
    ));
    let mut head: Vec<String> = vec!["ID".into()];
    head.extend(study.axes.iter().map(|a| a.name.clone()));
    head.extend(["STATUS", "ERROR", "CPU_S", "WALL_S", "STEPS", "RSS_MIB"].map(String::from));
    let mut cells: Vec<Vec<String>> = vec![head];
    for r in rows {
        let mut c = vec![r.id.clone()];
        c.extend(
            study
                .axes
                .iter()
                .zip(&r.picks)
                .map(|(a, &k)| value_text(&a.values[k])),
        );
        c.push(r.status.as_str().into());
        c.push(fmt_num(r.error));
        c.push(r.cpu_s.map_or("-".into(), |x| format!("{x:.2}")));
        c.push(r.wall_s.map_or("-".into(), |x| format!("{x:.2}")));
        c.push(r.steps.map_or("-".into(), |x| x.to_string()));
        c.push(r.peak_rss_mib.map_or("-".into(), |x| format!("{x:.1}")));
        cells.push(c);
    }
    let ncol = cells[0].len();
    let widths: Vec<usize> = (0..ncol)
        .map(|j| {
            cells
                .iter()
                .map(|r| r[j].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    for r in &cells {
        let line: Vec<String> = r
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:<w$}"))
            .collect();
        out.push_str(line.join("  ").trim_end());
        out.push('\n');
    }
    let bad: Vec<&Row> = rows
        .iter()
        .filter(|r| r.status != Outcome::Succeeded)
        .collect();
    if !bad.is_empty() {
        out.push_str("not succeeded:\n");
        for r in bad {
            out.push_str(&format!(
                "  {} ({}): {}: {}\n",
                r.id,
                r.label,
                r.reason.as_deref().unwrap_or(r.status.as_str()),
                r.message
            ));
        }
    }
    let doc = json_doc(study, rows, info);
    let front: Vec<String> = doc["pareto"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(Value::as_str)
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default();
    out.push_str(&format!(
        "Pareto front (error vs {}): {}\n",
        doc["cost"].as_str().unwrap_or("cost"),
        if front.is_empty() {
            "-".into()
        } else {
            front.join(", ")
        }
    ));
    out
}

/// Draw the Pareto plot (log error against log cost) to RGB pixels.
pub fn pareto_plot(study: &Study, rows: &[Row], w: u32, h: u32) -> Result<Vec<u8>, String> {
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    crate::plot::register_font()?;
    let (cost_label, cost) = costs(rows);
    let pts: Vec<(&Row, f64)> = rows
        .iter()
        .zip(cost)
        .filter(|(r, c)| {
            r.status == Outcome::Succeeded
                && c.is_finite()
                && *c > 0.0
                && r.error.is_finite()
                && r.error > 0.0
        })
        .collect();
    let front_ids = pareto_front(
        &pts.iter()
            .map(|(r, c)| (r.id.clone(), *c, r.error))
            .collect::<Vec<_>>(),
    );
    let bounds = |v: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
        if lo.is_finite() && hi.is_finite() {
            (lo / 1.4, hi * 1.4)
        } else {
            (0.1, 10.0)
        }
    };
    // axes in log10 units, with decade ticks drawn here (plotters' log axis labels nothing
    // below its first power of ten)
    let (x0, x1) = bounds(&mut pts.iter().map(|p| p.1));
    let (y0, y1) = bounds(&mut pts.iter().map(|p| p.0.error));
    let (lx0, lx1, ly0, ly1) = (x0.log10(), x1.log10(), y0.log10(), y1.log10());
    let schemes: Vec<String> = rows
        .iter()
        .map(|r| r.scheme.clone())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    const COLOURS: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let draw = || -> Result<(), Box<dyn std::error::Error>> {
            root.fill(&WHITE)?;
            let failed = rows.len() - pts.len();
            let caption = if failed > 0 {
                format!(
                    "{}: error against cost ({failed} variant(s) without a finite error not shown)",
                    study.name
                )
            } else {
                format!("{}: error against cost", study.name)
            };
            let mut chart = ChartBuilder::on(&root)
                .caption(caption, ("sans-serif", 20))
                .margin(15)
                .x_label_area_size(45)
                .y_label_area_size(70)
                .build_cartesian_2d(lx0..lx1, ly0..ly1)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(0)
                .y_labels(0)
                .x_desc(cost_label)
                .y_desc("error (max of the primary metrics)")
                .axis_desc_style(("sans-serif", 15))
                .draw()?;
            let label = ("sans-serif", 14).into_font();
            for (lv, major, labelled) in log_ticks(lx0, lx1) {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(lv, ly0), (lv, ly1)],
                    BLACK.mix(if major { 0.3 } else { 0.08 }),
                )))?;
                if labelled {
                    let (px, py) = chart.backend_coord(&(lv, ly0));
                    let st = label
                        .clone()
                        .into_text_style(&root)
                        .pos(Pos::new(HPos::Center, VPos::Top));
                    root.draw(&Text::new(axis_num(10f64.powf(lv)), (px, py + 6), st))?;
                }
            }
            for (lv, major, labelled) in log_ticks(ly0, ly1) {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(lx0, lv), (lx1, lv)],
                    BLACK.mix(if major { 0.3 } else { 0.08 }),
                )))?;
                if labelled {
                    let (px, py) = chart.backend_coord(&(lx0, lv));
                    let st = label
                        .clone()
                        .into_text_style(&root)
                        .pos(Pos::new(HPos::Right, VPos::Center));
                    root.draw(&Text::new(axis_num(10f64.powf(lv)), (px - 6, py), st))?;
                }
            }
            if front_ids.len() >= 2 {
                let line: Vec<(f64, f64)> = front_ids
                    .iter()
                    .filter_map(|id| pts.iter().find(|(r, _)| &r.id == id))
                    .map(|(r, c)| (c.log10(), r.error.log10()))
                    .collect();
                chart
                    .draw_series(LineSeries::new(line, BLACK.stroke_width(2)))?
                    .label("Pareto front")
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2))
                    });
            }
            for (si, sch) in schemes.iter().enumerate() {
                let col = COLOURS[si % COLOURS.len()];
                let mine: Vec<(f64, f64, String)> = pts
                    .iter()
                    .filter(|(r, _)| &r.scheme == sch)
                    .map(|(r, c)| (c.log10(), r.error.log10(), r.resolution.clone()))
                    .collect();
                if mine.is_empty() {
                    continue;
                }
                let style = col.filled();
                let shape = si % 4;
                let at = |(x, y, _): &(f64, f64, String)| (*x, *y);
                let anno = match shape {
                    0 => chart.draw_series(mine.iter().map(|p| Circle::new(at(p), 6, style)))?,
                    1 => chart
                        .draw_series(mine.iter().map(|p| TriangleMarker::new(at(p), 8, style)))?,
                    2 => chart.draw_series(mine.iter().map(|p| {
                        EmptyElement::at(at(p)) + Rectangle::new([(-5, -5), (5, 5)], style)
                    }))?,
                    _ => chart.draw_series(
                        mine.iter()
                            .map(|p| Cross::new(at(p), 6, col.stroke_width(3))),
                    )?,
                };
                anno.label(sch.clone()).legend(move |(x, y)| match shape {
                    0 => Circle::new((x + 10, y), 5, col.filled()).into_dyn(),
                    1 => TriangleMarker::new((x + 10, y), 7, col.filled()).into_dyn(),
                    2 => Rectangle::new([(x + 5, y - 5), (x + 15, y + 5)], col.filled()).into_dyn(),
                    _ => Cross::new((x + 10, y), 5, col.stroke_width(3)).into_dyn(),
                });
                // resolution beside each point
                chart.draw_series(mine.iter().map(|(x, y, res)| {
                    EmptyElement::at((*x, *y))
                        + Text::new(res.clone(), (8, -14), ("sans-serif", 12).into_font())
                }))?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
            root.present()?;
            Ok(())
        };
        draw().map_err(|e| format!("drawing the Pareto plot: {e}"))?;
    }
    Ok(buf)
}

// ---------------------------------------------------------------------------------------------
// The command

fn print_errors(path: &Path, errs: &[StudyError]) {
    let n = errs.iter().filter(|e| !e.pointer.is_empty()).count();
    eprintln!("{}: {n} error(s)", path.display());
    for e in errs {
        if e.pointer.is_empty() {
            eprintln!("  {}", e.message);
        } else {
            eprintln!("  {e}");
        }
    }
}

pub fn study(a: &StudyArgs) -> ExitCode {
    let (study, variants) = match load(&a.study, &a.only) {
        Ok(x) => x,
        Err(errs) => {
            print_errors(&a.study, &errs);
            return ExitCode::from(http::code::INVALID);
        }
    };
    if a.jobs == 0 || a.threads == 0 {
        eprintln!("error: --jobs and --threads must be at least 1");
        return ExitCode::from(http::code::INVALID);
    }
    if a.check {
        if a.json {
            let list: Vec<Value> = variants
                .iter()
                .map(|v| {
                    json!({
                        "id": v.id,
                        "index": v.index,
                        "label": study.label(&v.picks),
                        "scheme": study.scheme(&v.picks),
                        "resolution": study.resolution(&v.picks),
                        "scene": v.scene,
                    })
                })
                .collect();
            emit(&format!(
                "{}\n",
                serde_json::to_string_pretty(&json!({"name": study.name, "variants": list}))
                    .unwrap_or_default()
            ));
        } else {
            let mut text = format!(
                "{}: ok, {} variant(s) ({})\n",
                a.study.display(),
                variants.len(),
                match study.mode {
                    Mode::Product => "product",
                    Mode::Zip => "zip",
                }
            );
            for v in &variants {
                text.push_str(&format!("  {} {}\n", v.id, study.label(&v.picks)));
            }
            emit(&text);
        }
        return ExitCode::SUCCESS;
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join("studies").join(&study.name));
    let runs = out.join("runs");
    let make_runs = || {
        std::fs::create_dir_all(&runs)
            .map_err(|e| ApiError::Other(format!("creating {}: {e}", runs.display())))
    };
    eprintln!(
        "study {}: {} variant(s), {} at a time -> {}",
        study.name,
        variants.len(),
        a.jobs,
        out.display()
    );
    let (rows, info) = match &a.server {
        None => {
            if let Err(e) = make_runs() {
                eprintln!("error: {}", e.message());
                return ExitCode::from(http::code::OTHER);
            }
            (
                run_all_local(&study, &variants, &runs, a.jobs, a.threads),
                RunInfo {
                    runner: "local".into(),
                    jobs: a.jobs,
                    threads: Some(a.threads),
                    out: out.clone(),
                },
            )
        }
        Some(url) => {
            let srv = ServerArgs {
                server: url.clone(),
                token: a.token.clone(),
            };
            match run_all_remote(&srv, &study, &variants, &runs, a.jobs, make_runs) {
                Ok(r) => (
                    r,
                    RunInfo {
                        runner: format!("server {url}"),
                        jobs: a.jobs,
                        threads: None,
                        out: out.clone(),
                    },
                ),
                Err(e) => return e.report(url),
            }
        }
    };
    let doc = json_doc(&study, &rows, &info);
    let files = [
        ("study.csv", csv(&study, &rows).into_bytes()),
        (
            "study.json",
            serde_json::to_string_pretty(&doc)
                .unwrap_or_default()
                .into_bytes(),
        ),
    ];
    for (name, bytes) in files {
        let p = info.out.join(name);
        if let Err(e) = std::fs::write(&p, bytes) {
            eprintln!("error: writing {}: {e}", p.display());
            return ExitCode::from(http::code::OTHER);
        }
    }
    let png = info.out.join("pareto.png");
    let (pw, ph) = (1200, 800);
    if let Err(e) =
        pareto_plot(&study, &rows, pw, ph).and_then(|px| crate::plot::write_png(&png, pw, ph, &px))
    {
        eprintln!("error: {e}");
        return ExitCode::from(http::code::OTHER);
    }
    if a.json {
        emit(&format!(
            "{}\n",
            serde_json::to_string_pretty(&doc).unwrap_or_default()
        ));
    } else {
        emit(&format!(
            "{}wrote {}, {}, {}\n",
            table(&study, &rows, &info),
            info.out.join("study.csv").display(),
            info.out.join("study.json").display(),
            png.display()
        ));
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let raw = json!({"base": base(), "axes": axes});
        let v = expand(&p, &raw, &[]).expect("valid variants");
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
        let v = expand(&st, &raw, &[]).expect("valid");
        let ids: Vec<&str> = v.iter().map(|v| v.id.as_str()).collect();
        assert_eq!(ids, ["000", "001", "002"]);
        let only = parse_only(&st, &["grid.nx=16".into()]).expect("axis path");
        let v = expand(&st, &raw, &only).expect("valid");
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
        let errs = expand(&st, &raw, &[]).expect_err("invalid variants");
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

    #[test]
    fn pareto_front_keeps_the_non_dominated_points() {
        let p = |id: &str, c: f64, e: f64| (id.to_string(), c, e);
        let pts = vec![
            p("a", 1.0, 0.5),
            p("b", 2.0, 0.6), // dominated by a
            p("c", 3.0, 0.1),
            p("d", 3.0, 0.2), // as costly as c, worse
            p("e", 10.0, 0.05),
            p("f", 0.5, f64::NAN), // not finite: ignored
            p("g", 20.0, 0.05),    // not better than e
        ];
        assert_eq!(pareto_front(&pts), ["a", "c", "e"]);
    }

    #[test]
    fn primary_error_is_the_largest_maximum_error() {
        let m: BTreeMap<String, f64> = [
            ("ghia_u_max_abs", 0.02),
            ("ghia_v_max_abs", 0.03),
            ("ghia_u_rms", 0.5),
            ("ghia_v_max_abs_instantaneous", 0.9),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        assert_eq!(primary_error(&m), 0.03);
        let c: BTreeMap<String, f64> = [("couette_max_err_over_u".to_string(), 0.004)].into();
        assert_eq!(primary_error(&c), 0.004);
        assert!(primary_error(&BTreeMap::new()).is_nan());
    }

    #[test]
    fn log_ticks_cover_the_range() {
        // 0.003 .. 0.02: ticks at 3..9 e-3 and 1, 2 e-2; labels at 5e-3, 1e-2, 2e-2 (span < 1
        // decade: every tick labelled)
        let t = log_ticks(0.003f64.log10(), 0.02f64.log10());
        let vals: Vec<f64> = t.iter().map(|(v, _, _)| 10f64.powf(*v)).collect();
        assert_eq!(vals.len(), 9, "{vals:?}");
        assert!((vals[0] - 0.003).abs() < 1e-12 && (vals[8] - 0.02).abs() < 1e-12);
        assert!(t.iter().all(|(_, _, l)| *l));
        assert_eq!(t.iter().filter(|(_, major, _)| *major).count(), 1);
        // 1 .. 1000: 1, 2, 5 labelled per decade
        let t = log_ticks(0.0, 3.0);
        let labelled = t.iter().filter(|(_, _, l)| *l).count();
        assert_eq!(labelled, 10);
    }

    #[test]
    fn axis_labels_are_short() {
        assert_eq!(axis_num(0.005), "0.005");
        assert_eq!(axis_num(0.00517), "0.00517");
        assert_eq!(axis_num(20.0), "20");
        assert_eq!(axis_num(2.5), "2.5");
        assert_eq!(axis_num(1234.0), "1234");
        assert_eq!(axis_num(3e-6), "3.0e-6");
    }

    #[test]
    fn csv_cells_are_quoted_when_needed() {
        assert_eq!(csv_cell("plain"), "plain");
        assert_eq!(csv_cell("a,b"), "\"a,b\"");
        assert_eq!(csv_cell("say \"x\""), "\"say \"\"x\"\"\"");
    }
}
