//! Measurements for docs/scale-out.md (ignored by default: they time a loaded machine, so they
//! print numbers instead of asserting speed). Run with
//! `cargo test -p mlemp-tests --test postgres_bench -- --ignored --nocapture --test-threads 1`
//! (the study measurement also needs `cargo build -p mlemp-client`).

use mlemp_server::store::{PgStore, SharedQueue, Store};
use mlemp_tests::cavity;
use mlemp_tests::postgres::{Proc, TestDb};
use serde_json::Value;
use std::time::{Duration, Instant};

fn record(id: &str) -> mlemp_server::record::JobRecord {
    serde_json::from_value(serde_json::json!({
        "id": id, "name": "bench", "status": "queued", "created_ms": 1,
        "cancel_requested": false, "restarts": 0,
        "progress": {"step": 0, "t": 0.0, "t_end": 1.0, "fraction": 0.0}
    }))
    .expect("a job record")
}

/// Claim latency of the `FOR UPDATE SKIP LOCKED` query with 200 queued jobs.
#[test]
#[ignore]
fn claim_latency() {
    let db = TestDb::create("bench_claim");
    let store = PgStore::open(&db.url).expect("open");
    let n = 200;
    for k in 0..n {
        store
            .create_job(&record(&format!("j{k:06}")), b"scene", None)
            .expect("create");
    }
    let mut ms = Vec::new();
    for _ in 0..n {
        let t0 = Instant::now();
        let c = store
            .claim(Duration::from_secs(30), Duration::ZERO)
            .expect("claim");
        ms.push(t0.elapsed().as_secs_f64() * 1e3);
        assert!(c.is_some());
    }
    assert!(
        store
            .claim(Duration::from_secs(30), Duration::ZERO)
            .unwrap()
            .is_none()
    );
    ms.sort_by(f64::total_cmp);
    eprintln!(
        "claim latency over {n} claims: median {:.3} ms, p90 {:.3} ms, max {:.3} ms",
        ms[n / 2],
        ms[n * 9 / 10],
        ms[n - 1]
    );
}

#[allow(deprecated)]
async fn run_batch(workers: usize, jobs: usize, threads: usize) -> f64 {
    let _ = rustls::crypto::ring::default_provider().install_default();
    let http = reqwest::Client::new();
    let db = TestDb::create(&format!("bench_w{workers}"));
    let api = Proc::api_node("api", &db.url, 0, &[]);
    let _w: Vec<Proc> = (0..workers)
        .map(|k| Proc::worker(&format!("w{k}"), &db.url, threads, &[]))
        .collect();
    let scene = cavity(16, 0.5);
    let t0 = Instant::now();
    let mut ids = Vec::new();
    for _ in 0..jobs {
        let r = http
            .post(api.url("/v1/jobs"))
            .json(&scene)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), 202);
        let v: Value = r.json().await.unwrap();
        ids.push(v["id"].as_str().unwrap().to_string());
    }
    for id in &ids {
        loop {
            let v: Value = http
                .get(api.url(&format!("/v1/jobs/{id}")))
                .send()
                .await
                .unwrap()
                .json()
                .await
                .unwrap();
            if v["status"] == "succeeded" {
                break;
            }
            assert_ne!(v["status"], "failed", "{v}");
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
    t0.elapsed().as_secs_f64()
}

/// Throughput of 20 small jobs (cavity 16², t_end 0.5) with 1 and 2 workers of 1 thread each.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore]
async fn throughput_one_vs_two_workers() {
    let jobs = 20;
    for workers in [1, 2, 1, 2] {
        let s = run_batch(workers, jobs, 1).await;
        eprintln!(
            "{workers} worker(s) x 1 thread: {jobs} jobs in {s:.2} s = {:.2} jobs/s",
            jobs as f64 / s
        );
    }
}

/// Wall seconds of `mlemp-client study FILE --server URL` on an API node (no workers) with
/// `workers` worker processes of one solver thread each.
fn study_run(workers: usize, study: &std::path::Path, out: &std::path::Path) -> f64 {
    let db = TestDb::create(&format!("bench_study_w{workers}"));
    let api = Proc::api_node("api", &db.url, 0, &[]);
    let _w: Vec<Proc> = (0..workers)
        .map(|k| Proc::worker(&format!("w{k}"), &db.url, 1, &[]))
        .collect();
    let client = mlemp_tests::postgres::server_binary()
        .with_file_name(format!("mlemp-client{}", std::env::consts::EXE_SUFFIX));
    assert!(client.is_file(), "build mlemp-client first");
    let _ = std::fs::remove_dir_all(out);
    let t0 = Instant::now();
    let o = std::process::Command::new(&client)
        .arg("study")
        .arg(study)
        .args(["--server", api.base.as_deref().expect("API node"), "--out"])
        .arg(out)
        .output()
        .expect("mlemp-client runs");
    let s = t0.elapsed().as_secs_f64();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("study.csv")).expect("study.csv");
    let done = csv
        .lines()
        .skip(1)
        .filter(|l| l.contains("succeeded"))
        .count();
    assert_eq!(
        done,
        csv.lines().count() - 1,
        "every variant succeeded:\n{csv}"
    );
    s
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `mlemp-client study --server` with 1 and 2 workers (1 thread each), interleaved, 3 runs
/// each, for a study of tiny variants (per-job overhead) and one of ~1 s variants (cavity 32²
/// to t = 16, ~500 steps).
#[test]
#[ignore]
fn study_throughput_one_vs_two_workers() {
    let dir = tempfile::tempdir().expect("tempdir");
    for (tag, n, t_end, variants) in [("tiny", 8, 0.05, 24), ("medium", 32, 16.0, 12)] {
        let mut base = cavity(n, t_end);
        base["output"]["every"] = serde_json::json!(10);
        let speeds: Vec<f64> = (0..variants).map(|k| 1.0 + 0.02 * k as f64).collect();
        let study = serde_json::json!({
            "name": format!("bench-{tag}"),
            "base": base,
            "axes": [{"path": "boundaries.top.velocity", "values": speeds.iter().map(|u| serde_json::json!([u, 0.0])).collect::<Vec<_>>(), "name": "lid"}],
        });
        let file = dir.path().join(format!("{tag}.json"));
        std::fs::write(&file, serde_json::to_string(&study).unwrap()).unwrap();
        let (mut one, mut two) = (Vec::new(), Vec::new());
        for round in 0..3 {
            for workers in [1, 2] {
                let s = study_run(workers, &file, &dir.path().join(format!("out-{tag}")));
                eprintln!(
                    "{tag} round {round}: {variants} variants, {workers} worker(s): {s:.2} s = {:.2} variants/s",
                    variants as f64 / s
                );
                if workers == 1 {
                    one.push(s)
                } else {
                    two.push(s)
                }
            }
        }
        let (m1, m2) = (median(&mut one), median(&mut two));
        eprintln!(
            "{tag}: median {m1:.2} s with 1 worker, {m2:.2} s with 2 ({:.2}x); per variant {:.0} ms and {:.0} ms",
            m1 / m2,
            m1 * 1e3 / variants as f64,
            m2 * 1e3 / variants as f64
        );
    }
}
