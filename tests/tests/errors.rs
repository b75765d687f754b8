//! Scene validation over HTTP: every scene error class is a 422 problem+json naming the JSON
//! pointer; malformed bodies (truncated JSON, wrong types, huge numbers, deep nesting, 10 MB)
//! are 4xx, never 5xx, and the server stays healthy.

use mlemp_tests::{TestServer, cavity};
use serde_json::{Value, json};

fn with(mut v: Value, pointer: &str, x: Value) -> Value {
    *v.pointer_mut(pointer)
        .unwrap_or_else(|| panic!("{pointer} in the case")) = x;
    v
}

async fn expect_422(srv: &TestServer, scene: &Value, pointers: &[&str]) {
    let r = srv
        .http
        .post(srv.url("/v1/jobs"))
        .json(scene)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 422, "{scene}");
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    let p: Value = r.json().await.unwrap();
    assert_eq!(p["status"], 422);
    let got: Vec<&str> = p["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["pointer"].as_str().unwrap())
        .collect();
    for want in pointers {
        assert!(got.contains(want), "expected {want} in {got:?}: {p}");
    }
    assert!(
        p["errors"]
            .as_array()
            .unwrap()
            .iter()
            .all(|e| e["message"].is_string())
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_scene_error_class_is_422_with_pointer() {
    let srv = TestServer::start_with(|c| c.max_cells = 256 * 256).await;
    let base = cavity(16, 0.1);
    // unknown field (top level and nested)
    let mut v = base.clone();
    v["colour"] = json!("red");
    expect_422(&srv, &v, &["/colour"]).await;
    let mut v = base.clone();
    v["grid"]["nz"] = json!(3);
    expect_422(&srv, &v, &["/grid/nz"]).await;
    // wrong types, reported per section (all of them)
    let v = with(
        with(base.clone(), "/grid/nx", json!("sixteen")),
        "/fluid/density",
        json!([1]),
    );
    expect_422(&srv, &v, &["/grid/nx", "/fluid/density"]).await;
    // unknown enum variant / tag
    expect_422(
        &srv,
        &with(base.clone(), "/schemes/p2g", json!("magic")),
        &["/schemes/p2g"],
    )
    .await;
    expect_422(
        &srv,
        &with(base.clone(), "/boundaries/top", json!({"type": "lava"})),
        &["/boundaries/top/type"],
    )
    .await;
    // missing required field (an inflow needs its velocity)
    let v = with(base.clone(), "/boundaries/left", json!({"type": "inflow"}));
    expect_422(&srv, &v, &["/boundaries/left"]).await;
    // out-of-range values, several at once
    let v = with(
        with(
            with(base.clone(), "/domain/width", json!(-1.0)),
            "/schemes/flip",
            json!(2.0),
        ),
        "/stop/t_end",
        json!(0.0),
    );
    expect_422(&srv, &v, &["/domain/width", "/schemes/flip", "/stop/t_end"]).await;
    expect_422(
        &srv,
        &with(base.clone(), "/grid/nx", json!(1)),
        &["/grid/nx"],
    )
    .await;
    // cross-field: one periodic side without its opposite
    expect_422(
        &srv,
        &with(
            base.clone(),
            "/boundaries/left",
            json!({"type": "periodic"}),
        ),
        &["/boundaries/left/type"],
    )
    .await;
    // a probe outside the domain
    expect_422(
        &srv,
        &with(base.clone(), "/output/probes/0/to", json!([0.5, 7.0])),
        &["/output/probes/0/to"],
    )
    .await;
    // not an object
    expect_422(&srv, &json!([1, 2, 3]), &["/"]).await;
    // this server's size limits
    let v = with(base.clone(), "/grid", json!({"nx": 4096, "ny": 4096}));
    expect_422(&srv, &v, &["/grid"]).await;
    let mut v = base.clone();
    v["stop"]["max_steps"] = json!(u64::MAX);
    expect_422(&srv, &v, &["/stop/max_steps"]).await;
    srv.stop().await;
}

fn deep(n: usize) -> String {
    format!("{}{}", "[".repeat(n), "]".repeat(n))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fifty_malformed_bodies_are_4xx_and_the_server_stays_healthy() {
    let srv = TestServer::start().await;
    let good = serde_json::to_string(&cavity(16, 0.1)).unwrap();
    let mut bodies: Vec<(String, &str)> = Vec::new();
    // truncated JSON at many points
    for k in [
        0,
        1,
        2,
        5,
        10,
        20,
        50,
        100,
        200,
        300,
        400,
        500,
        good.len() / 2,
        good.len() - 2,
        good.len() - 1,
    ] {
        bodies.push((good[..k.min(good.len())].to_string(), "application/json"));
    }
    for b in [
        "null",
        "true",
        "42",
        "\"scene\"",
        "[]",
        "{}x",
        "{,}",
        "{\"name\":}",
        "{'name': 'x'}",
        "\u{0}\u{1}\u{2}",
        "{\"grid\": {\"nx\": 1e999}}",
        "{\"grid\": {\"nx\": -1}}",
        "{\"grid\": {\"nx\": 18446744073709551616}}",
        "{\"grid\": {\"nx\": 1.5}}",
        "{\"stop\": {\"t_end\": \"soon\"}}",
        "{\"domain\": null}",
        "{\"boundaries\": 7}",
        "{\"particles\": {\"per_cell\": 1e308}}",
        "{\"body_force\": [1, 2, 3]}",
        "{\"name\": 5}",
        "\u{feff}{}",
        "{\"a\":1,\"a\":2}",
        "NaN",
        "{\"time\": {\"dt\": Infinity}}",
        "{\"grid\": {\"nx\": 1e400}}",
        "{\"stop\": {\"max_steps\": -5}}",
        "{\"grid\": {\"nx\": 99999999999999999999999999999999}}",
    ] {
        bodies.push((b.to_string(), "application/json"));
    }
    bodies.push((deep(100_000), "application/json"));
    bodies.push((format!("{{\"name\": {}}}", deep(200)), "application/json"));
    bodies.push((
        format!("{{\"output\": {{\"probes\": {}}}}}", "[".repeat(5000)),
        "application/json",
    ));
    bodies.push((
        format!("{{\"name\": \"{}\"}}", "x".repeat(10 << 20)),
        "application/json",
    ));
    bodies.push((good.clone(), "text/plain"));
    bodies.push((good.clone(), "application/x-www-form-urlencoded"));
    bodies.push(("\u{fffd}\u{fffd}".into(), "application/json"));
    bodies.push((String::new(), "application/json"));
    bodies.push((format!("{}{}", good, good), "application/json"));
    bodies.push((
        "{\"grid\": {\"nx\": 16, \"ny\": 16, \"nx\": \"x\"}}".into(),
        "application/json",
    ));
    assert!(bodies.len() >= 50, "{} bodies", bodies.len());
    for (i, (b, ct)) in bodies.iter().enumerate() {
        let r = srv
            .http
            .post(srv.url("/v1/jobs"))
            .header("content-type", *ct)
            .body(b.clone())
            .send()
            .await
            .unwrap_or_else(|e| panic!("body {i}: {e}"));
        let s = r.status().as_u16();
        assert!(
            (400..500).contains(&s),
            "body {i} ({} bytes) -> {s}",
            b.len()
        );
        if s == 413 || s == 415 || s == 400 || s == 422 {
            assert_eq!(
                r.headers()["content-type"],
                "application/problem+json",
                "body {i}"
            );
        }
    }
    // 10 MB: 413
    let r = srv
        .http
        .post(srv.url("/v1/jobs"))
        .header("content-type", "application/json")
        .body(vec![b' '; 10 << 20])
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 413);
    let (s, h) = srv.get_json("/healthz").await;
    assert_eq!((s, h["status"].as_str()), (200, Some("ok")));
    // and it still runs jobs
    let id = srv.submit_ok(&cavity(16, 0.05)).await;
    srv.wait_for(&id, &["succeeded"], 30).await;
    // unknown routes and ids are problem+json 404s
    let (s, p) = srv.get_json("/v1/nope").await;
    assert_eq!((s, p["code"].as_str()), (404, Some("not_found")));
    let (s, _) = srv.get_json("/v1/jobs/jdoesnotexist").await;
    assert_eq!(s, 404);
    let (s, p) = srv
        .get_json(&format!("/v1/jobs/{id}/fields?format=xml"))
        .await;
    assert_eq!((s, p["code"].as_str()), (400, Some("invalid_format")));
    let (s, _) = srv
        .get_json(&format!("/v1/jobs/{id}/fields?format=npy"))
        .await;
    assert_eq!(s, 400);
    let (s, _) = srv.get_json("/v1/jobs?limit=abc").await;
    assert_eq!(s, 400);
    srv.stop().await;
}
