//! The run directory of DESIGN section 7, as named byte buffers (the caller writes or serves
//! them): `scene.json`, `result.json`, `diagnostics.csv`, `fields.json`, `fields.vtk`,
//! `u.npy`, `v.npy`, `p.npy`, and `points.csv` when the scene has point probes. One encoder for the local runner and the server, so both produce
//! the same files.

use crate::output::diagnostics::Diagnostics;
use crate::output::fields::Fields;
use crate::output::format;
use crate::output::result::RunResult;
use crate::scene::Scene;

/// File names of a run directory, in the order [`run_directory`] returns them (`points.csv`
/// only for a scene with point probes).
pub const RUN_FILES: [&str; 9] = [
    "scene.json",
    "result.json",
    "diagnostics.csv",
    "fields.json",
    "fields.vtk",
    "u.npy",
    "v.npy",
    "p.npy",
    "points.csv",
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
        out.push(("points.csv", points.csv().into_bytes()));
    }
    out
}
