//! The embedded default store: one redb file `mlemp.redb` in the data directory.
//!
//! Tables: `jobs` (id -> JSON record), `scenes` (id -> MessagePack scene), `files`
//! ("id/name" -> bytes), `checkpoints` (id -> MessagePack checkpoint), `records`
//! ((id, first index) -> MessagePack batch of diagnostics records), `idempotency` (key -> JSON
//! entry). Every value is sealed with its checksum ([`Sealed`]). Job ids sort by creation time,
//! so `jobs` iterates in creation order.

use super::{IdempotencyEntry, RecordBatch, Sealed, Store, StoreError, StoreResult};
use crate::record::JobRecord;
use redb::{Database, ReadableDatabase, ReadableTable, TableDefinition, TableHandle};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

const JOBS: TableDefinition<&str, &[u8]> = TableDefinition::new("jobs");
const SCENES: TableDefinition<&str, &[u8]> = TableDefinition::new("scenes");
const FILES: TableDefinition<&str, &[u8]> = TableDefinition::new("files");
const CHECKPOINTS: TableDefinition<&str, &[u8]> = TableDefinition::new("checkpoints");
const RECORDS: TableDefinition<(&str, u64), &[u8]> = TableDefinition::new("records");
const IDEMPOTENCY: TableDefinition<&str, &[u8]> = TableDefinition::new("idempotency");

/// Page cache of the store, bytes.
const CACHE_BYTES: usize = 64 << 20;

fn e(err: impl std::fmt::Display) -> StoreError {
    StoreError::Other(err.to_string())
}

/// Run a store operation, turning a panic inside redb (it panics on some damaged pages) into
/// [`StoreError::Corrupt`] naming `what`, so a damaged file never takes a request down.
fn guard<T>(what: impl FnOnce() -> String, f: impl FnOnce() -> StoreResult<T>) -> StoreResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        tracing::error!(panic = %msg, "the store panicked: treating the value as corrupt");
        Err(StoreError::Corrupt(what()))
    })
}

fn file_key(id: &str, name: &str) -> String {
    format!("{id}/{name}")
}

/// The checksum key of a value: table name and row key.
fn sum_key(table: &str, key: &str) -> String {
    format!("{table}:{key}")
}

fn records_key(id: &str, first: u64) -> String {
    format!("records:{id}#{first}")
}

/// redb-backed [`Store`].
pub struct RedbStore {
    db: Database,
    written: AtomicU64,
}

impl std::fmt::Debug for RedbStore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RedbStore").finish_non_exhaustive()
    }
}

impl RedbStore {
    /// Open (or create) the store in `dir` (created if missing). redb repairs the file after
    /// an unclean shutdown. An existing zero-byte `mlemp.redb` is refused (it is not a new
    /// store: something truncated it).
    ///
    /// # Errors
    /// The directory cannot be created, the file is empty, or the database cannot be opened
    /// (e.g. another server holds it, or it is damaged); the message names the file.
    pub fn open(dir: &Path) -> StoreResult<RedbStore> {
        let path = dir.join("mlemp.redb");
        guard(
            || format!("{} (redb panicked opening it)", path.display()),
            || Self::open_unguarded(dir),
        )
    }

    fn open_unguarded(dir: &Path) -> StoreResult<RedbStore> {
        std::fs::create_dir_all(dir)
            .map_err(|err| StoreError::Other(format!("creating {}: {err}", dir.display())))?;
        let path = dir.join("mlemp.redb");
        if std::fs::metadata(&path).is_ok_and(|m| m.len() == 0) {
            return Err(StoreError::Other(format!(
                "{} is empty (0 bytes): it is not a store; restore it from a backup or move it away to start a new one",
                path.display()
            )));
        }
        let named = |err: &dyn std::fmt::Display| {
            StoreError::Other(format!("opening {}: {err}", path.display()))
        };
        // redb's default page cache is 1 GiB; the server reads few pages per request
        let db = Database::builder()
            .set_cache_size(CACHE_BYTES)
            .create(&path)
            .map_err(|err| named(&err))?;
        let txn = db.begin_write().map_err(|err| named(&err))?;
        for t in [JOBS, SCENES, FILES, CHECKPOINTS, IDEMPOTENCY] {
            txn.open_table(t).map_err(|err| named(&err))?;
        }
        txn.open_table(RECORDS).map_err(|err| named(&err))?;
        txn.commit().map_err(|err| named(&err))?;
        Ok(RedbStore {
            db,
            written: AtomicU64::new(0),
        })
    }

    fn read_bytes(
        &self,
        table: TableDefinition<&str, &[u8]>,
        key: &str,
    ) -> StoreResult<Option<Vec<u8>>> {
        let name = table.name().to_string();
        guard(
            || format!("{name} `{key}`"),
            || {
                let txn = self.db.begin_read().map_err(e)?;
                let t = txn.open_table(table).map_err(e)?;
                match t.get(key).map_err(e)? {
                    None => Ok(None),
                    Some(v) => Sealed::open(&sum_key(&name, key), v.value())
                        .map(|p| Some(p.to_vec()))
                        .ok_or_else(|| StoreError::Corrupt(format!("{name} `{key}`"))),
                }
            },
        )
    }

    /// Seal `payload` for `table`/`key`, counting its bytes.
    fn seal(&self, table: &str, key: &str, payload: &[u8]) -> Vec<u8> {
        self.written
            .fetch_add(payload.len() as u64, Ordering::Relaxed);
        Sealed::seal(&sum_key(table, key), payload)
    }

    fn write<F>(&self, f: F) -> StoreResult<()>
    where
        F: FnOnce(&redb::WriteTransaction) -> Result<(), redb::Error>,
    {
        guard(
            || "a write transaction".into(),
            || {
                let txn = self.db.begin_write().map_err(e)?;
                f(&txn).map_err(e)?;
                txn.commit().map_err(e)
            },
        )
    }
}

fn job_json(job: &JobRecord) -> StoreResult<Vec<u8>> {
    serde_json::to_vec(job).map_err(e)
}

fn decode_job(key: &str, payload: &[u8]) -> StoreResult<JobRecord> {
    serde_json::from_slice(payload).map_err(|_| StoreError::Corrupt(format!("jobs `{key}`")))
}

impl Store for RedbStore {
    fn create_job(
        &self,
        job: &JobRecord,
        scene: &[u8],
        key: Option<(&str, &IdempotencyEntry)>,
    ) -> StoreResult<()> {
        let id = job.id.as_str();
        let rec = self.seal("jobs", id, &job_json(job)?);
        let scene = self.seal("scenes", id, scene);
        let idem = key
            .map(|(k, entry)| {
                serde_json::to_vec(entry).map(|b| (k, self.seal("idempotency", k, &b)))
            })
            .transpose()
            .map_err(e)?;
        self.write(|txn| {
            txn.open_table(JOBS)?.insert(id, rec.as_slice())?;
            txn.open_table(SCENES)?.insert(id, scene.as_slice())?;
            if let Some((k, b)) = &idem {
                txn.open_table(IDEMPOTENCY)?.insert(*k, b.as_slice())?;
            }
            Ok(())
        })
    }

    fn put_job(&self, job: &JobRecord) -> StoreResult<()> {
        let rec = self.seal("jobs", &job.id, &job_json(job)?);
        self.write(|txn| {
            txn.open_table(JOBS)?
                .insert(job.id.as_str(), rec.as_slice())?;
            Ok(())
        })
    }

    fn get_job(&self, id: &str) -> StoreResult<Option<JobRecord>> {
        self.read_bytes(JOBS, id)?
            .map(|b| decode_job(id, &b))
            .transpose()
    }

    fn list_jobs(&self) -> StoreResult<Vec<JobRecord>> {
        guard(|| "the job table".into(), || self.list_jobs_unguarded())
    }

    fn get_scene(&self, id: &str) -> StoreResult<Option<Vec<u8>>> {
        self.read_bytes(SCENES, id)
    }

    fn finish_job(&self, job: &JobRecord, files: &[(String, Vec<u8>)]) -> StoreResult<()> {
        self.finish_job_unguarded(job, files)
    }

    fn get_file(&self, id: &str, name: &str) -> StoreResult<Option<Vec<u8>>> {
        self.read_bytes(FILES, &file_key(id, name))
    }

    fn list_files(&self, id: &str) -> StoreResult<Vec<String>> {
        guard(
            || format!("files of `{id}`"),
            || self.list_files_unguarded(id),
        )
    }

    fn put_checkpoint(
        &self,
        job: &JobRecord,
        checkpoint: &[u8],
        records: Option<RecordBatch<'_>>,
    ) -> StoreResult<()> {
        self.put_checkpoint_unguarded(job, checkpoint, records)
    }

    fn get_checkpoint(&self, id: &str) -> StoreResult<Option<Vec<u8>>> {
        self.read_bytes(CHECKPOINTS, id)
    }

    fn get_records(&self, id: &str) -> StoreResult<Vec<(u64, Vec<u8>)>> {
        guard(
            || format!("records of `{id}`"),
            || self.get_records_unguarded(id),
        )
    }

    fn get_idempotency(&self, key: &str) -> StoreResult<Option<IdempotencyEntry>> {
        self.read_bytes(IDEMPOTENCY, key)?
            .map(|b| serde_json::from_slice(&b).map_err(e))
            .transpose()
    }

    fn delete_job(&self, id: &str) -> StoreResult<bool> {
        self.delete_job_unguarded(id)
    }

    fn bytes_written(&self) -> u64 {
        self.written.load(Ordering::Relaxed)
    }
}

/// The bodies of the multi-row operations (run under [`guard`] or inside `write`).
impl RedbStore {
    fn list_jobs_unguarded(&self) -> StoreResult<Vec<JobRecord>> {
        let txn = self.db.begin_read().map_err(e)?;
        let t = txn.open_table(JOBS).map_err(e)?;
        let mut out = Vec::new();
        for row in t.iter().map_err(e)? {
            let (k, v) = row.map_err(e)?;
            let key = k.value();
            match Sealed::open(&sum_key("jobs", key), v.value()).map(|p| decode_job(key, p)) {
                Some(Ok(job)) => out.push(job),
                _ => tracing::error!(job = %key, "job record fails its checksum: left out"),
            }
        }
        Ok(out)
    }

    fn finish_job_unguarded(
        &self,
        job: &JobRecord,
        files: &[(String, Vec<u8>)],
    ) -> StoreResult<()> {
        let id = job.id.as_str();
        let rec = self.seal("jobs", id, &job_json(job)?);
        let sealed: Vec<(String, Vec<u8>)> = files
            .iter()
            .map(|(name, bytes)| {
                let k = file_key(id, name);
                let v = self.seal("files", &k, bytes);
                (k, v)
            })
            .collect();
        self.write(|txn| {
            {
                let mut t = txn.open_table(FILES)?;
                for (k, v) in &sealed {
                    t.insert(k.as_str(), v.as_slice())?;
                }
            }
            txn.open_table(CHECKPOINTS)?.remove(id)?;
            txn.open_table(RECORDS)?
                .retain_in((id, 0)..=(id, u64::MAX), |_, _| false)?;
            txn.open_table(JOBS)?.insert(id, rec.as_slice())?;
            Ok(())
        })
    }

    fn list_files_unguarded(&self, id: &str) -> StoreResult<Vec<String>> {
        let txn = self.db.begin_read().map_err(e)?;
        let t = txn.open_table(FILES).map_err(e)?;
        // every key of this job lies in ["id/", "id0"): '0' follows '/' in ASCII
        let (lo, hi) = (format!("{id}/"), format!("{id}0"));
        let mut out = Vec::new();
        for row in t.range(lo.as_str()..hi.as_str()).map_err(e)? {
            let (k, _) = row.map_err(e)?;
            let key = k.value();
            // a damaged page can hand back a key outside the range
            match key.strip_prefix(lo.as_str()) {
                Some(name) => out.push(name.to_string()),
                None => return Err(StoreError::Corrupt(format!("files of `{id}`"))),
            }
        }
        Ok(out)
    }

    fn put_checkpoint_unguarded(
        &self,
        job: &JobRecord,
        checkpoint: &[u8],
        records: Option<RecordBatch<'_>>,
    ) -> StoreResult<()> {
        let id = job.id.as_str();
        let rec = self.seal("jobs", id, &job_json(job)?);
        let cp = self.seal("checkpoints", id, checkpoint);
        let batch = records.map(|b| (b.first, self.seal("", &records_key(id, b.first), b.bytes)));
        self.write(|txn| {
            txn.open_table(CHECKPOINTS)?.insert(id, cp.as_slice())?;
            if let Some((first, b)) = &batch {
                txn.open_table(RECORDS)?
                    .insert((id, *first), b.as_slice())?;
            }
            txn.open_table(JOBS)?.insert(id, rec.as_slice())?;
            Ok(())
        })
    }

    fn get_records_unguarded(&self, id: &str) -> StoreResult<Vec<(u64, Vec<u8>)>> {
        let txn = self.db.begin_read().map_err(e)?;
        let t = txn.open_table(RECORDS).map_err(e)?;
        let mut out = Vec::new();
        for row in t.range((id, 0)..=(id, u64::MAX)).map_err(e)? {
            let (k, v) = row.map_err(e)?;
            let (kid, first) = k.value();
            let payload = (kid == id)
                .then(|| Sealed::open(&sum_key("", &records_key(id, first)), v.value()))
                .flatten()
                .ok_or_else(|| StoreError::Corrupt(format!("records of `{id}`")))?;
            out.push((first, payload.to_vec()));
        }
        Ok(out)
    }

    fn delete_job_unguarded(&self, id: &str) -> StoreResult<bool> {
        // the idempotency key is in the record; a damaged record still gets deleted
        let key = match self.get_job(id) {
            Ok(j) => j.and_then(|j| j.idempotency_key),
            Err(_) => None,
        };
        let (lo, hi) = (file_key(id, ""), format!("{id}0"));
        let mut existed = false;
        self.write(|txn| {
            existed = txn.open_table(JOBS)?.remove(id)?.is_some();
            txn.open_table(SCENES)?.remove(id)?;
            txn.open_table(CHECKPOINTS)?.remove(id)?;
            txn.open_table(FILES)?
                .retain_in(lo.as_str()..hi.as_str(), |_, _| false)?;
            txn.open_table(RECORDS)?
                .retain_in((id, 0)..=(id, u64::MAX), |_, _| false)?;
            if let Some(k) = &key {
                txn.open_table(IDEMPOTENCY)?.remove(k.as_str())?;
            }
            Ok(())
        })?;
        Ok(existed)
    }
}
