//! Job semantics: queue full -> 429 + Retry-After; cancel a running job -> cancelled within one
//! step; cancel is idempotent and a no-op on finished jobs; a blowing-up job -> failed/diverged;
//! Idempotency-Key replays and conflicts.

use mlemp_tests::{TestServer, cavity, diverging};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn queue_full_is_429_with_retry_after() {
    let srv = TestServer::start_with(|c| c.max_queue = 2).await;
    let long = cavity(16, 1e4);
    let running = srv.submit_ok(&long).await;
    srv.wait_for(&running, &["running"], 30).await;
    let q1 = srv.submit_ok(&long).await;
    let q2 = srv.submit_ok(&long).await;
    let (s, h, p) = srv.submit(&long).await;
    assert_eq!(s, 429, "{p}");
    assert_eq!(p["code"], "queue_full");
    assert!(h["retry-after"].to_str().unwrap().parse::<u64>().unwrap() >= 1);
    // cancelling a queued job frees a slot at once
    let (s, j) = srv.cancel(&q1).await;
    assert_eq!(s, 200, "{j}");
    assert_eq!(
        (j["status"].as_str(), j["reason"].as_str()),
        (Some("cancelled"), Some("cancelled"))
    );
    let q3 = srv.submit_ok(&long).await;
    srv.cancel_all(&[&running, &q2, &q3], 30).await;
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_running_job_stops_within_one_step() {
    let srv = TestServer::start().await;
    let id = srv.submit_ok(&cavity(32, 1e4)).await;
    // wait until it has done some steps
    srv.wait_for_step(&id, 5, 30).await;
    let t0 = std::time::Instant::now();
    let (s, j) = srv.cancel(&id).await;
    assert_eq!(s, 202, "{j}");
    assert_eq!(j["cancel_requested"], true);
    let step_at_cancel = j["progress"]["step"].as_u64().unwrap();
    let done = srv.wait_for(&id, &["cancelled"], 30).await;
    let dt = t0.elapsed();
    let final_step = done["progress"]["step"].as_u64().unwrap();
    assert!(
        final_step <= step_at_cancel + 1,
        "stopped at {final_step}, cancel seen at {step_at_cancel}"
    );
    assert_eq!(done["reason"], "cancelled");
    eprintln!(
        "cancel took {:.1} ms, {} step(s) after the request",
        dt.as_secs_f64() * 1e3,
        final_step - step_at_cancel
    );
    // idempotent, and a no-op now
    for _ in 0..2 {
        let (s, j) = srv.cancel(&id).await;
        assert_eq!(s, 200, "{j}");
        assert_eq!(j["status"], "cancelled");
        assert_eq!(j["progress"]["step"].as_u64().unwrap(), final_step);
    }
    // the cancelled job keeps its fields and a result
    let (s, res) = srv.get_json(&format!("/v1/jobs/{id}/result")).await;
    assert_eq!((s, res["status"].as_str()), (200, Some("cancelled")));
    let (s, _, _) = srv
        .get_bytes(&format!("/v1/jobs/{id}/fields?format=npy&name=u"))
        .await;
    assert_eq!(s, 200);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn diverging_job_fails_with_reason_diverged() {
    let srv = TestServer::start().await;
    let id = srv.submit_ok(&diverging()).await;
    let (events, close) = srv.events(&id).await;
    assert_eq!(close, Some(1000));
    let last = events.last().unwrap();
    assert_eq!(last["job"]["status"], "failed", "{last}");
    assert_eq!(last["job"]["reason"], "diverged");
    let (s, res) = srv.get_json(&format!("/v1/jobs/{id}/result")).await;
    assert_eq!(s, 200);
    assert_eq!(
        (res["status"].as_str(), res["reason"].as_str()),
        (Some("failed"), Some("diverged"))
    );
    let (s, list) = srv.get_json("/v1/jobs?status=failed").await;
    assert_eq!(s, 200);
    assert_eq!(list["jobs"][0]["id"], id.as_str());
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idempotency_key_replays_and_conflicts() {
    let srv = TestServer::start().await;
    let scene = cavity(16, 0.05);
    let post = |body: serde_json::Value, key: &'static str| {
        srv.http
            .post(srv.url("/v1/jobs"))
            .header("idempotency-key", key)
            .json(&body)
            .send()
    };
    let a = post(scene.clone(), "k1").await.unwrap();
    assert_eq!(a.status().as_u16(), 202);
    let a: serde_json::Value = a.json().await.unwrap();
    let b = post(scene.clone(), "k1").await.unwrap();
    assert_eq!(b.status().as_u16(), 202);
    assert_eq!(b.headers()["idempotent-replayed"], "true");
    let b: serde_json::Value = b.json().await.unwrap();
    assert_eq!(a["id"], b["id"]);
    let mut other = scene.clone();
    other["stop"]["t_end"] = serde_json::json!(0.07);
    let c = post(other, "k1").await.unwrap();
    assert_eq!(c.status().as_u16(), 409);
    let c: serde_json::Value = c.json().await.unwrap();
    assert_eq!(c["code"], "idempotency_key_reused");
    let (_, page) = srv.get_json("/v1/jobs").await;
    assert_eq!(page["jobs"].as_array().unwrap().len(), 1);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pagination_walks_every_job_newest_first() {
    let srv = TestServer::start_with(|c| c.max_queue = 100).await;
    let mut ids = Vec::new();
    for _ in 0..7 {
        ids.push(srv.submit_ok(&cavity(8, 0.01)).await);
    }
    let mut seen = Vec::new();
    let mut next = Some("/v1/jobs?limit=3".to_string());
    while let Some(url) = next {
        let (s, page) = srv.get_json(&url).await;
        assert_eq!(s, 200, "{page}");
        seen.extend(
            page["jobs"]
                .as_array()
                .unwrap()
                .iter()
                .map(|j| j["id"].as_str().unwrap().to_string()),
        );
        next = page["next"].as_str().map(str::to_string);
    }
    ids.reverse();
    assert_eq!(seen, ids);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn graceful_shutdown_checkpoints_the_running_job_and_restart_resumes_it() {
    let srv = TestServer::start().await;
    let id = srv.submit_ok(&cavity(24, 1e4)).await;
    srv.wait_for_step(&id, 3, 30).await;
    // a websocket subscriber is told the server is going away
    let (mut ws, _) =
        tokio_tungstenite::connect_async(format!("{}/v1/jobs/{id}/events", srv.ws_base))
            .await
            .unwrap();
    let dir = srv.stop().await;
    let mut code = None;
    while let Some(Ok(m)) = futures_util::StreamExt::next(&mut ws).await {
        if let tokio_tungstenite::tungstenite::Message::Close(f) = m {
            code = f.map(|f| u16::from(f.code));
            break;
        }
    }
    assert_eq!(code, Some(1001));
    let srv = TestServer::start_in(dir, |_| {}).await;
    let j = srv.job(&id).await;
    assert_eq!(j["restarts"], 1, "{j}");
    assert_eq!(j["restart"]["from"], "checkpoint", "{j}");
    assert!(j["restart"]["step"].as_u64().unwrap() >= 3);
    srv.wait_for(&id, &["running"], 30).await;
    srv.cancel_all(&[&id], 30).await;
    srv.stop().await;
}
