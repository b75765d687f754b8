//! Durable job storage behind the [`Store`] trait: the embedded redb store (the default, one
//! process) and the PostgreSQL store (`--store postgres://...`, feature `postgres`), which also
//! holds the queue that many API nodes and workers share ([`SharedQueue`]).
//!
//! Owns: job records (JSON), submitted scenes and checkpoints (MessagePack, bit-exact floats),
//! the diagnostics records of running jobs (appended in batches at each checkpoint), the
//! run-directory files of finished jobs, and the idempotency-key index. Every stored value
//! carries a checksum ([`checksum`]) verified on every read: a mismatch is
//! [`StoreError::Corrupt`], never wrong bytes. Knows nothing about HTTP or the job runtime.

mod checksum;
#[cfg(feature = "postgres")]
mod pg_events;
#[cfg(feature = "postgres")]
mod pg_queue;
#[cfg(feature = "postgres")]
mod pg_store;
mod redb_store;

pub use checksum::{Sealed, sha256_hex};
#[cfg(feature = "postgres")]
pub use pg_store::{PgStore, SCHEMA_VERSION};
pub use redb_store::RedbStore;

use std::sync::Arc;
use std::time::Duration;

use crate::record::JobRecord;

/// A storage failure (logged by the caller; never echoed to HTTP clients).
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// A stored value failed its checksum, cannot be decoded, or made the database panic:
    /// names the value.
    #[error("store: {0} is damaged (checksum mismatch or unreadable page)")]
    Corrupt(String),
    /// The database cannot be reached right now (connection refused or cut, no connection
    /// within the pool's timeout, database not accepting connections): transient; HTTP
    /// answers 503 `store_unavailable`, workers retry with backoff.
    #[error("store unavailable: {0}")]
    Unavailable(String),
    /// Any other failure (I/O, the database, encoding).
    #[error("store: {0}")]
    Other(String),
}

impl StoreError {
    /// True for [`StoreError::Unavailable`] (worth retrying once the database is back).
    pub fn is_unavailable(&self) -> bool {
        matches!(self, StoreError::Unavailable(_))
    }
}

/// Result alias for store operations.
pub type StoreResult<T> = Result<T, StoreError>;

/// What an `Idempotency-Key` maps to.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct IdempotencyEntry {
    /// The job the key created.
    pub job_id: String,
    /// FNV-1a 64 of the request body.
    pub body_hash: u64,
}

/// A batch of diagnostics records appended with a checkpoint: `first` is the index (from 0)
/// of its first record in the job's run, `bytes` the encoded records.
#[derive(Debug, Clone, Copy)]
pub struct RecordBatch<'a> {
    /// Index of the first record in the job's run.
    pub first: u64,
    /// The encoded records.
    pub bytes: &'a [u8],
}

/// Durable job storage. Every method is one atomic transaction.
pub trait Store: Send + Sync + 'static {
    /// Insert a new job with its scene (and idempotency key, if any) atomically.
    fn create_job(
        &self,
        job: &JobRecord,
        scene: &[u8],
        key: Option<(&str, &IdempotencyEntry)>,
    ) -> StoreResult<()>;
    /// Overwrite a job record.
    fn put_job(&self, job: &JobRecord) -> StoreResult<()>;
    /// One job record.
    fn get_job(&self, id: &str) -> StoreResult<Option<JobRecord>>;
    /// All readable job records in id (= creation) order; a record that fails its checksum
    /// is logged and left out (its `get_job` answers [`StoreError::Corrupt`]).
    fn list_jobs(&self) -> StoreResult<Vec<JobRecord>>;
    /// The submitted scene (MessagePack of `mlemp_core::Scene`).
    fn get_scene(&self, id: &str) -> StoreResult<Option<Vec<u8>>>;
    /// Finish a job: store its files and final record, drop its checkpoint and record
    /// batches, atomically.
    fn finish_job(&self, job: &JobRecord, files: &[(String, Vec<u8>)]) -> StoreResult<()>;
    /// One stored file of a job.
    fn get_file(&self, id: &str, name: &str) -> StoreResult<Option<Vec<u8>>>;
    /// Names of a job's stored files.
    fn list_files(&self, id: &str) -> StoreResult<Vec<String>>;
    /// Replace a job's checkpoint and record, and append the records produced since the
    /// previous checkpoint, together (bytes written grow linearly with the steps).
    fn put_checkpoint(
        &self,
        job: &JobRecord,
        checkpoint: &[u8],
        records: Option<RecordBatch<'_>>,
    ) -> StoreResult<()>;
    /// A job's last checkpoint.
    fn get_checkpoint(&self, id: &str) -> StoreResult<Option<Vec<u8>>>;
    /// A job's appended record batches, in order: (first index, bytes).
    fn get_records(&self, id: &str) -> StoreResult<Vec<(u64, Vec<u8>)>>;
    /// Look up an idempotency key.
    fn get_idempotency(&self, key: &str) -> StoreResult<Option<IdempotencyEntry>>;
    /// Remove a job and everything stored for it (record, scene, files, checkpoint, records,
    /// idempotency key); false when there was no such job.
    fn delete_job(&self, id: &str) -> StoreResult<bool>;
    /// Payload bytes handed to the store since it was opened (what the writes cost; for
    /// tests and the bench).
    fn bytes_written(&self) -> u64;
    /// The queue this store shares with other processes, if it is a shared store (None: the
    /// queue lives in this process, as with redb).
    fn shared(&self) -> Option<&dyn SharedQueue> {
        None
    }
}

impl std::fmt::Debug for dyn Store {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.shared().is_some() {
            "Store(shared)"
        } else {
            "Store(local)"
        })
    }
}

/// A job as claimed from a shared queue.
#[derive(Debug, Clone)]
pub struct Claim {
    /// The job record as stored (status `queued`, or `running` when a lease expired).
    pub job: JobRecord,
    /// Claims of this job so far, this one included.
    pub attempts: u32,
    /// Cancellation was requested (from any node).
    pub cancel_requested: bool,
    /// The job was held by a worker whose lease expired (a takeover, not a first claim).
    pub lease_expired: bool,
}

/// The lease of a job this node holds, after a heartbeat.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LeaseState {
    /// The job.
    pub id: String,
    /// Cancellation was requested (from any node).
    pub cancel_requested: bool,
}

/// An event of a job running on another node, relayed through the database
/// ([`SharedQueue::watch`]).
#[derive(Debug, Clone)]
pub enum RemoteEvent {
    /// One event: the JSON text of a `record::Event`; `is_final` on the job's last state event.
    Event {
        /// The event as JSON text.
        text: Arc<str>,
        /// The final state event of the job.
        is_final: bool,
    },
    /// Events may have been lost (the listening connection was cut, or the publishing node
    /// dropped events): re-read the job from the store.
    Resync,
}

/// Operational numbers of a shared queue, for `/metrics` (cluster-wide: read from the database).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct QueueMetrics {
    /// Jobs by status (`queued`, `running`, `succeeded`, `failed`, `cancelled`).
    pub by_status: Vec<(String, u64)>,
    /// Jobs holding an unexpired lease, by the node holding it.
    pub claimed_by: Vec<(String, u64)>,
    /// Claims of a job whose lease had expired (its worker stopped heartbeating), since the
    /// database was created.
    pub lease_expiries: u64,
    /// Solver steps done by each node since it started, as its last heartbeat reported them.
    pub steps_by_node: Vec<(String, u64)>,
}

/// The queue of a store shared by many processes (API nodes and workers on any machines).
/// A worker claims a job with a lease and renews it by heartbeat; a job whose lease expires is
/// claimable again and resumes from its last checkpoint. Writes of a job's checkpoint and
/// final result are refused unless this node holds its lease.
pub trait SharedQueue: Send + Sync {
    /// This node's name in `lease_owner`.
    fn node_id(&self) -> &str;
    /// Claim the oldest claimable job for `lease`: queued, released, or running with a lease
    /// that expired at least `backoff * 2^(attempts - 1)` ago (attempts = claims so far, capped
    /// at 2^10), so a job whose workers keep vanishing is retried ever more slowly.
    fn claim(&self, lease: Duration, backoff: Duration) -> StoreResult<Option<Claim>>;
    /// Renew the leases of `ids` held by this node for `lease`; the ones still held.
    fn heartbeat(&self, ids: &[String], lease: Duration) -> StoreResult<Vec<LeaseState>>;
    /// Give up the lease of a job (graceful shutdown): another worker may take it at once.
    fn release(&self, id: &str) -> StoreResult<()>;
    /// Ask for a job to be cancelled (the worker holding it sees it at its next heartbeat);
    /// false when there is no such unfinished job.
    fn request_cancel(&self, id: &str) -> StoreResult<bool>;
    /// Jobs waiting for a worker.
    fn queued_count(&self) -> StoreResult<usize>;
    /// Round trip to the database.
    fn ping(&self) -> StoreResult<()>;
    /// Relay an event of a job this node runs to the other nodes' [`SharedQueue::watch`]ers
    /// (never blocks; events are sent in order, batched, in the background).
    fn publish(&self, job: &str, event: &str, is_final: bool);
    /// Follow the events other nodes [`publish`](SharedQueue::publish) for `job`: events
    /// published after this returns are received.
    fn watch(&self, job: &str) -> StoreResult<tokio::sync::broadcast::Receiver<RemoteEvent>>;
    /// Record this node's solver step counter (heartbeat; for `/metrics`).
    fn report_node(&self, steps: u64) -> StoreResult<()>;
    /// Cluster-wide queue numbers for `/metrics`.
    fn metrics(&self) -> StoreResult<QueueMetrics>;
}
