//! Unit tests of the job runtime: solver panics fail the job, scenes and checkpoints survive
//! the store bit for bit, the idempotency hash is stable.

use super::codec::{CheckpointRef, StoredCheckpoint};
use super::*;
use crate::record::JobReason;
use crate::store::RedbStore;
use mlemp_core::Diagnostics;
use mlemp_core::{Monitor, Simulation};
use std::time::Instant;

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
            serde_json::from_slice(&m.store.get_file(id, "result.json").unwrap().unwrap()).unwrap();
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

#[test]
fn local_metrics_count_jobs_by_status_and_every_solver_step() {
    let dir = tempfile::tempdir().unwrap();
    let m = manager(dir.path(), None);
    let s = scene(8, 0.3);
    let (a, _) = m.submit(&s, b"a", None).unwrap();
    let (b, _) = m.submit(&s, b"b", None).unwrap();
    let steps: u64 = [&a.id, &b.id]
        .into_iter()
        .map(|id| wait_final(&m, id).progress.step)
        .sum();
    let q = m.metrics().unwrap();
    assert_eq!(q.by_status, vec![("succeeded".to_string(), 2)]);
    assert_eq!(q.claimed_by, vec![(remote::LOCAL_NODE.to_string(), 0)]);
    assert_eq!(
        q.steps_by_node,
        vec![(remote::LOCAL_NODE.to_string(), steps)]
    );
    assert_eq!(q.lease_expiries, 0);
    assert!(steps > 0);
    m.shutdown();
}

/// A redb store whose `finish_job` is unavailable (as a database that went away) for its
/// first `outage` calls.
struct FlakyFinish {
    inner: RedbStore,
    outage: u32,
    calls: std::sync::atomic::AtomicU32,
}

impl Store for FlakyFinish {
    fn create_job(
        &self,
        job: &JobRecord,
        scene: &[u8],
        key: Option<(&str, &IdempotencyEntry)>,
    ) -> crate::store::StoreResult<()> {
        self.inner.create_job(job, scene, key)
    }
    fn put_job(&self, job: &JobRecord) -> crate::store::StoreResult<()> {
        self.inner.put_job(job)
    }
    fn get_job(&self, id: &str) -> crate::store::StoreResult<Option<JobRecord>> {
        self.inner.get_job(id)
    }
    fn list_jobs(&self) -> crate::store::StoreResult<Vec<JobRecord>> {
        self.inner.list_jobs()
    }
    fn get_scene(&self, id: &str) -> crate::store::StoreResult<Option<Vec<u8>>> {
        self.inner.get_scene(id)
    }
    fn finish_job(
        &self,
        job: &JobRecord,
        files: &[(String, Vec<u8>)],
    ) -> crate::store::StoreResult<()> {
        if self.calls.fetch_add(1, Ordering::SeqCst) < self.outage {
            return Err(StoreError::Unavailable("the database went away".into()));
        }
        self.inner.finish_job(job, files)
    }
    fn get_file(&self, id: &str, name: &str) -> crate::store::StoreResult<Option<Vec<u8>>> {
        self.inner.get_file(id, name)
    }
    fn list_files(&self, id: &str) -> crate::store::StoreResult<Vec<String>> {
        self.inner.list_files(id)
    }
    fn put_checkpoint(
        &self,
        job: &JobRecord,
        checkpoint: &[u8],
        records: Option<crate::store::RecordBatch<'_>>,
    ) -> crate::store::StoreResult<()> {
        self.inner.put_checkpoint(job, checkpoint, records)
    }
    fn get_checkpoint(&self, id: &str) -> crate::store::StoreResult<Option<Vec<u8>>> {
        self.inner.get_checkpoint(id)
    }
    fn get_records(&self, id: &str) -> crate::store::StoreResult<Vec<(u64, Vec<u8>)>> {
        self.inner.get_records(id)
    }
    fn get_idempotency(&self, key: &str) -> crate::store::StoreResult<Option<IdempotencyEntry>> {
        self.inner.get_idempotency(key)
    }
    fn delete_job(&self, id: &str) -> crate::store::StoreResult<bool> {
        self.inner.delete_job(id)
    }
    fn bytes_written(&self) -> u64 {
        self.inner.bytes_written()
    }
}

#[test]
fn a_final_result_is_held_while_the_store_is_unavailable_then_stored_once() {
    let dir = tempfile::tempdir().unwrap();
    let store = Arc::new(FlakyFinish {
        inner: RedbStore::open(dir.path()).unwrap(),
        outage: 4,
        calls: Default::default(),
    });
    let cfg = JobConfig {
        workers: 1,
        threads: 1,
        max_queue: 8,
        checkpoint_every: 0,
        panic_after_step: None,
        keep_finished: None,
    };
    let m = JobManager::open(store.clone(), cfg).unwrap();
    let (a, _) = m.submit(&scene(8, 0.3), b"a", None).unwrap();
    let t0 = Instant::now();
    let j = wait_final(&m, &a.id);
    // 4 refused writes, retried after 50 + 100 + 200 + 400 ms, then the fifth stored it
    assert_eq!(j.status, JobStatus::Succeeded);
    assert_eq!(store.calls.load(Ordering::SeqCst), 5);
    assert!(
        t0.elapsed() >= Duration::from_millis(750),
        "{:?}",
        t0.elapsed()
    );
    assert_eq!(
        store.inner.get_job(&a.id).unwrap().unwrap().status,
        JobStatus::Succeeded
    );
    assert!(!store.inner.list_files(&a.id).unwrap().is_empty());
    m.shutdown();
}
