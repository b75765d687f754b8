//! Scenes for the end-to-end tests, built from the shipped cases (`cases/`).

use serde_json::{Value, json};
use std::path::PathBuf;

/// Root of the workspace (for `cases/`).
pub fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `cases/cavity-re100.json` on an `n` x `n` grid, stopping at `t_end`, reporting every step.
pub fn cavity(n: usize, t_end: f64) -> Value {
    let text = std::fs::read_to_string(workspace().join("cases/cavity-re100.json"))
        .expect("cases/cavity-re100.json");
    let mut v: Value = serde_json::from_str(&text).expect("case JSON");
    v["grid"] = json!({ "nx": n, "ny": n });
    v["stop"]["t_end"] = json!(t_end);
    v["output"]["every"] = json!(1);
    // short test runs: no time averaging (it must be shorter than t_end), no steady stop
    v["output"]
        .as_object_mut()
        .expect("output")
        .remove("average_over");
    v["stop"]["steady_tol"] = Value::Null;
    v
}

/// A cavity whose fixed step is far beyond the explicit viscous limit (nu dt / h^2 = 128):
/// fails with reason `diverged` within a few steps.
pub fn diverging() -> Value {
    let mut v = cavity(16, 50.0);
    v["fluid"]["viscosity"] = json!(1.0);
    v["schemes"]["viscous"] = json!("grid");
    v["time"] = json!({ "dt": 0.5 });
    v
}

/// The workspace binary `name` beside the test executable, or in `$MLEMP_TEST_BIN_DIR` when set
/// (for a target directory that other builds share: its uplifted binaries may be another
/// checkout's).
///
/// # Panics
/// It is not built.
pub fn binary(name: &str) -> std::path::PathBuf {
    let dir = match std::env::var_os("MLEMP_TEST_BIN_DIR") {
        Some(d) => std::path::PathBuf::from(d),
        None => {
            let exe = std::env::current_exe().expect("test executable");
            exe.parent()
                .and_then(|deps| deps.parent())
                .expect("target/<profile>")
                .to_path_buf()
        }
    };
    let bin = dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    assert!(
        bin.is_file(),
        "{} not built: run `cargo build -p {name}` first",
        bin.display()
    );
    bin
}
