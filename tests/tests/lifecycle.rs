//! Issue 17 point 7: `POST /v1/jobs/{id}/cancel` cancels; `DELETE /v1/jobs/{id}` removes a
//! finished job and its files (409 while queued or running); `keep_finished` prunes old
//! finished jobs. Point 8: `Retry-After` on a full queue comes from the drain estimate.

use mlemp_server::config::Retention;
use mlemp_tests::{TestServer, cavity};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_is_post_and_delete_removes_only_finished_jobs() {
    let srv = TestServer::start().await;
    let long = cavity(16, 1e4);
    let running = srv.submit_ok(&long).await;
    srv.wait_for(&running, &["running"], 30).await;
    let queued = srv.submit_ok(&long).await;
    // DELETE refuses unfinished jobs and leaves them alone
    for id in [&running, &queued] {
        let (s, p) = srv.delete(id).await;
        assert_eq!(s, 409, "{p}");
        assert_eq!(p["code"], "job_not_finished");
    }
    assert_eq!(srv.job(&queued).await["status"], "queued");
    assert_eq!(srv.job(&running).await["status"], "running");
    // cancel: queued at once (200), running on its next step (202)
    let (s, j) = srv.cancel(&queued).await;
    assert_eq!((s, j["status"].as_str()), (200, Some("cancelled")), "{j}");
    let (s, j) = srv.cancel(&running).await;
    assert_eq!(s, 202, "{j}");
    assert_eq!(j["cancel_requested"], true);
    srv.wait_for(&running, &["cancelled"], 30).await;
    // idempotent on a finished job
    let (s, j) = srv.cancel(&running).await;
    assert_eq!((s, j["status"].as_str()), (200, Some("cancelled")));
    // DELETE a finished job: 204, then the job and its files are gone
    let (s, _) = srv.delete(&running).await;
    assert_eq!(s, 204);
    for path in [
        format!("/v1/jobs/{running}"),
        format!("/v1/jobs/{running}/files"),
        format!("/v1/jobs/{running}/files/result.json"),
        format!("/v1/jobs/{running}/result"),
    ] {
        let (s, p) = srv.get_json(&path).await;
        assert_eq!(s, 404, "{path}: {p}");
    }
    let (s, p) = srv.delete(&running).await;
    assert_eq!((s, p["code"].as_str()), (404, Some("not_found")));
    let list = srv.get_json("/v1/jobs").await.1;
    let ids: Vec<&str> = list["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, vec![queued.as_str()]);
    let (s, p) = srv.cancel("jnope").await;
    assert_eq!((s, p["code"].as_str()), (404, Some("not_found")));
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn keep_finished_prunes_the_oldest_finished_jobs() {
    let srv = TestServer::start_with(|c| c.keep_finished = Some(Retention::Count(2))).await;
    let mut ids = Vec::new();
    for _ in 0..4 {
        let id = srv.submit_ok(&cavity(8, 0.01)).await;
        srv.wait_for(&id, &["succeeded"], 60).await;
        ids.push(id);
    }
    // pruning runs after each finish: only the newest two remain, with their files
    let (s, _) = srv.get_json(&format!("/v1/jobs/{}", ids[0])).await;
    assert_eq!(s, 404);
    let (s, _) = srv.get_json(&format!("/v1/jobs/{}", ids[1])).await;
    assert_eq!(s, 404);
    for id in &ids[2..] {
        let (s, ..) = srv
            .get_bytes(&format!("/v1/jobs/{id}/files/result.json"))
            .await;
        assert_eq!(s, 200, "{id}");
    }
    srv.stop().await;
}

#[test]
fn retention_parses_counts_and_ages() {
    assert_eq!("100".parse::<Retention>().unwrap(), Retention::Count(100));
    assert_eq!(
        "7d".parse::<Retention>().unwrap(),
        Retention::Age(std::time::Duration::from_secs(7 * 86_400))
    );
    assert_eq!(
        "36h".parse::<Retention>().unwrap(),
        Retention::Age(std::time::Duration::from_secs(36 * 3_600))
    );
    for bad in ["", "d", "7w", "-1", "1.5d"] {
        assert!(bad.parse::<Retention>().is_err(), "{bad:?}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn retry_after_is_the_queue_drain_estimate() {
    let srv = TestServer::start_with(|c| c.max_queue = 2).await;
    // two finished jobs of known length give the mean run time
    let short = cavity(16, 0.5);
    let mut total = 0.0;
    for _ in 0..2 {
        let id = srv.submit_ok(&short).await;
        let j = srv.wait_for(&id, &["succeeded"], 60).await;
        let (_, r) = srv.get_json(&format!("/v1/jobs/{id}/result")).await;
        total += r["wall_s"].as_f64().unwrap();
        assert!(j["finished_at"].is_string());
    }
    let long = cavity(16, 1e4);
    let a = srv.submit_ok(&long).await;
    srv.wait_for(&a, &["running"], 30).await;
    let b = srv.submit_ok(&long).await;
    let c = srv.submit_ok(&long).await;
    let (s, h, p) = srv.submit(&long).await;
    assert_eq!(s, 429, "{p}");
    let retry: u64 = h["retry-after"].to_str().unwrap().parse().unwrap();
    // mean run time (from the server's own wall clock, >= the solver's wall_s) x 2 queued / 1
    // worker, rounded up, at least 1 s
    let floor = ((total / 2.0) * 2.0).ceil().max(1.0) as u64;
    assert!(
        retry >= floor && retry <= floor + 2,
        "Retry-After {retry} s, expected about {floor} s"
    );
    srv.cancel_all(&[&a, &b, &c], 30).await;
    srv.stop().await;
}
