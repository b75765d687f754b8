//! One worker thread: takes queued jobs and runs each inside the worker's rayon pool, off the
//! tokio runtime, catching solver panics (the job fails with reason `internal`, the server
//! lives on). The [`JobMonitor`] streams records, answers cancellation between steps, takes
//! snapshots on request and writes a checkpoint every K steps.

use super::codec::{CheckpointRef, StoredCheckpoint, from_msgpack, to_msgpack};
use super::finish::{job_done, synthetic_result};
use super::live::{Live, Snapshot, msg};
use super::{JobManager, lock};
use crate::jobs::model::{Event, JobStatus, Progress};
use crate::time::now_ms;
use mlemp_core::{Diagnostics, Monitor, Reason, RunResult, Scene, SetupError, Simulation, Status};
use std::panic::AssertUnwindSafe;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Instant;

/// The worker loop (returns when the manager stops).
pub(super) fn run(mgr: Arc<JobManager>, pool: rayon::ThreadPool) {
    while let Some(live) = mgr.next() {
        let span = tracing::info_span!("job", id = %live.id);
        let _enter = span.enter();
        if let Err(e) = run_job(&mgr, &pool, &live) {
            tracing::error!(error = %e, "job bookkeeping failed");
            lock(&mgr.inner).live.remove(&live.id);
        }
    }
}

/// CPU seconds (user + system) of the calling thread, from /proc (None elsewhere).
fn thread_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// CPU seconds of all threads of the current rayon pool (call inside `install`).
fn pool_cpu_s() -> Option<f64> {
    rayon::broadcast(|_| thread_cpu_s()).into_iter().sum()
}

struct Finished {
    result: RunResult,
    fields: mlemp_core::Fields,
    particles: mlemp_core::particles::Particles,
}

enum Outcome {
    Finished(Box<Finished>),
    /// Interrupted by shutdown: the checkpoint to resume from, the records not yet stored and
    /// the index of the first of them.
    Interrupted(Vec<u8>, Vec<u8>, u64),
    Setup(SetupError),
}

struct JobMonitor<'a> {
    mgr: &'a JobManager,
    live: &'a Live,
    t_end: f64,
    last_checkpoint: u64,
    /// Records of this run already appended to the store.
    stored_records: usize,
}

/// The checkpoint bytes and the batch of records not yet stored (from `stored` on).
fn checkpoint_parts(
    cp: &mlemp_core::Checkpoint,
    records: &[Diagnostics],
    stored: usize,
) -> Result<(Vec<u8>, Vec<u8>), crate::store::StoreError> {
    let batch = records.get(stored..).unwrap_or(&[]);
    Ok((
        to_msgpack(&CheckpointRef { checkpoint: cp })?,
        to_msgpack(batch)?,
    ))
}

impl JobMonitor<'_> {
    fn write_checkpoint(&mut self, sim: &Simulation) {
        let cp = sim.checkpoint();
        let clock = sim.clock();
        let progress = Progress {
            step: clock.iteration,
            t: clock.time,
            t_end: self.t_end,
            fraction: sim.progress(),
        };
        let (parts, job, n) = {
            let mut st = lock(&self.live.state);
            st.job.checkpoint_progress = Some(progress);
            let parts = checkpoint_parts(&cp, &st.records, self.stored_records);
            (parts, st.job.clone(), st.records.len())
        };
        let first = self.stored_records as u64;
        let written = parts.and_then(|(c, r)| {
            self.mgr.store.put_checkpoint(
                &job,
                &c,
                Some(crate::store::RecordBatch { first, bytes: &r }),
            )
        });
        match written {
            Ok(()) => {
                self.stored_records = n;
                tracing::debug!(step = clock.iteration, "checkpoint written");
            }
            Err(e) => tracing::warn!(error = %e, "checkpoint failed (the job goes on)"),
        }
        self.last_checkpoint = clock.iteration;
    }
}

impl Monitor for JobMonitor<'_> {
    fn on_record(&mut self, d: &Diagnostics) {
        let mut st = lock(&self.live.state);
        st.records.push(*d);
        st.job.last = Some(*d);
        self.live.emit(msg(&Event::Record { record: *d }, false));
    }

    fn cancelled(&mut self) -> bool {
        self.live.cancel.is_cancelled() || self.live.interrupt.load(Ordering::SeqCst)
    }

    fn after_step(&mut self, sim: &Simulation) {
        let clock = sim.clock();
        self.mgr.steps.fetch_add(1, Ordering::Relaxed);
        if self
            .mgr
            .cfg
            .panic_after_step
            .is_some_and(|n| clock.iteration >= n)
        {
            panic!("injected fault at step {}", clock.iteration);
        }
        {
            let mut st = lock(&self.live.state);
            st.job.progress = Progress {
                step: clock.iteration,
                t: clock.time,
                t_end: self.t_end,
                fraction: sim.progress(),
            };
        }
        if self.live.want_snapshot.swap(false, Ordering::SeqCst) {
            let snap = Snapshot {
                fields: sim.fields(),
                particles: sim.particles().clone(),
                taken: Instant::now(),
            };
            *lock(&self.live.snapshot) = Some(Arc::new(snap));
            self.live.snapshot_ready.notify_waiters();
        }
        self.live.frames.offer(clock.iteration, |wanted| {
            super::frames::Frame::render(
                clock.iteration,
                clock.time,
                sim.grid_info(),
                wanted,
                |k| sim.field(k),
            )
        });
        let every = self.mgr.cfg.checkpoint_every;
        if every > 0 && clock.iteration >= self.last_checkpoint + every {
            self.write_checkpoint(sim);
        }
    }
}

fn run_job(
    mgr: &JobManager,
    pool: &rayon::ThreadPool,
    live: &Live,
) -> Result<(), crate::store::StoreError> {
    let scene: Scene = mgr.load_scene(&live.id)?;
    let stored: Option<StoredCheckpoint> = match mgr.store.get_checkpoint(&live.id)? {
        Some(b) => match from_msgpack(&b) {
            Ok(cp) => Some(cp),
            Err(e) => {
                tracing::warn!(error = %e, "unreadable checkpoint: restarting from the start");
                None
            }
        },
        None => None,
    };
    let (start_step, start_fraction) = stored.as_ref().map_or((0, 0.0), |s| {
        let c = s.checkpoint.clock;
        (
            c.iteration,
            if scene.stop.t_end > 0.0 {
                (c.time / scene.stop.t_end).clamp(0.0, 1.0)
            } else {
                0.0
            },
        )
    });
    let (mut records, checkpoint) = match stored {
        Some(s) => (s.records, Some(s.checkpoint)),
        None => (Vec::new(), None),
    };
    if checkpoint.is_some() {
        for (first, bytes) in mgr.store.get_records(&live.id)? {
            // batches follow one another; one that overlaps (a legacy checkpoint) is skipped
            if first as usize == records.len() {
                records.extend(from_msgpack::<Vec<Diagnostics>>(&bytes)?);
            }
        }
    }
    let stored_records = records.len();
    lock(&live.state).records = records;
    let job = live.set_state(|j| {
        j.status = JobStatus::Running;
        j.started_ms = Some(now_ms());
        j.run_start_step = start_step;
        j.run_start_fraction = start_fraction;
    });
    mgr.store.put_job(&job)?;
    tracing::info!(resume_step = start_step, "job running");

    let t_end = scene.stop.t_end;
    let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| {
        pool.install(|| {
            let cpu0 = pool_cpu_s();
            let sim = match &checkpoint {
                Some(cp) => Simulation::restore(cp),
                None => Simulation::new(&scene),
            };
            let mut sim = match sim {
                Ok(s) => s,
                Err(e) => return Outcome::Setup(e),
            };
            let mut mon = JobMonitor {
                mgr,
                live,
                t_end,
                last_checkpoint: start_step,
                stored_records,
            };
            let summary = sim.run(&mut mon);
            let user_cancel = live.cancel.is_cancelled();
            if summary.status == Status::Cancelled
                && !user_cancel
                && live.interrupt.load(Ordering::SeqCst)
            {
                let cp = sim.checkpoint();
                let st = lock(&live.state);
                return match checkpoint_parts(&cp, &st.records, mon.stored_records) {
                    Ok((c, r)) => Outcome::Interrupted(c, r, mon.stored_records as u64),
                    Err(e) => Outcome::Setup(SetupError::Checkpoint(e.to_string())),
                };
            }
            let cpu = match (cpu0, pool_cpu_s()) {
                (Some(a), Some(b)) => Some(b - a),
                _ => None,
            };
            // wall_s is the core's time of this `run` call (a resumed job: since the restart)
            Outcome::Finished(Box::new(Finished {
                result: sim.result(&summary, cpu),
                fields: sim.output_fields(),
                particles: sim.particles().clone(),
            }))
        })
    }));

    let records = lock(&live.state).records.clone();
    let job = live.job();
    match outcome {
        Ok(Outcome::Finished(f)) => {
            let Finished {
                result,
                fields,
                particles,
            } = *f;
            let status = match result.status {
                Status::Succeeded => JobStatus::Succeeded,
                Status::Failed => JobStatus::Failed,
                Status::Cancelled => JobStatus::Cancelled,
            };
            mgr.finish(
                live,
                job_done(&job, &result, status),
                &scene,
                &result,
                &records,
                Some((&fields, &particles)),
            )
        }
        Ok(Outcome::Interrupted(bytes, batch, first)) => {
            let mut job = job;
            job.checkpoint_progress = Some(job.progress);
            mgr.store.put_checkpoint(
                &job,
                &bytes,
                Some(crate::store::RecordBatch {
                    first,
                    bytes: &batch,
                }),
            )?;
            lock(&mgr.inner).live.remove(&live.id);
            if let Some(q) = mgr.store.shared() {
                // another worker may take it over at once
                q.release(&live.id)?;
            }
            tracing::info!(
                step = job.progress.step,
                "job interrupted by shutdown: checkpoint written"
            );
            Ok(())
        }
        Ok(Outcome::Setup(e)) => {
            let reason = match e {
                SetupError::Unsupported(_) => Reason::Unsupported,
                _ => Reason::Internal,
            };
            let message = format!("cannot set up the simulation: {e}");
            tracing::warn!(%message);
            let result = synthetic_result(&job, Status::Failed, Some(reason), &message);
            mgr.finish(
                live,
                job_done(&job, &result, JobStatus::Failed),
                &scene,
                &result,
                &records,
                None,
            )
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            tracing::error!(panic = %what, "solver panicked: the job fails with reason internal");
            let result = synthetic_result(
                &job,
                Status::Failed,
                Some(Reason::Internal),
                "internal error: the solver panicked (see the server log)",
            );
            mgr.finish(
                live,
                job_done(&job, &result, JobStatus::Failed),
                &scene,
                &result,
                &records,
                None,
            )
        }
    }
}
