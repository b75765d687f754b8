//! The job runtime: a bounded queue, a fixed set of worker threads (each with its own rayon pool
//! that runs one job at a time), cancellation, live state and event fan-out, and recovery after
//! a restart. Jobs are persisted through [`crate::store::Store`]; HTTP lives in `routes/`.

mod codec;
mod finish;
pub mod frames;
mod live;
pub use crate::record as model;
mod recovery;
mod remote;
pub mod shared;
mod worker;

pub use codec::{fnv1a, from_msgpack, to_msgpack};
pub use live::{FieldSource, Live, Msg, Remote, Snapshot, Subscription};
pub use shared::LeaseConfig;

use crate::config::Retention;
use crate::store::{IdempotencyEntry, Store, StoreError};
use crate::time::now_ms;
use finish::{job_done, synthetic_result};
use mlemp_core::Scene;
use model::{JobRecord, JobStatus, Progress};
use std::collections::{BTreeMap, HashMap, HashSet, VecDeque};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Duration;

/// Internal (not run-directory) files stored with a finished job: the final fields and
/// particles in MessagePack, so every format and field name can be served bit-exactly.
pub const FIELDS_BIN: &str = "_fields.msgpack";
/// Internal file holding a finished job's final particles in MessagePack.
pub const PARTICLES_BIN: &str = "_particles.msgpack";

/// Runtime settings of the job system.
#[derive(Debug, Clone)]
pub struct JobConfig {
    /// Jobs run at once.
    pub workers: usize,
    /// rayon threads per running job.
    pub threads: usize,
    /// Queued (not yet running) jobs accepted before submissions get 429.
    pub max_queue: usize,
    /// Checkpoint a running job every this many steps (0: never).
    pub checkpoint_every: u64,
    /// Fault injection for tests: panic inside the solver's monitor after this step (None in
    /// every real configuration; not reachable from flags or the environment).
    #[doc(hidden)]
    pub panic_after_step: Option<u64>,
    /// Prune finished jobs beyond this (at start and after each job finishes); None keeps all.
    pub keep_finished: Option<Retention>,
}

/// Lock a mutex, recovering from poisoning (a panicking holder leaves consistent data here:
/// every critical section is a plain field update).
pub(crate) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Why a submission was refused.
#[derive(Debug)]
pub enum SubmitError {
    /// The queue is full.
    QueueFull {
        /// Jobs queued at the time.
        queued: usize,
    },
    /// The `Idempotency-Key` was used before with a different body.
    KeyReused {
        /// The job the key already names.
        job_id: String,
    },
    /// The server is shutting down.
    ShuttingDown,
    /// The store failed.
    Store(StoreError),
}

impl From<StoreError> for SubmitError {
    fn from(e: StoreError) -> Self {
        SubmitError::Store(e)
    }
}

/// What `DELETE /v1/jobs/{id}` found.
#[derive(Debug)]
pub enum Deleted {
    /// The job and its files are gone.
    Removed,
    /// No such job.
    NotFound,
    /// The job is queued or running: cancel it first.
    NotFinished(JobStatus),
}

/// Run times of the jobs finished by this process (for the queue drain estimate).
#[derive(Debug, Default)]
struct RunStats {
    jobs: u64,
    total_s: f64,
}

struct Inner {
    queue: VecDeque<Arc<Live>>,
    live: HashMap<String, Arc<Live>>,
    stopping: bool,
    seq: u64,
}

/// The job system.
pub struct JobManager {
    store: Arc<dyn Store>,
    cfg: JobConfig,
    inner: Mutex<Inner>,
    cv: Condvar,
    submit_lock: Mutex<()>,
    workers: Mutex<Vec<std::thread::JoinHandle<()>>>,
    /// Jobs with a stored value that failed its checksum.
    damaged: Mutex<HashSet<String>>,
    stats: Mutex<RunStats>,
    /// Lease settings on a shared queue (unused with a local queue).
    lease: LeaseConfig,
    /// Stops the heartbeat thread (after the workers have stopped).
    hb_stop: AtomicBool,
    heartbeat: Mutex<Option<std::thread::JoinHandle<()>>>,
    /// Solver steps done by this process's workers since it started (`/metrics`).
    steps: AtomicU64,
}

impl std::fmt::Debug for JobManager {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JobManager")
            .field("cfg", &self.cfg)
            .finish_non_exhaustive()
    }
}

impl JobManager {
    /// Open the job system on `store`: re-queue interrupted and queued jobs (interrupted ones
    /// resume from their checkpoint or from the start, recorded in `restart`), then start the
    /// workers.
    ///
    /// # Errors
    /// The store cannot be read, or a worker pool cannot be built.
    pub fn open(store: Arc<dyn Store>, cfg: JobConfig) -> Result<Arc<JobManager>, StoreError> {
        Self::open_with(store, cfg, LeaseConfig::default())
    }

    /// As [`JobManager::open`], with the lease settings used when `store` is shared
    /// ([`Store::shared`]). On a shared store nothing is re-queued at start (another node may
    /// hold the jobs: leases decide), `cfg.workers` may be 0 (an API node that only serves), and
    /// the workers claim jobs from the database instead of a local queue.
    ///
    /// # Errors
    /// As [`JobManager::open`].
    pub fn open_with(
        store: Arc<dyn Store>,
        cfg: JobConfig,
        lease: LeaseConfig,
    ) -> Result<Arc<JobManager>, StoreError> {
        let shared = store.shared().is_some();
        let mut resumed = Vec::new();
        let mut queued = Vec::new();
        let now = now_ms();
        let local = if shared {
            Vec::new()
        } else {
            store.list_jobs()?
        };
        for mut job in local {
            match job.status {
                JobStatus::Running => {
                    recovery::requeue_interrupted(store.as_ref(), &mut job, now)?;
                    store.put_job(&job)?;
                    resumed.push(Live::new(job));
                }
                JobStatus::Queued => queued.push(Live::new(job)),
                _ => {}
            }
        }
        let mut inner = Inner {
            queue: VecDeque::new(),
            live: HashMap::new(),
            stopping: false,
            seq: 0,
        };
        for l in resumed.into_iter().chain(queued) {
            inner.live.insert(l.id.clone(), l.clone());
            inner.queue.push_back(l);
        }
        let mgr = Arc::new(JobManager {
            store,
            cfg: cfg.clone(),
            inner: Mutex::new(inner),
            cv: Condvar::new(),
            submit_lock: Mutex::new(()),
            workers: Mutex::new(Vec::new()),
            damaged: Mutex::new(HashSet::new()),
            stats: Mutex::new(RunStats::default()),
            lease,
            hb_stop: AtomicBool::new(false),
            heartbeat: Mutex::new(None),
            steps: AtomicU64::new(0),
        });
        mgr.prune()?;
        let workers = if shared {
            cfg.workers
        } else {
            cfg.workers.max(1)
        };
        if shared && workers > 0 {
            let m = mgr.clone();
            let h = std::thread::Builder::new()
                .name("mlemp-heartbeat".into())
                .spawn(move || shared::heartbeat(m))
                .map_err(|e| StoreError::Other(format!("starting the heartbeat: {e}")))?;
            *lock(&mgr.heartbeat) = Some(h);
        }
        for w in 0..workers {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(cfg.threads.max(1))
                .thread_name(move |i| format!("mlemp-w{w}-t{i}"))
                .build()
                .map_err(|e| StoreError::Other(format!("building the solver pool: {e}")))?;
            let m = mgr.clone();
            let h = std::thread::Builder::new()
                .name(format!("mlemp-worker-{w}"))
                .spawn(move || worker::run(m, pool))
                .map_err(|e| StoreError::Other(format!("starting a worker: {e}")))?;
            lock(&mgr.workers).push(h);
        }
        Ok(mgr)
    }

    /// The job configuration.
    pub fn config(&self) -> &JobConfig {
        &self.cfg
    }

    /// The job store.
    pub fn store(&self) -> &Arc<dyn Store> {
        &self.store
    }

    fn new_id(&self) -> String {
        let seq = {
            let mut g = lock(&self.inner);
            g.seq += 1;
            g.seq
        };
        // time-ordered: ms since epoch, then a per-process counter and a random tail
        let rand = std::collections::hash_map::RandomState::new();
        let r = std::hash::BuildHasher::hash_one(&rand, seq) & 0xff_ffff;
        format!("j{:012x}{:04x}{:06x}", now_ms(), seq & 0xffff, r)
    }

    /// Queue a validated scene. With an idempotency key, the same key and body return the
    /// existing job (`false` = not newly created).
    ///
    /// # Errors
    /// [`SubmitError`]: queue full, key reused with a different body, shutting down, store.
    pub fn submit(
        &self,
        scene: &Scene,
        body: &[u8],
        key: Option<&str>,
    ) -> Result<(JobRecord, bool), SubmitError> {
        let _guard = lock(&self.submit_lock);
        let body_hash = fnv1a(body);
        if let Some(k) = key
            && let Some(entry) = self.store.get_idempotency(k)?
        {
            if entry.body_hash != body_hash {
                return Err(SubmitError::KeyReused {
                    job_id: entry.job_id,
                });
            }
            if let Some(job) = self.get(&entry.job_id)? {
                return Ok((job, false));
            }
        }
        {
            let g = lock(&self.inner);
            if g.stopping {
                return Err(SubmitError::ShuttingDown);
            }
            if self.store.shared().is_none() && g.queue.len() >= self.cfg.max_queue {
                return Err(SubmitError::QueueFull {
                    queued: g.queue.len(),
                });
            }
        }
        if let Some(q) = self.store.shared() {
            let queued = q.queued_count()?;
            if queued >= self.cfg.max_queue {
                return Err(SubmitError::QueueFull { queued });
            }
        }
        let id = self.new_id();
        let t_end = scene.stop.t_end;
        let job = JobRecord {
            id: id.clone(),
            name: scene.name.clone(),
            status: JobStatus::Queued,
            reason: None,
            stopped_by: None,
            message: None,
            created_ms: now_ms(),
            started_ms: None,
            finished_ms: None,
            progress: Progress {
                t_end,
                ..Progress::default()
            },
            last: None,
            cancel_requested: false,
            restarts: 0,
            restart: None,
            idempotency_key: key.map(str::to_string),
            run_start_step: 0,
            run_start_fraction: 0.0,
            checkpoint_progress: None,
            damaged: false,
        };
        let entry = IdempotencyEntry {
            job_id: id.clone(),
            body_hash,
        };
        self.store
            .create_job(&job, &to_msgpack(scene)?, key.map(|k| (k, &entry)))?;
        if self.store.shared().is_none() {
            let live = Live::new(job.clone());
            let mut g = lock(&self.inner);
            g.live.insert(id, live.clone());
            g.queue.push_back(live);
        }
        // a local worker picks it up now (on a shared queue: claims it, or another node does)
        self.cv.notify_one();
        tracing::info!(job = %job.id, name = %job.name, "job queued");
        Ok((job, true))
    }

    /// Number of queued (not running) jobs (on a shared queue: in the database, 0 when it
    /// cannot be reached).
    pub fn queued(&self) -> usize {
        match self.store.shared() {
            Some(q) => q.queued_count().unwrap_or(0),
            None => lock(&self.inner).queue.len(),
        }
    }

    /// Seconds until the queue has drained: mean run time of the jobs this process finished x
    /// queued jobs / workers, rounded up, at least 1 (5 before any job has finished).
    pub fn drain_estimate_s(&self) -> u64 {
        let queued = self.queued() as f64;
        let st = lock(&self.stats);
        if st.jobs == 0 {
            return 5;
        }
        let mean = st.total_s / st.jobs as f64;
        (mean * queued / self.cfg.workers.max(1) as f64)
            .ceil()
            .max(1.0) as u64
    }

    /// Record that a stored value of job `id` failed its checksum: its record is marked
    /// damaged where it is still readable, and the id is remembered.
    pub fn mark_damaged(&self, id: &str) {
        if !lock(&self.damaged).insert(id.to_string()) {
            return;
        }
        tracing::error!(job = %id, "stored data failed its checksum: job marked damaged");
        if let Ok(Some(mut j)) = self.store.get_job(id)
            && !j.damaged
        {
            j.damaged = true;
            let _ = self.store.put_job(&j);
        }
    }

    /// True when a stored value of the job failed its checksum.
    pub fn is_damaged(&self, id: &str) -> bool {
        lock(&self.damaged).contains(id)
    }

    /// Remove a finished job and everything stored for it.
    ///
    /// # Errors
    /// Store failures.
    pub fn delete(&self, id: &str) -> Result<Deleted, StoreError> {
        if let Some(l) = self.live(id) {
            return Ok(Deleted::NotFinished(l.job().status));
        }
        if self.store.shared().is_some()
            && let Some(j) = self.store.get_job(id)?
            && !j.status.is_final()
        {
            return Ok(Deleted::NotFinished(j.status));
        }
        let out = if self.store.delete_job(id)? {
            Deleted::Removed
        } else {
            Deleted::NotFound
        };
        lock(&self.damaged).remove(id);
        Ok(out)
    }

    /// Apply `keep_finished`: delete the finished jobs beyond the newest N, or finished longer
    /// ago than the age.
    ///
    /// # Errors
    /// Store failures.
    pub fn prune(&self) -> Result<usize, StoreError> {
        let Some(keep) = self.cfg.keep_finished else {
            return Ok(0);
        };
        let mut done: Vec<(u64, String)> = self
            .store
            .list_jobs()?
            .into_iter()
            .filter(|j| j.status.is_final())
            .map(|j| (j.finished_ms.unwrap_or(j.created_ms), j.id))
            .collect();
        // newest first (ids are time-ordered: they break ties)
        done.sort_by(|a, b| b.cmp(a));
        let now = now_ms();
        let doomed: Vec<String> = match keep {
            Retention::Count(n) => done.into_iter().skip(n).map(|(_, id)| id).collect(),
            Retention::Age(age) => {
                let cutoff = now.saturating_sub(age.as_millis() as u64);
                done.into_iter()
                    .filter(|(t, _)| *t < cutoff)
                    .map(|(_, id)| id)
                    .collect()
            }
        };
        for id in &doomed {
            self.store.delete_job(id)?;
            tracing::info!(job = %id, "pruned (keep_finished)");
        }
        Ok(doomed.len())
    }

    fn live(&self, id: &str) -> Option<Arc<Live>> {
        lock(&self.inner).live.get(id).cloned()
    }

    /// The current record of a job.
    ///
    /// # Errors
    /// Store failures.
    pub fn get(&self, id: &str) -> Result<Option<JobRecord>, StoreError> {
        if let Some(l) = self.live(id) {
            return Ok(Some(l.job()));
        }
        self.store.get_job(id)
    }

    /// Every job, oldest first, with live state for queued and running ones.
    ///
    /// # Errors
    /// Store failures.
    pub fn list(&self) -> Result<Vec<JobRecord>, StoreError> {
        let live: Vec<Arc<Live>> = lock(&self.inner).live.values().cloned().collect();
        let mut by_id: BTreeMap<String, JobRecord> = self
            .store
            .list_jobs()?
            .into_iter()
            .map(|j| (j.id.clone(), j))
            .collect();
        for l in live {
            by_id.insert(l.id.clone(), l.job());
        }
        Ok(by_id.into_values().collect())
    }

    /// Cancel a job (idempotent; a no-op on finished jobs). A queued job is cancelled at once;
    /// a running one stops before its next step.
    ///
    /// # Errors
    /// Store failures.
    pub fn cancel(&self, id: &str) -> Result<Option<JobRecord>, StoreError> {
        let queued = {
            let mut g = lock(&self.inner);
            match g.queue.iter().position(|l| l.id == id) {
                Some(pos) => g.queue.remove(pos),
                None => None,
            }
        };
        if let Some(l) = queued {
            let job = l.job();
            let scene = self.load_scene(id)?;
            let result = synthetic_result(
                &job,
                mlemp_core::Status::Cancelled,
                Some(mlemp_core::Reason::Cancelled),
                "cancelled before it started",
            );
            self.finish(
                &l,
                job_done(&job, &result, JobStatus::Cancelled),
                &scene,
                &result,
                &[],
                None,
            )?;
            return self.get(id);
        }
        if let Some(l) = self.live(id) {
            // set the token first, then read the progress: the run stops at most one step later
            l.cancel.cancel();
            let job = l.set_state(|j| j.cancel_requested = true);
            if let Some(q) = self.store.shared() {
                q.request_cancel(id)?;
            }
            return Ok(Some(job));
        }
        if let Some(q) = self.store.shared() {
            // the worker holding it (on any node) cancels it at its next heartbeat
            q.request_cancel(id)?;
        }
        self.store.get_job(id)
    }

    /// Fields of a job: stored for finished jobs, a fresh snapshot (taken after the next step)
    /// for running jobs; `Ok(None)` when there is no such job.
    ///
    /// # Errors
    /// Store failures; `Err(Ok(status))` style outcomes are encoded as [`FieldsError`].
    pub async fn field_source(&self, id: &str) -> Result<FieldSource, FieldsError> {
        for _ in 0..2 {
            let Some(l) = self.live(id) else { break };
            let job = l.job();
            match job.status {
                JobStatus::Queued => return Err(FieldsError::NotStarted),
                JobStatus::Running => {}
                _ => break,
            }
            if let Some(s) = lock(&l.snapshot).clone()
                && s.taken.elapsed() < Duration::from_millis(200)
            {
                return Ok(FieldSource::Snapshot(s));
            }
            let notified = l.snapshot_ready.notified();
            tokio::pin!(notified);
            notified.as_mut().enable();
            l.want_snapshot.store(true, Ordering::SeqCst);
            let _ = tokio::time::timeout(Duration::from_secs(10), notified).await;
            if let Some(s) = lock(&l.snapshot).clone() {
                return Ok(FieldSource::Snapshot(s));
            }
        }
        match self.store.get_job(id).map_err(FieldsError::Store)? {
            None => Err(FieldsError::NotFound),
            Some(j) if j.status.is_final() => Ok(FieldSource::Stored(Box::new(j))),
            Some(_) => Err(FieldsError::NotStarted),
        }
    }

    fn load_scene(&self, id: &str) -> Result<Scene, StoreError> {
        let bytes = self
            .store
            .get_scene(id)?
            .ok_or_else(|| StoreError::Other(format!("scene of {id} missing")))?;
        from_msgpack(&bytes)
    }

    /// Next job for a worker (blocks); None once stopping.
    fn next(&self) -> Option<Arc<Live>> {
        if let Some(q) = self.store.shared() {
            return shared::next(self, q);
        }
        let mut g = lock(&self.inner);
        loop {
            if g.stopping {
                return None;
            }
            if let Some(l) = g.queue.pop_front() {
                return Some(l);
            }
            g = self
                .cv
                .wait(g)
                .unwrap_or_else(std::sync::PoisonError::into_inner);
        }
    }

    /// Stop: refuse new work, interrupt running jobs (they checkpoint), wait for the workers.
    pub fn shutdown(&self) {
        {
            let mut g = lock(&self.inner);
            g.stopping = true;
            for l in g.live.values() {
                l.interrupt.store(true, Ordering::SeqCst);
            }
        }
        self.cv.notify_all();
        let handles: Vec<_> = lock(&self.workers).drain(..).collect();
        for h in handles {
            let _ = h.join();
        }
        self.hb_stop.store(true, Ordering::SeqCst);
        if let Some(h) = lock(&self.heartbeat).take() {
            let _ = h.join();
        }
    }
}

/// Why fields cannot be served.
#[derive(Debug)]
pub enum FieldsError {
    /// No such job.
    NotFound,
    /// The job is queued and has no fields yet.
    NotStarted,
    /// The store failed.
    Store(StoreError),
}

#[cfg(test)]
mod tests;
