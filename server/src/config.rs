//! Server configuration: command-line flags, each also read from an `MLEMP_*` variable.

use clap::Parser;
use std::path::PathBuf;
use std::time::Duration;

/// How long finished jobs are kept (`--keep-finished`): the newest N, or those finished within
/// an age (`7d`, `36h`, `90m`, `600s`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Retention {
    /// Keep the newest N finished jobs.
    Count(usize),
    /// Keep jobs finished at most this long ago.
    Age(Duration),
}

impl std::str::FromStr for Retention {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}`: expected a count (100) or an age (7d, 36h, 90m, 600s)");
        if let Ok(n) = s.parse::<usize>() {
            return Ok(Retention::Count(n));
        }
        let unit = s.chars().last().ok_or_else(bad)?;
        let secs: u64 = match unit {
            'd' => 86_400,
            'h' => 3_600,
            'm' => 60,
            's' => 1,
            _ => return Err(bad()),
        };
        let n: u64 = s[..s.len() - 1].parse().map_err(|_| bad())?;
        Ok(Retention::Age(Duration::from_secs(
            n.checked_mul(secs).ok_or_else(bad)?,
        )))
    }
}

/// What a `mlemp-server` process does besides the default API node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::Subcommand)]
pub enum Role {
    /// Run jobs from the shared store (`--store postgres://...`, required) with no HTTP:
    /// `mlemp-server worker --store URL [--threads T] [--workers N]`.
    Worker,
}

/// Default `--max-cells`.
pub const DEFAULT_MAX_CELLS: u64 = 1 << 20;

/// mlemp job service.
#[derive(Debug, Clone, Parser)]
#[command(
    name = "mlemp-server",
    version,
    about = "mlemp job service: submit scenes, stream diagnostics, fetch fields"
)]
pub struct Config {
    /// Address to listen on.
    #[arg(long, env = "MLEMP_BIND", default_value = "127.0.0.1:8080")]
    pub bind: String,
    /// Data directory of the embedded store. Default: $XDG_DATA_HOME/mlemp or ~/.local/share/mlemp.
    #[arg(long, env = "MLEMP_DATA_DIR")]
    pub data_dir: Option<PathBuf>,
    /// Bearer token required on every route except /healthz, /openapi.json and /docs.
    #[arg(long, env = "MLEMP_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// Queued jobs accepted before submissions are refused with 429.
    #[arg(long, env = "MLEMP_MAX_QUEUE", default_value_t = 64)]
    pub max_queue: usize,
    /// Jobs run at once (with `--store postgres://...`, 0 runs an API node that only serves).
    #[arg(long, env = "MLEMP_WORKERS", default_value_t = 1, global = true)]
    pub workers: usize,
    /// Solver threads per running job. Default: available cores / workers.
    #[arg(long, env = "MLEMP_THREADS", global = true)]
    pub threads: Option<usize>,
    /// Checkpoint running jobs every this many steps (0: never).
    #[arg(
        long,
        env = "MLEMP_CHECKPOINT_EVERY",
        default_value_t = 200,
        global = true
    )]
    pub checkpoint_every: u64,
    /// Shared store: `postgres://USER@HOST:PORT/DB` (every API node and worker on the same
    /// database shares one queue). Default: the embedded redb store in `--data-dir`.
    #[arg(long, env = "MLEMP_STORE", global = true)]
    pub store: Option<String>,
    /// Lease of a job claimed from a shared store, ms: another worker takes the job over this
    /// long after its worker's last heartbeat (every third of it).
    #[arg(long, env = "MLEMP_LEASE_MS", default_value_t = 15_000, global = true)]
    pub lease_ms: u64,
    /// Base of the retry backoff after a lost lease, ms: a job whose worker stopped is claimed
    /// again `backoff * 2^(takeovers so far)` after its lease ran out. Default: lease / 10.
    #[arg(long, env = "MLEMP_RETRY_BACKOFF_MS", global = true)]
    pub retry_backoff_ms: Option<u64>,
    /// Role of this process. Default: an API node (HTTP + websocket, with `--workers` workers).
    #[command(subcommand)]
    pub role: Option<Role>,
    /// Largest accepted request body, bytes.
    #[arg(long, env = "MLEMP_MAX_BODY_BYTES", default_value_t = 1 << 20)]
    pub max_body_bytes: usize,
    /// Largest accepted grid, cells (nx * ny). Default: 2^20. Measured peak memory of one
    /// cavity job: ~4.0-4.5 kB per cell at 256^2 and 512^2 (`measure.rs`, `bytes_per_cell`),
    /// so one job at this limit takes about 4.2 GiB.
    #[arg(long, env = "MLEMP_MAX_CELLS", default_value_t = DEFAULT_MAX_CELLS)]
    pub max_cells: u64,
    /// Largest accepted initial particle count (cells * per_cell).
    #[arg(long, env = "MLEMP_MAX_PARTICLES", default_value_t = 16 << 20)]
    pub max_particles: u64,
    /// Largest accepted `stop.max_steps`.
    #[arg(long, env = "MLEMP_MAX_STEPS", default_value_t = 10_000_000)]
    pub max_steps: u64,
    /// Prune finished jobs (record and files): keep the newest N (`100`) or those finished
    /// within an age (`7d`, `36h`). Default: keep every job.
    #[arg(long, env = "MLEMP_KEEP_FINISHED")]
    pub keep_finished: Option<Retention>,
    /// Time a client has to send a request's headers (also the idle timeout between requests
    /// of a kept-alive connection), ms.
    #[arg(long, env = "MLEMP_HEADER_TIMEOUT_MS", default_value_t = 10_000)]
    pub header_timeout_ms: u64,
    /// Time a client has to send a request's body once its headers arrived, ms.
    #[arg(long, env = "MLEMP_BODY_TIMEOUT_MS", default_value_t = 30_000)]
    pub body_timeout_ms: u64,
    /// Connections held at once; more are answered 503 `too_many_connections` and closed.
    #[arg(long, env = "MLEMP_MAX_CONNECTIONS", default_value_t = 4096)]
    pub max_connections: usize,
    /// Allowed CORS origins, comma-separated (`*` for any). Default: none (no CORS headers).
    #[arg(long, env = "MLEMP_CORS_ORIGINS", value_delimiter = ',')]
    pub cors_origins: Vec<String>,
    /// Print the OpenAPI document and exit.
    #[arg(long)]
    pub print_openapi: bool,
}

impl Config {
    /// Defaults (as with no flags and no environment) on `data_dir`: for tests and embedding.
    pub fn with_data_dir(data_dir: impl Into<PathBuf>) -> Config {
        Config {
            bind: "127.0.0.1:0".into(),
            data_dir: Some(data_dir.into()),
            token: None,
            max_queue: 64,
            workers: 1,
            threads: None,
            checkpoint_every: 200,
            store: None,
            lease_ms: 15_000,
            retry_backoff_ms: None,
            role: None,
            max_body_bytes: 1 << 20,
            max_cells: DEFAULT_MAX_CELLS,
            max_particles: 16 << 20,
            max_steps: 10_000_000,
            keep_finished: None,
            header_timeout_ms: 10_000,
            body_timeout_ms: 30_000,
            max_connections: 4096,
            cors_origins: Vec::new(),
            print_openapi: false,
        }
    }

    /// The data directory in use.
    pub fn data_dir(&self) -> PathBuf {
        if let Some(d) = &self.data_dir {
            return d.clone();
        }
        if let Some(x) = std::env::var_os("XDG_DATA_HOME").filter(|x| !x.is_empty()) {
            return PathBuf::from(x).join("mlemp");
        }
        if let Some(h) = std::env::var_os("HOME").filter(|h| !h.is_empty()) {
            return PathBuf::from(h).join(".local/share/mlemp");
        }
        PathBuf::from("mlemp-data")
    }

    /// Solver threads per job.
    pub fn threads(&self) -> usize {
        self.threads.unwrap_or_else(|| {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            (cores / self.workers.max(1)).max(1)
        })
    }
}
