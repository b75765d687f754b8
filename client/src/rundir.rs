//! Writing the run directory (contents from `mlemp_core::output`) and measuring CPU time.

use anyhow::{Context, Result};
use mlemp_core::{Diagnostics, Fields, RunResult, Scene, output};
use std::fs;
use std::path::Path;

/// Write every file of a run directory into `dir` (created if needed).
pub fn write(
    dir: &Path,
    scene: &Scene,
    result: &RunResult,
    records: &[Diagnostics],
    fields: &Fields,
) -> Result<()> {
    fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for (name, bytes) in output::run_directory(scene, result, records, fields) {
        let p = dir.join(name);
        fs::write(&p, bytes).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}

/// CPU seconds of this process (user + system) from /proc, None where unavailable.
pub fn cpu_seconds() -> Option<f64> {
    let stat = fs::read_to_string("/proc/self/stat").ok()?;
    // fields after the command name (which is in parentheses and may contain spaces)
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}
