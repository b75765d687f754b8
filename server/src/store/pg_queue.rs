//! The shared queue of the PostgreSQL store ([`SharedQueue`]): claims under `FOR UPDATE SKIP
//! LOCKED` with a lease and a retry backoff, heartbeats, cancellation requests, the event relay
//! to other nodes ([`super::pg_events`]) and the numbers behind `/metrics`.
//!
//! A job whose lease expired is claimable again only `backoff * 2^(attempts - 1)` after the
//! lease ran out (attempts = claims so far, the exponent capped at 10), so a job whose workers
//! keep vanishing is retried ever more slowly; a released lease (graceful shutdown) is
//! claimable at once. Every such takeover adds one to `mlemp_counters.lease_expiries`.

use super::pg_store::{PgStore, decode_job, e, now_ms_sql};
use super::{Claim, LeaseState, QueueMetrics, RemoteEvent, SharedQueue, StoreResult};
use sqlx::Row;
use std::time::Duration;
use tokio::sync::broadcast;

impl SharedQueue for PgStore {
    fn node_id(&self) -> &str {
        &self.node
    }

    fn claim(&self, lease: Duration, backoff: Duration) -> StoreResult<Option<Claim>> {
        let (pool, node) = (self.pool.clone(), self.node.clone());
        let lease_ms = lease.as_millis() as i64;
        let backoff_ms = backoff.as_millis() as i64;
        self.block(async move {
            let row = sqlx::query(concat!(
                "WITH picked AS (SELECT id, lease_owner IS NOT NULL AS expired FROM jobs \
                   WHERE status IN ('queued', 'running') \
                     AND (lease_owner IS NULL OR lease_until \
                          + $3 * (1::bigint << LEAST(GREATEST(attempts - 1, 0), 10)) < ",
                now_ms_sql!(),
                ") ORDER BY id FOR UPDATE SKIP LOCKED LIMIT 1), \
                 claimed AS (UPDATE jobs j SET lease_owner = $1, lease_until = ",
                now_ms_sql!(),
                " + $2, attempts = j.attempts + 1 FROM picked WHERE j.id = picked.id \
                   RETURNING j.id, j.record, j.attempts, j.cancel_requested, picked.expired), \
                 counted AS (UPDATE mlemp_counters SET value = value + 1 \
                   WHERE name = 'lease_expiries' AND EXISTS (SELECT 1 FROM claimed WHERE expired)) \
                 SELECT id, record, attempts, cancel_requested, expired FROM claimed"
            ))
            .bind(node)
            .bind(lease_ms)
            .bind(backoff_ms)
            .fetch_optional(&pool)
            .await
            .map_err(e)?;
            let Some(r) = row else { return Ok(None) };
            let id: String = r.get("id");
            let cancel_requested: bool = r.get("cancel_requested");
            let attempts: i32 = r.get("attempts");
            Ok(Some(Claim {
                job: decode_job(&id, r.get("record"), cancel_requested)?,
                attempts: attempts.max(0) as u32,
                cancel_requested,
                lease_expired: r.get("expired"),
            }))
        })
    }

    fn heartbeat(&self, ids: &[String], lease: Duration) -> StoreResult<Vec<LeaseState>> {
        if ids.is_empty() {
            return Ok(Vec::new());
        }
        let (pool, node, ids) = (self.pool.clone(), self.node.clone(), ids.to_vec());
        let lease_ms = lease.as_millis() as i64;
        self.block(async move {
            let rows: Vec<(String, bool)> = sqlx::query_as(concat!(
                "UPDATE jobs SET lease_until = ",
                now_ms_sql!(),
                " + $2 WHERE lease_owner = $1 AND id = ANY($3) RETURNING id, cancel_requested"
            ))
            .bind(node)
            .bind(lease_ms)
            .bind(ids)
            .fetch_all(&pool)
            .await
            .map_err(e)?;
            Ok(rows
                .into_iter()
                .map(|(id, cancel_requested)| LeaseState {
                    id,
                    cancel_requested,
                })
                .collect())
        })
    }

    fn release(&self, id: &str) -> StoreResult<()> {
        let (pool, node, id) = (self.pool.clone(), self.node.clone(), id.to_string());
        self.block(async move {
            sqlx::query(
                "UPDATE jobs SET lease_owner = NULL, lease_until = NULL \
                 WHERE id = $1 AND lease_owner = $2",
            )
            .bind(id)
            .bind(node)
            .execute(&pool)
            .await
            .map_err(e)?;
            Ok(())
        })
    }

    fn request_cancel(&self, id: &str) -> StoreResult<bool> {
        let (pool, id) = (self.pool.clone(), id.to_string());
        self.block(async move {
            let n = sqlx::query(
                "UPDATE jobs SET cancel_requested = true \
                 WHERE id = $1 AND status IN ('queued', 'running')",
            )
            .bind(id)
            .execute(&pool)
            .await
            .map_err(e)?
            .rows_affected();
            Ok(n > 0)
        })
    }

    fn queued_count(&self) -> StoreResult<usize> {
        let pool = self.pool.clone();
        self.block(async move {
            let n: i64 = sqlx::query_scalar("SELECT count(*) FROM jobs WHERE status = 'queued'")
                .fetch_one(&pool)
                .await
                .map_err(e)?;
            Ok(n.max(0) as usize)
        })
    }

    fn ping(&self) -> StoreResult<()> {
        let pool = self.pool.clone();
        self.block(async move {
            sqlx::query("SELECT 1").execute(&pool).await.map_err(e)?;
            Ok(())
        })
    }

    fn publish(&self, job: &str, event: &str, is_final: bool) {
        self.relay.publish(job, event, is_final);
    }

    fn watch(&self, job: &str) -> StoreResult<broadcast::Receiver<RemoteEvent>> {
        let relay = self.relay.clone();
        self.block(async move { relay.ensure_listening().await })?;
        Ok(self.relay.subscribe(job))
    }

    fn report_node(&self, steps: u64) -> StoreResult<()> {
        let (pool, node) = (self.pool.clone(), self.node.clone());
        self.block(async move {
            sqlx::query(concat!(
                "INSERT INTO mlemp_nodes (node, steps, seen_ms) VALUES ($1, $2, ",
                now_ms_sql!(),
                ") ON CONFLICT (node) DO UPDATE SET steps = EXCLUDED.steps, \
                 seen_ms = EXCLUDED.seen_ms"
            ))
            .bind(&node)
            .bind(steps as i64)
            .execute(&pool)
            .await
            .map_err(e)?;
            // nodes silent for a day are gone (their series end)
            sqlx::query(concat!(
                "DELETE FROM mlemp_nodes WHERE seen_ms < ",
                now_ms_sql!(),
                " - 86400000"
            ))
            .execute(&pool)
            .await
            .map_err(e)?;
            Ok(())
        })
    }

    fn metrics(&self) -> StoreResult<QueueMetrics> {
        let pool = self.pool.clone();
        self.block(async move {
            let by_status: Vec<(String, i64)> =
                sqlx::query_as("SELECT status, count(*) FROM jobs GROUP BY status ORDER BY status")
                    .fetch_all(&pool)
                    .await
                    .map_err(e)?;
            let claimed_by: Vec<(String, i64)> = sqlx::query_as(concat!(
                "SELECT lease_owner, count(*) FROM jobs WHERE lease_owner IS NOT NULL \
                 AND lease_until >= ",
                now_ms_sql!(),
                " GROUP BY lease_owner ORDER BY lease_owner"
            ))
            .fetch_all(&pool)
            .await
            .map_err(e)?;
            let expiries: Option<i64> = sqlx::query_scalar(
                "SELECT value FROM mlemp_counters WHERE name = 'lease_expiries'",
            )
            .fetch_optional(&pool)
            .await
            .map_err(e)?;
            let steps: Vec<(String, i64)> =
                sqlx::query_as("SELECT node, steps FROM mlemp_nodes ORDER BY node")
                    .fetch_all(&pool)
                    .await
                    .map_err(e)?;
            let u = |v: Vec<(String, i64)>| -> Vec<(String, u64)> {
                v.into_iter().map(|(k, n)| (k, n.max(0) as u64)).collect()
            };
            Ok(QueueMetrics {
                by_status: u(by_status),
                claimed_by: u(claimed_by),
                lease_expiries: expiries.unwrap_or(0).max(0) as u64,
                steps_by_node: u(steps),
            })
        })
    }
}
