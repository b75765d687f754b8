//! Issue 17 point 3: checkpoints append the new diagnostics records instead of rewriting all of
//! them, so the bytes a job writes to the store grow linearly with its steps. The ignored
//! measurement is the 20,000-step `output.every = 1` 8x8 run against `every = 1000`
//! (`cargo test -p mlemp-server --test checkpoint_growth -- --ignored --nocapture`).

use mlemp_core::Scene;
use mlemp_server::jobs::{JobConfig, JobManager};
use mlemp_server::store::{RedbStore, Store};
use serde_json::json;
use std::sync::Arc;
use std::time::{Duration, Instant};

fn scene(steps: u64, every: u64) -> (Scene, Vec<u8>) {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../cases/cavity-re100.json"
    ))
    .unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["grid"] = json!({"nx": 8, "ny": 8});
    v["stop"] = json!({"t_end": 1e6, "max_steps": steps, "steady_tol": null});
    v["output"]["every"] = json!(every);
    v["output"].as_object_mut().unwrap().remove("average_over");
    let body = serde_json::to_vec(&v).unwrap();
    (Scene::from_value(&v).unwrap(), body)
}

/// Run one job to the end with a checkpoint every `checkpoint_every` steps: (store bytes
/// written, seconds, store file size).
fn run(steps: u64, every: u64, checkpoint_every: u64) -> (u64, f64, u64) {
    let dir = tempfile::tempdir().unwrap();
    let store = Arc::new(RedbStore::open(dir.path()).unwrap());
    let cfg = JobConfig {
        workers: 1,
        threads: 1,
        max_queue: 4,
        checkpoint_every,
        panic_after_step: None,
        keep_finished: None,
    };
    let dyn_store: Arc<dyn Store> = store.clone();
    let mgr = JobManager::open(dyn_store, cfg).unwrap();
    let before = store.bytes_written();
    let t0 = Instant::now();
    let (sc, body) = scene(steps, every);
    let (job, _) = mgr.submit(&sc, &body, None).unwrap();
    loop {
        let j = mgr.get(&job.id).unwrap().unwrap();
        if j.status.is_final() {
            assert_eq!(j.progress.step, steps, "{j:?}");
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(600),
            "job never finished"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let secs = t0.elapsed().as_secs_f64();
    let written = store.bytes_written() - before;
    mgr.shutdown();
    drop(mgr);
    let size = std::fs::metadata(dir.path().join("mlemp.redb"))
        .unwrap()
        .len();
    (written, secs, size)
}

#[test]
fn checkpoint_bytes_grow_linearly_with_steps() {
    let (n1, ..) = run(200, 1, 10);
    let (n4, ..) = run(800, 1, 10);
    let ratio = n4 as f64 / n1 as f64;
    eprintln!("store bytes written: 200 steps {n1}, 800 steps {n4}, ratio {ratio:.2}");
    // linear: ~4 (fixed costs make it a little less); rewriting every record at each
    // checkpoint grows as the square of the steps (~16 for 4x)
    assert!(
        ratio < 4.6,
        "bytes written grew {ratio:.2}x for 4x the steps"
    );
    assert!(
        ratio > 2.5,
        "bytes written grew only {ratio:.2}x: is anything stored?"
    );
}

#[test]
#[ignore = "measurement: 20,000 steps twice (about a minute)"]
fn twenty_thousand_steps_every_1_vs_every_1000() {
    for every in [1, 1000] {
        let (w, s, size) = run(20_000, every, 200);
        eprintln!(
            "20,000 steps 8x8, output.every = {every}, checkpoint every 200: {:.1} MB written, store {:.1} MB, {s:.2} s",
            w as f64 / 1e6,
            size as f64 / 1e6
        );
    }
}
