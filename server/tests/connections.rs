//! Issue 17 point 2: 1,100 idle connections (partial headers, partial bodies, or nothing at
//! all) do not make the server unreachable: `/healthz` answers within 1 s while they are open,
//! and the server closes each of them within its header / body timeout.

mod common;

use std::io::{ErrorKind, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

/// True once the server has closed `s` (EOF or reset), false while it is still open.
fn closed(s: &mut TcpStream) -> bool {
    s.set_nonblocking(true).ok();
    let mut buf = [0u8; 4096];
    loop {
        match s.read(&mut buf) {
            Ok(0) => return true,
            // a 408/400 answer before the close is fine: read on to the EOF
            Ok(_) => continue,
            Err(e) if e.kind() == ErrorKind::WouldBlock => return false,
            Err(_) => return true,
        }
    }
}

fn healthz_ms(addr: &str) -> f64 {
    let t0 = Instant::now();
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(5))).ok();
    s.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
        .unwrap();
    let mut out = Vec::new();
    s.read_to_end(&mut out).expect("healthz answer");
    assert!(
        out.starts_with(b"HTTP/1.1 200"),
        "{}",
        String::from_utf8_lossy(&out)
    );
    t0.elapsed().as_secs_f64() * 1e3
}

#[test]
fn eleven_hundred_idle_connections_leave_healthz_reachable_and_are_closed() {
    let dir = tempfile::tempdir().unwrap();
    let srv = common::spawn(
        dir.path(),
        &[
            "--header-timeout-ms",
            "2000",
            "--body-timeout-ms",
            "2000",
            "--max-connections",
            "4096",
        ],
    );
    let addr = srv.addr.clone();
    let mut idle = Vec::new();
    for i in 0..1100 {
        let mut s = TcpStream::connect(&addr).expect("connect an idle client");
        match i % 3 {
            // partial headers
            0 => s.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n").unwrap(),
            // full headers, partial body
            1 => s
                .write_all(
                    b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n{\"name\":",
                )
                .unwrap(),
            // nothing at all
            _ => {}
        }
        idle.push(s);
    }
    let t_open = Instant::now();
    let mut worst = 0.0f64;
    for _ in 0..5 {
        worst = worst.max(healthz_ms(&addr));
    }
    eprintln!("healthz under 1,100 idle connections: worst of 5 = {worst:.1} ms");
    assert!(worst < 1000.0, "healthz took {worst:.0} ms");
    // every idle connection is closed within the 2 s timeouts (+ margin for a loaded machine)
    let deadline = t_open + Duration::from_secs(8);
    let mut open: Vec<usize> = (0..idle.len()).collect();
    while !open.is_empty() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(200));
        open.retain(|&i| !closed(&mut idle[i]));
    }
    let closed_after = t_open.elapsed().as_secs_f64();
    eprintln!(
        "idle connections closed by the server after {closed_after:.1} s ({} still open)",
        open.len()
    );
    assert!(
        open.is_empty(),
        "{} of 1100 idle connections still open after 8 s (first: #{})",
        open.len(),
        open[0]
    );
    // not before the timeout either: the limit is the configured one, not an accident
    assert!(closed_after >= 1.8, "closed after {closed_after:.1} s");
    // and the server is healthy afterwards
    assert!(healthz_ms(&addr) < 1000.0);
}

#[test]
fn connections_beyond_the_cap_are_refused_not_queued() {
    let dir = tempfile::tempdir().unwrap();
    let srv = common::spawn(dir.path(), &["--max-connections", "8"]);
    let mut held: Vec<TcpStream> = (0..8)
        .map(|_| TcpStream::connect(&srv.addr).unwrap())
        .collect();
    std::thread::sleep(Duration::from_millis(300));
    let mut extra = TcpStream::connect(&srv.addr).unwrap();
    extra.set_read_timeout(Some(Duration::from_secs(5))).ok();
    let mut out = Vec::new();
    let _ = extra.read_to_end(&mut out);
    let text = String::from_utf8_lossy(&out);
    assert!(text.starts_with("HTTP/1.1 503"), "{text}");
    assert!(text.contains("\"code\":\"too_many_connections\""), "{text}");
    held.clear();
    std::thread::sleep(Duration::from_millis(300));
    assert!(healthz_ms(&srv.addr) < 1000.0);
}
