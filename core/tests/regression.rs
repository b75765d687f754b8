//! Regression tier: the observed numbers of the default cases, pinned.
//!
//! Each shipped case in `cases/` (cavity Re 100 / 400 / 1000 and the 32² quickstart, Couette,
//! Poiseuille, the open Couette and Poiseuille channels, the developing channel, the step,
//! Taylor-Green, and the cavity with the FLIP + divfree and the rbf_mq G2P schemes) runs
//! truncated to a few dozen steps (`stop.max_steps`), and everything its result reports is
//! compared with the stored numbers in `core/tests/regression/<name>.json`: every metric,
//! every probe sample, the step count, the time, the stop cause, the last diagnostics record
//! and every reported record, every field except the timings (`wall_s`, `cpu_s`, `ms_*`) and
//! the version string. A number passes when it is within a relative 1e-9 of the stored one
//! (`null`, a non-finite value, must stay `null`); the runs are deterministic (the same
//! numbers bit for bit with 1 and 2 rayon threads), so any change of the numerics fails here.
//!
//! **Re-bless on purpose** (after a change that is meant to move the numbers, and say so in
//! the commit): `MLEMP_BLESS=1 cargo test -p mlemp-core --test regression` rewrites the JSON
//! files from the current code; review the diff before committing it. A missing file fails
//! with that instruction.

mod support;

use serde_json::{Map, Value};
use std::path::PathBuf;

/// Relative tolerance of a pinned number.
const REL_TOL: f64 = 1e-9;

/// Keys dropped before the comparison: timings and the version string.
fn is_untracked(key: &str) -> bool {
    key == "wall_s" || key == "cpu_s" || key == "version" || key.starts_with("ms_")
}

fn strip_untracked(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.retain(|k, _| !is_untracked(k));
            m.values_mut().for_each(strip_untracked);
        }
        Value::Array(a) => a.iter_mut().for_each(strip_untracked),
        _ => {}
    }
}

/// The case run truncated by `overrides`, as the JSON that is stored.
fn observe(case: &str, overrides: &[&str]) -> Value {
    let scene = support::case(case, overrides);
    let (result, records) = support::run_recorded(&scene);
    let mut out = Map::new();
    out.insert("case".into(), Value::from(case));
    out.insert("overrides".into(), Value::from(overrides.to_vec()));
    out.insert(
        "result".into(),
        serde_json::to_value(&result).expect("result"),
    );
    out.insert(
        "records".into(),
        serde_json::to_value(&records).expect("records"),
    );
    let mut v = Value::Object(out);
    strip_untracked(&mut v);
    v
}

/// Appends a line to `diffs` for every difference of `observed` from `blessed` below `path`.
fn compare(path: &str, blessed: &Value, observed: &Value, diffs: &mut Vec<String>) {
    match (blessed, observed) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (
                a.as_f64().unwrap_or(f64::NAN),
                b.as_f64().unwrap_or(f64::NAN),
            );
            if (a - b).abs() > REL_TOL * a.abs().max(b.abs()) || a.is_nan() != b.is_nan() {
                diffs.push(format!("{path}: blessed {a:e}, observed {b:e}"));
            }
        }
        (Value::Object(a), Value::Object(b)) => {
            for (k, va) in a {
                match b.get(k) {
                    Some(vb) => compare(&format!("{path}/{k}"), va, vb, diffs),
                    None => diffs.push(format!("{path}/{k}: missing")),
                }
            }
            for k in b.keys().filter(|k| !a.contains_key(*k)) {
                diffs.push(format!("{path}/{k}: new, not blessed"));
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            for (i, (va, vb)) in a.iter().zip(b).enumerate() {
                compare(&format!("{path}/{i}"), va, vb, diffs);
            }
        }
        (a, b) if a == b => {}
        (a, b) => diffs.push(format!("{path}: blessed {a}, observed {b}")),
    }
}

/// Number of numbers in `v` (what a file pins).
fn count_numbers(v: &Value) -> usize {
    match v {
        Value::Number(_) => 1,
        Value::Object(m) => m.values().map(count_numbers).sum(),
        Value::Array(a) => a.iter().map(count_numbers).sum(),
        _ => 0,
    }
}

fn blessed_path(name: &str) -> PathBuf {
    PathBuf::from(format!(
        "{}/tests/regression/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    ))
}

/// Runs `case` with `overrides` and compares with (or, under `MLEMP_BLESS=1`, rewrites)
/// `core/tests/regression/{name}.json`.
fn check(name: &str, case: &str, overrides: &[&str]) {
    let observed = observe(case, overrides);
    let path = blessed_path(name);
    if std::env::var("MLEMP_BLESS").is_ok_and(|v| v == "1") {
        let text = serde_json::to_string_pretty(&observed).expect("json") + "\n";
        std::fs::write(&path, text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        println!("{name}: blessed {} numbers", count_numbers(&observed));
        return;
    }
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; no blessed numbers for `{name}`: run \
             `MLEMP_BLESS=1 cargo test -p mlemp-core --test regression` to create them",
            path.display()
        )
    });
    let blessed: Value = serde_json::from_str(&text).expect("blessed JSON");
    let mut diffs = Vec::new();
    compare("", &blessed, &observed, &mut diffs);
    let n = count_numbers(&blessed);
    assert!(n > 0, "{name}: the blessed file pins nothing");
    assert!(
        diffs.is_empty(),
        "{name}: {} of {n} pinned values changed (re-bless on purpose with MLEMP_BLESS=1):\n{}",
        diffs.len(),
        diffs.join("\n")
    );
    // a bit-for-bit comparison, for the record
    println!(
        "{name}: {n} numbers within {REL_TOL:e}; bit-identical: {}",
        blessed == observed
    );
}

macro_rules! regression {
    ($($test:ident: $case:literal, [$($o:literal),*];)*) => {$(
        #[test]
        fn $test() {
            check(stringify!($test), $case, &[$($o),*]);
        }
    )*};
}

regression! {
    cavity_quickstart_32: "cavity", ["stop.max_steps=60"];
    cavity_re100: "cavity-re100", ["stop.max_steps=40"];
    cavity_re100_fast: "cavity-re100-fast", ["stop.max_steps=40"];
    cavity_re400: "cavity-re400", ["stop.max_steps=40"];
    cavity_re1000: "cavity-re1000", ["stop.max_steps=15"];
    cavity_re100_flip_divfree: "cavity-re100",
        ["stop.max_steps=30", "schemes.transfer=\"flip\"", "schemes.flip=0.95", "schemes.g2p=\"divfree\""];
    cavity_re100_g2p_rbf_mq: "cavity-re100",
        ["stop.max_steps=30", "schemes.transfer=\"flip\"", "schemes.flip=0.95", "schemes.g2p=\"rbf_mq\""];
    couette_re100: "couette-re100", ["stop.max_steps=60"];
    poiseuille_re12_5: "poiseuille-re12_5", ["stop.max_steps=60"];
    couette_open_re100: "couette-open-re100", ["stop.max_steps=60"];
    poiseuille_open_re12_5: "poiseuille-open-re12_5", ["stop.max_steps=60"];
    channel_re100_developing: "channel-re100", ["stop.max_steps=40"];
    step_re100: "step-re100", ["stop.max_steps=30"];
    taylor_green_re100: "taylor-green-re100", ["stop.max_steps=40"];
}
