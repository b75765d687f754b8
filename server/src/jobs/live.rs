//! The in-memory side of a queued or running job: its current record, cancellation token,
//! event channel (snapshot-then-live contract for subscribers) and the latest field snapshot.

use super::frames;
use super::lock;
use crate::record::{Event, JobRecord};
use crate::store::{RemoteEvent, Store};
use crate::time::now_ms;
use mlemp_core::particles::Particles;
use mlemp_core::{CancelToken, Diagnostics, Fields};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use tokio::sync::{Notify, broadcast};

/// Capacity of each job's event ring (shared by its subscribers; a subscriber that falls
/// further behind is resynced with a snapshot).
const EVENT_CAPACITY: usize = 64;
/// Diagnostics records a snapshot event carries.
pub(super) const RECENT: usize = 32;

/// An event message as sent on a job's broadcast channel (JSON text, serialised once).
#[derive(Debug, Clone)]
pub struct Msg {
    /// The event as JSON text.
    pub text: Arc<str>,
    /// The final state event of the job.
    pub is_final: bool,
}

pub(super) fn msg(event: &Event, is_final: bool) -> Msg {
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
    pub(super) cancel: CancelToken,
    /// Set at shutdown: stop at the next step and checkpoint (not a cancellation).
    pub(super) interrupt: AtomicBool,
    pub(super) state: Mutex<LiveState>,
    pub(super) events: broadcast::Sender<Msg>,
    pub(super) snapshot: Mutex<Option<Arc<Snapshot>>>,
    pub(super) want_snapshot: AtomicBool,
    pub(super) snapshot_ready: Notify,
    /// The latest live field frame (websocket subscribers).
    pub frames: Arc<frames::Frames>,
    /// A shared store that relays this job's events to the other nodes (None: local only).
    relay: Option<Arc<dyn Store>>,
}

#[derive(Debug)]
pub(super) struct LiveState {
    pub(super) job: JobRecord,
    /// Every diagnostics record of the current run so far (diagnostics.csv at the end).
    pub(super) records: Vec<Diagnostics>,
}

impl Live {
    pub(super) fn new(job: JobRecord) -> Arc<Live> {
        Self::relayed(job, None)
    }

    /// A live job whose events `relay` (a shared store) also publishes to the other nodes.
    pub(super) fn relayed(job: JobRecord, relay: Option<Arc<dyn Store>>) -> Arc<Live> {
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
            relay,
        })
    }

    /// Send an event to this node's subscribers and, on a shared store, to the other nodes'.
    pub(super) fn emit(&self, m: Msg) {
        if let Some(q) = self.relay.as_ref().and_then(|s| s.shared()) {
            q.publish(&self.id, &m.text, m.is_final);
        }
        let _ = self.events.send(m);
    }

    /// The current record.
    pub fn job(&self) -> JobRecord {
        lock(&self.state).job.clone()
    }

    /// Update the record and broadcast a state event (under the state lock, so subscribers
    /// that snapshot under the same lock never miss or duplicate an event).
    pub(super) fn set_state(&self, f: impl FnOnce(&mut JobRecord)) -> JobRecord {
        let mut st = lock(&self.state);
        f(&mut st.job);
        let job = st.job.clone();
        let is_final = job.status.is_final();
        self.emit(msg(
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
    /// The job is queued or running here: follow its events.
    Live(Arc<Live>),
    /// The job is queued, or running on another node (shared store): its stored state, then
    /// the events that node relays.
    Remote(Box<Remote>),
    /// The job has finished: its stored record.
    Finished(Box<JobRecord>),
}

/// A job followed through the shared store: the snapshot as stored (the record and records as
/// of the running node's last checkpoint), then the events its node publishes.
pub struct Remote {
    /// The stored record.
    pub job: JobRecord,
    /// The last stored diagnostics records (at most 32).
    pub recent: Vec<Diagnostics>,
    /// The events other nodes publish for the job (subscribed before `job` was read).
    pub rx: broadcast::Receiver<RemoteEvent>,
}

/// Where a job's fields come from.
pub enum FieldSource {
    /// Stored final fields of a finished job.
    Stored(Box<JobRecord>),
    /// The latest snapshot of a running job.
    Snapshot(Arc<Snapshot>),
}
