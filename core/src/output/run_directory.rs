//! The run directory of DESIGN section 7, as named byte buffers (the caller writes or serves
//! them): `scene.json`, `result.json`, `diagnostics.csv`, `fields.json`, `fields.vtk`,
//! `u.npy`, `v.npy`, `p.npy`, and `points.csv` when the scene has point probes. One encoder for the local runner and the server, so both produce
//! the same files.

use crate::output::diagnostics::Diagnostics;
use crate::output::fields::Fields;
use crate::output::format;
use crate::output::result::RunResult;
use crate::scene::Scene;

/// File names every run directory has, in the order [`run_directory`] returns them.
pub const RUN_FILES: [&str; 8] = [
    "scene.json",
    "result.json",
    "diagnostics.csv",
    "fields.json",
    "fields.vtk",
    "u.npy",
    "v.npy",
    "p.npy",
];

/// The point-probe series (`output.points`), only in the run directory of a scene with points.
pub const POINTS_FILE: &str = "points.csv";

/// Every name a run directory may hold: [`RUN_FILES`], then the files of optional outputs
/// ([`POINTS_FILE`]).
pub const ALL_RUN_FILES: [&str; 9] = [
    RUN_FILES[0],
    RUN_FILES[1],
    RUN_FILES[2],
    RUN_FILES[3],
    RUN_FILES[4],
    RUN_FILES[5],
    RUN_FILES[6],
    RUN_FILES[7],
    POINTS_FILE,
];

/// diagnostics.csv: the header and one row per record.
pub fn diagnostics_csv(records: &[Diagnostics]) -> String {
    let mut csv = String::from(Diagnostics::CSV_HEADER);
    csv.push('\n');
    for r in records {
        csv.push_str(&r.csv_row());
        csv.push('\n');
    }
    csv
}

/// fields.json text.
pub fn fields_json(fields: &Fields) -> String {
    serde_json::to_string(fields).unwrap_or_default()
}

/// Every file of a run directory as (name, bytes).
pub fn run_directory(
    scene: &Scene,
    result: &RunResult,
    records: &[Diagnostics],
    fields: &Fields,
) -> Vec<(&'static str, Vec<u8>)> {
    let mut out: Vec<(&'static str, Vec<u8>)> = vec![
        (
            "scene.json",
            serde_json::to_string_pretty(scene)
                .unwrap_or_default()
                .into_bytes(),
        ),
        (
            "result.json",
            serde_json::to_string_pretty(result)
                .unwrap_or_default()
                .into_bytes(),
        ),
        ("diagnostics.csv", diagnostics_csv(records).into_bytes()),
        ("fields.json", fields_json(fields).into_bytes()),
        ("fields.vtk", format::vtk(fields, &[]).into_bytes()),
    ];
    for (file, name) in [("u.npy", "u"), ("v.npy", "v"), ("p.npy", "p")] {
        out.push((file, format::field_npy(fields, name).unwrap_or_default()));
    }
    if let Some(points) = &result.points {
        out.push((POINTS_FILE, points.csv().into_bytes()));
    }
    out
}
