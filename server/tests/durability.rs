//! Durability with the real binary: start `mlemp-server`, submit 3 jobs, SIGKILL it mid-run,
//! restart it on the same data directory. Every accepted job is present and ends `succeeded`;
//! results finished before the kill are byte-identical afterwards; the interrupted job resumes
//! from its checkpoint and its final fields equal an uninterrupted local run bit for bit.

use mlemp_core::{Monitor, Scene, Simulation};
use serde_json::{Value, json};
mod common;

use common::{THREADS, get_json, http, spawn};
use std::process::Command;
use std::time::{Duration, Instant};

fn scene(t_end: f64, seed: u64) -> Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../cases/cavity-re100.json"
    ))
    .unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["grid"] = json!({"nx": 24, "ny": 24});
    v["stop"]["t_end"] = json!(t_end);
    v["particles"]["seed"] = json!(seed);
    v["output"]["every"] = json!(5);
    v["output"].as_object_mut().unwrap().remove("average_over");
    v["stop"]["steady_tol"] = Value::Null;
    v
}

fn local_fields(scene: &Value) -> Vec<u8> {
    struct Quiet;
    impl Monitor for Quiet {}
    let scene = Scene::from_value(scene).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(&scene).unwrap();
        sim.run(&mut Quiet);
        mlemp_core::output::fields_json(&sim.output_fields()).into_bytes()
    })
}

fn wait(addr: &str, id: &str, pred: impl Fn(&Value) -> bool, secs: u64) -> Value {
    let t0 = Instant::now();
    loop {
        let j = get_json(addr, &format!("/v1/jobs/{id}"));
        if pred(&j) {
            return j;
        }
        assert!(
            t0.elapsed().as_secs() < secs,
            "timeout waiting on {id}: {j}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn sigkill_mid_run_then_restart_loses_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = spawn(dir.path(), &[]);
    let scenes = [scene(0.5, 1), scene(30.0, 2), scene(0.5, 3)];
    let mut ids = Vec::new();
    for s in &scenes {
        let (st, b) = http(&p.addr, "POST", "/v1/jobs", Some(s));
        assert_eq!(st, 202, "{}", String::from_utf8_lossy(&b));
        ids.push(
            serde_json::from_slice::<Value>(&b).unwrap()["id"]
                .as_str()
                .unwrap()
                .to_string(),
        );
    }
    // the first finishes; kill while the second is running past a checkpoint
    wait(&p.addr, &ids[0], |j| j["status"] == "succeeded", 60);
    wait(
        &p.addr,
        &ids[1],
        |j| j["status"] == "running" && j["progress"]["step"].as_u64().unwrap_or(0) >= 25,
        60,
    );
    let before: Vec<(String, Vec<u8>)> = mlemp_core::output::RUN_FILES
        .iter()
        .map(|f| {
            (
                f.to_string(),
                http(
                    &p.addr,
                    "GET",
                    &format!("/v1/jobs/{}/files/{f}", ids[0]),
                    None,
                )
                .1,
            )
        })
        .collect();
    let step_at_kill = get_json(&p.addr, &format!("/v1/jobs/{}", ids[1]))["progress"]["step"]
        .as_u64()
        .unwrap();
    p.child.kill().expect("SIGKILL");
    p.child.wait().unwrap();

    let mut p = spawn(dir.path(), &[]);
    let list = get_json(&p.addr, "/v1/jobs");
    let listed: Vec<&str> = list["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["id"].as_str().unwrap())
        .collect();
    for id in &ids {
        assert!(listed.contains(&id.as_str()), "{id} survived the kill");
    }
    let resumed = get_json(&p.addr, &format!("/v1/jobs/{}", ids[1]));
    assert_eq!(resumed["restarts"], 1, "{resumed}");
    assert_eq!(resumed["restart"]["from"], "checkpoint", "{resumed}");
    let cp_step = resumed["restart"]["step"].as_u64().unwrap();
    assert!(
        cp_step >= 10 && cp_step <= step_at_kill,
        "checkpoint at {cp_step}, killed at {step_at_kill}"
    );
    for id in &ids {
        let j = wait(
            &p.addr,
            id,
            |j| {
                j["status"]
                    .as_str()
                    .is_some_and(|s| s != "queued" && s != "running")
            },
            120,
        );
        assert_eq!(j["status"], "succeeded", "{j}");
    }
    for (f, bytes) in &before {
        let (s, now) = http(
            &p.addr,
            "GET",
            &format!("/v1/jobs/{}/files/{f}", ids[0]),
            None,
        );
        assert_eq!(s, 200);
        assert_eq!(
            &now, bytes,
            "{f} of the job finished before the kill is byte-identical"
        );
    }
    // the resumed job's fields equal an uninterrupted run, bit for bit
    for (id, s) in ids.iter().zip(&scenes) {
        let (st, got) = http(
            &p.addr,
            "GET",
            &format!("/v1/jobs/{id}/fields?format=json"),
            None,
        );
        assert_eq!(st, 200);
        assert!(
            got == local_fields(s),
            "fields of {id} equal a continuous local run"
        );
    }
    // its diagnostics are complete: one row per reported step, no gap or repeat at the restart
    let (_, csv) = http(
        &p.addr,
        "GET",
        &format!("/v1/jobs/{}/files/diagnostics.csv", ids[1]),
        None,
    );
    let steps: Vec<u64> = String::from_utf8(csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    let last = *steps.last().unwrap();
    let want: Vec<u64> = (1..=last).filter(|s| s % 5 == 0 || *s == last).collect();
    assert_eq!(steps, want);
    eprintln!(
        "durability: killed at step {step_at_kill}, resumed from checkpoint step {cp_step}, all 3 jobs succeeded"
    );
    // graceful stop: SIGTERM, exit 0
    let pid = p.child.id().to_string();
    Command::new("kill").args(["-TERM", &pid]).status().unwrap();
    let status = p.child.wait().unwrap();
    assert!(status.success(), "graceful exit: {status}");
}
