//! `mlemp-client study STUDY.json`: run every variant of a parameter study and tabulate error
//! against cost (the study itself: [`crate::study`]).

use crate::http::{self, ApiError, ServerArgs};
use crate::study::{self, Mode, StudyError, local, pareto_plot, remote, report};
use clap::Args;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Jobs kept in flight on a server by default: enough to keep 16 workers busy.
pub const REMOTE_IN_FLIGHT: usize = 16;

#[derive(Args)]
pub struct StudyArgs {
    /// Study file (JSON; format in cases/studies/README.md).
    pub study: PathBuf,
    /// Variants run at the same time: local child processes (default 1), or jobs in flight with
    /// --server (default 16, so the variants spread over all the workers sharing the server's
    /// queue; a full queue's 429 is retried).
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Output directory. Default: runs/studies/<study name>.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Submit the variants to this job server instead of running them here.
    #[arg(long, value_name = "URL")]
    pub server: Option<String>,
    /// Bearer token for --server.
    #[arg(long, env = "MLEMP_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// Solver threads of each local variant (its RAYON_NUM_THREADS).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Only the variants whose axis PATH takes VALUE (JSON, else a string). Repeatable: the same
    /// path again means "or", different paths "and".
    #[arg(long = "only", value_name = "PATH=VALUE")]
    pub only: Vec<String>,
    /// Validate the study file and list its variants; run nothing.
    #[arg(long)]
    pub check: bool,
    /// Print study.json (or, with --check, the variants) to stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

fn print_errors(path: &Path, errs: &[StudyError]) {
    let n = errs.iter().filter(|e| !e.pointer.is_empty()).count();
    eprintln!("{}: {n} error(s)", path.display());
    for e in errs {
        if e.pointer.is_empty() {
            eprintln!("  {}", e.message);
        } else {
            eprintln!("  {e}");
        }
    }
}

/// Check, run and report a study (exit 2 for an invalid study, 0 when it ran).
pub fn study(a: &StudyArgs) -> ExitCode {
    let (study, variants) = match study::load(&a.study, &a.only) {
        Ok(x) => x,
        Err(errs) => {
            print_errors(&a.study, &errs);
            return ExitCode::from(http::code::INVALID);
        }
    };
    let jobs = a.jobs.unwrap_or(if a.server.is_some() {
        REMOTE_IN_FLIGHT
    } else {
        1
    });
    if jobs == 0 || a.threads == 0 {
        eprintln!("error: --jobs and --threads must be at least 1");
        return ExitCode::from(http::code::INVALID);
    }
    if a.check {
        if a.json {
            let list: Vec<Value> = variants
                .iter()
                .map(|v| {
                    json!({
                        "id": v.id,
                        "index": v.index,
                        "label": study.label(&v.picks),
                        "scheme": study.scheme(&v.picks),
                        "resolution": study.resolution(&v.picks),
                        "scene": v.scene,
                    })
                })
                .collect();
            local::emit(&format!(
                "{}\n",
                serde_json::to_string_pretty(&json!({"name": study.name, "variants": list}))
                    .unwrap_or_default()
            ));
        } else {
            let mut text = format!(
                "{}: ok, {} variant(s) ({})\n",
                a.study.display(),
                variants.len(),
                match study.mode {
                    Mode::Product => "product",
                    Mode::Zip => "zip",
                }
            );
            for v in &variants {
                text.push_str(&format!("  {} {}\n", v.id, study.label(&v.picks)));
            }
            local::emit(&text);
        }
        return ExitCode::SUCCESS;
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join("studies").join(&study.name));
    let runs = out.join("runs");
    let make_runs = || {
        std::fs::create_dir_all(&runs)
            .map_err(|e| ApiError::Other(format!("creating {}: {e}", runs.display())))
    };
    eprintln!(
        "study {}: {} variant(s), {} at a time -> {}",
        study.name,
        variants.len(),
        jobs,
        out.display()
    );
    let (rows, info) = match &a.server {
        None => {
            if let Err(e) = make_runs() {
                eprintln!("error: {}", e.message());
                return ExitCode::from(http::code::OTHER);
            }
            (
                local::run_all_local(&study, &variants, &runs, jobs, a.threads),
                report::RunInfo {
                    runner: "local".into(),
                    jobs,
                    threads: Some(a.threads),
                    out: out.clone(),
                },
            )
        }
        Some(url) => {
            let srv = ServerArgs {
                server: url.clone(),
                token: a.token.clone(),
            };
            match remote::run_all_remote(&srv, &study, &variants, &runs, jobs, make_runs) {
                Ok(r) => (
                    r,
                    report::RunInfo {
                        runner: format!("server {url}"),
                        jobs,
                        threads: None,
                        out: out.clone(),
                    },
                ),
                Err(e) => return e.report(url),
            }
        }
    };
    let doc = report::json_doc(&study, &rows, &info);
    let files = [
        ("study.csv", report::csv(&study, &rows).into_bytes()),
        (
            "study.json",
            serde_json::to_string_pretty(&doc)
                .unwrap_or_default()
                .into_bytes(),
        ),
    ];
    for (name, bytes) in files {
        let p = info.out.join(name);
        if let Err(e) = std::fs::write(&p, bytes) {
            eprintln!("error: writing {}: {e}", p.display());
            return ExitCode::from(http::code::OTHER);
        }
    }
    let png = info.out.join("pareto.png");
    let (pw, ph) = (1200, 800);
    if let Err(e) = pareto_plot::pareto_plot(&study, &rows, pw, ph)
        .and_then(|px| crate::plot::write_png(&png, pw, ph, &px))
    {
        eprintln!("error: {e}");
        return ExitCode::from(http::code::OTHER);
    }
    if a.json {
        local::emit(&format!(
            "{}\n",
            serde_json::to_string_pretty(&doc).unwrap_or_default()
        ));
    } else {
        local::emit(&format!(
            "{}wrote {}, {}, {}\n",
            report::table(&study, &rows, &info),
            info.out.join("study.csv").display(),
            info.out.join("study.json").display(),
            png.display()
        ));
    }
    ExitCode::SUCCESS
}
