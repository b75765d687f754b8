//! Events across nodes on one PostgreSQL database (issue 16), every node a separate process:
//! a websocket subscriber on API node A follows a job running on the worker of API node B
//! (snapshot, then live records and state changes relayed by LISTEN/NOTIFY, then the final
//! state and close 1000); a cancel sent to A stops the job running on B; after `kill -9` of
//! the API node a client streams from, no accepted job is lost and the client, reconnecting to
//! the other node, resyncs and follows the job to its end. Fails (never skips) without a
//! database.

use mlemp_tests::postgres::{
    Proc, Stream, TestDb, get_bytes, get_json, http, open_events, read_events, submit, wait_final,
};
use mlemp_tests::{THREADS, cavity};
use serde_json::Value;
use std::time::{Duration, Instant};

/// The steps of the record events, which must follow one another (no record lost or doubled
/// between the first and the last relayed one).
fn contiguous_steps(s: &Stream) -> Vec<u64> {
    let steps: Vec<u64> = s
        .of("record")
        .iter()
        .map(|e| e["record"]["step"].as_u64().expect("record step"))
        .collect();
    for w in steps.windows(2) {
        assert_eq!(w[1], w[0] + 1, "records not contiguous: {steps:?}");
    }
    steps
}

/// Steps listed in a job's diagnostics.csv.
async fn csv_steps(http: &reqwest::Client, node: &Proc, id: &str) -> Vec<u64> {
    let csv = get_bytes(
        http,
        &node.url(&format!("/v1/jobs/{id}/files/diagnostics.csv")),
    )
    .await;
    String::from_utf8_lossy(&csv)
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').next()?.parse().ok())
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_subscriber_on_node_a_follows_a_job_running_on_node_b() {
    let db = TestDb::create("events");
    let http = http();
    let a = Proc::api_node("api-a", &db.url, 0, &[]);
    let b = Proc::api_node(
        "api-b",
        &db.url,
        1,
        &[
            "--threads",
            &THREADS.to_string(),
            "--checkpoint-every",
            "25",
        ],
    );
    let id = submit(&http, &a, &cavity(24, 2.0)).await;
    let mut ws = open_events(&a, &id).await;
    let s = read_events(&mut ws, 120, |_| false).await;
    let first = &s.events[0];
    assert_eq!(first["type"], "snapshot", "{first}");
    let last = s.events.last().expect("events");
    assert_eq!(
        (&last["type"], &last["job"]["status"]),
        (&"state".into(), &"succeeded".into()),
        "{last}"
    );
    assert_eq!(s.close, Some(1000));
    let steps = contiguous_steps(&s);
    let total = wait_final(&http, &a, &id, 10).await["progress"]["step"]
        .as_u64()
        .expect("steps");
    eprintln!(
        "relayed {} of {total} records live (steps {:?}..{:?}), {} state events",
        steps.len(),
        steps.first(),
        steps.last(),
        s.of("state").len()
    );
    // live: the run was followed from early on to its last step, with its state changes
    assert!(
        steps.len() as u64 >= total / 2,
        "{} of {total} records relayed",
        steps.len()
    );
    assert_eq!(steps.last().copied(), Some(total));
    // each relayed record is the one stored in diagnostics.csv for its step
    let csv = csv_steps(&http, &b, &id).await;
    assert!(
        steps.iter().all(|k| csv.contains(k)),
        "relayed steps are in diagnostics.csv"
    );
    assert!(b.count(&["claimed"]) == 1 && a.count(&["claimed"]) == 0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cancel_sent_to_node_a_stops_the_job_running_on_node_b() {
    let db = TestDb::create("cancel");
    let http = http();
    let a = Proc::api_node("api-a", &db.url, 0, &[]);
    let b = Proc::api_node("api-b", &db.url, 1, &["--lease-ms", "1500"]);
    let id = submit(&http, &b, &cavity(32, 200.0)).await;
    let t0 = Instant::now();
    loop {
        let (_, j) = get_json(&http, &a.url(&format!("/v1/jobs/{id}"))).await;
        if j["status"] == "running" {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "not running: {j}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let mut ws = open_events(&a, &id).await;
    let sent = Instant::now();
    let r = http
        .post(a.url(&format!("/v1/jobs/{id}/cancel")))
        .send()
        .await
        .expect("cancel");
    assert!(r.status().is_success(), "{}", r.status());
    let s = read_events(&mut ws, 60, |_| false).await;
    let last = s.events.last().expect("events");
    assert_eq!(last["job"]["status"], "cancelled", "{last}");
    assert_eq!(s.close, Some(1000));
    let j = wait_final(&http, &b, &id, 10).await;
    assert_eq!(j["status"], "cancelled", "{j}");
    let took = sent.elapsed().as_secs_f64();
    eprintln!("cancelled on node B {took:.2} s after the cancel reached node A");
    // the heartbeat (every lease / 3 = 0.5 s) carries it: well within one lease
    assert!(took < 1.5 + 1.0, "{took} s");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn killing_the_api_node_a_client_streams_from_loses_nothing() {
    let db = TestDb::create("apikill");
    let http = http();
    let mut a = Proc::api_node("api-a", &db.url, 0, &[]);
    let b = Proc::api_node("api-b", &db.url, 0, &[]);
    let w = Proc::worker("worker-1", &db.url, THREADS, &["--checkpoint-every", "25"]);
    let long = submit(&http, &a, &cavity(24, 3.0)).await;
    let mut ids = vec![long.clone()];
    for k in 0..4 {
        let mut s = cavity(8, 0.3);
        s["name"] = Value::from(format!("after-{k}"));
        ids.push(submit(&http, &a, &s).await);
    }
    // a client follows the long job on node A until records flow, then A dies
    let mut ws = open_events(&a, &long).await;
    let mut seen = 0;
    let before = read_events(&mut ws, 60, |e| {
        seen += usize::from(e["type"] == "record");
        seen >= 5
    })
    .await;
    assert_eq!(before.events[0]["type"], "snapshot");
    a.kill9();
    let cut = read_events(&mut ws, 10, |_| false).await;
    assert_eq!(cut.close, None, "no close frame from a killed node");
    // the client reconnects to node B: snapshot (the stored state), live records, final state
    let mut ws = open_events(&b, &long).await;
    let after = read_events(&mut ws, 120, |_| false).await;
    assert_eq!(after.events[0]["type"], "snapshot", "{}", after.events[0]);
    assert!(
        after.events[0]["job"]["progress"]["step"]
            .as_u64()
            .is_some()
    );
    let last = after.events.last().expect("events");
    assert_eq!(last["job"]["status"], "succeeded", "{last}");
    assert_eq!(after.close, Some(1000));
    let steps = contiguous_steps(&after);
    let total = wait_final(&http, &b, &long, 10).await["progress"]["step"].as_u64();
    assert_eq!(steps.last().copied(), total, "followed to the last step");
    eprintln!(
        "after the kill: {} records relayed on node B up to step {:?}",
        steps.len(),
        total
    );
    // every job accepted by the killed node finishes, once
    for id in &ids {
        let j = wait_final(&http, &b, id, 120).await;
        assert_eq!(j["status"], "succeeded", "{j}\n{}", w.log());
    }
    assert_eq!(db.sql("SELECT count(*), sum(completions) FROM jobs"), "5|5");
}
