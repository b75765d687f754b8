//! `watch ID`, `status ID`, `list`, `cancel ID`, `result ID`: the job commands.

use crate::http::{self, Api, ApiError, ServerArgs, clean, code, job_path, s};
use crate::watch::OnInterrupt;
use clap::Args;
use serde_json::Value;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub struct WatchArgs {
    /// Job id.
    pub id: String,
    /// Also download the run directory into this directory when the job ends.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// On Ctrl-C, cancel the job (and wait until it is cancelled) instead of only stopping
    /// watching.
    #[arg(long)]
    pub cancel_on_interrupt: bool,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    #[command(flatten)]
    pub srv: ServerArgs,
}

#[derive(Args)]
pub struct IdArgs {
    /// Job id.
    pub id: String,
    /// Print the server's JSON instead of a summary.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub srv: ServerArgs,
}

#[derive(Args)]
pub struct ListArgs {
    /// Only jobs with this status: queued | running | succeeded | failed | cancelled.
    #[arg(long)]
    pub status: Option<String>,
    /// At most this many jobs (newest first; pages are followed).
    #[arg(long, default_value_t = 50)]
    pub limit: usize,
    /// Print the jobs as a JSON array.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub srv: ServerArgs,
}

/// Run `f` on a fresh runtime and report its error.
fn block<F>(srv: &ServerArgs, f: impl FnOnce(Api) -> F) -> ExitCode
where
    F: std::future::Future<Output = Result<ExitCode, ApiError>>,
{
    let rt = match http::runtime() {
        Ok(r) => r,
        Err(e) => return e.report(&srv.server),
    };
    let res = rt.block_on(async {
        let api = Api::new(srv)?;
        f(api).await
    });
    res.unwrap_or_else(|e| e.report(&srv.server))
}

fn print_json(v: &Value) {
    println!(
        "{}",
        serde_json::to_string_pretty(v).unwrap_or_else(|_| v.to_string())
    );
}

pub fn watch(a: &WatchArgs) -> ExitCode {
    block(&a.srv, |api| async move {
        let on_int = if a.cancel_on_interrupt {
            OnInterrupt::Cancel
        } else {
            OnInterrupt::Detach
        };
        match &a.out {
            Some(out) => crate::submit::finish(&api, &a.id, on_int, Some(out), a.quiet).await,
            None => match crate::watch::follow(&api, &a.id, on_int, a.quiet).await? {
                crate::watch::Outcome::Final(job) => {
                    let line = crate::watch::summary(&job);
                    if s(&job, "status") == "succeeded" {
                        println!("{line}");
                    } else {
                        eprintln!("{line}");
                    }
                    Ok(ExitCode::from(http::status_code(&job)))
                }
                crate::watch::Outcome::Detached => Ok(ExitCode::from(code::INTERRUPTED)),
            },
        }
    })
}

fn num(v: &Value, p: &str) -> f64 {
    v.pointer(p).and_then(Value::as_f64).unwrap_or(f64::NAN)
}

/// Human-readable lines for one job.
fn describe(job: &Value) -> String {
    let mut out = String::new();
    let mut kv = |k: &str, v: String| out.push_str(&format!("{k:<10} {}\n", clean(&v)));
    kv("id", s(job, "id").into());
    kv("name", s(job, "name").into());
    let mut st = s(job, "status").to_string();
    if let Some(r) = job.get("reason").and_then(Value::as_str) {
        st.push_str(&format!(" ({r})"));
    }
    if let Some(r) = job.get("stopped_by").and_then(Value::as_str) {
        st.push_str(&format!(" (stopped by {r})"));
    }
    if job.get("cancel_requested").and_then(Value::as_bool) == Some(true) {
        st.push_str(" (cancel requested)");
    }
    kv("status", st);
    if let Some(m) = job.get("message").and_then(Value::as_str) {
        kv("message", m.into());
    }
    let eta = job
        .pointer("/progress/eta_s")
        .and_then(Value::as_f64)
        .map(|e| format!(", eta {e:.0} s"))
        .unwrap_or_default();
    kv(
        "progress",
        format!(
            "step {} t {:.4}/{} ({:.1}%){eta}",
            job.pointer("/progress/step")
                .and_then(Value::as_u64)
                .unwrap_or(0),
            num(job, "/progress/t"),
            num(job, "/progress/t_end"),
            100.0 * num(job, "/progress/fraction"),
        ),
    );
    for k in ["created_at", "started_at", "finished_at"] {
        if let Some(t) = job.get(k).and_then(Value::as_str) {
            kv(k.trim_end_matches("_at"), t.into());
        }
    }
    if let Some(l) = job.get("last").filter(|l| !l.is_null()) {
        kv(
            "last",
            format!(
                "ke {:.4e} div {:.2e} residual {:.3e} cfl {:.3} particles {}",
                num(l, "/kinetic_energy"),
                num(l, "/div_grid_max"),
                num(l, "/steady_residual"),
                num(l, "/cfl"),
                l.get("particles").and_then(Value::as_u64).unwrap_or(0)
            ),
        );
    }
    if let Some(r) = job.get("restart").filter(|r| !r.is_null()) {
        kv(
            "restart",
            format!(
                "{} times, last from {} at step {}",
                job.get("restarts").and_then(Value::as_u64).unwrap_or(0),
                s(r, "from"),
                r.get("step").and_then(Value::as_u64).unwrap_or(0)
            ),
        );
    }
    out
}

pub fn status(a: &IdArgs) -> ExitCode {
    block(&a.srv, |api| async move {
        let job = api.get_json(&job_path(&a.id)).await?;
        if a.json {
            print_json(&job);
        } else {
            print!("{}", describe(&job));
        }
        Ok(ExitCode::SUCCESS)
    })
}

pub fn cancel(a: &IdArgs) -> ExitCode {
    block(&a.srv, |api| async move {
        let job = api.cancel(&a.id).await?;
        if a.json {
            print_json(&job);
        } else {
            let st = s(&job, "status");
            let note = match st {
                "cancelled" => "cancelled",
                "running" => "cancel requested (stops before its next step)",
                _ => "already finished: left as it is",
            };
            println!("job {} {st}: {note}", clean(s(&job, "id")));
        }
        Ok(ExitCode::SUCCESS)
    })
}

fn enc(q: &str) -> String {
    q.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b == b'-' || b == b'_' {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

pub fn list(a: &ListArgs) -> ExitCode {
    block(&a.srv, |api| async move {
        let limit = a.limit.max(1);
        let mut path = format!("/v1/jobs?limit={}", limit.min(500));
        if let Some(st) = &a.status {
            path.push_str(&format!("&status={}", enc(st)));
        }
        let mut jobs: Vec<Value> = Vec::new();
        loop {
            let page = api.get_json(&path).await?;
            if let Some(js) = page.get("jobs").and_then(Value::as_array) {
                jobs.extend(js.iter().cloned());
            }
            match page.get("next").and_then(Value::as_str) {
                Some(n) if jobs.len() < limit && n.starts_with("/v1/jobs") => path = n.to_string(),
                _ => break,
            }
        }
        jobs.truncate(limit);
        if a.json {
            print_json(&Value::Array(jobs));
            return Ok(ExitCode::SUCCESS);
        }
        if jobs.is_empty() {
            println!("no jobs");
            return Ok(ExitCode::SUCCESS);
        }
        println!(
            "{:<28} {:<24} {:<10} {:>10} {:>7}  CREATED",
            "ID", "NAME", "STATUS", "STEP", "DONE"
        );
        for j in &jobs {
            let mut st = s(j, "status").to_string();
            if let Some(r) = j.get("reason").and_then(Value::as_str) {
                st = format!("{st}:{r}");
            }
            println!(
                "{:<28} {:<24} {:<10} {:>10} {:>6.1}%  {}",
                clean(s(j, "id")),
                clean(s(j, "name")),
                st,
                j.pointer("/progress/step")
                    .and_then(Value::as_u64)
                    .unwrap_or(0),
                100.0 * num(j, "/progress/fraction"),
                clean(s(j, "created_at"))
            );
        }
        Ok(ExitCode::SUCCESS)
    })
}

/// Human-readable result.json.
pub fn describe_result(r: &Value) -> String {
    let mut out = format!(
        "status {}{}\nsteps {} t {:.4} wall {:.2} s\n",
        s(r, "status"),
        r.get("reason")
            .and_then(Value::as_str)
            .map(|x| format!(" ({x})"))
            .unwrap_or_default(),
        r.get("steps").and_then(Value::as_u64).unwrap_or(0),
        num(r, "/t"),
        num(r, "/wall_s"),
    );
    if let Some(m) = r.get("message").and_then(Value::as_str) {
        out.push_str(&format!("{m}\n"));
    }
    if let Some(ms) = r.get("metrics").and_then(Value::as_object)
        && !ms.is_empty()
    {
        out.push_str("metrics:\n");
        for (k, v) in ms {
            match v.as_f64() {
                Some(x) => out.push_str(&format!("  {k:<36} {x:.6}\n")),
                None => out.push_str(&format!("  {k:<36} {v}\n")),
            }
        }
    }
    if let Some(ps) = r.get("probes").and_then(Value::as_object)
        && !ps.is_empty()
    {
        let names: Vec<&str> = ps.keys().map(String::as_str).collect();
        out.push_str(&format!("probes: {}\n", names.join(", ")));
    }
    clean_lines(&out)
}

fn clean_lines(t: &str) -> String {
    t.lines().map(|l| clean(l) + "\n").collect()
}

pub fn result(a: &IdArgs) -> ExitCode {
    block(&a.srv, |api| async move {
        let r = api.get_json(&format!("{}/result", job_path(&a.id))).await?;
        if a.json {
            print_json(&r);
        } else {
            print!("{}", describe_result(&r));
        }
        Ok(ExitCode::SUCCESS)
    })
}
