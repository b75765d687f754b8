//! Running the variants on a job server: each submitted, polled to its end, its run directory
//! downloaded; CPU and wall seconds are what the server recorded in result.json.

use super::local::progress_line;
use super::plan::Study;
use super::row::{Outcome, Row, blank_row, from_result, read_result};
use super::variants::Variant;
use crate::http::{self, Api, ApiError, ServerArgs, wire_name};
use mlemp_api::{JobReason, JobStatus};
use std::path::Path;
use std::time::{Duration, Instant};

/// Longest wait between two polls of a job in flight.
const POLL_CAP: Duration = Duration::from_millis(500);

/// Submit one variant, follow it to its end (polling), download its run directory.
async fn run_remote(api: &Api, study: &Study, v: &Variant, runs: &Path) -> Row {
    let mut row = blank_row(study, v);
    let _ = std::fs::write(
        runs.join(format!("{}.scene.json", v.id)),
        serde_json::to_string_pretty(&v.scene).unwrap_or_default(),
    );
    let fail = |row: &mut Row, e: &ApiError| {
        row.status = Outcome::Failed;
        row.reason = Some(
            match e {
                ApiError::Unreachable(_) => "unreachable",
                ApiError::Auth(..) => "unauthorized",
                ApiError::Invalid(..) => "invalid",
                ApiError::Status(..) | ApiError::Other(_) => "server_error",
            }
            .into(),
        );
        row.message = http::clean(&e.message());
    };
    let start = Instant::now();
    let job = match api.submit(&v.scene).await {
        Ok(j) => j,
        Err(e) => {
            fail(&mut row, &e);
            return row;
        }
    };
    let id = job.id.clone();
    row.job = Some(id.clone());
    let mut job = job;
    // poll at most every half second: a study keeps many jobs in flight, and a finished one
    // seen late holds its slot (with a 2 s cap, jobs of under a second were seen up to 1 s
    // late and two workers finished a study no sooner than one)
    let mut delay = Duration::from_millis(100);
    while !job.status.is_final() {
        tokio::time::sleep(delay).await;
        delay = (delay * 2).min(POLL_CAP);
        match api.job(&id).await {
            Ok(j) => job = j,
            Err(e) => {
                fail(&mut row, &e);
                return row;
            }
        }
    }
    let dir = runs.join(&v.id);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = crate::follow::download(api, &id, &dir).await;
    let result = read_result(&dir);
    match result {
        Some(r) => {
            from_result(&mut row, &r);
            row.cpu_s = r.cpu_s;
            row.wall_s = Some(r.wall_s);
        }
        None => {
            row.status = match (job.status, job.reason) {
                (JobStatus::Cancelled, _) => Outcome::Cancelled,
                (JobStatus::Failed, Some(JobReason::Diverged)) => Outcome::Diverged,
                _ => Outcome::Failed,
            };
            row.reason = Some(
                job.reason
                    .map_or_else(|| "no_result".into(), |r| wire_name(&r)),
            );
            row.message = http::clean(job.message.as_deref().unwrap_or(""));
            row.wall_s = Some(start.elapsed().as_secs_f64());
        }
    }
    row
}

/// Run the variants as jobs on the server of `srv`, `jobs` in flight; `make_runs` creates the
/// output directory once the server answered.
pub fn run_all_remote(
    srv: &ServerArgs,
    study: &Study,
    variants: &[Variant],
    runs: &Path,
    jobs: usize,
    make_runs: impl FnOnce() -> Result<(), ApiError>,
) -> Result<Vec<Row>, ApiError> {
    use futures_util::StreamExt;
    let rt = http::runtime()?;
    rt.block_on(async {
        let api = Api::new(srv)?;
        // fail early (and with the right exit code), before creating anything, when the server
        // is not there or refuses the token
        api.get_text("/v1/version").await?;
        make_runs()?;
        let total = variants.len();
        let mut done = 0usize;
        let mut rows: Vec<Option<Row>> = vec![None; total];
        let mut stream = futures_util::stream::iter(variants.iter().enumerate())
            .map(|(k, v)| {
                let api = &api;
                async move { (k, run_remote(api, study, v, runs).await) }
            })
            .buffer_unordered(jobs.max(1));
        while let Some((k, row)) = stream.next().await {
            done += 1;
            eprintln!("{}", progress_line(done, total, &row));
            rows[k] = Some(row);
        }
        Ok(rows.into_iter().flatten().collect())
    })
}
