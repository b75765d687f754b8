//! Schema migrations of the PostgreSQL store: a database at an older schema version is migrated
//! at start (its jobs still readable), one at a newer version is refused with a clear error.
//! Fails (never skips) without a database on 127.0.0.1:5432.

use mlemp_server::store::{PgStore, SCHEMA_VERSION, SharedQueue, Store};
use mlemp_tests::postgres::TestDb;

fn record(id: &str) -> mlemp_server::record::JobRecord {
    serde_json::from_value(serde_json::json!({
        "id": id, "name": "old", "status": "queued", "created_ms": 1,
        "cancel_requested": false, "restarts": 0,
        "progress": {"step": 0, "t": 0.0, "t_end": 1.0, "fraction": 0.0}
    }))
    .expect("a job record")
}

#[test]
fn an_older_schema_is_migrated_and_its_jobs_survive() {
    let db = TestDb::create("schema_old");
    {
        let v1 = PgStore::open_at(&db.url, 1).expect("open at version 1");
        assert_eq!(v1.schema_version().unwrap(), 1);
        v1.create_job(&record("j1"), b"scene", None)
            .expect("job at v1");
    }
    let store = PgStore::open(&db.url).expect("migrates");
    assert_eq!(store.schema_version().unwrap(), SCHEMA_VERSION);
    assert_eq!(
        db.sql("SELECT string_agg(version::text, ',' ORDER BY version) FROM mlemp_schema"),
        "1,2,3"
    );
    let job = store.get_job("j1").unwrap().expect("the v1 job");
    assert_eq!(job.name, "old");
    assert_eq!(
        store.get_scene("j1").unwrap().as_deref(),
        Some(&b"scene"[..])
    );
    // the migrated job is claimable through the v2 lease columns (and the v3 counters)
    let c = store
        .claim(std::time::Duration::from_secs(5), std::time::Duration::ZERO)
        .unwrap()
        .expect("claim");
    assert_eq!((c.job.id.as_str(), c.attempts), ("j1", 1));
    assert!(
        store
            .claim(std::time::Duration::from_secs(5), std::time::Duration::ZERO)
            .unwrap()
            .is_none()
    );
    // opening again is a no-op
    drop(PgStore::open(&db.url).expect("reopen"));
    assert_eq!(db.sql("SELECT count(*) FROM mlemp_schema"), "3");
}

#[test]
fn a_newer_schema_is_refused_with_a_clear_error() {
    let db = TestDb::create("schema_new");
    drop(PgStore::open(&db.url).expect("fresh database"));
    db.sql("INSERT INTO mlemp_schema (version, applied_ms) VALUES (99, 0)");
    let err = PgStore::open(&db.url)
        .expect_err("newer schema refused")
        .to_string();
    assert!(
        err.contains("version 99")
            && err.contains("newer")
            && err.contains(&SCHEMA_VERSION.to_string()),
        "{err}"
    );
}

#[test]
fn an_unreachable_database_is_a_clear_error() {
    let err = PgStore::open("postgres://postgres@127.0.0.1:1/none")
        .expect_err("nothing listens on port 1")
        .to_string();
    assert!(err.contains("postgres"), "{err}");
}
