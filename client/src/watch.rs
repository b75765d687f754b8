//! Following a job's websocket events (`submit --wait`, `watch`): a progress bar on a terminal,
//! plain lines otherwise; Ctrl-C handling; downloading the run directory.

use crate::http::{Api, ApiError, clean, job_path, s};
use futures_util::StreamExt;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::Value;
use std::io::{IsTerminal, Write};
use std::path::Path;
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message;

/// What to do on Ctrl-C.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnInterrupt {
    /// Send DELETE and keep following until the job is cancelled.
    Cancel,
    /// Ask on a terminal; leave the job running elsewhere (or when the answer is no).
    Ask,
    /// Leave the job running.
    Detach,
}

/// How following ended.
pub enum Outcome {
    /// The job reached a final state (the job JSON).
    Final(Value),
    /// The user interrupted; the job keeps running.
    Detached,
}

/// Progress display: an indicatif bar on a terminal (stderr), otherwise plain lines on stdout
/// at most once a second (no control characters).
struct Display {
    bar: Option<ProgressBar>,
    quiet: bool,
    t_end: f64,
    first: Option<(Instant, f64)>,
    last_line: Option<Instant>,
    last_status: String,
}

fn fmt_eta(eta: Option<f64>) -> String {
    match eta {
        Some(e) if e.is_finite() && e >= 0.0 => {
            let e = e.round() as u64;
            if e >= 3600 {
                format!("{}h{:02}m", e / 3600, (e % 3600) / 60)
            } else if e >= 60 {
                format!("{}m{:02}s", e / 60, e % 60)
            } else {
                format!("{e}s")
            }
        }
        _ => "?".into(),
    }
}

impl Display {
    fn new(quiet: bool) -> Display {
        let tty = std::io::stderr().is_terminal() && !quiet;
        let bar = tty.then(|| {
            let b = ProgressBar::new(1000);
            b.set_style(
                ProgressStyle::with_template("{spinner} [{bar:30}] {percent:>3}% {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b.enable_steady_tick(Duration::from_millis(200));
            b
        });
        Display {
            bar,
            quiet,
            t_end: f64::NAN,
            first: None,
            last_line: None,
            last_status: String::new(),
        }
    }

    fn line(&self, text: &str) {
        if self.quiet {
            return;
        }
        match &self.bar {
            Some(b) => b.println(text),
            None => println!("{}", clean(text)),
        }
    }

    fn job(&mut self, job: &Value) {
        if let Some(t) = job.pointer("/progress/t_end").and_then(Value::as_f64) {
            self.t_end = t;
        }
        let st = s(job, "status").to_string();
        if st != self.last_status {
            let mut text = format!("job {} {st}", s(job, "id"));
            if let Some(r) = job.get("restart").filter(|r| !r.is_null()) {
                text.push_str(&format!(
                    " (restarted from {} at step {})",
                    r.get("from").and_then(Value::as_str).unwrap_or("?"),
                    r.get("step").and_then(Value::as_u64).unwrap_or(0)
                ));
            }
            self.line(&text);
            self.last_status = st;
        }
        if let Some(rec) = job.get("last").filter(|r| !r.is_null()) {
            self.record(rec, true);
        }
    }

    fn record(&mut self, rec: &Value, force: bool) {
        let f = |k: &str| rec.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN);
        let step = rec.get("step").and_then(Value::as_u64).unwrap_or(0);
        let t = f("t");
        let frac = if self.t_end > 0.0 {
            (t / self.t_end).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let now = Instant::now();
        let (t0, f0) = *self.first.get_or_insert((now, frac));
        let el = now.duration_since(t0).as_secs_f64();
        let eta = (frac > f0 && el >= 0.5).then(|| el * (1.0 - frac) / (frac - f0));
        let res = f("steady_residual");
        // no steady residual before the first averaging window
        let res = if res.is_finite() {
            format!("{res:.3e}")
        } else {
            "-".into()
        };
        let msg = format!(
            "step {step} t {t:.4}/{} eta {} residual {res} cfl {:.3}",
            self.t_end,
            fmt_eta(eta),
            f("cfl"),
        );
        if let Some(b) = &self.bar {
            b.set_position((frac * 1000.0) as u64);
            b.set_message(msg);
        } else if !self.quiet
            && (force
                || self
                    .last_line
                    .is_none_or(|l| l.elapsed() >= Duration::from_secs(1)))
        {
            self.last_line = Some(now);
            println!(
                "step {step} t {t:.4}/{} ({:.1}%) eta {} residual {res} cfl {:.3}",
                self.t_end,
                100.0 * frac,
                fmt_eta(eta),
                f("cfl"),
            );
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Ask "cancel?" on the terminal; true for yes.
async fn ask_cancel(id: &str, bar: Option<&ProgressBar>) -> bool {
    let prompt = format!("\ninterrupted: cancel job {id}? [y/N] ");
    let ask = move || {
        eprint!("{prompt}");
        let _ = std::io::stderr().flush();
        let mut line = String::new();
        if std::io::stdin().read_line(&mut line).is_err() {
            return false;
        }
        matches!(line.trim().to_ascii_lowercase().as_str(), "y" | "yes")
    };
    if let Some(b) = bar {
        b.disable_steady_tick();
    }
    let yes = tokio::task::spawn_blocking(ask).await.unwrap_or(false);
    if let Some(b) = bar {
        b.enable_steady_tick(Duration::from_millis(200));
    }
    yes
}

fn is_final(job: &Value) -> bool {
    matches!(s(job, "status"), "succeeded" | "failed" | "cancelled")
}

/// Follow job `id` until it reaches a final state (reconnecting if the socket drops early).
pub async fn follow(
    api: &Api,
    id: &str,
    on_interrupt: OnInterrupt,
    quiet: bool,
) -> Result<Outcome, ApiError> {
    let mut disp = Display::new(quiet);
    let res = follow_inner(api, id, on_interrupt, &mut disp).await;
    disp.finish();
    res
}

async fn follow_inner(
    api: &Api,
    id: &str,
    on_interrupt: OnInterrupt,
    disp: &mut Display,
) -> Result<Outcome, ApiError> {
    let mut sig = Box::pin(tokio::signal::ctrl_c());
    let mut cancelling = false;
    let mut drops = 0u32;
    loop {
        let mut ws = api.events(id).await?;
        loop {
            tokio::select! {
                msg = ws.next() => {
                    let text = match msg {
                        Some(Ok(Message::Text(t))) => t.to_string(),
                        Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                        Some(Ok(_)) => continue,
                    };
                    let ev: Value = serde_json::from_str(&text).map_err(|e| {
                        ApiError::Other(format!("bad event from the server: {e}"))
                    })?;
                    match ev.get("type").and_then(Value::as_str) {
                        Some("snapshot") => {
                            if let Some(job) = ev.get("job") {
                                disp.job(job);
                                if is_final(job) {
                                    return Ok(Outcome::Final(job.clone()));
                                }
                            }
                        }
                        Some("record") => {
                            if let Some(r) = ev.get("record") {
                                disp.record(r, false);
                            }
                        }
                        Some("state") => {
                            if let Some(job) = ev.get("job") {
                                disp.job(job);
                                if is_final(job) {
                                    return Ok(Outcome::Final(job.clone()));
                                }
                            }
                        }
                        _ => {}
                    }
                }
                r = &mut sig => {
                    sig = Box::pin(tokio::signal::ctrl_c());
                    if r.is_err() {
                        continue;
                    }
                    let cancel = if cancelling {
                        // a second Ctrl-C while waiting for the cancellation: stop waiting
                        disp.line(&format!("job {id} is being cancelled; not waiting"));
                        return Ok(Outcome::Detached);
                    } else {
                        match on_interrupt {
                            OnInterrupt::Cancel => true,
                            OnInterrupt::Ask if std::io::stdin().is_terminal()
                                && std::io::stderr().is_terminal() =>
                            {
                                ask_cancel(id, disp.bar.as_ref()).await
                            }
                            _ => false,
                        }
                    };
                    if !cancel {
                        disp.line(&format!(
                            "job {id} keeps running; follow it with `mlemp-client watch {id}`"
                        ));
                        return Ok(Outcome::Detached);
                    }
                    let job = api.cancel(id).await?;
                    cancelling = true;
                    disp.line(&format!("cancel requested for job {id}"));
                    if is_final(&job) {
                        return Ok(Outcome::Final(job));
                    }
                }
            }
        }
        // the socket closed without a final state: ask, then reconnect
        let job = api.get_json(&job_path(id)).await?;
        if is_final(&job) {
            disp.job(&job);
            return Ok(Outcome::Final(job));
        }
        drops += 1;
        if drops > 20 {
            return Err(ApiError::Other(
                "the event stream keeps closing before the job finished".into(),
            ));
        }
        tokio::time::sleep(Duration::from_millis(250 * u64::from(drops.min(8)))).await;
    }
}

/// One-line summary of a finished job.
pub fn summary(job: &Value) -> String {
    let mut out = format!("job {} {}", s(job, "id"), s(job, "status"));
    if let Some(r) = job.get("reason").and_then(Value::as_str) {
        out.push_str(&format!(" ({r})"));
    }
    if let Some(c) = job.get("stopped_by").and_then(Value::as_str) {
        out.push_str(&format!(" (stopped by {c})"));
    }
    if let Some(p) = job.get("progress") {
        out.push_str(&format!(
            " after {} steps, t = {:.4}",
            p.get("step").and_then(Value::as_u64).unwrap_or(0),
            p.get("t").and_then(Value::as_f64).unwrap_or(f64::NAN)
        ));
    }
    if let Some(m) = job.get("message").and_then(Value::as_str) {
        out.push_str(&format!(": {m}"));
    }
    clean(&out)
}

/// Download every run-directory file of finished job `id` into `dir`; the names written.
pub async fn download(api: &Api, id: &str, dir: &Path) -> Result<Vec<String>, ApiError> {
    let list = api.get_json(&format!("{}/files", job_path(id))).await?;
    let names: Vec<String> = list
        .get("files")
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .filter_map(Value::as_str)
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default();
    std::fs::create_dir_all(dir)
        .map_err(|e| ApiError::Other(format!("creating {}: {e}", dir.display())))?;
    let mut written = Vec::new();
    for name in names {
        // only the run directory's own names: never a path from the server
        if !mlemp_core::output::RUN_FILES.contains(&name.as_str()) {
            continue;
        }
        let bytes = api
            .get_bytes(&format!("{}/files/{name}", job_path(id)))
            .await?;
        let p = dir.join(&name);
        std::fs::write(&p, bytes)
            .map_err(|e| ApiError::Other(format!("writing {}: {e}", p.display())))?;
        written.push(name);
    }
    Ok(written)
}
