//! End-to-end tests of the server-facing commands: a real `mlemp-server` in this process on
//! 127.0.0.1:0, the `mlemp-client` binary as a child process (stdout/stderr are pipes, so the
//! non-terminal output path is what runs).

mod support;

use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use support::{bin, no_control, read_json, text, workspace};

const THREADS: usize = 2;

struct Srv {
    url: String,
    server: Option<mlemp_server::Server>,
    rt: tokio::runtime::Runtime,
    _dir: tempfile::TempDir,
}

impl Srv {
    fn start(f: impl FnOnce(&mut mlemp_server::Config)) -> Srv {
        let _ = tracing_subscriber::fmt()
            .with_env_filter(
                tracing_subscriber::EnvFilter::try_from_default_env()
                    .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
            )
            .with_test_writer()
            .try_init();
        let dir = tempfile::tempdir().expect("tempdir");
        let mut cfg = mlemp_server::Config::with_data_dir(dir.path());
        cfg.threads = Some(THREADS);
        f(&mut cfg);
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .expect("runtime");
        let server = rt
            .block_on(mlemp_server::start(cfg))
            .expect("server starts");
        Srv {
            url: format!("http://{}", server.addr),
            server: Some(server),
            rt,
            _dir: dir,
        }
    }
}

impl Drop for Srv {
    fn drop(&mut self) {
        if let Some(s) = self.server.take() {
            let _ = self.rt.block_on(s.stop());
        }
    }
}

/// The small cavity of these tests: 16x16, t_end 0.5, no averaging window, no steady stop.
const SMALL: [&str; 5] = [
    "grid.nx=16",
    "grid.ny=16",
    "stop.t_end=0.5",
    "output.average_over=null",
    "stop.steady_tol=null",
];

fn sets(extra: &[&str]) -> Vec<String> {
    SMALL
        .iter()
        .chain(extra)
        .flat_map(|s| ["--set".to_string(), s.to_string()])
        .collect()
}

#[test]
fn submit_wait_equals_local_run_and_job_commands_work() {
    let srv = Srv::start(|_| {});
    let tmp = tempfile::tempdir().expect("tempdir");
    let remote = tmp.path().join("remote");
    let local = tmp.path().join("local");
    // with a point probe: points.csv must come back from the server as the local run writes it
    let points = r#"output.points=[{"name": "centre", "at": [0.5, 0.5]}]"#;
    let o = bin()
        .arg("submit")
        .arg("cases/cavity-re100.json")
        .args(sets(&[points]))
        .args(["--wait", "--server", &srv.url, "--out"])
        .arg(&remote)
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    // not a terminal: plain progress lines, no escapes or carriage returns
    assert!(no_control(&o.stdout), "{}", text(&o));
    assert!(no_control(&o.stderr), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("step "), "{}", text(&o));
    assert!(out.contains("succeeded"), "{}", text(&o));
    let id = out
        .lines()
        .find_map(|l| l.strip_prefix("submitted job "))
        .and_then(|l| l.split_whitespace().next())
        .expect("job id line")
        .to_string();

    let o = bin()
        .arg("run")
        .arg("cases/cavity-re100.json")
        .args(sets(&[points]))
        .args(["--threads", &THREADS.to_string(), "--quiet", "--out"])
        .arg(&local)
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));

    for f in mlemp_core::output::ALL_RUN_FILES {
        assert!(remote.join(f).is_file(), "{f} downloaded");
    }
    for f in [
        "scene.json",
        "points.csv",
        "fields.json",
        "fields.vtk",
        "u.npy",
        "v.npy",
        "p.npy",
    ] {
        let a = std::fs::read(remote.join(f)).expect("remote file");
        let b = std::fs::read(local.join(f)).expect("local file");
        assert!(a == b, "{f} differs between submit --wait and run");
    }
    let (ra, rb) = (
        read_json(&remote.join("result.json")),
        read_json(&local.join("result.json")),
    );
    for k in [
        "status", "steps", "t", "metrics", "probes", "points", "last",
    ] {
        if k == "last" {
            // timings differ; the physics does not
            for q in ["step", "t", "kinetic_energy", "steady_residual", "cfl"] {
                assert_eq!(ra[k][q], rb[k][q], "result.json last.{q}");
            }
        } else {
            assert_eq!(ra[k], rb[k], "result.json {k}");
        }
    }
    assert!(
        ra["metrics"]
            .as_object()
            .is_some_and(|m| m.contains_key("ghia_u_max_abs")),
        "{ra}"
    );
    // the plain lines end with the final progress line, then the state
    let lines: Vec<&str> = out.lines().collect();
    let state = lines
        .iter()
        .position(|l| l.starts_with(&format!("job {id} succeeded")))
        .expect("a state line");
    let last_step = ra["last"]["step"].as_u64().expect("last step");
    assert!(
        state > 0
            && lines[state - 1].starts_with(&format!("step {last_step} t 0.5000/0.5 (100.0%)")),
        "line before the state is not the final progress line:\n{out}"
    );
    assert!(
        lines[state + 1..].iter().all(|l| !l.starts_with("step ")),
        "a progress line after the state:\n{out}"
    );

    // status / list / result / fields against the finished job
    let o = bin()
        .args(["status", &id, "--json", "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let job: Value = serde_json::from_slice(&o.stdout).expect("status --json");
    assert_eq!(job["status"], "succeeded");
    let o = bin()
        .args(["status", &id, "--server", &srv.url])
        .output()
        .expect("spawn");
    assert!(String::from_utf8_lossy(&o.stdout).contains("succeeded"));

    let o = bin()
        .args([
            "list",
            "--json",
            "--status",
            "succeeded",
            "--server",
            &srv.url,
        ])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let list: Value = serde_json::from_slice(&o.stdout).expect("list --json");
    assert!(
        list.as_array()
            .is_some_and(|a| a.iter().any(|j| j["id"] == id.as_str()))
    );
    let o = bin()
        .args(["list", "--status", "failed", "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "no jobs");

    let o = bin()
        .args(["result", &id, "--json", "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let r: Value = serde_json::from_slice(&o.stdout).expect("result --json");
    assert_eq!(r["metrics"], ra["metrics"]);

    let npy = tmp.path().join("u.npy");
    let o = bin()
        .args([
            "fields", &id, "--format", "npy", "--name", "u", "--server", &srv.url,
        ])
        .arg("-o")
        .arg(&npy)
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(std::fs::read(&npy).ok() == std::fs::read(local.join("u.npy")).ok());
    let o = bin()
        .args(["fields", &id, "--format", "vtk", "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(Some(o.stdout) == std::fs::read(local.join("fields.vtk")).ok());

    // compare: within a generous tolerance, beyond a tiny one
    let o = bin()
        .arg("compare")
        .arg(&remote)
        .args(["--tolerance", "10"])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("ghia_u_max_abs"));
    let o = bin()
        .arg("compare")
        .arg(&remote)
        .args(["--tolerance", "1e-9"])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));

    // unknown job: exit 6
    let o = bin()
        .args(["status", "nope", "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(6), "{}", text(&o));
}

#[test]
fn invalid_scene_exits_2_with_pointers() {
    // locally: no server needed, every error listed by pointer
    let o = bin()
        .args(["submit", "cases/cavity-re100.json"])
        .args(["--set", "grid.nx=-3", "--set", "fluid.viscosity=\"x\""])
        .args(["--server", "http://127.0.0.1:9"])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("/grid/nx"), "{}", text(&o));
    assert!(err.contains("/fluid/viscosity"), "{}", text(&o));
}

#[test]
fn server_side_422_exits_2() {
    let srv = Srv::start(|c| c.max_cells = 100);
    let o = bin()
        .args(["submit", "cases/cavity-re100.json"])
        .args(sets(&[]))
        .args(["--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/grid"));
}

#[test]
fn unreachable_server_exits_4() {
    let port = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
        l.local_addr().expect("addr").port()
    };
    let url = format!("http://127.0.0.1:{port}");
    for args in [
        vec!["submit", "cases/cavity-re100.json", "--wait"],
        vec!["list"],
        vec!["status", "x"],
    ] {
        let o = bin()
            .args(&args)
            .args(["--server", &url])
            .output()
            .expect("spawn");
        assert_eq!(o.status.code(), Some(4), "{args:?}: {}", text(&o));
        assert!(String::from_utf8_lossy(&o.stderr).contains("cannot reach"));
    }
}

#[test]
fn token_401_exits_5() {
    let srv = Srv::start(|c| c.token = Some("s3cret".into()));
    for tok in [None, Some("wrong")] {
        let mut c = bin();
        c.args(["submit", "cases/cavity-re100.json"])
            .args(sets(&[]))
            .args(["--server", &srv.url]);
        if let Some(t) = tok {
            c.env("MLEMP_TOKEN", t);
        }
        let o = c.output().expect("spawn");
        assert_eq!(o.status.code(), Some(5), "{tok:?}: {}", text(&o));
        let o = bin()
            .args(["list", "--server", &srv.url])
            .output()
            .expect("spawn");
        assert_eq!(o.status.code(), Some(5), "{}", text(&o));
    }
    let o = bin()
        .args(["submit", "cases/cavity-re100.json"])
        .args(sets(&[]))
        .args([
            "--wait", "--quiet", "--server", &srv.url, "--token", "s3cret",
        ])
        .arg("--out")
        .arg(tempfile::tempdir().expect("tempdir").path())
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

#[test]
fn diverging_job_exits_1() {
    let srv = Srv::start(|_| {});
    let tmp = tempfile::tempdir().expect("tempdir");
    let o = bin()
        .args(["submit", "cases/cavity-re100.json"])
        .args(sets(&[
            "time={\"dt\":0.8}",
            "schemes.viscous=grid",
            "stop.t_end=50",
        ]))
        .args(["--wait", "--server", &srv.url, "--out"])
        .arg(tmp.path())
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("diverged"),
        "{}",
        text(&o)
    );
    assert!(no_control(&o.stdout) && no_control(&o.stderr));
}

/// A long job: 64x64 to t = 1000.
fn long_sets() -> Vec<String> {
    [
        "grid.nx=64",
        "grid.ny=64",
        "stop.t_end=1000",
        "stop.steady_tol=null",
    ]
    .iter()
    .flat_map(|s| ["--set".to_string(), s.to_string()])
    .collect()
}

/// Spawn `submit --wait` on a long job, wait for its first progress line, send SIGINT.
fn interrupt(srv: &Srv, extra: &[&str]) -> (Output, String) {
    let mut child = bin()
        .args(["submit", "cases/cavity-re100.json"])
        .args(long_sets())
        .args(["--wait", "--server", &srv.url])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let stdout = child.stdout.take().expect("stdout");
    let mut lines = BufReader::new(stdout).lines();
    let mut seen = String::new();
    let mut id = String::new();
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(60) {
        let Some(Ok(l)) = lines.next() else { break };
        seen.push_str(&l);
        seen.push('\n');
        if let Some(rest) = l.strip_prefix("submitted job ") {
            id = rest.split_whitespace().next().unwrap_or("").to_string();
        }
        if l.starts_with("step ") {
            break;
        }
    }
    assert!(!id.is_empty(), "no job id in: {seen}");
    // the websocket is open and the Ctrl-C handler installed once progress is printed
    std::thread::sleep(Duration::from_millis(300));
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(k.success());
    for l in lines.map_while(Result::ok) {
        seen.push_str(&l);
        seen.push('\n');
    }
    let mut o = child.wait_with_output().expect("wait");
    o.stdout = seen.into_bytes();
    (o, id)
}

#[test]
fn cancel_on_interrupt_exits_3() {
    let srv = Srv::start(|_| {});
    let (o, _id) = interrupt(&srv, &["--cancel-on-interrupt"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("cancel requested"));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cancelled"));
    assert!(no_control(&o.stdout) && no_control(&o.stderr));
}

/// The server stores job records as JSON; a `last` record whose `steady_residual` is NaN (before
/// the first steady window) is written as null and cannot be read back: GET /v1/jobs/{id} and
/// /files answered 500 for a job cancelled that early (fixed in core: null reads back as NaN).
#[test]
fn status_of_a_job_cancelled_before_its_first_steady_window() {
    let srv = Srv::start(|_| {});
    let (o, id) = interrupt(&srv, &["--cancel-on-interrupt"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let o = bin()
        .args(["status", &id, "--json", "--server", &srv.url])
        .output()
        .expect("spawn");
    let job: Value =
        serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", text(&o)));
    assert_eq!(job["status"], "cancelled");
}

#[test]
fn interrupt_on_non_tty_leaves_job_running_and_cancel_then_watch_exits_3() {
    let srv = Srv::start(|_| {});
    let (o, id) = interrupt(&srv, &[]);
    assert_eq!(o.status.code(), Some(130), "{}", text(&o));
    let o = bin()
        .args(["status", &id, "--json", "--server", &srv.url])
        .output()
        .expect("spawn");
    let job: Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(job["status"], "running", "{job}");
    let o = bin()
        .args(["cancel", &id, "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let o = bin()
        .args(["watch", &id, "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    assert!(no_control(&o.stdout) && no_control(&o.stderr));
}

#[test]
fn study_with_a_server_submits_every_variant_and_records_its_outcome() {
    let srv = Srv::start(|_| {});
    let tmp = tempfile::tempdir().expect("tempdir");
    // zip: (8^2, implicit viscous) succeeds, (16^2, explicit viscous at dt = 0.5) diverges
    let study = serde_json::json!({
        "name": "remote",
        "base": workspace().join("cases/cavity-re100.json"),
        "mode": "zip",
        "axes": [
            {"path": ["grid.nx", "grid.ny"], "values": [8, 16], "name": "n"},
            {"path": "schemes.viscous", "values": ["grid_implicit", "grid"]}
        ],
        "set": {"time.dt": 0.5, "stop.t_end": 10, "output.average_over": null,
                "stop.steady_tol": null}
    });
    let file = tmp.path().join("remote.json");
    std::fs::write(&file, study.to_string()).expect("write");
    let out = tmp.path().join("out");
    let o = bin()
        .arg("study")
        .arg(&file)
        .args(["--json", "--jobs", "2", "--server", &srv.url, "--out"])
        .arg(&out)
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let doc: Value = serde_json::from_slice(&o.stdout).expect("json");
    assert!(
        doc["runner"]
            .as_str()
            .is_some_and(|r| r.starts_with("server "))
    );
    let rows = doc["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 2, "{doc}");
    let (ok, bad) = (&rows[0], &rows[1]);
    assert_eq!(ok["status"], "succeeded", "{ok}");
    assert!(
        ok["error"].as_f64().is_some_and(|e| e > 0.0 && e < 1.0),
        "{ok}"
    );
    assert_eq!(ok["steps"], 20, "{ok}");
    assert!(ok["job"].as_str().is_some_and(|j| !j.is_empty()), "{ok}");
    // the server measures its solver pool's CPU time; peak memory of a job is not available
    assert!(
        ok["cpu_s"].is_null() || ok["cpu_s"].as_f64().is_some_and(|c| c >= 0.0),
        "{ok}"
    );
    assert!(ok["peak_rss_mib"].is_null(), "{ok}");
    assert!(out.join("runs/000/result.json").is_file());
    assert_eq!(bad["status"], "diverged", "{bad}");
    assert!(
        bad["message"]
            .as_str()
            .is_some_and(|m| m.contains("diverged")),
        "{bad}"
    );
    assert!(out.join("study.csv").is_file() && out.join("pareto.png").is_file());

    // a server that is not there: exit 4 before anything runs
    let port = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
        l.local_addr().expect("addr").port()
    };
    let o = bin()
        .arg("study")
        .arg(&file)
        .args(["--server", &format!("http://127.0.0.1:{port}"), "--out"])
        .arg(tmp.path().join("none"))
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(4), "{}", text(&o));
    assert!(
        !tmp.path().join("none").exists(),
        "nothing written without a server"
    );
}

#[test]
fn delete_of_an_unfinished_job_is_refused_with_the_way_out() {
    // DELETE removes finished jobs only: a queued or running job answers 409. The job runs
    // to t = 1e4 (320,000 steps of the 16^2 grid): still running when the delete comes, however
    // fast the machine (a t_end of 0.5 finished first on an idle one)
    let srv = Srv::start(|_| {});
    let o = bin()
        .args(["submit", "cases/cavity-re100.json"])
        .args(sets(&["stop.t_end=10000"]))
        .args(["--quiet", "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let id = String::from_utf8_lossy(&o.stdout).trim().to_string();
    let o = bin()
        .args(["delete", &id, "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(6), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains(&format!("cancel it first with `mlemp-client cancel {id}`")),
        "{}",
        text(&o)
    );
    let o = bin()
        .args(["cancel", &id, "--server", &srv.url])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}
