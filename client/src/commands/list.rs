//! `mlemp-client list`: jobs, newest first (pages are followed).

use super::{block, print_json};
use crate::http::{ServerArgs, clean, status_name, wire_name};
use clap::Args;
use mlemp_api::{Job, JobPage};
use std::process::ExitCode;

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

/// Percent-encoding of a query value.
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

/// Print the jobs as a table (or a JSON array).
pub fn list(a: &ListArgs) -> ExitCode {
    block(&a.srv, |api| async move {
        let limit = a.limit.max(1);
        let mut path = format!("/v1/jobs?limit={}", limit.min(500));
        if let Some(st) = &a.status {
            path.push_str(&format!("&status={}", enc(st)));
        }
        let mut jobs: Vec<Job> = Vec::new();
        loop {
            let page: JobPage = api.get(&path).await?;
            jobs.extend(page.jobs);
            match page.next {
                Some(n) if jobs.len() < limit && n.starts_with("/v1/jobs") => path = n,
                _ => break,
            }
        }
        jobs.truncate(limit);
        if a.json {
            print_json(&jobs);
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
            let mut st = status_name(j.status).to_string();
            if let Some(r) = j.reason {
                st = format!("{st}:{}", wire_name(&r));
            }
            println!(
                "{:<28} {:<24} {:<10} {:>10} {:>6.1}%  {}",
                clean(&j.id),
                clean(&j.name),
                st,
                j.progress.step,
                100.0 * j.progress.fraction,
                clean(&j.created_at)
            );
        }
        Ok(ExitCode::SUCCESS)
    })
}
