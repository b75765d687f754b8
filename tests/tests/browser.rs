//! The web app in a real browser: Debian's `chromium`, headless, driven over WebDriver
//! (`chromedriver`, through `fantoccini`), against a server started in this process.
//!
//! Never skipped: without chromium and chromedriver the tests fail and say how to install
//! them (`.ci/run` does, or `apt-get install -y chromium chromium-driver`). Screenshots go to
//! `target/browser-test/` and are decoded and checked for content (distinct colours). Every
//! page's collected console errors (`window.__mlempErrors`, filled by `/assets/errors.js`)
//! must be empty.

use fantoccini::{Client, ClientBuilder, Locator};
use mlemp_tests::TestServer;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const INSTALL: &str = "the browser tests need Debian's chromium and chromium-driver: run .ci/run, or `apt-get install -y chromium chromium-driver`";

/// One browser test at a time (each starts its own chromium; the machine is small).
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn run(test: impl std::future::Future<Output = ()>) {
    let _guard = SERIAL
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime")
        .block_on(test);
}

fn find(names: &[&str]) -> Option<PathBuf> {
    for n in names {
        let p = Path::new(n);
        if p.is_absolute() && p.exists() {
            return Some(p.to_path_buf());
        }
        let paths = std::env::var_os("PATH").unwrap_or_default();
        for dir in std::env::split_paths(&paths) {
            let c = dir.join(n);
            if c.is_file() {
                return Some(c);
            }
        }
    }
    None
}

/// Where screenshots go: `target/browser-test/` of the workspace.
fn out_dir() -> PathBuf {
    let d = mlemp_tests::workspace().join("target/browser-test");
    std::fs::create_dir_all(&d).expect("target/browser-test");
    d
}

/// chromedriver on a free port plus a headless chromium session; both end on drop.
struct Browser {
    client: Client,
    driver: Child,
    _profile: tempfile::TempDir,
}

impl Browser {
    async fn start(width: u32, height: u32) -> Browser {
        let chromium = find(&["/usr/lib/chromium/chromium", "chromium", "chromium-browser"])
            .unwrap_or_else(|| panic!("chromium not found. {INSTALL}"));
        let driver_bin =
            find(&["chromedriver"]).unwrap_or_else(|| panic!("chromedriver not found. {INSTALL}"));
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a free port")
            .port();
        let driver = Command::new(&driver_bin)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}. {INSTALL}", driver_bin.display()));
        let profile = tempfile::tempdir().expect("profile dir");
        let caps = json!({
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": chromium,
                "args": [
                    "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                    "--disable-background-networking", "--disable-extensions",
                    "--no-first-run", "--no-default-browser-check",
                    format!("--user-data-dir={}", profile.path().display()),
                    format!("--window-size={width},{height}"),
                ]
            }
        });
        let caps = match caps {
            Value::Object(m) => m,
            _ => unreachable!(),
        };
        let url = format!("http://127.0.0.1:{port}");
        let t0 = Instant::now();
        let client = loop {
            let mut b =
                ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new());
            b.capabilities(caps.clone());
            match b.connect(&url).await {
                Ok(c) => break c,
                Err(e) if t0.elapsed() < Duration::from_secs(30) => {
                    let _ = e;
                    tokio::time::sleep(Duration::from_millis(200)).await;
                }
                Err(e) => panic!(
                    "no WebDriver session from {}: {e}. {INSTALL}",
                    driver_bin.display()
                ),
            }
        };
        client
            .set_window_size(width, height)
            .await
            .expect("window size");
        Browser {
            client,
            driver,
            _profile: profile,
        }
    }

    async fn js(&self, script: &str) -> Value {
        self.client
            .execute(script, vec![])
            .await
            .unwrap_or_else(|e| panic!("script `{script}` failed: {e}"))
    }

    /// Wait until `script` (an expression) is truthy; its value.
    async fn until(&self, what: &str, script: &str, timeout: Duration) -> Value {
        let t0 = Instant::now();
        loop {
            let v = self.js(&format!("return ({script});")).await;
            let ok = match &v {
                Value::Null | Value::Bool(false) => false,
                Value::String(s) => !s.is_empty(),
                Value::Number(n) => n.as_f64() != Some(0.0),
                _ => true,
            };
            if ok {
                return v;
            }
            if t0.elapsed() > timeout {
                let errors = self.js("return window.__mlempErrors || [];").await;
                let status = self
                    .js("var s = document.getElementById('status'); return s ? s.textContent : null;")
                    .await;
                panic!(
                    "timed out after {timeout:?} waiting for {what} (`{script}`); status {status}, page errors {errors}"
                );
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    async fn no_page_errors(&self) {
        let errors = self.js("return window.__mlempErrors;").await;
        assert_eq!(
            errors,
            json!([]),
            "console errors on {}",
            self.client
                .current_url()
                .await
                .map(|u| u.to_string())
                .unwrap_or_default()
        );
    }

    /// Save a screenshot under target/browser-test/ and return the number of distinct colours.
    async fn screenshot(&self, name: &str) -> usize {
        let png = self.client.screenshot().await.expect("screenshot");
        let path = out_dir().join(name);
        std::fs::write(&path, &png).expect("write screenshot");
        distinct_colours(&png)
    }

    async fn close(mut self) {
        let _ = self.client.clone().close().await;
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.driver.kill();
    }
}

/// Distinct RGB colours of a PNG (a blank page has one or two).
fn distinct_colours(png_bytes: &[u8]) -> usize {
    let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = decoder.read_info().expect("PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("PNG size")];
    let info = reader.next_frame(&mut buf).expect("PNG data");
    let channels = info.color_type.samples();
    let mut seen = std::collections::HashSet::new();
    for px in buf[..info.buffer_size()].chunks(channels) {
        seen.insert((px[0], px[1], px[2]));
    }
    seen.len()
}

/// Fill the first override row with `path` = `value`, adding rows as needed.
async fn set_override(b: &Browser, index: usize, path: &str, value: &str) {
    let rows = b
        .js("return document.querySelectorAll('.override').length;")
        .await;
    if rows.as_u64().unwrap_or(0) as usize <= index {
        b.client
            .find(Locator::Id("add-override"))
            .await
            .expect("add override button")
            .click()
            .await
            .expect("click add override");
    }
    let p = b
        .client
        .find(Locator::Css(&format!(
            ".override:nth-of-type({}) .ovr-path",
            index + 1
        )))
        .await
        .expect("override path input");
    p.send_keys(path).await.expect("type path");
    let v = b
        .client
        .find(Locator::Css(&format!(
            ".override:nth-of-type({}) .ovr-value",
            index + 1
        )))
        .await
        .expect("override value input");
    v.send_keys(value).await.expect("type value");
}

async fn open_home(b: &Browser, srv: &TestServer) {
    b.client.goto(&srv.url("/")).await.expect("open /");
    b.until(
        "the shipped cases in the form",
        "document.querySelectorAll('#case option').length > 0 && document.getElementById('case').value",
        Duration::from_secs(20),
    )
    .await;
}

async fn click(b: &Browser, id: &str) {
    b.client
        .find(Locator::Id(id))
        .await
        .unwrap_or_else(|e| panic!("#{id}: {e}"))
        .click()
        .await
        .unwrap_or_else(|e| panic!("click #{id}: {e}"));
}

/// The canvas as a data URL and the step of the frame on it.
async fn canvas_state(b: &Browser) -> (String, u64) {
    let v = b
        .js("var c = document.getElementById('field-canvas'); return [c.toDataURL(), Number(c.dataset.step || -1)];")
        .await;
    (
        v[0].as_str().unwrap_or_default().to_string(),
        v[1].as_u64().unwrap_or(0),
    )
}

#[test]
fn the_quick_start_cavity_runs_live_in_the_page_and_ends_with_probe_plots() {
    run(async {
        let srv = TestServer::start().await;
        let b = Browser::start(1280, 800).await;
        open_home(&b, &srv).await;
        assert_eq!(
            b.js("return document.getElementById('case').value;").await,
            "cavity",
            "the quick-start cavity is the form's default"
        );
        click(&b, "submit").await;
        b.until(
            "the job page",
            "/^\\/jobs\\/j/.test(location.pathname)",
            Duration::from_secs(20),
        )
        .await;
        // the live field: a first frame, then a later one that looks different
        b.until(
            "a first field frame",
            "Number(document.getElementById('field-canvas').dataset.frames || 0) >= 1",
            Duration::from_secs(60),
        )
        .await;
        let (img1, step1) = canvas_state(&b).await;
        let residual1 = b
            .until(
                "residual points",
                "Number(document.getElementById('plot-residual').dataset.points || 0)",
                Duration::from_secs(60),
            )
            .await
            .as_u64()
            .unwrap_or(0);
        b.until(
            "a second field frame",
            &format!("Number(document.getElementById('field-canvas').dataset.step) > {step1}"),
            Duration::from_secs(60),
        )
        .await;
        let (img2, step2) = canvas_state(&b).await;
        assert!(step2 > step1);
        assert_ne!(
            img1, img2,
            "the canvas of step {step2} equals that of step {step1}"
        );
        let running_colours = b.screenshot("running-cavity.png").await;
        assert!(
            running_colours > 50,
            "running-cavity.png has only {running_colours} colours"
        );
        b.until(
            "more residual points",
            &format!(
                "Number(document.getElementById('plot-residual').dataset.points) > {residual1}"
            ),
            Duration::from_secs(120),
        )
        .await;
        b.until(
            "the final state",
            "document.getElementById('status').dataset.status === 'succeeded'",
            Duration::from_secs(300),
        )
        .await;
        // the probe plots against Ghia et al. (1982): both centrelines, run and reference
        let probes = b
            .until(
                "the probe plots",
                "(function(){ var c = document.querySelectorAll('#probes canvas'); var ok = c.length === 2; c.forEach(function(x){ ok = ok && Number(x.dataset.points) > 100 && Number(x.dataset.referencePoints) > 10; }); return ok ? c.length : 0; })()",
                Duration::from_secs(30),
            )
            .await;
        assert_eq!(probes, 2);
        let files = b
            .until(
                "the run directory links",
                "document.querySelectorAll('#run-files a').length",
                Duration::from_secs(20),
            )
            .await;
        assert!(files.as_u64().unwrap_or(0) >= 7, "{files} run files listed");
        assert!(b.screenshot("finished-cavity.png").await > 50);
        b.no_page_errors().await;
        // a narrow window: one column, nothing wider than the window
        b.client.set_window_size(400, 900).await.expect("narrow");
        b.client.refresh().await.expect("reload");
        b.until(
            "the finished job page, narrow",
            "document.getElementById('status').dataset.status === 'succeeded' && document.querySelectorAll('#probes canvas').length === 2",
            Duration::from_secs(30),
        )
        .await;
        let overflow = b
            .js("return document.documentElement.scrollWidth - window.innerWidth;")
            .await;
        assert!(
            overflow.as_i64().unwrap_or(1) <= 0,
            "the narrow page scrolls sideways by {overflow} px"
        );
        assert!(b.screenshot("finished-cavity-narrow.png").await > 50);
        b.no_page_errors().await;
        // the job list shows it, with a link to the bookmarkable job page
        open_home(&b, &srv).await;
        b.until(
            "the job in the list",
            "document.querySelector('#jobs tbody tr[data-status=succeeded] a[href^=\"/jobs/j\"]')",
            Duration::from_secs(10),
        )
        .await;
        assert!(b.screenshot("job-list-narrow.png").await > 10);
        b.no_page_errors().await;
        b.close().await;
        srv.stop().await;
    });
}

#[test]
fn an_invalid_override_submitted_by_keyboard_shows_its_error_next_to_the_field_it_names() {
    run(async {
        let srv = TestServer::start().await;
        let b = Browser::start(1280, 800).await;
        open_home(&b, &srv).await;
        set_override(&b, 0, "grid.nx", "0").await;
        set_override(&b, 1, "fluid.viscosity", "-1").await;
        // every form control has a label
        let unlabelled = b
            .js("return Array.from(document.querySelectorAll('input, select')).filter(function (e) { return e.labels.length === 0 && !e.getAttribute('aria-label'); }).map(function (e) { return e.id || e.name; });")
            .await;
        assert_eq!(unlabelled, json!([]), "inputs without a label");
        // submitted from the keyboard: Enter in the last value field
        b.client
            .find(Locator::Css(".override:nth-of-type(2) .ovr-value"))
            .await
            .expect("second override value")
            .send_keys("\u{E007}")
            .await
            .expect("press Enter");
        let nx = b
            .until(
                "the error next to grid.nx",
                "document.querySelector('.override[data-pointer=\"/grid/nx\"] .field-error').textContent",
                Duration::from_secs(20),
            )
            .await;
        assert!(nx.as_str().unwrap_or_default().contains("/grid/nx"), "{nx}");
        let mu = b
            .until(
                "the error next to fluid.viscosity",
                "document.querySelector('.override[data-pointer=\"/fluid/viscosity\"] .field-error').textContent",
                Duration::from_secs(5),
            )
            .await;
        assert!(
            mu.as_str().unwrap_or_default().contains("/fluid/viscosity"),
            "{mu}"
        );
        // still on the form, the invalid value marked for assistive technology
        assert_eq!(b.js("return location.pathname;").await, "/");
        assert_eq!(
            b.js("return document.querySelectorAll('.ovr-value[aria-invalid=true]').length;")
                .await,
            2
        );
        assert!(b.screenshot("invalid-scene.png").await > 10);
        b.no_page_errors().await;
        b.close().await;
        srv.stop().await;
    });
}

#[test]
fn with_a_token_the_page_signs_in_watches_over_the_subprotocol_and_cancels() {
    run(async {
        let token = "s3cr3t/+= token";
        let srv = TestServer::start_with(|c| c.token = Some(token.into())).await;
        let b = Browser::start(1280, 800).await;
        b.client.goto(&srv.url("/")).await.expect("open /");
        b.until(
            "the login form",
            "!document.getElementById('login').hidden",
            Duration::from_secs(20),
        )
        .await;
        b.client
            .find(Locator::Id("token"))
            .await
            .expect("token input")
            .send_keys(token)
            .await
            .expect("type token");
        b.client
            .find(Locator::Css("#login button[type=submit]"))
            .await
            .expect("sign in button")
            .click()
            .await
            .expect("sign in");
        b.until(
            "the signed-in form",
            "document.getElementById('login').hidden && !document.getElementById('logout').hidden && document.getElementById('case').value",
            Duration::from_secs(20),
        )
        .await;
        // a run long enough to cancel: 64x64, no steady stop
        set_override(&b, 0, "grid", "{\"nx\": 64, \"ny\": 64}").await;
        set_override(&b, 1, "stop.steady_tol", "null").await;
        set_override(&b, 2, "stop.t_end", "1000").await;
        click(&b, "submit").await;
        b.until(
            "the job page",
            "/^\\/jobs\\/j/.test(location.pathname)",
            Duration::from_secs(20),
        )
        .await;
        // frames arrive over the websocket authenticated by the subprotocol
        b.until(
            "a field frame",
            "Number(document.getElementById('field-canvas').dataset.frames || 0) >= 1",
            Duration::from_secs(60),
        )
        .await;
        assert!(b.screenshot("running-64-token.png").await > 50);
        let url = b.js("return location.href;").await;
        assert!(!url.as_str().unwrap_or_default().contains("s3cr3t"));
        click(&b, "cancel").await;
        b.until(
            "the cancelled state",
            "document.getElementById('status').dataset.status === 'cancelled'",
            Duration::from_secs(60),
        )
        .await;
        assert_eq!(
            b.js("return document.getElementById('cancel').disabled;")
                .await,
            true
        );
        b.no_page_errors().await;
        b.close().await;
        srv.stop().await;
    });
}
