//! Measurements for the service report (ignored: run with
//! `cargo test -p mlemp-server --test measure -- --ignored --nocapture`): submit latency,
//! 256^2 field fetch latency (medians of repeated requests over loopback, one connection each),
//! and the server's RSS with 100 finished jobs stored.

mod common;

use common::{get_json, http, spawn};
use serde_json::{Value, json};
use std::time::{Duration, Instant};

fn scene(n: usize, steps: u64) -> Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../cases/cavity-re100.json"
    ))
    .unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["grid"] = json!({"nx": n, "ny": n});
    v["stop"] = json!({"t_end": 1e3, "max_steps": steps, "steady_tol": null});
    v["output"].as_object_mut().unwrap().remove("average_over");
    v
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn timed(n: usize, mut f: impl FnMut()) -> f64 {
    let ms = (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    median(ms)
}

fn wait_all_final(addr: &str, n: usize) {
    let t0 = Instant::now();
    loop {
        let done: usize = ["succeeded", "failed", "cancelled"]
            .iter()
            .map(|s| {
                get_json(addr, &format!("/v1/jobs?status={s}&limit=500"))["jobs"]
                    .as_array()
                    .unwrap()
                    .len()
            })
            .sum();
        if done >= n {
            return;
        }
        assert!(t0.elapsed().as_secs() < 300);
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn rss_kib(pid: u32) -> u64 {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    s.lines()
        .find(|l| l.starts_with("VmRSS:"))
        .unwrap()
        .split_whitespace()
        .nth(1)
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
#[ignore = "measurement, not a check"]
fn report_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let p = spawn(dir.path(), &["--max-queue", "1000"]);
    let addr = p.addr.clone();
    let rss0 = rss_kib(p.child.id());
    // 100 small jobs: submit latency, then RSS once all are finished and stored
    let small = scene(16, 20);
    let mut lat = Vec::new();
    for _ in 0..100 {
        let t = Instant::now();
        let (s, _) = http(&addr, "POST", "/v1/jobs", Some(&small));
        lat.push(t.elapsed().as_secs_f64() * 1e3);
        assert_eq!(s, 202);
    }
    wait_all_final(&addr, 100);
    let rss100 = rss_kib(p.child.id());
    // a 256^2 job (1 step), then field fetches
    let (s, b) = http(&addr, "POST", "/v1/jobs", Some(&scene(256, 1)));
    assert_eq!(s, 202);
    let id = serde_json::from_slice::<Value>(&b).unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    wait_all_final(&addr, 101);
    let mut rows = Vec::new();
    for q in [
        "format=npy&name=u",
        "format=npy&name=speed",
        "format=json",
        "format=vtk",
    ] {
        let path = format!("/v1/jobs/{id}/fields?{q}");
        let size = http(&addr, "GET", &path, None).1.len();
        let ms = timed(21, || assert_eq!(http(&addr, "GET", &path, None).0, 200));
        rows.push(format!(
            "  GET fields?{q}: median {ms:.2} ms ({size} bytes)"
        ));
    }
    let rss_after_256 = rss_kib(p.child.id());
    drop(p);
    // restart on the same store: idle RSS with 101 jobs stored
    let p = spawn(dir.path(), &[]);
    std::thread::sleep(Duration::from_millis(300));
    let list_ms = timed(11, || {
        assert_eq!(http(&p.addr, "GET", "/v1/jobs?limit=100", None).0, 200)
    });
    let rss_restart = rss_kib(p.child.id());
    let db = std::fs::metadata(dir.path().join("mlemp.redb"))
        .unwrap()
        .len();
    eprintln!(
        "submit (16^2 scene, 100 POSTs): median {:.2} ms, max {:.2} ms",
        median(lat.clone()),
        lat.iter().copied().fold(0.0, f64::max)
    );
    for r in rows {
        eprintln!("{r}");
    }
    eprintln!("GET /v1/jobs?limit=100 with 101 jobs: median {list_ms:.2} ms");
    eprintln!(
        "RSS: fresh {rss0} KiB; 100 finished jobs {rss100} KiB; after the 256^2 job and fetches {rss_after_256} KiB; restarted with 101 stored {rss_restart} KiB; store file {:.1} MiB",
        db as f64 / 1048576.0
    );
}

fn hwm_kib(pid: u32) -> u64 {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))
        .unwrap()
        .split_whitespace()
        .nth(1)
        .unwrap()
        .parse()
        .unwrap()
}

/// Peak memory per grid cell of one job (the basis of the `--max-cells` default): the server's
/// peak RSS growth running one n x n job of 3 steps (default 4 particles per cell), over n^2.
#[test]
#[ignore = "measurement, not a check"]
fn bytes_per_cell() {
    for n in [256usize, 512] {
        let dir = tempfile::tempdir().unwrap();
        let p = spawn(dir.path(), &[]);
        std::thread::sleep(Duration::from_millis(200));
        let before = hwm_kib(p.child.id());
        let (s, _) = http(&p.addr, "POST", "/v1/jobs", Some(&scene(n, 3)));
        assert_eq!(s, 202);
        wait_all_final(&p.addr, 1);
        let after = hwm_kib(p.child.id());
        let per_cell = (after - before) as f64 * 1024.0 / (n * n) as f64;
        eprintln!("{n}x{n}: peak RSS {before} -> {after} KiB: {per_cell:.0} bytes per cell");
    }
}
