//! The job runtime: a bounded queue, a fixed set of worker threads (each with its own rayon pool
//! that runs one job at a time), cancellation, live state and event fan-out, and recovery after
//! a restart. Jobs are persisted through [`crate::store::Store`]; HTTP lives in `routes/`.

pub mod frames;
pub use crate::record as model;
mod worker;

use crate::config::Retention;
use crate::store::{IdempotencyEntry, Store, StoreError};
use crate::time::now_ms;
use mlemp_core::particles::Particles;
use mlemp_core::{CancelToken, Diagnostics, Fields, RunResult, Scene, simulation::VERSION};
use model::{Event, JobReason, JobRecord, JobStatus, Progress, RestartFrom, RestartInfo};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap, HashSet, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};
use tokio::sync::{Notify, broadcast};

/// Internal (not run-directory) files stored with a finished job: the final fields and
/// particles in MessagePack, so every format and field name can be served bit-exactly.
pub const FIELDS_BIN: &str = "_fields.msgpack";
/// Internal file holding a finished job's final particles in MessagePack.
pub const PARTICLES_BIN: &str = "_particles.msgpack";

/// Capacity of each job's event ring (shared by its subscribers; a subscriber that falls
/// further behind is resynced with a snapshot).
const EVENT_CAPACITY: usize = 64;
/// Diagnostics records a snapshot event carries.
const RECENT: usize = 32;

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

/// An event message as sent on a job's broadcast channel (JSON text, serialised once).
#[derive(Debug, Clone)]
pub struct Msg {
    /// The event as JSON text.
    pub text: Arc<str>,
    /// The final state event of the job.
    pub is_final: bool,
}

fn msg(event: &Event, is_final: bool) -> Msg {
    Msg {
        text: serde_json::to_string(event).unwrap_or_default().into(),
        is_final,
    }
}

/// The latest fields and particles of a running job.
#[derive(Debug)]
pub struct Snapshot {
    /// The cell-centred fields.
    pub fields: Fields,
    /// The particles.
    pub particles: Particles,
    /// When the snapshot was taken.
    pub taken: Instant,
}

/// A job that is queued or running: its current record and the channels to observe and stop it.
#[derive(Debug)]
pub struct Live {
    /// The job id.
    pub id: String,
    cancel: CancelToken,
    /// Set at shutdown: stop at the next step and checkpoint (not a cancellation).
    interrupt: AtomicBool,
    state: Mutex<LiveState>,
    events: broadcast::Sender<Msg>,
    snapshot: Mutex<Option<Arc<Snapshot>>>,
    want_snapshot: AtomicBool,
    snapshot_ready: Notify,
    /// The latest live field frame (websocket subscribers).
    pub frames: Arc<frames::Frames>,
}

#[derive(Debug)]
struct LiveState {
    job: JobRecord,
    /// Every diagnostics record of the current run so far (diagnostics.csv at the end).
    records: Vec<Diagnostics>,
}

impl Live {
    fn new(job: JobRecord) -> Arc<Live> {
        let (events, _) = broadcast::channel(EVENT_CAPACITY);
        Arc::new(Live {
            id: job.id.clone(),
            cancel: CancelToken::new(),
            interrupt: AtomicBool::new(false),
            state: Mutex::new(LiveState {
                job,
                records: Vec::new(),
            }),
            events,
            snapshot: Mutex::new(None),
            want_snapshot: AtomicBool::new(false),
            snapshot_ready: Notify::new(),
            frames: Arc::default(),
        })
    }

    /// The current record.
    pub fn job(&self) -> JobRecord {
        lock(&self.state).job.clone()
    }

    /// Update the record and broadcast a state event (under the state lock, so subscribers
    /// that snapshot under the same lock never miss or duplicate an event).
    fn set_state(&self, f: impl FnOnce(&mut JobRecord)) -> JobRecord {
        let mut st = lock(&self.state);
        f(&mut st.job);
        let job = st.job.clone();
        let is_final = job.status.is_final();
        let _ = self.events.send(msg(
            &Event::State {
                job: job.view(now_ms()),
            },
            is_final,
        ));
        job
    }

    fn snapshot_event(st: &LiveState, resync: bool) -> Event {
        let n = st.records.len();
        Event::Snapshot {
            job: st.job.view(now_ms()),
            recent: st.records[n.saturating_sub(RECENT)..].to_vec(),
            resync,
        }
    }

    /// A snapshot event and a receiver for everything after it.
    pub fn subscribe(&self, resync: bool) -> (Event, JobRecord, broadcast::Receiver<Msg>) {
        let st = lock(&self.state);
        (
            Self::snapshot_event(&st, resync),
            st.job.clone(),
            self.events.subscribe(),
        )
    }
}

/// What a websocket subscriber gets.
pub enum Subscription {
    /// The job is queued or running: follow its events.
    Live(Arc<Live>),
    /// The job has finished: its stored record.
    Finished(Box<JobRecord>),
}

/// Where a job's fields come from.
pub enum FieldSource {
    /// Stored final fields of a finished job.
    Stored(Box<JobRecord>),
    /// The latest snapshot of a running job.
    Snapshot(Arc<Snapshot>),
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

/// A checkpoint as stored: the core's full state. The diagnostics records are appended beside
/// it in batches ([`crate::store::RecordBatch`]), so a checkpoint costs the same at every step.
#[derive(Serialize)]
struct CheckpointRef<'a> {
    checkpoint: &'a mlemp_core::Checkpoint,
}

#[derive(Deserialize)]
struct StoredCheckpoint {
    checkpoint: mlemp_core::Checkpoint,
    /// Records stored inside the checkpoint by servers before record batches (read only).
    #[serde(default)]
    records: Vec<Diagnostics>,
}

/// MessagePack with named fields (the core's scene uses internally tagged enums and skipped
/// fields, which need a self-describing encoding; floats stay bit-exact).
pub fn to_msgpack<T: Serialize + ?Sized>(v: &T) -> Result<Vec<u8>, StoreError> {
    rmp_serde::to_vec_named(v).map_err(|e| StoreError::Other(format!("encoding: {e}")))
}

/// Decode [`to_msgpack`] output.
pub fn from_msgpack<T: serde::de::DeserializeOwned>(b: &[u8]) -> Result<T, StoreError> {
    rmp_serde::from_slice(b).map_err(|e| StoreError::Other(format!("decoding: {e}")))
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
}

impl std::fmt::Debug for JobManager {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JobManager")
            .field("cfg", &self.cfg)
            .finish_non_exhaustive()
    }
}

/// FNV-1a 64 of `bytes` (stable across builds, for idempotency keys).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

impl JobManager {
    /// Open the job system on `store`: re-queue interrupted and queued jobs (interrupted ones
    /// resume from their checkpoint or from the start, recorded in `restart`), then start the
    /// workers.
    ///
    /// # Errors
    /// The store cannot be read, or a worker pool cannot be built.
    pub fn open(store: Arc<dyn Store>, cfg: JobConfig) -> Result<Arc<JobManager>, StoreError> {
        let mut resumed = Vec::new();
        let mut queued = Vec::new();
        let now = now_ms();
        for mut job in store.list_jobs()? {
            match job.status {
                JobStatus::Running => {
                    let cp = store.get_checkpoint(&job.id)?.is_some();
                    let from = if cp {
                        RestartFrom::Checkpoint
                    } else {
                        RestartFrom::Start
                    };
                    let at = if cp {
                        job.checkpoint_progress.unwrap_or_default()
                    } else {
                        Progress {
                            t_end: job.progress.t_end,
                            ..Progress::default()
                        }
                    };
                    job.status = JobStatus::Queued;
                    job.restarts += 1;
                    job.restart = Some(RestartInfo {
                        from,
                        step: at.step,
                        at_ms: now,
                    });
                    job.progress = at;
                    job.started_ms = None;
                    store.put_job(&job)?;
                    tracing::info!(job = %job.id, from = ?from, step = at.step, "resuming interrupted job");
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
        });
        mgr.prune()?;
        for w in 0..cfg.workers.max(1) {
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
            if g.queue.len() >= self.cfg.max_queue {
                return Err(SubmitError::QueueFull {
                    queued: g.queue.len(),
                });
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
        let live = Live::new(job.clone());
        let mut g = lock(&self.inner);
        g.live.insert(id, live.clone());
        g.queue.push_back(live);
        drop(g);
        self.cv.notify_one();
        tracing::info!(job = %job.id, name = %job.name, "job queued");
        Ok((job, true))
    }

    /// Number of queued (not running) jobs.
    pub fn queued(&self) -> usize {
        lock(&self.inner).queue.len()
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
            return Ok(Some(job));
        }
        self.store.get_job(id)
    }

    /// A websocket subscription.
    ///
    /// # Errors
    /// Store failures.
    pub fn subscribe(&self, id: &str) -> Result<Option<Subscription>, StoreError> {
        if let Some(l) = self.live(id) {
            return Ok(Some(Subscription::Live(l)));
        }
        Ok(self
            .store
            .get_job(id)?
            .map(|j| Subscription::Finished(Box::new(j))))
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

    /// Store a finished job (files + final record, checkpoint dropped), then announce it.
    fn finish(
        &self,
        live: &Live,
        job: JobRecord,
        scene: &Scene,
        result: &RunResult,
        records: &[Diagnostics],
        out: Option<(&Fields, &Particles)>,
    ) -> Result<(), StoreError> {
        let mut files: Vec<(String, Vec<u8>)> = match out {
            Some((fields, particles)) => {
                let mut f: Vec<(String, Vec<u8>)> =
                    mlemp_core::output::run_directory(scene, result, records, fields)
                        .into_iter()
                        .map(|(n, b)| (n.to_string(), b))
                        .collect();
                f.push((FIELDS_BIN.into(), to_msgpack(fields)?));
                f.push((PARTICLES_BIN.into(), to_msgpack(particles)?));
                f
            }
            None => vec![
                (
                    "scene.json".into(),
                    serde_json::to_string_pretty(scene)
                        .unwrap_or_default()
                        .into_bytes(),
                ),
                (
                    "result.json".into(),
                    serde_json::to_string_pretty(result)
                        .unwrap_or_default()
                        .into_bytes(),
                ),
                (
                    "diagnostics.csv".into(),
                    mlemp_core::output::diagnostics_csv(records).into_bytes(),
                ),
            ],
        };
        files.sort_by(|a, b| a.0.cmp(&b.0));
        self.store.finish_job(&job, &files)?;
        lock(&self.inner).live.remove(&live.id);
        if let (Some(start), Some(end)) = (job.started_ms, job.finished_ms) {
            let mut st = lock(&self.stats);
            st.jobs += 1;
            st.total_s += end.saturating_sub(start) as f64 / 1000.0;
        }
        live.set_state(|j| *j = job.clone());
        live.snapshot_ready.notify_waiters();
        tracing::info!(job = %job.id, status = ?job.status, reason = ?job.reason, steps = job.progress.step, "job finished");
        if let Err(e) = self.prune() {
            tracing::warn!(error = %e, "pruning finished jobs failed");
        }
        Ok(())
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

/// A result.json for a job that ended without a simulation to ask (cancelled while queued,
/// setup failure, solver panic).
fn synthetic_result(
    job: &JobRecord,
    status: mlemp_core::Status,
    reason: Option<mlemp_core::Reason>,
    message: &str,
) -> RunResult {
    RunResult {
        status,
        reason,
        stopped_by: None,
        message: message.into(),
        steps: job.progress.step,
        t: job.progress.t,
        wall_s: 0.0,
        cpu_s: None,
        version: VERSION.into(),
        last: job.last,
        probes: BTreeMap::new(),
        metrics: BTreeMap::new(),
    }
}

/// The final record of a job from its result.
fn job_done(job: &JobRecord, result: &RunResult, status: JobStatus) -> JobRecord {
    let mut j = job.clone();
    j.status = status;
    j.reason = result.reason.map(JobReason::from);
    j.stopped_by = result.stopped_by;
    j.message = Some(result.message.clone());
    j.finished_ms = Some(now_ms());
    j.progress.step = result.steps;
    j.progress.t = result.t;
    if j.progress.t_end > 0.0 {
        j.progress.fraction = (result.t / j.progress.t_end).clamp(0.0, 1.0);
    }
    j.last = result.last.or(j.last);
    j.cancel_requested = false;
    j
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::RedbStore;
    use mlemp_core::{Monitor, Simulation};

    fn scene(n: usize, t_end: f64) -> Scene {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../cases/cavity-re100.json"
        ))
        .unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v["grid"] = serde_json::json!({"nx": n, "ny": n});
        v["stop"]["t_end"] = serde_json::json!(t_end);
        v["stop"]["steady_tol"] = serde_json::Value::Null;
        v["output"].as_object_mut().unwrap().remove("average_over");
        Scene::from_value(&v).unwrap()
    }

    fn manager(dir: &std::path::Path, panic_after_step: Option<u64>) -> Arc<JobManager> {
        let store: Arc<dyn Store> = Arc::new(RedbStore::open(dir).unwrap());
        let cfg = JobConfig {
            workers: 1,
            threads: 2,
            max_queue: 8,
            checkpoint_every: 0,
            panic_after_step,
            keep_finished: None,
        };
        JobManager::open(store, cfg).unwrap()
    }

    fn wait_final(m: &JobManager, id: &str) -> JobRecord {
        let t0 = Instant::now();
        loop {
            let j = m.get(id).unwrap().unwrap();
            if j.status.is_final() {
                return j;
            }
            assert!(t0.elapsed().as_secs() < 60, "{id} never finished");
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    #[test]
    fn solver_panic_fails_the_job_with_internal_and_the_workers_live_on() {
        let dir = tempfile::tempdir().unwrap();
        let m = manager(dir.path(), Some(3));
        let s = scene(8, 1.0);
        let (a, _) = m.submit(&s, b"a", None).unwrap();
        let (b, _) = m.submit(&s, b"b", None).unwrap();
        for id in [&a.id, &b.id] {
            let j = wait_final(&m, id);
            assert_eq!(
                (j.status, j.reason),
                (JobStatus::Failed, Some(JobReason::Internal))
            );
            assert!(j.message.unwrap().contains("panicked"));
            let result: serde_json::Value =
                serde_json::from_slice(&m.store.get_file(id, "result.json").unwrap().unwrap())
                    .unwrap();
            assert_eq!(result["reason"], "internal");
        }
        m.shutdown();
    }

    #[test]
    fn scene_and_checkpoint_round_trip_through_the_store_bit_for_bit() {
        struct StopAt(u64, Option<mlemp_core::Checkpoint>);
        impl Monitor for StopAt {
            fn cancelled(&mut self) -> bool {
                self.1.is_some()
            }
            fn after_step(&mut self, sim: &Simulation) {
                if sim.clock().iteration == self.0 {
                    self.1 = Some(sim.checkpoint());
                }
            }
        }
        let dir = tempfile::tempdir().unwrap();
        let store = RedbStore::open(dir.path()).unwrap();
        let mut sc = scene(16, 1e3);
        sc.stop.max_steps = 40;
        // the scene survives the store exactly
        let back: Scene = from_msgpack(&to_msgpack(&sc).unwrap()).unwrap();
        assert_eq!(back, sc);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        pool.install(|| {
            let mut cont = Simulation::new(&sc).unwrap();
            cont.run(&mut mlemp_core::NoMonitor);
            let mut first = Simulation::new(&sc).unwrap();
            let mut stop = StopAt(20, None);
            first.run(&mut stop);
            let cp = stop.1.unwrap();
            let records = vec![Diagnostics::default(); 3];
            let job = JobRecord {
                id: "j1".into(),
                name: "t".into(),
                status: JobStatus::Running,
                reason: None,
                stopped_by: None,
                message: None,
                created_ms: 0,
                started_ms: None,
                finished_ms: None,
                progress: Progress::default(),
                last: None,
                cancel_requested: false,
                restarts: 0,
                restart: None,
                idempotency_key: None,
                run_start_step: 0,
                run_start_fraction: 0.0,
                checkpoint_progress: None,
                damaged: false,
            };
            store
                .put_checkpoint(
                    &job,
                    &to_msgpack(&CheckpointRef { checkpoint: &cp }).unwrap(),
                    Some(crate::store::RecordBatch {
                        first: 0,
                        bytes: &to_msgpack(&records).unwrap(),
                    }),
                )
                .unwrap();
            let stored: StoredCheckpoint =
                from_msgpack(&store.get_checkpoint("j1").unwrap().unwrap()).unwrap();
            // byte-equal re-encoding (PartialEq would fail on a NaN diagnostics entry)
            assert_eq!(
                to_msgpack(&stored.checkpoint).unwrap(),
                to_msgpack(&cp).unwrap()
            );
            let batches = store.get_records("j1").unwrap();
            assert_eq!(batches.len(), 1);
            let back: Vec<Diagnostics> = from_msgpack(&batches[0].1).unwrap();
            assert_eq!(back.len(), 3);
            let mut resumed = Simulation::restore(&stored.checkpoint).unwrap();
            resumed.run(&mut mlemp_core::NoMonitor);
            assert_eq!(resumed.clock().iteration, 40);
            let (a, b) = (cont.checkpoint(), resumed.checkpoint());
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a.u), bits(&b.u));
            assert_eq!(bits(&a.v), bits(&b.v));
            assert_eq!(bits(&a.p), bits(&b.p));
            assert_eq!(bits(&a.particles.x), bits(&b.particles.x));
            assert_eq!(bits(&a.particles.u), bits(&b.particles.u));
            assert_eq!(a.clock, b.clock);
            assert_eq!(
                mlemp_core::output::fields_json(&cont.output_fields()),
                mlemp_core::output::fields_json(&resumed.output_fields())
            );
        });
    }

    #[test]
    fn fnv1a_is_stable() {
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
