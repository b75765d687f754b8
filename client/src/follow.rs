//! Following a job's websocket events (`submit --wait`, `watch`): a progress bar on a terminal,
//! plain lines otherwise; Ctrl-C handling; downloading the run directory.

use crate::http::{Api, ApiError, clean, job_path, status_name, wire_name};
use crate::wire;
use futures_util::StreamExt;
use indicatif::{ProgressBar, ProgressStyle};
use mlemp_api::{Diagnostics, Event, FileList, Job, JobStatus};
use std::io::{IsTerminal, Write};
use std::path::Path;
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message;

/// What to do on Ctrl-C.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnInterrupt {
    /// Cancel the job and keep following until it is cancelled.
    Cancel,
    /// Ask on a terminal; leave the job running elsewhere (or when the answer is no).
    Ask,
    /// Leave the job running.
    Detach,
}

/// How following ended.
pub enum Outcome {
    /// The job reached a final state.
    Final(Box<Job>),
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
    /// Step of the last progress line printed.
    last_step: Option<u64>,
    last_status: Option<JobStatus>,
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
            last_step: None,
            last_status: None,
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

    /// A job from a snapshot or state event: the status when it changed and the last record
    /// (when not shown yet); a final status comes after the record, so the plain output ends
    /// with the final progress line and then the state.
    fn job(&mut self, job: &Job) {
        self.t_end = job.progress.t_end;
        let last_word = job.status.is_final();
        if !last_word {
            self.status(job);
        }
        if let Some(rec) = &job.last {
            self.record(rec, true);
        }
        if last_word {
            self.status(job);
        }
    }

    /// `job ID running` when the status changed.
    fn status(&mut self, job: &Job) {
        if self.last_status == Some(job.status) {
            return;
        }
        let mut text = format!("job {} {}", job.id, status_name(job.status));
        if let Some(r) = &job.restart {
            text.push_str(&format!(
                " (restarted from {} at step {})",
                wire_name(&r.from),
                r.step
            ));
        }
        self.line(&text);
        self.last_status = Some(job.status);
    }

    /// One diagnostics record: the bar's message, or a plain line at most once a second
    /// (`force`: now, unless this step was the last line already).
    fn record(&mut self, rec: &Diagnostics, force: bool) {
        let step = rec.step;
        let t = rec.t;
        let frac = if self.t_end > 0.0 {
            (t / self.t_end).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let now = Instant::now();
        let (t0, f0) = *self.first.get_or_insert((now, frac));
        let el = now.duration_since(t0).as_secs_f64();
        let eta = (frac > f0 && el >= 0.5).then(|| el * (1.0 - frac) / (frac - f0));
        let res = rec.steady_residual;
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
            rec.cfl,
        );
        if let Some(b) = &self.bar {
            b.set_position((frac * 1000.0) as u64);
            b.set_message(msg);
        } else if !self.quiet
            && self.last_step != Some(step)
            && (force
                || self
                    .last_line
                    .is_none_or(|l| l.elapsed() >= Duration::from_secs(1)))
        {
            self.last_line = Some(now);
            self.last_step = Some(step);
            println!(
                "step {step} t {t:.4}/{} ({:.1}%) eta {} residual {res} cfl {:.3}",
                self.t_end,
                100.0 * frac,
                fmt_eta(eta),
                rec.cfl,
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
                    let ev: Event = match wire::from_str(&text) {
                        Ok(ev) => ev,
                        // an event this client cannot read (an unknown type, a number sent as
                        // null inside a tagged event): the job itself says where it stands
                        Err(_) => {
                            let job = api.job(id).await?;
                            if job.status.is_final() {
                                disp.job(&job);
                                return Ok(Outcome::Final(Box::new(job)));
                            }
                            continue;
                        }
                    };
                    match ev {
                        Event::Snapshot { job, .. } | Event::State { job } => {
                            disp.job(&job);
                            if job.status.is_final() {
                                return Ok(Outcome::Final(Box::new(job)));
                            }
                        }
                        Event::Record { record } => disp.record(&record, false),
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
                    if job.status.is_final() {
                        return Ok(Outcome::Final(Box::new(job)));
                    }
                }
            }
        }
        // the socket closed without a final state: ask, then reconnect
        let job = api.job(id).await?;
        if job.status.is_final() {
            disp.job(&job);
            return Ok(Outcome::Final(Box::new(job)));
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
pub fn summary(job: &Job) -> String {
    let mut out = format!("job {} {}", job.id, status_name(job.status));
    if let Some(r) = job.reason {
        out.push_str(&format!(" ({})", wire_name(&r)));
    }
    if let Some(c) = job.stopped_by {
        out.push_str(&format!(" (stopped by {})", wire_name(&c)));
    }
    out.push_str(&format!(
        " after {} steps, t = {:.4}",
        job.progress.step, job.progress.t
    ));
    if let Some(m) = &job.message {
        out.push_str(&format!(": {m}"));
    }
    clean(&out)
}

/// Download every run-directory file of finished job `id` into `dir`; the names written.
pub async fn download(api: &Api, id: &str, dir: &Path) -> Result<Vec<String>, ApiError> {
    let list: FileList = api.get(&format!("{}/files", job_path(id))).await?;
    let names = list.files;
    std::fs::create_dir_all(dir)
        .map_err(|e| ApiError::Other(format!("creating {}: {e}", dir.display())))?;
    let mut written = Vec::new();
    for name in names {
        // only the run directory's own names: never a path from the server
        if !mlemp_core::output::ALL_RUN_FILES.contains(&name.as_str()) {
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
