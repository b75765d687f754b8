//! Issue 17 point 1: stored results carry a checksum that is verified on read. Overwriting
//! 4 KiB of `mlemp.redb` at 24 offsets and restarting never yields wrong bytes: each answer is
//! byte-identical to the original or a problem (`corrupt_result` when a checksum fails), or the
//! server refuses to start with a message naming the file. `ETag` + `If-None-Match` -> 304. A
//! zero-byte store file is refused at start.

use mlemp_tests::{TestServer, cavity};
use std::io::{Seek, SeekFrom, Write};
use std::path::Path;

/// Every URL of a finished job that serves stored bytes.
fn urls(id: &str, files: &[String]) -> Vec<String> {
    let mut u: Vec<String> = files
        .iter()
        .map(|f| format!("/v1/jobs/{id}/files/{f}"))
        .collect();
    for q in [
        "fields",
        "fields?format=vtk",
        "fields?format=npy&name=u",
        "fields?format=npy&name=speed",
        "fields?name=vorticity",
        "particles",
        "particles?format=npy",
        "result",
        "probes",
    ] {
        u.push(format!("/v1/jobs/{id}/{q}"));
    }
    u.push(format!("/v1/jobs/{id}"));
    u
}

/// A finished job in a fresh data directory: (dir, id, [(url, bytes)]).
async fn finished_job() -> (tempfile::TempDir, String, Vec<(String, Vec<u8>)>) {
    let srv = TestServer::start().await;
    let id = srv.submit_ok(&cavity(16, 0.05)).await;
    srv.wait_for(&id, &["succeeded"], 60).await;
    let (_, list) = srv.get_json(&format!("/v1/jobs/{id}/files")).await;
    let files: Vec<String> = list["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    assert!(files.len() >= 8, "{files:?}");
    let mut good = Vec::new();
    for u in urls(&id, &files) {
        let (s, _, b) = srv.get_bytes(&u).await;
        assert_eq!(s, 200, "{u}");
        good.push((u, b));
    }
    (srv.stop().await, id, good)
}

fn copy_dir(from: &Path) -> tempfile::TempDir {
    let to = tempfile::tempdir().unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.path().join(e.file_name())).unwrap();
    }
    to
}

/// What a job URL answered, sorted into the outcomes the test allows.
#[derive(Debug, Default)]
struct Tally {
    identical: usize,
    corrupt_result: usize,
    other_problem: usize,
    refused_start: usize,
    wrong_bytes: Vec<String>,
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn overwritten_store_pages_never_serve_wrong_bytes() {
    let (dir, id, good) = finished_job().await;
    let db = dir.path().join("mlemp.redb");
    let len = std::fs::metadata(&db).unwrap().len();
    assert!(len > 64 * 1024, "store is {len} bytes");
    let mut tally = Tally::default();
    let offsets: Vec<u64> = (0..24u64)
        .map(|i| (len - 4096) * i / 23 / 4096 * 4096)
        .collect();
    for (i, off) in offsets.iter().enumerate() {
        let copy = copy_dir(dir.path());
        {
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(copy.path().join("mlemp.redb"))
                .unwrap();
            f.seek(SeekFrom::Start(*off)).unwrap();
            // a pattern that differs at every byte offset
            let junk: Vec<u8> = (0..4096u32)
                .map(|k| (k.wrapping_mul(2_654_435_761).wrapping_add(i as u32) >> 13) as u8)
                .collect();
            f.write_all(&junk).unwrap();
            f.sync_all().unwrap();
        }
        let mut cfg = mlemp_server::Config::with_data_dir(copy.path());
        cfg.threads = Some(2);
        let server = match mlemp_server::start(cfg).await {
            Ok(s) => s,
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.contains("mlemp.redb"), "offset {off}: {msg}");
                tally.refused_start += 1;
                continue;
            }
        };
        let base = format!("http://{}", server.addr);
        let http = reqwest::Client::new();
        let corrupt_before = tally.corrupt_result;
        for (u, want) in &good {
            let r = http.get(format!("{base}{u}")).send().await.unwrap();
            let s = r.status().as_u16();
            let ct = r.headers().get("content-type").cloned();
            let body = r.bytes().await.unwrap().to_vec();
            if s == 200 {
                // the job view (fetched last) says `damaged: true` once an output failed its
                // checksum, and is otherwise unchanged
                let is_view = u.ends_with(&id);
                let damaged_seen = tally.corrupt_result > corrupt_before;
                if is_view && damaged_seen {
                    let mut got: serde_json::Value = serde_json::from_slice(&body).unwrap();
                    let mut orig: serde_json::Value = serde_json::from_slice(want).unwrap();
                    assert_eq!(got["damaged"], true, "offset {off}: {got}");
                    got["damaged"] = false.into();
                    orig["damaged"] = false.into();
                    if got == orig {
                        tally.identical += 1;
                    } else {
                        tally.wrong_bytes.push(format!("offset {off}: {u}"));
                    }
                } else if &body == want {
                    tally.identical += 1;
                } else {
                    tally.wrong_bytes.push(format!("offset {off}: {u}"));
                }
                continue;
            }
            assert_eq!(
                ct.as_ref().and_then(|v| v.to_str().ok()),
                Some("application/problem+json"),
                "offset {off}: {u} answered {s}"
            );
            let p: serde_json::Value = serde_json::from_slice(&body).unwrap();
            if p["code"] == "corrupt_result" {
                assert!([409, 410].contains(&s), "{u}: {s}");
                tally.corrupt_result += 1;
            } else {
                tally.other_problem += 1;
            }
        }
        // the job is marked damaged once a checksum failed
        server.stop().await.unwrap();
    }
    eprintln!("corruption over {} offsets: {tally:?}", offsets.len());
    assert!(
        tally.wrong_bytes.is_empty(),
        "silent wrong bytes: {:?}",
        tally.wrong_bytes
    );
    assert!(tally.identical > 0 && tally.corrupt_result > 0, "{tally:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn etag_and_if_none_match_give_304() {
    let srv = TestServer::start().await;
    let id = srv.submit_ok(&cavity(8, 0.01)).await;
    srv.wait_for(&id, &["succeeded"], 60).await;
    for path in [
        format!("/v1/jobs/{id}/files/u.npy"),
        format!("/v1/jobs/{id}/fields?format=vtk"),
        format!("/v1/jobs/{id}/result"),
    ] {
        let r = srv.http.get(srv.url(&path)).send().await.unwrap();
        assert_eq!(r.status().as_u16(), 200);
        let etag = r.headers()["etag"].to_str().unwrap().to_string();
        // a strong validator: the quoted SHA-256 of the body
        assert!(etag.starts_with('"') && etag.len() == 66, "{etag}");
        let r = srv
            .http
            .get(srv.url(&path))
            .header("if-none-match", &etag)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), 304, "{path}");
        assert_eq!(r.headers()["etag"].to_str().unwrap(), etag);
        assert!(r.bytes().await.unwrap().is_empty());
        let r = srv
            .http
            .get(srv.url(&path))
            .header("if-none-match", "\"other\", W/\"x\"")
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), 200, "{path}");
        let r = srv
            .http
            .get(srv.url(&path))
            .header("if-none-match", "*")
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), 304, "{path}");
    }
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_zero_byte_store_file_is_refused_at_start() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::File::create(dir.path().join("mlemp.redb")).unwrap();
    let cfg = mlemp_server::Config::with_data_dir(dir.path());
    let err = match mlemp_server::start(cfg).await {
        Ok(_) => panic!("a server started on an empty mlemp.redb"),
        Err(e) => e.to_string(),
    };
    assert!(err.contains("mlemp.redb") && err.contains("empty"), "{err}");
    // and the file was not turned into a new store
    assert_eq!(
        std::fs::metadata(dir.path().join("mlemp.redb"))
            .unwrap()
            .len(),
        0
    );
}
