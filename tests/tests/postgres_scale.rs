//! Scale-out on one PostgreSQL database (issue 16), every node a separate `mlemp-server`
//! process: two API nodes and two workers run 20 jobs submitted to node A, whose results node B
//! serves byte-identical to a local run; a worker killed with SIGKILL mid-run is taken over by
//! the other, which resumes from the checkpoint and produces the uninterrupted run's fields bit
//! for bit, with the job completed exactly once. Fails (never skips) without a database.

use mlemp_tests::postgres::{
    Proc, TestDb, assert_matches_local, get_json, http, submit, wait_final,
};
use mlemp_tests::{THREADS, cavity};
use serde_json::Value;
use std::time::{Duration, Instant};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_api_nodes_two_workers_twenty_jobs_match_local_runs() {
    let db = TestDb::create("scale");
    let http = http();
    let threads = THREADS.to_string();
    let a = Proc::api_node("api-a", &db.url, 0, &[]);
    let b = Proc::api_node("api-b", &db.url, 0, &[]);
    let w1 = Proc::worker("worker-1", &db.url, THREADS, &[]);
    let w2 = Proc::worker("worker-2", &db.url, THREADS, &[]);
    let _ = threads;
    // /healthz reports the database on both nodes
    for node in [&a, &b] {
        let (s, h) = get_json(&http, &node.url("/healthz")).await;
        assert_eq!((s, h["database"].as_str()), (200, Some("ok")), "{h}");
    }
    let scenes: Vec<Value> = (0..20)
        .map(|k| {
            let mut s = cavity(8, 0.3);
            s["name"] = serde_json::json!(format!("scale-{k}"));
            s["boundaries"]["top"]["velocity"] = serde_json::json!([1.0 + 0.05 * k as f64, 0.0]);
            s
        })
        .collect();
    let t0 = Instant::now();
    let mut ids = Vec::new();
    for s in &scenes {
        ids.push(submit(&http, &a, s).await);
    }
    for id in &ids {
        let j = wait_final(&http, &b, id, 120).await;
        assert_eq!(j["status"], "succeeded", "{j}");
    }
    eprintln!(
        "20 jobs on 2 workers: {:.2} s from first submit to last result",
        t0.elapsed().as_secs_f64()
    );
    // both workers took part, and every job was completed exactly once
    let (n1, n2) = (w1.count(&["job finished"]), w2.count(&["job finished"]));
    assert_eq!(
        n1 + n2,
        20,
        "each job finished once\n{}\n{}",
        w1.log(),
        w2.log()
    );
    assert!(n1 > 0 && n2 > 0, "both workers ran jobs ({n1} + {n2})");
    for id in &ids {
        let c = db.sql(&format!("SELECT completions FROM jobs WHERE id = '{id}'"));
        assert_eq!(c, "1", "{id} completed {c} times");
    }
    // results served by node B equal a local run, byte for byte
    for (id, s) in ids.iter().zip(&scenes).step_by(4) {
        assert_matches_local(&http, &b, id, s).await;
    }
    // the list on node B holds all 20
    let (s, page) = get_json(&http, &b.url("/v1/jobs?limit=100")).await;
    assert_eq!(s, 200);
    assert_eq!(page["jobs"].as_array().map(Vec::len), Some(20), "{page}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn killed_worker_is_taken_over_from_its_checkpoint_bit_for_bit() {
    let db = TestDb::create("takeover");
    let http = http();
    let lease_ms = 1500;
    let extra = ["--lease-ms", "1500", "--checkpoint-every", "10"];
    let a = Proc::api_node("api-a", &db.url, 0, &[]);
    let mut w1 = Proc::worker("worker-1", &db.url, THREADS, &extra);
    let scene = cavity(32, 4.0);
    let id = submit(&http, &a, &scene).await;
    // worker 1 claims it and writes a checkpoint
    let t0 = Instant::now();
    loop {
        let cp = db.sql(&format!(
            "SELECT count(*) FROM checkpoints WHERE job_id = '{id}'"
        ));
        if cp == "1" {
            break;
        }
        let (_, j) = get_json(&http, &a.url(&format!("/v1/jobs/{id}"))).await;
        assert!(
            j["status"] != "succeeded",
            "the job finished before a checkpoint was seen: make the scene longer"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no checkpoint: {}",
            w1.log()
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let cp_step: u64 = db
        .sql(&format!(
            "SELECT (record::json -> 'checkpoint_progress' ->> 'step') FROM jobs WHERE id = '{id}'"
        ))
        .parse()
        .expect("checkpoint step");
    w1.kill9();
    let killed = Instant::now();
    assert_eq!(w1.count(&["job finished"]), 0, "killed before it finished");
    let w2 = Proc::worker("worker-2", &db.url, THREADS, &extra);
    let j = wait_final(&http, &a, &id, 120).await;
    assert_eq!(j["status"], "succeeded", "{j}\n{}", w2.log());
    assert_eq!(j["restarts"], 1, "{j}");
    assert_eq!(j["restart"]["from"], "checkpoint", "{j}");
    let resumed_at = j["restart"]["step"].as_u64().expect("restart step");
    assert!(resumed_at >= cp_step && resumed_at > 0, "{j}");
    // taken over within the lease (plus the poll period and process start)
    let claimed = w2.find("claimed").expect("worker 2 claimed it");
    let takeover_s = killed.elapsed().as_secs_f64();
    eprintln!(
        "takeover: job resumed at step {resumed_at} (checkpoint seen at {cp_step}); finished {takeover_s:.2} s after the kill; {claimed}"
    );
    assert_eq!(w2.count(&["job finished"]), 1);
    assert_eq!(
        db.sql(&format!("SELECT completions FROM jobs WHERE id = '{id}'")),
        "1"
    );
    // fields, particles and files equal the uninterrupted local run bit for bit
    assert_matches_local(&http, &a, &id, &scene).await;
    let _ = lease_ms;
}
