//! Durable job storage behind the [`Store`] trait (the embedded redb store is the default; a
//! networked store can be added as another implementation).
//!
//! Owns: job records (JSON), submitted scenes and checkpoints (MessagePack, bit-exact floats),
//! the run-directory files of finished jobs, and the idempotency-key index. Knows nothing about
//! HTTP or the job runtime.

mod redb_store;

pub use redb_store::RedbStore;

use crate::jobs::model::JobRecord;

/// A storage failure (logged by the caller; never echoed to HTTP clients).
#[derive(Debug, thiserror::Error)]
#[error("store: {0}")]
pub struct StoreError(pub String);

/// Result alias for store operations.
pub type StoreResult<T> = Result<T, StoreError>;

/// What an `Idempotency-Key` maps to.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct IdempotencyEntry {
    pub job_id: String,
    /// FNV-1a 64 of the request body.
    pub body_hash: u64,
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
    /// All job records in id (= creation) order.
    fn list_jobs(&self) -> StoreResult<Vec<JobRecord>>;
    /// The submitted scene (MessagePack of `mlemp_core::Scene`).
    fn get_scene(&self, id: &str) -> StoreResult<Option<Vec<u8>>>;
    /// Finish a job: store its files and final record and drop its checkpoint, atomically.
    fn finish_job(&self, job: &JobRecord, files: &[(String, Vec<u8>)]) -> StoreResult<()>;
    /// One stored file of a job.
    fn get_file(&self, id: &str, name: &str) -> StoreResult<Option<Vec<u8>>>;
    /// Names of a job's stored files.
    fn list_files(&self, id: &str) -> StoreResult<Vec<String>>;
    /// Replace a job's checkpoint and record together.
    fn put_checkpoint(&self, job: &JobRecord, checkpoint: &[u8]) -> StoreResult<()>;
    /// A job's last checkpoint.
    fn get_checkpoint(&self, id: &str) -> StoreResult<Option<Vec<u8>>>;
    /// Look up an idempotency key.
    fn get_idempotency(&self, key: &str) -> StoreResult<Option<IdempotencyEntry>>;
}
