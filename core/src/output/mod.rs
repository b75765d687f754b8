//! Everything a run reports, and nothing it computes: the per-step record ([`diagnostics`]),
//! cell-centred fields and probes ([`fields`]), forces on the solids ([`forces`]), every error metric ([`metrics`]), periodic-flow metrics
//! ([`periodic`]), point-probe time series ([`point_series`]), result.json
//! ([`result`]), the NumPy / VTK encodings ([`format`]) and the run directory
//! ([`run_directory`]). Depends on the scene, grid and particles; never on the step or the run
//! controller.

pub mod diagnostics;
pub mod fields;
pub mod forces;
pub mod format;
pub mod metrics;
pub mod periodic;
pub mod point_series;
pub mod points;
pub mod result;
pub mod run_directory;

pub use run_directory::{
    ALL_RUN_FILES, POINTS_FILE, RUN_FILES, diagnostics_csv, fields_json, run_directory,
};
