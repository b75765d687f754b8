//! The run directory of DESIGN section 7: scene.json, result.json, diagnostics.csv,
//! fields.json, fields.vtk, u.npy, v.npy, p.npy.

use anyhow::{Context, Result};
use mlemp_core::{Diagnostics, Fields, RunResult, Scene, format};
use std::fs;
use std::path::Path;

/// Write every file of a run directory into `dir` (created if needed).
pub fn write(dir: &Path, scene: &Scene, result: &RunResult, records: &[Diagnostics], fields: &Fields) -> Result<()> {
    fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let put = |name: &str, bytes: &[u8]| -> Result<()> {
        let p = dir.join(name);
        fs::write(&p, bytes).with_context(|| format!("writing {}", p.display()))
    };
    put("scene.json", serde_json::to_string_pretty(scene)?.as_bytes())?;
    put("result.json", serde_json::to_string_pretty(result)?.as_bytes())?;
    let mut csv = String::from(Diagnostics::CSV_HEADER);
    csv.push('\n');
    for r in records {
        csv.push_str(&r.csv_row());
        csv.push('\n');
    }
    put("diagnostics.csv", csv.as_bytes())?;
    put("fields.json", serde_json::to_string(fields)?.as_bytes())?;
    put("fields.vtk", format::vtk(fields, &[]).as_bytes())?;
    for name in ["u", "v", "p"] {
        if let Some(b) = format::field_npy(fields, name) {
            put(&format!("{name}.npy"), &b)?;
        }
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
