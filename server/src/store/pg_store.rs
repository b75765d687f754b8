//! The PostgreSQL store (`--store postgres://USER@HOST:PORT/DB`): the same [`Store`] as redb,
//! plus the queue shared by every API node and worker on the database ([`SharedQueue`]).
//!
//! Tables (see `migrations/`): `jobs` (record as JSON text, scene as MessagePack `bytea`,
//! idempotency key, lease columns), `checkpoints`, `record_batches`, `files`, and
//! `mlemp_schema` (one row per applied migration). Binary values are `bytea`: PostgreSQL limits
//! one value to 1 GiB, and this store refuses writes above [`MAX_VALUE_BYTES`] with an error
//! naming the value (a 512² cavity checkpoint is ~20 MB, its result files ~10 MB).
//!
//! Claims use `UPDATE ... WHERE id = (SELECT ... FOR UPDATE SKIP LOCKED LIMIT 1) RETURNING`;
//! lease times are PostgreSQL's clock in ms since the epoch, so nodes need no clock agreement.
//! The trait is synchronous: every call runs on the store's own tokio runtime and the caller
//! blocks until it is done (callers are worker threads or short handler sections, as with redb).

use super::pg_events::Relay;
use super::{IdempotencyEntry, RecordBatch, SharedQueue, Store, StoreError, StoreResult};
use crate::record::{JobRecord, JobStatus};
use sqlx::postgres::{PgPool, PgPoolOptions};
use sqlx::{Executor, Row};
use std::future::Future;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// The schema version this build writes and reads (the last entry of [`MIGRATIONS`]).
pub const SCHEMA_VERSION: i32 = 3;

/// Largest binary value (checkpoint, record batch, file) written, bytes: PostgreSQL's 1 GiB
/// field limit less room for the protocol.
pub const MAX_VALUE_BYTES: usize = (1 << 30) - (1 << 20);

/// Versioned migrations, applied in order at start; version N is the Nth entry.
const MIGRATIONS: &[(i32, &str)] = &[
    (1, include_str!("migrations/0001_jobs.sql")),
    (2, include_str!("migrations/0002_leases.sql")),
    (3, include_str!("migrations/0003_operations.sql")),
];

/// Advisory lock key held while migrating (two nodes starting at once migrate once).
const MIGRATE_LOCK: i64 = 0x6d6c_656d_7001;

/// PostgreSQL's clock, ms since the epoch.
macro_rules! now_ms_sql {
    () => {
        "(extract(epoch from clock_timestamp()) * 1000)::bigint"
    };
}
pub(super) use now_ms_sql;

/// A failure turned into a [`StoreError`]: database outages become
/// [`StoreError::Unavailable`], everything else [`StoreError::Other`].
pub(super) trait Classify: std::fmt::Display {
    /// True when the failure means the database cannot be reached right now.
    fn unavailable(&self) -> bool {
        false
    }
}

impl Classify for serde_json::Error {}
impl Classify for std::io::Error {}

impl Classify for sqlx::Error {
    fn unavailable(&self) -> bool {
        match self {
            sqlx::Error::Io(_)
            | sqlx::Error::Tls(_)
            | sqlx::Error::Protocol(_)
            | sqlx::Error::PoolTimedOut
            | sqlx::Error::PoolClosed
            | sqlx::Error::WorkerCrashed => true,
            sqlx::Error::Database(d) => {
                let code = d.code().unwrap_or_default();
                // SQLSTATE classes 08 (connection exception) and 53 (insufficient resources);
                // 57P01-03 (server shutting down, crashed, starting); 3D000 (the database does
                // not exist); 55000 when the database does not accept connections
                code.starts_with("08")
                    || code.starts_with("53")
                    || code.starts_with("57P0")
                    || code == "3D000"
                    || (code == "55000" && d.message().contains("accepting connections"))
            }
            _ => false,
        }
    }
}

/// Classify a failure of the database (see [`Classify`]).
pub(super) fn e(err: impl Classify) -> StoreError {
    if err.unavailable() {
        StoreError::Unavailable(format!("postgres: {err}"))
    } else {
        StoreError::Other(format!("postgres: {err}"))
    }
}

fn status_str(s: JobStatus) -> String {
    serde_json::to_value(s)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

fn check_size(what: &str, id: &str, len: usize) -> StoreResult<()> {
    if len > MAX_VALUE_BYTES {
        return Err(StoreError::Other(format!(
            "{what} of job {id} is {len} bytes; the PostgreSQL store holds at most {MAX_VALUE_BYTES} per value"
        )));
    }
    Ok(())
}

pub(super) fn decode_job(id: &str, text: &str, cancel_requested: bool) -> StoreResult<JobRecord> {
    let mut job: JobRecord = serde_json::from_str(text)
        .map_err(|_| StoreError::Corrupt(format!("jobs `{id}` (record is not a job)")))?;
    job.cancel_requested |= cancel_requested && !job.status.is_final();
    Ok(job)
}

/// PostgreSQL-backed [`Store`] and [`SharedQueue`].
pub struct PgStore {
    pub(super) pool: PgPool,
    rt: Option<tokio::runtime::Runtime>,
    pub(super) node: String,
    written: AtomicU64,
    /// Events published to and received from other nodes (LISTEN/NOTIFY).
    pub(super) relay: Relay,
}

impl std::fmt::Debug for PgStore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PgStore")
            .field("node", &self.node)
            .finish_non_exhaustive()
    }
}

impl Drop for PgStore {
    fn drop(&mut self) {
        // may run inside an async context: never block there
        if let Some(rt) = self.rt.take() {
            rt.shutdown_background();
        }
    }
}

/// A node name unique across machines and restarts: host, process id and a random tail.
fn node_name() -> String {
    let host = std::fs::read_to_string("/etc/hostname")
        .ok()
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "host".into());
    let r = std::hash::BuildHasher::hash_one(
        &std::collections::hash_map::RandomState::new(),
        crate::time::now_ms(),
    ) & 0xff_ffff;
    format!("{host}-{}-{r:06x}", std::process::id())
}

impl PgStore {
    /// Connect to `url` and bring its schema to [`SCHEMA_VERSION`].
    ///
    /// # Errors
    /// The database cannot be reached, or its schema is newer than this build (the message
    /// says both versions), or a migration fails.
    pub fn open(url: &str) -> StoreResult<PgStore> {
        Self::open_at(url, SCHEMA_VERSION)
    }

    /// Connect and migrate up to `version` only (tests of the migration path use older
    /// versions; a server always uses [`PgStore::open`]).
    ///
    /// # Errors
    /// As [`PgStore::open`].
    #[doc(hidden)]
    pub fn open_at(url: &str, version: i32) -> StoreResult<PgStore> {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .thread_name("mlemp-pg")
            .enable_all()
            .build()
            .map_err(e)?;
        let opts = PgPoolOptions::new()
            // 8 for queries, one held by the event publisher, one by the listener
            .max_connections(10)
            .acquire_timeout(Duration::from_secs(5));
        let url = url.to_string();
        let (tx, rx) = std::sync::mpsc::sync_channel(1);
        rt.spawn(async move {
            let _ = tx.send(opts.connect(&url).await.map_err(e));
        });
        let pool = rx
            .recv()
            .map_err(|_| StoreError::Other("postgres: the connect task ended".into()))??;
        let node = node_name();
        let relay = Relay::start(rt.handle(), pool.clone(), node.clone());
        let store = PgStore {
            pool,
            rt: Some(rt),
            node,
            written: AtomicU64::new(0),
            relay,
        };
        store.migrate(version)?;
        Ok(store)
    }

    /// Run `f` on the store's runtime and wait for it.
    pub(super) fn block<T: Send + 'static>(
        &self,
        f: impl Future<Output = StoreResult<T>> + Send + 'static,
    ) -> StoreResult<T> {
        let rt = self
            .rt
            .as_ref()
            .ok_or_else(|| StoreError::Other("postgres: store closed".into()))?;
        let (tx, rx) = std::sync::mpsc::sync_channel(1);
        rt.spawn(async move {
            let _ = tx.send(f.await);
        });
        rx.recv()
            .map_err(|_| StoreError::Other("postgres: the query task ended".into()))?
    }

    /// The schema version recorded in the database (0: none).
    ///
    /// # Errors
    /// The database cannot be read.
    pub fn schema_version(&self) -> StoreResult<i32> {
        let pool = self.pool.clone();
        self.block(async move {
            let v: Option<i32> = sqlx::query_scalar("SELECT max(version) FROM mlemp_schema")
                .fetch_one(&pool)
                .await
                .map_err(e)?;
            Ok(v.unwrap_or(0))
        })
    }

    /// Apply the migrations after the database's version up to `target`, under an advisory
    /// lock, in one transaction; refuse a database newer than this build.
    fn migrate(&self, target: i32) -> StoreResult<()> {
        let pool = self.pool.clone();
        self.block(async move {
            let mut tx = pool.begin().await.map_err(e)?;
            sqlx::query("SELECT pg_advisory_xact_lock($1)")
                .bind(MIGRATE_LOCK)
                .execute(&mut *tx)
                .await
                .map_err(e)?;
            tx.execute(
                "CREATE TABLE IF NOT EXISTS mlemp_schema (version integer PRIMARY KEY, \
                 applied_ms bigint NOT NULL)",
            )
            .await
            .map_err(e)?;
            let have: Option<i32> = sqlx::query_scalar("SELECT max(version) FROM mlemp_schema")
                .fetch_one(&mut *tx)
                .await
                .map_err(e)?;
            let have = have.unwrap_or(0);
            if have > SCHEMA_VERSION {
                return Err(StoreError::Other(format!(
                    "postgres: the database schema is version {have}, newer than this \
                     mlemp-server supports ({SCHEMA_VERSION}): upgrade mlemp-server"
                )));
            }
            for (v, sql) in MIGRATIONS.iter().filter(|(v, _)| *v > have && *v <= target) {
                sqlx::raw_sql(*sql).execute(&mut *tx).await.map_err(|err| {
                    StoreError::Other(format!("postgres: migration {v} failed: {err}"))
                })?;
                sqlx::query(concat!(
                    "INSERT INTO mlemp_schema (version, applied_ms) VALUES ($1, ",
                    now_ms_sql!(),
                    ")"
                ))
                .bind(*v)
                .execute(&mut *tx)
                .await
                .map_err(e)?;
                tracing::info!(version = v, "postgres schema migrated");
            }
            tx.commit().await.map_err(e)
        })
    }

    /// How many times a job's final result was stored (1 for a finished job: a worker that lost
    /// its lease cannot store one).
    ///
    /// # Errors
    /// The database cannot be read.
    pub fn completions(&self, id: &str) -> StoreResult<Option<i32>> {
        let (pool, id) = (self.pool.clone(), id.to_string());
        self.block(async move {
            sqlx::query_scalar("SELECT completions FROM jobs WHERE id = $1")
                .bind(id)
                .fetch_optional(&pool)
                .await
                .map_err(e)
        })
    }

    /// Refuse a write of a job this node does not hold the lease of (`owner` = lease_owner).
    pub(super) fn lease_lost(id: &str) -> StoreError {
        StoreError::Other(format!(
            "postgres: job {id} is leased by another node (this worker's lease expired): write refused"
        ))
    }
}

impl Store for PgStore {
    fn create_job(
        &self,
        job: &JobRecord,
        scene: &[u8],
        key: Option<(&str, &IdempotencyEntry)>,
    ) -> StoreResult<()> {
        check_size("the scene", &job.id, scene.len())?;
        let rec = serde_json::to_string(job).map_err(e)?;
        let (pool, id, status, scene) = (
            self.pool.clone(),
            job.id.clone(),
            status_str(job.status),
            scene.to_vec(),
        );
        let key = key.map(|(k, entry)| (k.to_string(), entry.body_hash as i64));
        self.written
            .fetch_add((rec.len() + scene.len()) as u64, Ordering::Relaxed);
        self.block(async move {
            sqlx::query(
                "INSERT INTO jobs (id, status, record, scene, idempotency_key, body_hash) \
                 VALUES ($1, $2, $3, $4, $5, $6)",
            )
            .bind(id)
            .bind(status)
            .bind(rec)
            .bind(scene)
            .bind(key.as_ref().map(|k| k.0.clone()))
            .bind(key.map(|k| k.1))
            .execute(&pool)
            .await
            .map_err(e)?;
            Ok(())
        })
    }

    fn put_job(&self, job: &JobRecord) -> StoreResult<()> {
        let rec = serde_json::to_string(job).map_err(e)?;
        self.written.fetch_add(rec.len() as u64, Ordering::Relaxed);
        let (pool, id, status, node) = (
            self.pool.clone(),
            job.id.clone(),
            status_str(job.status),
            self.node.clone(),
        );
        self.block(async move {
            let n = sqlx::query(
                "UPDATE jobs SET record = $2, status = $3 \
                 WHERE id = $1 AND (lease_owner IS NULL OR lease_owner = $4)",
            )
            .bind(&id)
            .bind(rec)
            .bind(status)
            .bind(node)
            .execute(&pool)
            .await
            .map_err(e)?
            .rows_affected();
            if n == 0 {
                return Err(Self::lease_lost(&id));
            }
            Ok(())
        })
    }

    fn get_job(&self, id: &str) -> StoreResult<Option<JobRecord>> {
        let (pool, id) = (self.pool.clone(), id.to_string());
        self.block(async move {
            let row = sqlx::query("SELECT record, cancel_requested FROM jobs WHERE id = $1")
                .bind(&id)
                .fetch_optional(&pool)
                .await
                .map_err(e)?;
            row.map(|r| decode_job(&id, r.get("record"), r.get("cancel_requested")))
                .transpose()
        })
    }

    fn list_jobs(&self) -> StoreResult<Vec<JobRecord>> {
        let pool = self.pool.clone();
        self.block(async move {
            let rows = sqlx::query("SELECT id, record, cancel_requested FROM jobs ORDER BY id")
                .fetch_all(&pool)
                .await
                .map_err(e)?;
            let mut out = Vec::with_capacity(rows.len());
            for r in rows {
                let id: String = r.get("id");
                match decode_job(&id, r.get("record"), r.get("cancel_requested")) {
                    Ok(j) => out.push(j),
                    Err(err) => {
                        tracing::error!(job = %id, error = %err, "unreadable job record: left out")
                    }
                }
            }
            Ok(out)
        })
    }

    fn get_scene(&self, id: &str) -> StoreResult<Option<Vec<u8>>> {
        let (pool, id) = (self.pool.clone(), id.to_string());
        self.block(async move {
            sqlx::query_scalar("SELECT scene FROM jobs WHERE id = $1")
                .bind(id)
                .fetch_optional(&pool)
                .await
                .map_err(e)
        })
    }

    fn finish_job(&self, job: &JobRecord, files: &[(String, Vec<u8>)]) -> StoreResult<()> {
        for (name, bytes) in files {
            check_size(&format!("file {name}"), &job.id, bytes.len())?;
        }
        let rec = serde_json::to_string(job).map_err(e)?;
        let written = rec.len() + files.iter().map(|(_, b)| b.len()).sum::<usize>();
        self.written.fetch_add(written as u64, Ordering::Relaxed);
        let (pool, id, status, node, files) = (
            self.pool.clone(),
            job.id.clone(),
            status_str(job.status),
            self.node.clone(),
            files.to_vec(),
        );
        self.block(async move {
            let mut tx = pool.begin().await.map_err(e)?;
            let n = sqlx::query(
                "UPDATE jobs SET record = $2, status = $3, lease_owner = NULL, lease_until = NULL, \
                 completions = completions + 1, cancel_requested = false \
                 WHERE id = $1 AND lease_owner = $4",
            )
            .bind(&id)
            .bind(rec)
            .bind(status)
            .bind(node)
            .execute(&mut *tx)
            .await
            .map_err(e)?
            .rows_affected();
            if n == 0 {
                return Err(Self::lease_lost(&id));
            }
            for (name, bytes) in files {
                sqlx::query(
                    "INSERT INTO files (job_id, name, data) VALUES ($1, $2, $3) \
                     ON CONFLICT (job_id, name) DO UPDATE SET data = EXCLUDED.data",
                )
                .bind(&id)
                .bind(name)
                .bind(bytes)
                .execute(&mut *tx)
                .await
                .map_err(e)?;
            }
            for sql in [
                "DELETE FROM checkpoints WHERE job_id = $1",
                "DELETE FROM record_batches WHERE job_id = $1",
            ] {
                sqlx::query(sql)
                    .bind(&id)
                    .execute(&mut *tx)
                    .await
                    .map_err(e)?;
            }
            tx.commit().await.map_err(e)
        })
    }

    fn get_file(&self, id: &str, name: &str) -> StoreResult<Option<Vec<u8>>> {
        let (pool, id, name) = (self.pool.clone(), id.to_string(), name.to_string());
        self.block(async move {
            sqlx::query_scalar("SELECT data FROM files WHERE job_id = $1 AND name = $2")
                .bind(id)
                .bind(name)
                .fetch_optional(&pool)
                .await
                .map_err(e)
        })
    }

    fn list_files(&self, id: &str) -> StoreResult<Vec<String>> {
        let (pool, id) = (self.pool.clone(), id.to_string());
        self.block(async move {
            sqlx::query_scalar("SELECT name FROM files WHERE job_id = $1 ORDER BY name")
                .bind(id)
                .fetch_all(&pool)
                .await
                .map_err(e)
        })
    }

    fn put_checkpoint(
        &self,
        job: &JobRecord,
        checkpoint: &[u8],
        records: Option<RecordBatch<'_>>,
    ) -> StoreResult<()> {
        check_size("the checkpoint", &job.id, checkpoint.len())?;
        if let Some(b) = &records {
            check_size("a record batch", &job.id, b.bytes.len())?;
        }
        let rec = serde_json::to_string(job).map_err(e)?;
        let written = rec.len() + checkpoint.len() + records.as_ref().map_or(0, |b| b.bytes.len());
        self.written.fetch_add(written as u64, Ordering::Relaxed);
        let (pool, id, status, node, cp) = (
            self.pool.clone(),
            job.id.clone(),
            status_str(job.status),
            self.node.clone(),
            checkpoint.to_vec(),
        );
        let batch = records.map(|b| (b.first as i64, b.bytes.to_vec()));
        self.block(async move {
            let mut tx = pool.begin().await.map_err(e)?;
            let n = sqlx::query(
                "UPDATE jobs SET record = $2, status = $3 \
                 WHERE id = $1 AND (lease_owner IS NULL OR lease_owner = $4)",
            )
            .bind(&id)
            .bind(rec)
            .bind(status)
            .bind(node)
            .execute(&mut *tx)
            .await
            .map_err(e)?
            .rows_affected();
            if n == 0 {
                return Err(Self::lease_lost(&id));
            }
            sqlx::query(
                "INSERT INTO checkpoints (job_id, data) VALUES ($1, $2) \
                 ON CONFLICT (job_id) DO UPDATE SET data = EXCLUDED.data",
            )
            .bind(&id)
            .bind(cp)
            .execute(&mut *tx)
            .await
            .map_err(e)?;
            if let Some((first, bytes)) = batch {
                sqlx::query(
                    "INSERT INTO record_batches (job_id, first, data) VALUES ($1, $2, $3) \
                     ON CONFLICT (job_id, first) DO UPDATE SET data = EXCLUDED.data",
                )
                .bind(&id)
                .bind(first)
                .bind(bytes)
                .execute(&mut *tx)
                .await
                .map_err(e)?;
            }
            tx.commit().await.map_err(e)
        })
    }

    fn get_checkpoint(&self, id: &str) -> StoreResult<Option<Vec<u8>>> {
        let (pool, id) = (self.pool.clone(), id.to_string());
        self.block(async move {
            sqlx::query_scalar("SELECT data FROM checkpoints WHERE job_id = $1")
                .bind(id)
                .fetch_optional(&pool)
                .await
                .map_err(e)
        })
    }

    fn get_records(&self, id: &str) -> StoreResult<Vec<(u64, Vec<u8>)>> {
        let (pool, id) = (self.pool.clone(), id.to_string());
        self.block(async move {
            let rows: Vec<(i64, Vec<u8>)> = sqlx::query_as(
                "SELECT first, data FROM record_batches WHERE job_id = $1 ORDER BY first",
            )
            .bind(id)
            .fetch_all(&pool)
            .await
            .map_err(e)?;
            Ok(rows.into_iter().map(|(f, b)| (f as u64, b)).collect())
        })
    }

    fn get_idempotency(&self, key: &str) -> StoreResult<Option<IdempotencyEntry>> {
        let (pool, key) = (self.pool.clone(), key.to_string());
        self.block(async move {
            let row: Option<(String, Option<i64>)> =
                sqlx::query_as("SELECT id, body_hash FROM jobs WHERE idempotency_key = $1")
                    .bind(key)
                    .fetch_optional(&pool)
                    .await
                    .map_err(e)?;
            Ok(row.map(|(job_id, h)| IdempotencyEntry {
                job_id,
                body_hash: h.unwrap_or(0) as u64,
            }))
        })
    }

    fn delete_job(&self, id: &str) -> StoreResult<bool> {
        let (pool, id) = (self.pool.clone(), id.to_string());
        self.block(async move {
            let n = sqlx::query("DELETE FROM jobs WHERE id = $1")
                .bind(id)
                .execute(&pool)
                .await
                .map_err(e)?
                .rows_affected();
            Ok(n > 0)
        })
    }

    fn bytes_written(&self) -> u64 {
        self.written.load(Ordering::Relaxed)
    }

    fn shared(&self) -> Option<&dyn SharedQueue> {
        Some(self)
    }
}
