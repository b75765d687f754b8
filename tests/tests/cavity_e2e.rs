//! Submit a small cavity, follow it over the websocket to `succeeded`, and check that fields
//! (json, npy, vtk), particles and the run-directory files equal a local in-process run of the
//! same scene on the same thread count.

use mlemp_core::format;
use mlemp_tests::{TestServer, cavity, csv_sans_timing, local_run, result_sans_timing};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cavity_over_websocket_matches_local_run() {
    let srv = TestServer::start().await;
    let scene = cavity(16, 2.0);
    let t0 = std::time::Instant::now();
    let (status, headers, job) = srv.submit(&scene).await;
    let submit_ms = t0.elapsed().as_secs_f64() * 1e3;
    assert_eq!(status, 202, "{job}");
    let id = job["id"].as_str().unwrap().to_string();
    assert_eq!(
        headers["location"].to_str().unwrap(),
        format!("/v1/jobs/{id}")
    );
    assert_eq!(job["status"], "queued");
    assert_eq!(job["links"]["events"], format!("/v1/jobs/{id}/events"));
    eprintln!("submit latency {submit_ms:.2} ms");

    let (events, close) = srv.events(&id).await;
    assert_eq!(close, Some(1000), "clean close after the final state");
    assert_eq!(events[0]["type"], "snapshot", "first event is a snapshot");
    let last = events.last().unwrap();
    assert_eq!(last["type"], "state");
    assert_eq!(last["job"]["status"], "succeeded", "{last}");
    assert_eq!(last["job"]["stopped_by"], "end_time");
    let records: Vec<_> = events.iter().filter(|e| e["type"] == "record").collect();
    assert!(!records.is_empty(), "live records arrive");
    // the steps seen (snapshot history + live records) are contiguous up to the last one
    let mut steps: Vec<u64> = events[0]["recent"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["step"].as_u64().unwrap())
        .collect();
    steps.extend(
        records
            .iter()
            .map(|r| r["record"]["step"].as_u64().unwrap()),
    );
    steps.dedup();
    let n = last["job"]["progress"]["step"].as_u64().unwrap();
    assert_eq!(steps, (steps[0]..=n).collect::<Vec<_>>());

    let (local, particles) = local_run(&scene);
    let file = |name: &str| {
        local
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, b)| b.clone())
            .unwrap()
    };

    let (s, ct, json) = srv
        .get_bytes(&format!("/v1/jobs/{id}/fields?format=json"))
        .await;
    assert_eq!((s, ct.as_str()), (200, "application/json"));
    assert_eq!(json, file("fields.json"), "fields.json identical");
    let local_fields: mlemp_core::Fields = serde_json::from_slice(&file("fields.json")).unwrap();
    for name in ["u", "v", "p"] {
        let (s, ct, npy) = srv
            .get_bytes(&format!("/v1/jobs/{id}/fields?format=npy&name={name}"))
            .await;
        assert_eq!((s, ct.as_str()), (200, "application/x-npy"));
        assert_eq!(npy, file(&format!("{name}.npy")), "{name}.npy identical");
    }
    // derived fields are encoded on the fly from the stored fields: compare numbers with the
    // local run's (NaN-aware: solid cells)
    for name in ["speed", "vorticity"] {
        let (s, _, npy) = srv
            .get_bytes(&format!("/v1/jobs/{id}/fields?format=npy&name={name}"))
            .await;
        assert_eq!(s, 200);
        let hlen = u16::from_le_bytes([npy[8], npy[9]]) as usize;
        let got: Vec<f64> = npy[10 + hlen..]
            .chunks(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let want = local_fields.fields.get(name).unwrap();
        assert_eq!(got.len(), want.len());
        for (a, b) in got.iter().zip(want) {
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()) || a == b,
                "{name}: {a} vs {b}"
            );
        }
    }
    let (s, ct, vtk) = srv
        .get_bytes(&format!("/v1/jobs/{id}/fields?format=vtk"))
        .await;
    assert_eq!((s, ct.as_str()), (200, "application/x-vtk"));
    assert_eq!(vtk, file("fields.vtk"), "fields.vtk identical");
    let (_, _, one) = srv
        .get_bytes(&format!("/v1/jobs/{id}/fields?format=vtk&name=p"))
        .await;
    assert_eq!(
        String::from_utf8(one).unwrap(),
        format::vtk(&local_fields, &["p"])
    );

    let (s, ct, pnpy) = srv
        .get_bytes(&format!("/v1/jobs/{id}/particles?format=npy"))
        .await;
    assert_eq!((s, ct.as_str()), (200, "application/x-npy"));
    assert_eq!(
        pnpy,
        format::particles_npy(&particles),
        "particles identical"
    );
    let (s, pj) = srv.get_json(&format!("/v1/jobs/{id}/particles")).await;
    assert_eq!(s, 200);
    assert_eq!(pj["x"].as_array().unwrap().len(), particles.len());

    // the whole run directory, for `submit --wait --out DIR`
    let (s, list) = srv.get_json(&format!("/v1/jobs/{id}/files")).await;
    assert_eq!(s, 200);
    let names: Vec<&str> = list["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    // every run-directory file (the cavity has no point probes: no points.csv)
    assert_eq!(names, mlemp_core::output::RUN_FILES.to_vec());
    for (name, bytes) in &local {
        let (s, _, got) = srv.get_bytes(&format!("/v1/jobs/{id}/files/{name}")).await;
        assert_eq!(s, 200, "{name}");
        match *name {
            "result.json" => assert!(
                result_sans_timing(&got) == result_sans_timing(bytes),
                "result.json equal up to timings"
            ),
            "diagnostics.csv" => assert_eq!(csv_sans_timing(&got), csv_sans_timing(bytes)),
            _ => assert_eq!(&got, bytes, "{name} identical"),
        }
    }
    let (s, result) = srv.get_json(&format!("/v1/jobs/{id}/result")).await;
    assert_eq!((s, result["status"].as_str()), (200, Some("succeeded")));
    assert!(
        result["cpu_s"].as_f64().is_some(),
        "per-job CPU time recorded"
    );
    let (s, probes) = srv.get_json(&format!("/v1/jobs/{id}/probes")).await;
    assert_eq!(s, 200);
    assert!(probes["u_vertical"]["u"].is_array(), "{probes}");

    // a late subscriber gets the snapshot and the final state, then a clean close
    let (late, close) = srv.events(&id).await;
    assert_eq!(close, Some(1000));
    assert_eq!(late.len(), 2);
    assert_eq!(late[0]["type"], "snapshot");
    assert_eq!(late[1]["job"]["status"], "succeeded");

    // list and filters
    let (s, page) = srv.get_json("/v1/jobs?status=succeeded").await;
    assert_eq!(s, 200);
    assert_eq!(page["jobs"][0]["id"], id.as_str());
    let (_, page) = srv.get_json("/v1/jobs?status=queued").await;
    assert_eq!(page["jobs"].as_array().unwrap().len(), 0);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn running_job_serves_latest_snapshot() {
    let srv = TestServer::start().await;
    let id = srv.submit_ok(&cavity(16, 200.0)).await;
    srv.wait_for(&id, &["running"], 30).await;
    let (s, ct, b) = srv
        .get_bytes(&format!("/v1/jobs/{id}/fields?format=json"))
        .await;
    assert_eq!(
        (s, ct.as_str()),
        (200, "application/json"),
        "{}",
        String::from_utf8_lossy(&b)
    );
    let f: serde_json::Value = serde_json::from_slice(&b).unwrap();
    assert!(f["step"].as_u64().unwrap() >= 1);
    let (s, _, _) = srv
        .get_bytes(&format!("/v1/jobs/{id}/particles?format=npy"))
        .await;
    assert_eq!(s, 200);
    let (s, _) = srv.get_json(&format!("/v1/jobs/{id}/result")).await;
    assert_eq!(s, 409, "no result while running");
    srv.cancel_all(&[&id], 30).await;
    srv.stop().await;
}
