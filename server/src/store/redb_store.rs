//! The embedded default store: one redb file `mlemp.redb` in the data directory.
//!
//! Tables: `jobs` (id -> JSON record), `scenes` (id -> MessagePack scene), `files`
//! ("id/name" -> bytes), `checkpoints` (id -> MessagePack checkpoint), `idempotency`
//! (key -> JSON entry). Job ids sort by creation time, so `jobs` iterates in creation order.

use super::{IdempotencyEntry, Store, StoreError, StoreResult};
use crate::jobs::model::JobRecord;
use redb::{Database, ReadableDatabase, ReadableTable, TableDefinition};
use std::path::Path;

const JOBS: TableDefinition<&str, &[u8]> = TableDefinition::new("jobs");
const SCENES: TableDefinition<&str, &[u8]> = TableDefinition::new("scenes");
const FILES: TableDefinition<&str, &[u8]> = TableDefinition::new("files");
const CHECKPOINTS: TableDefinition<&str, &[u8]> = TableDefinition::new("checkpoints");
const IDEMPOTENCY: TableDefinition<&str, &[u8]> = TableDefinition::new("idempotency");

/// Page cache of the store, bytes.
const CACHE_BYTES: usize = 64 << 20;

fn e(err: impl std::fmt::Display) -> StoreError {
    StoreError(err.to_string())
}

fn file_key(id: &str, name: &str) -> String {
    format!("{id}/{name}")
}

/// redb-backed [`Store`].
pub struct RedbStore {
    db: Database,
}

impl std::fmt::Debug for RedbStore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RedbStore").finish_non_exhaustive()
    }
}

impl RedbStore {
    /// Open (or create) the store in `dir` (created if missing). redb repairs the file after
    /// an unclean shutdown.
    ///
    /// # Errors
    /// The directory cannot be created, or the database cannot be opened (e.g. another server
    /// holds it).
    pub fn open(dir: &Path) -> StoreResult<RedbStore> {
        std::fs::create_dir_all(dir)
            .map_err(|err| StoreError(format!("creating {}: {err}", dir.display())))?;
        let path = dir.join("mlemp.redb");
        // redb's default page cache is 1 GiB; the server reads few pages per request
        let db = Database::builder()
            .set_cache_size(CACHE_BYTES)
            .create(&path)
            .map_err(|err| StoreError(format!("opening {}: {err}", path.display())))?;
        let txn = db.begin_write().map_err(e)?;
        for t in [JOBS, SCENES, FILES, CHECKPOINTS, IDEMPOTENCY] {
            txn.open_table(t).map_err(e)?;
        }
        txn.commit().map_err(e)?;
        Ok(RedbStore { db })
    }

    fn read_bytes(
        &self,
        table: TableDefinition<&str, &[u8]>,
        key: &str,
    ) -> StoreResult<Option<Vec<u8>>> {
        let txn = self.db.begin_read().map_err(e)?;
        let t = txn.open_table(table).map_err(e)?;
        Ok(t.get(key).map_err(e)?.map(|v| v.value().to_vec()))
    }

    fn write<F>(&self, f: F) -> StoreResult<()>
    where
        F: FnOnce(&redb::WriteTransaction) -> Result<(), redb::Error>,
    {
        let txn = self.db.begin_write().map_err(e)?;
        f(&txn).map_err(e)?;
        txn.commit().map_err(e)
    }
}

fn job_json(job: &JobRecord) -> StoreResult<Vec<u8>> {
    serde_json::to_vec(job).map_err(e)
}

impl Store for RedbStore {
    fn create_job(
        &self,
        job: &JobRecord,
        scene: &[u8],
        key: Option<(&str, &IdempotencyEntry)>,
    ) -> StoreResult<()> {
        let rec = job_json(job)?;
        let idem = key
            .map(|(k, entry)| serde_json::to_vec(entry).map(|b| (k, b)))
            .transpose()
            .map_err(e)?;
        self.write(|txn| {
            txn.open_table(JOBS)?
                .insert(job.id.as_str(), rec.as_slice())?;
            txn.open_table(SCENES)?.insert(job.id.as_str(), scene)?;
            if let Some((k, b)) = &idem {
                txn.open_table(IDEMPOTENCY)?.insert(*k, b.as_slice())?;
            }
            Ok(())
        })
    }

    fn put_job(&self, job: &JobRecord) -> StoreResult<()> {
        let rec = job_json(job)?;
        self.write(|txn| {
            txn.open_table(JOBS)?
                .insert(job.id.as_str(), rec.as_slice())?;
            Ok(())
        })
    }

    fn get_job(&self, id: &str) -> StoreResult<Option<JobRecord>> {
        self.read_bytes(JOBS, id)?
            .map(|b| serde_json::from_slice(&b).map_err(e))
            .transpose()
    }

    fn list_jobs(&self) -> StoreResult<Vec<JobRecord>> {
        let txn = self.db.begin_read().map_err(e)?;
        let t = txn.open_table(JOBS).map_err(e)?;
        let mut out = Vec::new();
        for row in t.iter().map_err(e)? {
            let (_, v) = row.map_err(e)?;
            out.push(serde_json::from_slice(v.value()).map_err(e)?);
        }
        Ok(out)
    }

    fn get_scene(&self, id: &str) -> StoreResult<Option<Vec<u8>>> {
        self.read_bytes(SCENES, id)
    }

    fn finish_job(&self, job: &JobRecord, files: &[(String, Vec<u8>)]) -> StoreResult<()> {
        let rec = job_json(job)?;
        self.write(|txn| {
            {
                let mut t = txn.open_table(FILES)?;
                for (name, bytes) in files {
                    t.insert(file_key(&job.id, name).as_str(), bytes.as_slice())?;
                }
            }
            txn.open_table(CHECKPOINTS)?.remove(job.id.as_str())?;
            txn.open_table(JOBS)?
                .insert(job.id.as_str(), rec.as_slice())?;
            Ok(())
        })
    }

    fn get_file(&self, id: &str, name: &str) -> StoreResult<Option<Vec<u8>>> {
        self.read_bytes(FILES, &file_key(id, name))
    }

    fn list_files(&self, id: &str) -> StoreResult<Vec<String>> {
        let txn = self.db.begin_read().map_err(e)?;
        let t = txn.open_table(FILES).map_err(e)?;
        // every key of this job lies in ["id/", "id0"): '0' follows '/' in ASCII
        let (lo, hi) = (format!("{id}/"), format!("{id}0"));
        let mut out = Vec::new();
        for row in t.range(lo.as_str()..hi.as_str()).map_err(e)? {
            let (k, _) = row.map_err(e)?;
            out.push(k.value()[lo.len()..].to_string());
        }
        Ok(out)
    }

    fn put_checkpoint(&self, job: &JobRecord, checkpoint: &[u8]) -> StoreResult<()> {
        let rec = job_json(job)?;
        self.write(|txn| {
            txn.open_table(CHECKPOINTS)?
                .insert(job.id.as_str(), checkpoint)?;
            txn.open_table(JOBS)?
                .insert(job.id.as_str(), rec.as_slice())?;
            Ok(())
        })
    }

    fn get_checkpoint(&self, id: &str) -> StoreResult<Option<Vec<u8>>> {
        self.read_bytes(CHECKPOINTS, id)
    }

    fn get_idempotency(&self, key: &str) -> StoreResult<Option<IdempotencyEntry>> {
        self.read_bytes(IDEMPOTENCY, key)?
            .map(|b| serde_json::from_slice(&b).map_err(e))
            .transpose()
    }
}
