//! mlemp-server: the job service (DESIGN section 6). `main.rs` only parses the configuration;
//! [`start`] builds and runs the app, so tests run it on 127.0.0.1:0.
//!
//! Modules, each importing only those after it: `app` (router assembly + OpenAPI), `routes/`
//! (one file per resource), `extract` (rejection-to-problem extractors), `state` (what the
//! handlers share), `jobs/` (queue, workers on rayon, state machine), `store/` (durable,
//! checksummed storage behind a trait), `record` (the stored job record), `serve` (the accept
//! loop and its connection limits), `error` (the one problem+json error type), `config`,
//! `time`. `tests/layering.rs` checks that the `crate::` imports form no circle. Depends on
//! `mlemp-core`'s public API only.

#![warn(missing_docs)]

pub mod app;
pub mod config;
pub mod error;
pub mod extract;
pub mod jobs;
pub mod record;
pub mod routes;
pub mod serve;
pub mod state;
pub mod store;
pub mod time;
pub mod web;

pub use app::openapi;
pub use config::Config;

use jobs::{JobConfig, JobManager};
use std::net::SocketAddr;
use std::sync::Arc;

/// Why the server could not start.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    /// The store in `file` cannot be opened or read.
    #[error("{file}: {err}")]
    Store {
        /// Path of the store.
        file: String,
        /// What failed.
        err: store::StoreError,
    },
    /// The listen address cannot be bound.
    #[error("cannot listen on {addr}: {err}")]
    Bind {
        /// The address.
        addr: String,
        /// The bind error.
        err: std::io::Error,
    },
}

/// A running server.
pub struct Server {
    /// The address it listens on (the real port when bound to port 0).
    pub addr: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<std::io::Result<()>>,
}

impl Server {
    /// Graceful shutdown: stop accepting, close websockets, checkpoint running jobs.
    ///
    /// # Errors
    /// The serve loop failed.
    pub async fn stop(mut self) -> std::io::Result<()> {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        self.wait().await
    }

    /// Wait until the server has stopped (after [`Server::stop`] or a signal passed to
    /// [`start_with_shutdown`]).
    ///
    /// # Errors
    /// The serve loop failed.
    pub async fn wait(self) -> std::io::Result<()> {
        self.task.await.map_err(std::io::Error::other)?
    }
}

/// Where the store of `cfg` lives, for messages: the redb file, or the database URL without
/// its password.
fn store_label(cfg: &Config) -> String {
    match &cfg.store {
        Some(url) => match (url.find("://"), url.rfind('@')) {
            (Some(s), Some(at)) if at > s => {
                let cred = &url[s + 3..at];
                let user = cred.split(':').next().unwrap_or("");
                format!("{}{user}{}", &url[..s + 3], &url[at..])
            }
            _ => url.clone(),
        },
        None => cfg.data_dir().join("mlemp.redb").display().to_string(),
    }
}

/// Open the store `cfg` names (redb in the data directory, or `--store postgres://...`).
///
/// # Errors
/// The URL is not a supported store, or the store cannot be opened.
pub fn open_store(cfg: &Config) -> Result<Arc<dyn store::Store>, store::StoreError> {
    match cfg.store.as_deref() {
        None => Ok(Arc::new(store::RedbStore::open(&cfg.data_dir())?)),
        Some(url) if url.starts_with("postgres://") || url.starts_with("postgresql://") => {
            #[cfg(feature = "postgres")]
            {
                Ok(Arc::new(store::PgStore::open(url)?))
            }
            #[cfg(not(feature = "postgres"))]
            {
                Err(store::StoreError::Other(
                    "--store postgres://...: this mlemp-server was built without the `postgres` feature".into(),
                ))
            }
        }
        Some(_) => Err(store::StoreError::Other(
            "--store: expected a postgres://USER@HOST:PORT/DB URL (without --store the embedded redb store in --data-dir is used)".into(),
        )),
    }
}

/// Open the store and the job system of `cfg` (off the async runtime).
async fn open_jobs(cfg: &Config) -> Result<Arc<JobManager>, StartError> {
    let file = store_label(cfg);
    let store_error = |err| StartError::Store {
        file: file.clone(),
        err,
    };
    let job_cfg = JobConfig {
        workers: if cfg.store.is_some() {
            cfg.workers
        } else {
            cfg.workers.max(1)
        },
        threads: cfg.threads(),
        max_queue: cfg.max_queue,
        checkpoint_every: cfg.checkpoint_every,
        panic_after_step: None,
        keep_finished: cfg.keep_finished,
    };
    let mut lease =
        jobs::LeaseConfig::with_lease(std::time::Duration::from_millis(cfg.lease_ms.max(3)));
    if let Some(ms) = cfg.retry_backoff_ms {
        lease.retry_backoff = std::time::Duration::from_millis(ms);
    }
    let c = cfg.clone();
    tokio::task::spawn_blocking(move || -> Result<_, store::StoreError> {
        let store = open_store(&c)?;
        JobManager::open_with(store, job_cfg, lease)
    })
    .await
    .map_err(|e| store_error(store::StoreError::Other(e.to_string())))?
    .map_err(store_error)
}

/// The worker role (`mlemp-server worker --store URL`): run jobs from the shared store with no
/// HTTP until `signal` completes, then interrupt the running jobs (they checkpoint and give up
/// their leases, so another worker resumes them at once).
///
/// # Errors
/// No shared store is configured, or it cannot be opened.
pub async fn run_worker(
    cfg: Config,
    signal: impl std::future::Future<Output = ()> + Send + 'static,
) -> Result<(), StartError> {
    if cfg.store.is_none() {
        return Err(StartError::Store {
            file: "--store".into(),
            err: store::StoreError::Other(
                "the worker role needs a shared store: --store postgres://USER@HOST:PORT/DB".into(),
            ),
        });
    }
    let mut cfg = cfg;
    cfg.workers = cfg.workers.max(1);
    let jobs = open_jobs(&cfg).await?;
    let node = jobs
        .store()
        .shared()
        .map(|q| q.node_id().to_string())
        .unwrap_or_default();
    tracing::info!(%node, workers = jobs.config().workers, threads = jobs.config().threads, "worker ready");
    println!("mlemp-server worker {node} ready");
    signal.await;
    tracing::info!("worker stopping: checkpointing running jobs, releasing their leases");
    tokio::task::spawn_blocking(move || jobs.shutdown())
        .await
        .map_err(|e| StartError::Store {
            file: "shutdown".into(),
            err: store::StoreError::Other(e.to_string()),
        })?;
    Ok(())
}

/// Open the store, resume its jobs and serve on `cfg.bind` until [`Server::stop`].
///
/// # Errors
/// [`StartError`].
pub async fn start(cfg: Config) -> Result<Server, StartError> {
    start_with_shutdown(cfg, std::future::pending()).await
}

/// As [`start`], also stopping when `signal` completes.
///
/// # Errors
/// [`StartError`].
pub async fn start_with_shutdown(
    cfg: Config,
    signal: impl std::future::Future<Output = ()> + Send + 'static,
) -> Result<Server, StartError> {
    if let Some((before, after)) = serve::raise_fd_limit()
        && after > before
    {
        tracing::info!(before, after, "raised the soft open-file limit");
    }
    let jobs = open_jobs(&cfg).await?;
    let listener = tokio::net::TcpListener::bind(&cfg.bind)
        .await
        .map_err(|err| StartError::Bind {
            addr: cfg.bind.clone(),
            err,
        })?;
    let addr = listener.local_addr().map_err(|err| StartError::Bind {
        addr: cfg.bind.clone(),
        err,
    })?;
    let (shutdown_tx, shutdown_rx) = tokio::sync::watch::channel(false);
    let state = state::AppState {
        jobs: jobs.clone(),
        cfg: Arc::new(cfg.clone()),
        shutdown: shutdown_rx,
    };
    let router = app::router(state);
    let limits = serve::Limits {
        header_timeout: std::time::Duration::from_millis(cfg.header_timeout_ms.max(1)),
        max_connections: cfg.max_connections,
    };
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    tracing::info!(%addr, store = %store_label(&cfg), workers = jobs.config().workers, threads = jobs.config().threads, "listening");
    let task = tokio::spawn(async move {
        let shutdown = async move {
            tokio::select! {
                _ = stop_rx => {}
                () = signal => {}
            }
            tracing::info!("shutting down: no new requests, checkpointing running jobs");
            let _ = shutdown_tx.send(true);
        };
        let served = serve::serve(listener, router, limits, shutdown).await;
        let j = jobs.clone();
        tokio::task::spawn_blocking(move || j.shutdown())
            .await
            .map_err(std::io::Error::other)?;
        // upgraded websocket connections outlive `serve`: wait (bounded) until they have let go
        // of the state, so the store is closed when this task ends and a new server can open it
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
        while Arc::strong_count(&jobs) > 1 && std::time::Instant::now() < deadline {
            tokio::time::sleep(std::time::Duration::from_millis(20)).await;
        }
        if Arc::strong_count(&jobs) > 1 {
            tracing::warn!(
                "connections still hold the job system after 10 s; the store closes when they end"
            );
        }
        drop(jobs);
        served
    });
    Ok(Server {
        addr,
        stop: Some(stop_tx),
        task,
    })
}
