//! Events across nodes on PostgreSQL: a worker relays every event of the jobs it runs with
//! `NOTIFY mlemp_events`, and an API node `LISTEN`s and hands them to the websocket
//! subscribers of those jobs ([`super::SharedQueue::publish`], [`super::SharedQueue::watch`]).
//!
//! Publishing never blocks the solver: events go to an unbounded in-process queue (at most
//! [`MAX_PENDING`] waiting; beyond that they are dropped and the next notification tells every
//! listener to resync) and one background task sends them, in order, over one dedicated
//! connection (notifications of one session arrive in the order sent), packed into
//! notifications of at most [`MAX_PAYLOAD`] bytes (PostgreSQL's limit is 8000). A payload is
//! JSON: `{"node": "...", "resync": false, "items": [{"job": "...", "final": false,
//! "event": "<Event JSON text>"}]}`; an event too large for one notification travels as
//! `"event": null`, and its listeners re-read the job from the store instead.
//!
//! A listener whose connection is cut reconnects (with backoff) and tells its subscribers to
//! resync, since notifications sent meanwhile are lost.

use super::RemoteEvent;
use serde::{Deserialize, Serialize};
use sqlx::postgres::{PgListener, PgPool};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::{broadcast, mpsc};

/// The notification channel.
pub const CHANNEL: &str = "mlemp_events";
/// Largest notification payload sent, bytes (PostgreSQL refuses payloads of 8000 and more).
pub const MAX_PAYLOAD: usize = 7900;
/// Events waiting to be sent before further ones are dropped (and listeners told to resync).
pub const MAX_PENDING: usize = 16_384;
/// Events buffered per websocket subscriber (one that falls further behind resyncs).
const SUBSCRIBER_CAPACITY: usize = 256;

struct Outgoing {
    job: String,
    text: String,
    is_final: bool,
}

#[derive(Serialize, Deserialize)]
struct Item {
    job: String,
    #[serde(rename = "final")]
    is_final: bool,
    event: Option<String>,
}

#[derive(Serialize, Deserialize)]
struct Payload {
    node: String,
    resync: bool,
    items: Vec<Item>,
}

type Subscribers = Arc<Mutex<HashMap<String, broadcast::Sender<RemoteEvent>>>>;

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The relay of one node: its publisher queue and (started on the first watch) its listener.
#[derive(Clone)]
pub(super) struct Relay {
    tx: mpsc::UnboundedSender<Outgoing>,
    pending: Arc<AtomicUsize>,
    lost: Arc<AtomicBool>,
    subs: Subscribers,
    listening: Arc<tokio::sync::Mutex<bool>>,
    pool: PgPool,
}

impl Relay {
    /// Start the publisher task on `rt` (it connects when the first event comes).
    pub(super) fn start(rt: &tokio::runtime::Handle, pool: PgPool, node: String) -> Relay {
        let (tx, rx) = mpsc::unbounded_channel();
        let relay = Relay {
            tx,
            pending: Arc::default(),
            lost: Arc::default(),
            subs: Arc::default(),
            listening: Arc::default(),
            pool: pool.clone(),
        };
        rt.spawn(publisher(
            pool,
            node,
            rx,
            relay.pending.clone(),
            relay.lost.clone(),
        ));
        relay
    }

    /// Queue an event for the other nodes (never blocks).
    pub(super) fn publish(&self, job: &str, text: &str, is_final: bool) {
        if self.pending.fetch_add(1, Ordering::Relaxed) >= MAX_PENDING {
            self.pending.fetch_sub(1, Ordering::Relaxed);
            self.lost.store(true, Ordering::Relaxed);
            return;
        }
        let sent = self.tx.send(Outgoing {
            job: job.to_string(),
            text: text.to_string(),
            is_final,
        });
        if sent.is_err() {
            self.pending.fetch_sub(1, Ordering::Relaxed);
        }
    }

    /// LISTEN (once per node): returns when the listener is connected, so every notification
    /// sent after it is received.
    pub(super) async fn ensure_listening(&self) -> super::StoreResult<()> {
        let mut started = self.listening.lock().await;
        if *started {
            return Ok(());
        }
        let listener = listen(&self.pool).await.map_err(super::pg_store::e)?;
        tokio::spawn(listen_loop(self.pool.clone(), listener, self.subs.clone()));
        *started = true;
        Ok(())
    }

    /// A receiver of the events of `job` (call after [`Relay::ensure_listening`]).
    pub(super) fn subscribe(&self, job: &str) -> broadcast::Receiver<RemoteEvent> {
        let mut subs = lock(&self.subs);
        subs.retain(|_, s| s.receiver_count() > 0);
        subs.entry(job.to_string())
            .or_insert_with(|| broadcast::channel(SUBSCRIBER_CAPACITY).0)
            .subscribe()
    }
}

async fn listen(pool: &PgPool) -> Result<PgListener, sqlx::Error> {
    let mut l = PgListener::connect_with(pool).await?;
    l.ignore_pool_close_event(true);
    l.listen(CHANNEL).await?;
    Ok(l)
}

/// Every subscriber re-reads its job (notifications may have been lost).
fn resync_all(subs: &Subscribers) {
    for s in lock(subs).values() {
        let _ = s.send(RemoteEvent::Resync);
    }
}

fn dispatch(subs: &Subscribers, payload: &str) {
    let Ok(p) = serde_json::from_str::<Payload>(payload) else {
        tracing::warn!("unreadable event notification: subscribers resync");
        resync_all(subs);
        return;
    };
    if p.resync {
        resync_all(subs);
    }
    let subs = lock(subs);
    for item in p.items {
        let Some(s) = subs.get(&item.job) else {
            continue;
        };
        let _ = s.send(match item.event {
            Some(text) => RemoteEvent::Event {
                text: text.into(),
                is_final: item.is_final,
            },
            None => RemoteEvent::Resync,
        });
    }
}

/// Receive notifications forever; a cut connection is re-established with backoff (every
/// subscriber resyncs, since what was sent meanwhile is lost).
async fn listen_loop(pool: PgPool, listener: PgListener, subs: Subscribers) {
    let mut listener = Some(listener);
    let mut backoff = Duration::from_millis(50);
    loop {
        let Some(l) = listener.as_mut() else {
            match listen(&pool).await {
                Ok(l) => {
                    tracing::info!("event listener reconnected");
                    listener = Some(l);
                    backoff = Duration::from_millis(50);
                    resync_all(&subs);
                }
                Err(err) => {
                    tracing::warn!(error = %err, "event listener cannot reconnect; retrying");
                    tokio::time::sleep(backoff).await;
                    backoff = (backoff * 2).min(Duration::from_secs(5));
                }
            }
            continue;
        };
        match l.try_recv().await {
            Ok(Some(n)) => dispatch(&subs, n.payload()),
            // the connection was lost and re-established: notifications may be missing
            Ok(None) => resync_all(&subs),
            Err(err) => {
                tracing::warn!(error = %err, "event listener lost its connection");
                listener = None;
                resync_all(&subs);
            }
        }
    }
}

/// The encoded size of `item` within a payload (its JSON and a separating comma).
fn item_len(item: &Item) -> usize {
    serde_json::to_string(item).map_or(usize::MAX, |s| s.len() + 1)
}

/// Send queued events in order, packed into notifications of at most [`MAX_PAYLOAD`] bytes,
/// over one connection (re-acquired after a failure; what failed to send is dropped and the
/// next payload asks for a resync).
async fn publisher(
    pool: PgPool,
    node: String,
    mut rx: mpsc::UnboundedReceiver<Outgoing>,
    pending: Arc<AtomicUsize>,
    lost: Arc<AtomicBool>,
) {
    let mut conn: Option<sqlx::pool::PoolConnection<sqlx::Postgres>> = None;
    let mut carry: Option<Outgoing> = None;
    let overhead = serde_json::to_string(&Payload {
        node: node.clone(),
        resync: false,
        items: Vec::new(),
    })
    .map_or(0, |s| s.len());
    loop {
        let first = match carry.take() {
            Some(m) => m,
            None => match rx.recv().await {
                Some(m) => m,
                None => return,
            },
        };
        let mut items = Vec::new();
        let mut size = overhead;
        let mut next = Some(first);
        while let Some(m) = next.take() {
            let mut item = Item {
                job: m.job.clone(),
                is_final: m.is_final,
                event: Some(m.text.clone()),
            };
            let mut len = item_len(&item);
            if overhead + len > MAX_PAYLOAD {
                item.event = None;
                len = item_len(&item);
            }
            if !items.is_empty() && size + len > MAX_PAYLOAD {
                carry = Some(m);
                break;
            }
            size += len;
            items.push(item);
            pending.fetch_sub(1, Ordering::Relaxed);
            next = rx.try_recv().ok();
        }
        let payload = Payload {
            node: node.clone(),
            resync: lost.swap(false, Ordering::Relaxed),
            items,
        };
        let Ok(text) = serde_json::to_string(&payload) else {
            continue;
        };
        if conn.is_none() {
            conn = pool.acquire().await.ok();
        }
        let sent = match conn.as_mut() {
            Some(c) => sqlx::query("SELECT pg_notify($1, $2)")
                .bind(CHANNEL)
                .bind(&text)
                .execute(&mut **c)
                .await
                .map(|_| ()),
            None => Err(sqlx::Error::PoolTimedOut),
        };
        if let Err(err) = sent {
            tracing::debug!(error = %err, "publishing events failed: listeners will resync");
            lost.store(true, Ordering::Relaxed);
            conn = None;
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_event_too_large_for_a_notification_travels_as_a_resync() {
        let big = Item {
            job: "j1".into(),
            is_final: false,
            event: Some("x".repeat(MAX_PAYLOAD)),
        };
        assert!(item_len(&big) > MAX_PAYLOAD);
        let subs: Subscribers = Arc::default();
        let mut rx = {
            let (tx, rx) = broadcast::channel(4);
            lock(&subs).insert("j1".into(), tx);
            rx
        };
        let p = Payload {
            node: "n".into(),
            resync: false,
            items: vec![
                Item {
                    job: "j1".into(),
                    is_final: false,
                    event: None,
                },
                Item {
                    job: "j1".into(),
                    is_final: true,
                    event: Some("{\"type\":\"state\"}".into()),
                },
                Item {
                    job: "other".into(),
                    is_final: true,
                    event: Some("{}".into()),
                },
            ],
        };
        dispatch(&subs, &serde_json::to_string(&p).unwrap());
        assert!(matches!(rx.try_recv(), Ok(RemoteEvent::Resync)));
        match rx.try_recv() {
            Ok(RemoteEvent::Event { text, is_final }) => {
                assert_eq!((&*text, is_final), ("{\"type\":\"state\"}", true));
            }
            other => panic!("expected the final event, got {other:?}"),
        }
        assert!(rx.try_recv().is_err(), "nothing for other jobs");
    }
}
