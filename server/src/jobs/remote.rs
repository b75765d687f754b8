//! Following jobs across nodes and the numbers behind `/metrics`.
//!
//! A websocket subscriber of a job this node does not run (shared store): it subscribes to the
//! events other nodes relay ([`crate::store::SharedQueue::watch`]) before it reads the stored
//! record, so it misses nothing published after its snapshot; the snapshot is the record and
//! records as of the running node's last checkpoint (or state change).

use super::codec::from_msgpack;
use super::live::{RECENT, Remote, Subscription};
use super::{JobManager, lock};
use crate::record::{JobRecord, JobStatus};
use crate::store::{QueueMetrics, StoreError};
use mlemp_core::Diagnostics;
use std::sync::atomic::Ordering;

/// Node label of the embedded (single-process) store in `/metrics`.
pub const LOCAL_NODE: &str = "local";

impl JobManager {
    /// A websocket subscription: the live job when this node runs it (or, with a local store,
    /// queues it), the stored state plus the relayed events when another node does, the stored
    /// record of a finished job.
    ///
    /// # Errors
    /// Store failures.
    pub fn subscribe(&self, id: &str) -> Result<Option<Subscription>, StoreError> {
        if let Some(l) = self.live(id) {
            return Ok(Some(Subscription::Live(l)));
        }
        let Some(q) = self.store.shared() else {
            return Ok(self
                .store
                .get_job(id)?
                .map(|j| Subscription::Finished(Box::new(j))));
        };
        let rx = q.watch(id)?;
        let Some((job, recent)) = self.stored_snapshot(id)? else {
            return Ok(None);
        };
        if job.status.is_final() {
            return Ok(Some(Subscription::Finished(Box::new(job))));
        }
        Ok(Some(Subscription::Remote(Box::new(Remote {
            job,
            recent,
            rx,
        }))))
    }

    /// The stored record of a job and its last stored diagnostics records (at most 32: those
    /// appended with its checkpoints, or the record's last one); None when there is no job.
    ///
    /// # Errors
    /// Store failures; undecodable record batches are [`StoreError::Corrupt`].
    pub fn stored_snapshot(
        &self,
        id: &str,
    ) -> Result<Option<(JobRecord, Vec<Diagnostics>)>, StoreError> {
        let Some(job) = self.store.get_job(id)? else {
            return Ok(None);
        };
        let mut recent: Vec<Diagnostics> = Vec::new();
        if !job.status.is_final() {
            for (_, bytes) in self.store.get_records(id)? {
                recent.extend(from_msgpack::<Vec<Diagnostics>>(&bytes)?);
            }
        }
        if recent.is_empty() {
            recent.extend(job.last);
        }
        let keep = recent.len().saturating_sub(RECENT);
        recent.drain(..keep);
        Ok(Some((job, recent)))
    }

    /// Solver steps done by this process's workers since it started.
    pub fn steps(&self) -> u64 {
        self.steps.load(Ordering::Relaxed)
    }

    /// The queue numbers of `/metrics`: cluster-wide from the database on a shared store; for
    /// the embedded store, this process's jobs, with node [`LOCAL_NODE`] and no lease expiries.
    ///
    /// # Errors
    /// Store failures.
    pub fn metrics(&self) -> Result<QueueMetrics, StoreError> {
        if let Some(q) = self.store.shared() {
            return q.metrics();
        }
        let mut counts = std::collections::BTreeMap::<String, u64>::new();
        for j in self.list()? {
            let name = serde_json::to_value(j.status)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default();
            *counts.entry(name).or_default() += 1;
        }
        let running = lock(&self.inner)
            .live
            .values()
            .filter(|l| l.job().status == JobStatus::Running)
            .count() as u64;
        Ok(QueueMetrics {
            by_status: counts.into_iter().collect(),
            claimed_by: vec![(LOCAL_NODE.into(), running)],
            lease_expiries: 0,
            steps_by_node: vec![(LOCAL_NODE.into(), self.steps())],
        })
    }
}
