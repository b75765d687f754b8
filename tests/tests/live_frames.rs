//! Live field frames over the websocket: what a subscriber receives, and (ignored, run by hand
//! with `--ignored --nocapture`) what frames cost the solver and the server.

use futures_util::{SinkExt, StreamExt};
use mlemp_core::{Monitor, Scene, Simulation};
use mlemp_server::jobs::frames::{Encoding, FieldKind, Frame, FrameRequest, Frames};
use mlemp_tests::{TestServer, cavity};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;

/// The header of a binary frame: (step, t, nx, ny, name, min, max, encoding).
fn header(b: &[u8]) -> (u64, f64, u32, u32, String, f32, f32, u8) {
    let u32_at = |o: usize| u32::from_le_bytes(b[o..o + 4].try_into().unwrap());
    let f32_at = |o: usize| f32::from_le_bytes(b[o..o + 4].try_into().unwrap());
    let len = b[5] as usize;
    (
        u64::from_le_bytes(b[8..16].try_into().unwrap()),
        f64::from_le_bytes(b[16..24].try_into().unwrap()),
        u32_at(24),
        u32_at(28),
        String::from_utf8(b[48..48 + len].to_vec()).unwrap(),
        f32_at(32),
        f32_at(36),
        b[4],
    )
}

fn long_cavity(n: usize) -> serde_json::Value {
    let mut s = cavity(n, 1e4);
    s["output"]["every"] = serde_json::json!(10);
    s
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_subscriber_gets_throttled_binary_frames_of_the_field_it_asks_for_and_can_switch() {
    let srv = TestServer::start().await;
    let id = srv.submit_ok(&long_cavity(24)).await;
    let url = format!(
        "{}/v1/jobs/{id}/events?frames=speed&encoding=f32&every_steps=5",
        srv.ws_base
    );
    let (mut ws, _) = tokio_tungstenite::connect_async(url).await.unwrap();
    let mut frames = Vec::new();
    while frames.len() < 4 {
        match tokio::time::timeout(Duration::from_secs(60), ws.next())
            .await
            .expect("a message within 60 s")
            .unwrap()
            .unwrap()
        {
            Message::Binary(b) => frames.push(b),
            Message::Text(_) => {}
            m => panic!("unexpected {m:?}"),
        }
    }
    let mut last_step = None;
    for b in &frames {
        let (step, t, nx, ny, name, min, max, enc) = header(b);
        assert_eq!((nx, ny, name.as_str(), enc), (24, 24, "speed", 0));
        assert_eq!(b.len(), 56 + 4 * 24 * 24);
        assert!(t > 0.0 && min >= 0.0 && max > min, "{t} {min} {max}");
        if let Some(s0) = last_step {
            assert!(
                step >= s0 + 5,
                "frames at steps {s0} and {step}: fewer than 5 apart"
            );
        }
        last_step = Some(step);
    }
    // switch to u8 vorticity with a text message
    ws.send(Message::text(
        r#"{"frames": {"field": "vorticity", "encoding": "u8", "every_ms": 20}}"#,
    ))
    .await
    .unwrap();
    let t0 = Instant::now();
    loop {
        assert!(t0.elapsed() < Duration::from_secs(30), "no vorticity frame");
        if let Message::Binary(b) = ws.next().await.unwrap().unwrap() {
            let (_, _, _, _, name, min, max, enc) = header(&b);
            if name == "vorticity" {
                assert_eq!(enc, 1);
                assert_eq!(b.len(), 48 + 12 + 24 * 24);
                assert!(min < 0.0 && max > 0.0, "vorticity {min}..{max}");
                break;
            }
        }
    }
    // a bad request closes with 1008 and names the parameter
    ws.send(Message::text(r#"{"frames": {"field": "temperature"}}"#))
        .await
        .unwrap();
    let t0 = Instant::now();
    loop {
        assert!(t0.elapsed() < Duration::from_secs(30), "no close");
        if let Message::Close(Some(f)) = ws.next().await.unwrap().unwrap() {
            assert_eq!(u16::from(f.code), 1008);
            assert!(f.reason.as_str().starts_with("frames:"), "{}", f.reason);
            break;
        }
    }
    let r = srv
        .http
        .post(srv.url(&format!("/v1/jobs/{id}/cancel")))
        .send()
        .await
        .unwrap();
    assert!(r.status().is_success(), "{}", r.status());
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bad_frame_query_is_a_400_naming_the_parameter() {
    let srv = TestServer::start().await;
    let id = srv.submit_ok(&long_cavity(8)).await;
    let url = format!(
        "{}/v1/jobs/{id}/events?frames=speed&every_ms=1",
        srv.ws_base
    );
    match tokio_tungstenite::connect_async(url).await {
        Err(tokio_tungstenite::tungstenite::Error::Http(r)) => {
            assert_eq!(r.status().as_u16(), 400);
            let body: serde_json::Value =
                serde_json::from_slice(r.body().as_deref().unwrap_or_default()).unwrap();
            assert_eq!(body["code"], "invalid_query");
            assert!(body["detail"].as_str().unwrap().starts_with("every_ms:"));
        }
        other => panic!("expected a 400, got {other:?}"),
    }
    let _ = srv
        .http
        .post(srv.url(&format!("/v1/jobs/{id}/cancel")))
        .send()
        .await;
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_browser_websocket_authenticates_with_the_token_subprotocol_only() {
    let token = "s3cr3t/+=";
    let srv = TestServer::start_with(|c| c.token = Some(token.into())).await;
    let r = srv
        .http
        .post(srv.url("/v1/jobs"))
        .bearer_auth(token)
        .json(&long_cavity(8))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 202);
    let id = r.json::<serde_json::Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let url = format!("{}/v1/jobs/{id}/events", srv.ws_base);
    let with = |protocols: &str| {
        let mut req = url.as_str().into_client_request().unwrap();
        req.headers_mut()
            .insert("sec-websocket-protocol", protocols.parse().unwrap());
        req
    };
    // base64url("s3cr3t/+=") = czNjcjN0Lys9
    let (ws, resp) = tokio_tungstenite::connect_async(with("mlemp.v1, mlemp.bearer.czNjcjN0Lys9"))
        .await
        .expect("the token subprotocol is accepted");
    assert_eq!(resp.headers()["sec-websocket-protocol"], "mlemp.v1");
    drop(ws);
    for bad in ["mlemp.v1, mlemp.bearer.d3Jvbmc", "mlemp.v1"] {
        match tokio_tungstenite::connect_async(with(bad)).await {
            Err(tokio_tungstenite::tungstenite::Error::Http(r)) => {
                assert_eq!(r.status().as_u16(), 401, "{bad}")
            }
            other => panic!("{bad}: expected 401, got {other:?}"),
        }
    }
    let _ = srv
        .http
        .post(srv.url(&format!("/v1/jobs/{id}/cancel")))
        .bearer_auth(token)
        .send()
        .await;
    srv.stop().await;
}

/// Runs `steps` steps; with `frames`, offers a frame after each (as the job worker does) and
/// sums the time spent in `offer`.
struct Offering<'a> {
    frames: Option<&'a Frames>,
    steps: u64,
    done: u64,
    offer_s: f64,
    rendered: u64,
}

impl Monitor for Offering<'_> {
    fn cancelled(&mut self) -> bool {
        self.done >= self.steps
    }
    fn after_step(&mut self, sim: &Simulation) {
        self.done += 1;
        if let Some(f) = self.frames {
            let t0 = Instant::now();
            let mut rendered = false;
            let c = sim.clock();
            f.offer(c.iteration, |wanted| {
                rendered = true;
                Frame::render(c.iteration, c.time, sim.grid_info(), wanted, |k| {
                    sim.field(k)
                })
            });
            self.offer_s += t0.elapsed().as_secs_f64();
            self.rendered += u64::from(rendered);
        }
    }
}

/// Measured on 256 x 256 with a subscriber asking for one frame per second: the solver's time
/// in frame rendering as a share of its run time (must be < 2%; the frame budget
/// `MAX_SOLVER_SHARE` lowers the rate when a render is expensive), the frame rate it got, and
/// the step time with and without the subscriber, interleaved to share the machine's load.
#[test]
#[ignore = "measurement: 256x256 cavity, about a minute"]
fn frames_asked_at_one_per_second_cost_a_256_solver_under_2_percent() {
    let scene = Scene::from_value(&long_cavity(256)).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    pool.install(|| {
        let frames = Arc::new(Frames::default());
        let mut sim = Simulation::new(&scene).unwrap();
        let steps = 15;
        let quiet = |steps| Offering { frames: None, steps, done: 0, offer_s: 0.0, rendered: 0 };
        sim.run(&mut quiet(3)); // warm-up
        let t0 = Instant::now();
        let mut f = sim.fields();
        for _ in 1..5 {
            f = sim.fields();
        }
        let fields_ms = 1e3 * t0.elapsed().as_secs_f64() / 5.0;
        let t0 = Instant::now();
        for _ in 0..5 {
            drop(Frame::from_fields(&f));
        }
        let convert_ms = 1e3 * t0.elapsed().as_secs_f64() / 5.0;
        let c = sim.clock();
        let mut one_ms = [0.0; 5];
        for kind in FieldKind::ALL {
            let t0 = Instant::now();
            for _ in 0..5 {
                drop(Frame::render(c.iteration, c.time, sim.grid_info(), &[kind], |k| sim.field(k)));
            }
            one_ms[kind as usize] = 1e3 * t0.elapsed().as_secs_f64() / 5.0;
        }
        let frame = Frame::from_fields(&f);
        let t0 = Instant::now();
        for _ in 0..5 {
            drop(mlemp_server::jobs::frames::encode(
                &frame,
                FieldKind::Speed,
                frame.values(FieldKind::Speed).unwrap(),
                Encoding::U8,
            ));
        }
        let encode_ms = 1e3 * t0.elapsed().as_secs_f64() / 5.0;
        println!(
            "256x256: Simulation::fields() (all five) {fields_ms:.2} ms, conversion to f32 {convert_ms:.2} ms; one field rendered alone (u, v, p, speed, vorticity): {:.2?} ms; u8 encoding (subscriber side) {encode_ms:.2} ms",
            one_ms
        );
        let (mut plain, mut with, mut offer, mut rendered, mut sent) = (0.0, 0.0, 0.0, 0, 0);
        for _ in 0..3 {
            let t0 = Instant::now();
            sim.run(&mut quiet(steps));
            plain += t0.elapsed().as_secs_f64();
            let sub = frames.subscribe(FrameRequest {
                field: FieldKind::Speed,
                encoding: Encoding::U8,
                every_steps: None,
                every_ms: Some(1000),
            });
            // the subscriber side (encoding, sending) runs on another thread, as in the server
            let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
            let reader = {
                let stop = stop.clone();
                std::thread::spawn(move || read_until(sub, &stop))
            };
            let mut m = Offering { frames: Some(&frames), steps, done: 0, offer_s: 0.0, rendered: 0 };
            let t0 = Instant::now();
            sim.run(&mut m);
            with += t0.elapsed().as_secs_f64();
            offer += m.offer_s;
            rendered += m.rendered;
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
            sent += reader.join().unwrap();
        }
        let n = 3.0 * steps as f64;
        let (ms_plain, ms_with) = (1e3 * plain / n, 1e3 * with / n);
        let share = offer / with;
        let render_ms = 1e3 * offer / rendered.max(1) as f64;
        println!(
            "256x256, 1 thread: step {ms_plain:.1} ms without a subscriber, {ms_with:.1} ms with one asking 1 frame/s ({:+.1}%); {rendered} frames rendered in {with:.1} s ({:.2} frames/s; {sent} encoded and read), {render_ms:.2} ms each; time in offer = {:.3}% of the run",
            100.0 * (ms_with / ms_plain - 1.0),
            rendered as f64 / with,
            100.0 * share
        );
        // asked for 1 frame/s: the budget must not hold it back any more (it did at 0.53/s
        // when a render was all five fields)
        assert!(
            rendered as f64 / with >= 0.8,
            "{rendered} frames in {with:.1} s: the rate asked for was not reached"
        );
        assert!(share < 0.02, "frames took {:.2}% of the solver's time", 100.0 * share);
    });

    fn read_until(
        mut sub: mlemp_server::jobs::frames::FrameSubscription,
        stop: &std::sync::atomic::AtomicBool,
    ) -> usize {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        rt.block_on(async {
            let mut n = 0;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                if let Ok(Some(_)) =
                    tokio::time::timeout(Duration::from_millis(100), sub.next()).await
                {
                    n += 1;
                }
            }
            n
        })
    }
}

/// VmRSS and VmHWM of this process (the in-process server and its clients), kB.
fn rss_kb() -> (u64, u64) {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let get = |k: &str| {
        s.lines()
            .find(|l| l.starts_with(k))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    };
    (get("VmRSS:"), get("VmHWM:"))
}

/// CPU seconds (user + system) of this process's threads: (the solver thread `mlemp-w0-t0`,
/// all threads), from /proc.
fn cpu_s() -> (f64, f64) {
    let stat = |path: &std::path::Path| -> f64 {
        let s = std::fs::read_to_string(path).unwrap_or_default();
        let rest = s.rfind(')').map_or("", |k| &s[k + 2..]);
        let f: Vec<&str> = rest.split_whitespace().collect();
        let tick = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
        (tick(11) + tick(12)) / 100.0
    };
    let mut solver = 0.0;
    for e in std::fs::read_dir("/proc/self/task")
        .into_iter()
        .flatten()
        .flatten()
    {
        let comm = std::fs::read_to_string(e.path().join("comm")).unwrap_or_default();
        if comm.trim() == "mlemp-w0-t0" {
            solver = stat(&e.path().join("stat"));
        }
    }
    (solver, stat(std::path::Path::new("/proc/self/stat")))
}

/// Over `secs` of a running job: mean wall ms per step (from its progress), the solver
/// thread's CPU ms per step, and the CPU share (of one core) of every other thread.
async fn step_ms(srv: &TestServer, id: &str, secs: u64) -> (f64, f64, f64) {
    let s0 = srv.job(id).await["progress"]["step"].as_u64().unwrap();
    let (c0, all0) = cpu_s();
    let t0 = Instant::now();
    tokio::time::sleep(Duration::from_secs(secs)).await;
    let s1 = srv.job(id).await["progress"]["step"].as_u64().unwrap();
    let (c1, all1) = cpu_s();
    let wall = t0.elapsed().as_secs_f64();
    let steps = (s1 - s0).max(1) as f64;
    (
        1e3 * wall / steps,
        1e3 * (c1 - c0) / steps,
        ((all1 - all0) - (c1 - c0)) / wall,
    )
}

/// 50 browser-style subscribers (frames of speed, u8, every 500 ms, as the job page asks; 10
/// of them never read, like a stalled tab) on one 128x128 run: step time against none, RSS.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "measurement: about two minutes"]
async fn fifty_subscribers_keep_the_solver_step_cost_within_5_percent_and_the_rss_bounded() {
    let srv = TestServer::start_with(|c| c.threads = Some(1)).await;
    let id = srv.submit_ok(&long_cavity(128)).await;
    srv.wait_for(&id, &["running"], 60).await;
    tokio::time::sleep(Duration::from_secs(3)).await;
    let window = 10;
    let url = format!(
        "{}/v1/jobs/{id}/events?frames=speed&encoding=u8&every_ms=500",
        srv.ws_base
    );
    let received = Arc::new(std::sync::atomic::AtomicU64::new(0));
    let (mut none, mut fifty, mut rss) = (Vec::new(), Vec::new(), Vec::new());
    let (rss_start, _) = rss_kb();
    for _round in 0..3 {
        none.push(step_ms(&srv, &id, window).await);
        let mut clients = Vec::new();
        for k in 0..50 {
            let (ws, _) = tokio_tungstenite::connect_async(url.as_str())
                .await
                .unwrap();
            let received = received.clone();
            clients.push(tokio::spawn(async move {
                let mut ws = ws;
                if k < 10 {
                    // a stalled tab: keeps the connection, never reads
                    tokio::time::sleep(Duration::from_secs(3600)).await;
                }
                while let Some(Ok(m)) = ws.next().await {
                    if let Message::Binary(b) = m {
                        received.fetch_add(b.len() as u64, std::sync::atomic::Ordering::Relaxed);
                    }
                }
            }));
        }
        tokio::time::sleep(Duration::from_secs(1)).await;
        fifty.push(step_ms(&srv, &id, window).await);
        rss.push(rss_kb().0);
        for c in &clients {
            c.abort();
        }
        tokio::time::sleep(Duration::from_secs(1)).await;
    }
    let mean = |v: &[(f64, f64, f64)], k: usize| {
        v.iter().map(|x| [x.0, x.1, x.2][k]).sum::<f64>() / v.len() as f64
    };
    let (none_ms, with) = (mean(&none, 0), mean(&fifty, 0));
    let (none_cpu, with_cpu) = (mean(&none, 1), mean(&fifty, 1));
    let (none_rest, with_rest) = (mean(&none, 2), mean(&fifty, 2));
    let mb = received.load(std::sync::atomic::Ordering::Relaxed) as f64 / 1e6;
    println!(
        "128x128, 1 solver thread, {window} s windows interleaved, (wall ms/step, solver CPU ms/step, other threads' CPU in cores): no subscriber {none:.2?}, 50 subscribers {fifty:.2?}; means: wall {none_ms:.2} / {with:.2} ms ({:+.1}%), solver CPU {none_cpu:.2} / {with_cpu:.2} ms ({:+.1}%), other threads {none_rest:.2} / {with_rest:.2} cores; {mb:.1} MB of frames read by the 40 reading clients; VmRSS {rss_start} kB at the start, {rss:?} kB at the end of each 50-subscriber window",
        100.0 * (with / none_ms - 1.0),
        100.0 * (with_cpu / none_cpu - 1.0)
    );
    let rss2 = *rss.last().unwrap();
    let rss0 = rss_start;
    let _ = srv
        .http
        .post(srv.url(&format!("/v1/jobs/{id}/cancel")))
        .send()
        .await;
    srv.stop().await;
    assert!(mb > 1.0, "the subscribers received only {mb} MB");
    // The step's own cost is the solver thread's CPU time per step: on a shared machine the
    // wall time per step swings more between the quiet windows than the effect measured here
    // (53.5-72.5 ms per step on the project's 2-core machine), so the wall figures are printed,
    // the CPU figures asserted.
    assert!(
        with_cpu < 1.05 * none_cpu,
        "solver CPU {with_cpu:.2} ms per step with 50 subscribers against {none_cpu:.2} ms"
    );
    assert!(
        with_rest < 0.1,
        "the websocket side took {with_rest:.2} cores"
    );
    // bounded: no growth from one 50-subscriber window to the next, and a fixed ceiling
    let rss1 = rss[rss.len() - 2];
    assert!(
        rss2 < rss1 + 8 * 1024,
        "RSS still growing: {rss1} -> {rss2} kB"
    );
    assert!(rss2 < rss0 + 64 * 1024, "RSS grew from {rss0} to {rss2} kB");
}
