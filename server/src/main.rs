//! `mlemp-server`: parse flags/environment, set up logging, serve until SIGINT/SIGTERM.

use clap::Parser;
use mlemp_server::Config;
use std::io::IsTerminal;
use std::process::ExitCode;

async fn signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => {}
        () = term => {}
    }
}

#[tokio::main]
async fn main() -> ExitCode {
    let cfg = Config::parse();
    if cfg.print_openapi {
        match mlemp_server::openapi().to_pretty_json() {
            Ok(s) => {
                println!("{s}");
                return ExitCode::SUCCESS;
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info,tower_http=info")),
        )
        .with_ansi(std::io::stdout().is_terminal())
        .init();
    if cfg.role == Some(mlemp_server::config::Role::Worker) {
        return match mlemp_server::run_worker(cfg, signal()).await {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("mlemp-server worker: {e}");
                ExitCode::FAILURE
            }
        };
    }
    let server = match mlemp_server::start_with_shutdown(cfg, signal()).await {
        Ok(s) => s,
        Err(e) => {
            eprintln!("mlemp-server: {e}");
            return ExitCode::FAILURE;
        }
    };
    // a plain line for people and scripts (the port is real when bound to :0)
    println!("mlemp-server listening on http://{}", server.addr);
    match server.wait().await {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mlemp-server: {e}");
            ExitCode::FAILURE
        }
    }
}
