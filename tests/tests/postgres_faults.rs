//! Faults on the PostgreSQL store (issue 16): the database going away mid-run (every
//! connection cut and new ones refused, the "connection cut" form of a restart that leaves the
//! other databases on the server alone) answers 503 `store_unavailable`, never 500, and loses
//! nothing: workers and API nodes reconnect and every accepted job finishes once, bit for bit
//! as a local run. Retries: a lost lease is retried after a doubling backoff, a job whose
//! workers keep vanishing fails after the cap, a deterministic failure is never retried.
//! Fails (never skips) without a database.

use mlemp_server::store::{PgStore, SharedQueue, Store};
use mlemp_tests::postgres::{
    Proc, TestDb, assert_matches_local, cut, get_json, http, open_events, read_events, restore,
    submit, wait_final,
};
use mlemp_tests::{THREADS, cavity, diverging};
use serde_json::Value;
use std::time::{Duration, Instant};

/// A 503 problem with code `store_unavailable` and a Retry-After.
async fn assert_unavailable(resp: reqwest::Response, what: &str) {
    let status = resp.status().as_u16();
    let ct = resp
        .headers()
        .get("content-type")
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .to_string();
    let retry = resp.headers().get("retry-after").is_some();
    let body: Value = resp.json().await.unwrap_or(Value::Null);
    assert_eq!(status, 503, "{what}: {body}");
    assert_eq!(ct, "application/problem+json", "{what}");
    assert_eq!(body["code"], "store_unavailable", "{what}: {body}");
    assert!(retry, "{what}: Retry-After");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_database_outage_answers_503_and_loses_no_job() {
    let db = TestDb::create("outage");
    let http = http();
    let a = Proc::api_node("api-a", &db.url, 0, &[]);
    let w = Proc::worker(
        "worker-1",
        &db.url,
        THREADS,
        &["--checkpoint-every", "10", "--lease-ms", "3000"],
    );
    let long = cavity(32, 8.0);
    let mut ids = vec![submit(&http, &a, &long).await];
    for k in 0..3 {
        let mut s = cavity(8, 0.3);
        s["name"] = serde_json::json!(format!("short-{k}"));
        ids.push(submit(&http, &a, &s).await);
    }
    // the long job runs and has checkpointed when the database goes away
    let t0 = Instant::now();
    while db.sql(&format!(
        "SELECT count(*) FROM checkpoints WHERE job_id = '{}'",
        ids[0]
    )) != "1"
    {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no checkpoint: {}",
            w.log()
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    // a client follows the long job on the API node (relayed from the worker)
    let mut ws = open_events(&a, &ids[0]).await;
    let mut records = 0;
    let before = read_events(&mut ws, 60, |e| {
        records += usize::from(e["type"] == "record");
        records >= 3
    })
    .await;
    assert_eq!(before.events[0]["type"], "snapshot");
    cut(&db);
    let down = Instant::now();
    let job = http
        .get(a.url(&format!("/v1/jobs/{}", ids[0])))
        .send()
        .await
        .expect("GET");
    assert_unavailable(job, "GET /v1/jobs/{id}").await;
    let posted = http
        .post(a.url("/v1/jobs"))
        .json(&cavity(8, 0.3))
        .send()
        .await
        .expect("POST");
    assert_unavailable(posted, "POST /v1/jobs").await;
    let list = http.get(a.url("/v1/jobs")).send().await.expect("GET");
    assert_unavailable(list, "GET /v1/jobs").await;
    let metrics = http.get(a.url("/metrics")).send().await.expect("GET");
    assert_unavailable(metrics, "GET /metrics").await;
    let (s, h) = get_json(&http, &a.url("/healthz")).await;
    assert_eq!(
        (s, h["database"].as_str()),
        (503, Some("unreachable")),
        "{h}"
    );
    // the outage lasts at least two heartbeats of the worker
    tokio::time::sleep(Duration::from_millis(2500).saturating_sub(down.elapsed())).await;
    let (s, j) = get_json(&http, &a.url(&format!("/v1/jobs/{}", ids[0]))).await;
    assert_eq!(s, 503, "still down: {j}");
    restore(&db);
    let outage_s = down.elapsed().as_secs_f64();
    let (s, h) = get_json(&http, &a.url("/healthz")).await;
    assert_eq!((s, h["database"].as_str()), (200, Some("ok")), "{h}");
    // the subscriber's relay reconnected and resynced it from the store, then it got the end
    let after = read_events(&mut ws, 120, |_| false).await;
    let resyncs = after
        .of("snapshot")
        .iter()
        .filter(|e| e["resync"] == true)
        .count();
    assert!(
        resyncs >= 1,
        "a resync snapshot after the outage: {:?}",
        after.events.first()
    );
    let last = after.events.last().expect("events");
    assert_eq!(last["job"]["status"], "succeeded", "{last}");
    assert_eq!(after.close, Some(1000));
    for id in &ids {
        let j = wait_final(&http, &a, id, 120).await;
        assert_eq!(j["status"], "succeeded", "{j}\n{}", w.log());
    }
    eprintln!(
        "outage of {outage_s:.2} s; worker log: {} failed heartbeats logged, {} failed checkpoints",
        w.count(&["heartbeat failed"]),
        w.count(&["checkpoint failed"])
    );
    assert!(
        w.count(&["heartbeat failed"]) + w.count(&["checkpoint failed"]) > 0,
        "the worker saw the outage:\n{}",
        w.log()
    );
    // nothing lost, nothing run twice, the request refused during the outage not half-done
    assert_eq!(db.sql("SELECT count(*) FROM jobs"), "4");
    assert_eq!(db.sql("SELECT sum(completions) FROM jobs"), "4");
    assert_matches_local(&http, &a, &ids[0], &long).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_deterministic_failure_is_never_retried() {
    let db = TestDb::create("noretry");
    let http = http();
    let a = Proc::api_node("api-a", &db.url, 1, &["--lease-ms", "600"]);
    let id = submit(&http, &a, &diverging()).await;
    let j = wait_final(&http, &a, &id, 60).await;
    assert_eq!(
        (&j["status"], &j["reason"]),
        (&"failed".into(), &"diverged".into()),
        "{j}"
    );
    // several lease periods later it is still claimed once and stored once
    tokio::time::sleep(Duration::from_millis(1500)).await;
    assert_eq!(
        db.sql(&format!(
            "SELECT attempts, completions, lease_owner IS NULL FROM jobs WHERE id = '{id}'"
        )),
        "1|1|t"
    );
    assert_eq!(a.count(&["claimed"]), 1, "{}", a.log());
}

fn record(id: &str) -> mlemp_server::record::JobRecord {
    serde_json::from_value(serde_json::json!({
        "id": id, "name": "retry", "status": "queued", "created_ms": 1,
        "cancel_requested": false, "restarts": 0,
        "progress": {"step": 0, "t": 0.0, "t_end": 1.0, "fraction": 0.0}
    }))
    .expect("a job record")
}

/// Set the lease of `id` to have ended `ago_ms` ago (PostgreSQL's clock).
fn lease_ended(db: &TestDb, id: &str, ago_ms: i64) {
    db.sql(&format!(
        "UPDATE jobs SET lease_until = (extract(epoch from clock_timestamp()) * 1000)::bigint - {ago_ms} WHERE id = '{id}'"
    ));
}

#[test]
fn a_lost_lease_is_retried_after_a_doubling_backoff() {
    let db = TestDb::create("backoff");
    let (s1, s2) = (
        PgStore::open(&db.url).expect("node 1"),
        PgStore::open(&db.url).expect("node 2"),
    );
    let (lease, backoff) = (Duration::from_secs(60), Duration::from_secs(10));
    s1.create_job(&record("j1"), b"scene", None).expect("job");
    let c = s1.claim(lease, backoff).unwrap().expect("first claim");
    assert_eq!((c.attempts, c.lease_expired), (1, false));
    assert!(s2.claim(lease, backoff).unwrap().is_none(), "leased");
    // node 1 stopped: after its first claim the job waits backoff * 2^0 past the lease's end
    lease_ended(&db, "j1", 9_000);
    assert!(
        s2.claim(lease, backoff).unwrap().is_none(),
        "within the backoff"
    );
    lease_ended(&db, "j1", 11_000);
    let c = s2.claim(lease, backoff).unwrap().expect("taken over");
    assert_eq!((c.attempts, c.lease_expired), (2, true));
    // node 2 stopped too: now backoff * 2^1
    lease_ended(&db, "j1", 19_000);
    assert!(
        s1.claim(lease, backoff).unwrap().is_none(),
        "within 2 x backoff"
    );
    lease_ended(&db, "j1", 21_000);
    let c = s1.claim(lease, backoff).unwrap().expect("taken over again");
    assert_eq!((c.attempts, c.lease_expired), (3, true));
    // a released lease (graceful shutdown) is claimable at once and is no expiry
    s1.release("j1").unwrap();
    let c = s2.claim(lease, backoff).unwrap().expect("released");
    assert_eq!((c.attempts, c.lease_expired), (4, false));
    let m = s1.metrics().unwrap();
    assert_eq!(m.lease_expiries, 2);
    assert_eq!(m.claimed_by, vec![(s2.node_id().to_string(), 1)]);
    assert_eq!(m.by_status, vec![("queued".to_string(), 1)]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_whose_workers_keep_vanishing_fails_after_the_cap() {
    let db = TestDb::create("retrycap");
    let http = http();
    let a = Proc::api_node("api-a", &db.url, 0, &[]);
    let id = submit(&http, &a, &cavity(8, 0.3)).await;
    // five workers claimed it and died
    db.sql(&format!(
        "UPDATE jobs SET status = 'running', lease_owner = 'gone', lease_until = 0, attempts = 5 WHERE id = '{id}'"
    ));
    let w = Proc::worker("worker-1", &db.url, THREADS, &["--retry-backoff-ms", "0"]);
    let j = wait_final(&http, &a, &id, 60).await;
    assert_eq!(
        (&j["status"], &j["reason"]),
        (&"failed".into(), &"internal".into()),
        "{j}\n{}",
        w.log()
    );
    assert!(
        j["message"]
            .as_str()
            .unwrap_or("")
            .contains("given up after 5 claims"),
        "{j}"
    );
    assert_eq!(
        db.sql(&format!(
            "SELECT attempts, completions FROM jobs WHERE id = '{id}'"
        )),
        "6|1"
    );
    let (s, text) = {
        let r = http
            .get(a.url("/metrics"))
            .send()
            .await
            .expect("GET /metrics");
        (r.status().as_u16(), r.text().await.unwrap_or_default())
    };
    assert_eq!(s, 200, "{text}");
    assert!(
        text.lines().any(|l| l == "mlemp_lease_expiries_total 1"),
        "{text}"
    );
    assert!(
        text.lines().any(|l| l == "mlemp_jobs{status=\"failed\"} 1"),
        "{text}"
    );
}
