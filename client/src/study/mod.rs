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

pub mod local;
pub mod pareto_plot;
pub mod plan;
pub mod remote;
pub mod report;
pub mod row;
pub mod spec;
pub mod variants;

pub use plan::{Study, parse};
pub use spec::{Mode, StudyError, serr};
pub use variants::{Variant, expand, parse_only};

use serde_json::Value;
use std::path::Path;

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
    let variants = expand(&study, &only)?;
    Ok((study, variants))
}
