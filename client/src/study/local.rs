//! Running the variants on this machine: each a child `mlemp-client run` process, `--jobs` at
//! a time, its CPU seconds and peak resident set from `wait4(2)`'s rusage of that child.

use super::plan::Study;
use super::report::fmt_num;
use super::row::{Outcome, Row, blank_row, from_result, read_result};
use super::variants::Variant;
use crate::http;
use std::path::Path;
use std::time::Instant;

/// Exit status, CPU seconds and peak RSS (MiB) of a finished child.
struct ChildUsage {
    /// `Ok(code)` for a normal exit, `Err(signal)` when killed.
    exit: Result<i32, i32>,
    cpu_s: Option<f64>,
    peak_rss_mib: Option<f64>,
}

/// Wait for `child` and read its resource usage (wait4: this child's own rusage).
#[cfg(unix)]
fn wait_usage(child: std::process::Child) -> std::io::Result<ChildUsage> {
    let pid = libc::pid_t::try_from(child.id())
        .map_err(|_| std::io::Error::other("child pid out of range"))?;
    let mut status: libc::c_int = 0;
    // SAFETY: rusage is plain old data; all-zero is a valid value.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        // SAFETY: `pid` is our own unreaped child (std's `Child` has not waited for it), and
        // `status` and `ru` are valid for writes for the duration of the call.
        let r = unsafe { libc::wait4(pid, &mut status, 0, &mut ru) };
        if r == pid {
            break;
        }
        let err = std::io::Error::last_os_error();
        if err.kind() != std::io::ErrorKind::Interrupted {
            return Err(err);
        }
    }
    // the child is reaped: dropping `Child` only closes handles
    drop(child);
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    let exit = if libc::WIFEXITED(status) {
        Ok(libc::WEXITSTATUS(status))
    } else if libc::WIFSIGNALED(status) {
        Err(libc::WTERMSIG(status))
    } else {
        Ok(-1)
    };
    // Linux and the BSDs report ru_maxrss in KiB (macOS in bytes)
    let rss_kib = if cfg!(target_os = "macos") {
        ru.ru_maxrss as f64 / 1024.0
    } else {
        ru.ru_maxrss as f64
    };
    Ok(ChildUsage {
        exit,
        cpu_s: Some(tv(ru.ru_utime) + tv(ru.ru_stime)),
        peak_rss_mib: Some(rss_kib / 1024.0),
    })
}

#[cfg(not(unix))]
fn wait_usage(mut child: std::process::Child) -> std::io::Result<ChildUsage> {
    let st = child.wait()?;
    Ok(ChildUsage {
        exit: st.code().ok_or(-1),
        cpu_s: None,
        peak_rss_mib: None,
    })
}

fn last_line(path: &Path) -> String {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| {
            t.lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .map(|l| http::clean(l.trim()))
        })
        .unwrap_or_default()
}

/// Run one variant as a child `mlemp-client run` process.
fn run_local(study: &Study, v: &Variant, runs: &Path, threads: usize) -> Row {
    let mut row = blank_row(study, v);
    let scene_file = runs.join(format!("{}.scene.json", v.id));
    let dir = runs.join(&v.id);
    let log = runs.join(format!("{}.log", v.id));
    let fail = |row: &mut Row, reason: &str, message: String| {
        row.status = Outcome::Failed;
        row.reason = Some(reason.into());
        row.message = message;
    };
    let text = serde_json::to_string_pretty(&v.scene).unwrap_or_default();
    if let Err(e) = std::fs::write(&scene_file, text) {
        fail(
            &mut row,
            "io",
            format!("writing {}: {e}", scene_file.display()),
        );
        return row;
    }
    let exe = match std::env::current_exe() {
        Ok(p) => p,
        Err(e) => {
            fail(&mut row, "io", format!("cannot find this program: {e}"));
            return row;
        }
    };
    let out = match std::fs::File::create(&log) {
        Ok(f) => f,
        Err(e) => {
            fail(&mut row, "io", format!("creating {}: {e}", log.display()));
            return row;
        }
    };
    let err = match out.try_clone() {
        Ok(f) => f,
        Err(e) => {
            fail(&mut row, "io", format!("{}: {e}", log.display()));
            return row;
        }
    };
    let _ = std::fs::remove_dir_all(&dir);
    let start = Instant::now();
    let child = std::process::Command::new(exe)
        .arg("run")
        .arg(&scene_file)
        .arg("--out")
        .arg(&dir)
        .args(["--threads", &threads.to_string()])
        .env("RAYON_NUM_THREADS", threads.to_string())
        .stdin(std::process::Stdio::null())
        .stdout(out)
        .stderr(err)
        .spawn();
    let usage = match child.and_then(wait_usage) {
        Ok(u) => u,
        Err(e) => {
            fail(&mut row, "io", format!("running the variant: {e}"));
            return row;
        }
    };
    row.wall_s = Some(start.elapsed().as_secs_f64());
    row.cpu_s = usage.cpu_s;
    row.peak_rss_mib = usage.peak_rss_mib;
    let result = read_result(&dir);
    match (usage.exit, result) {
        (Ok(0 | 1), Some(r)) => from_result(&mut row, &r),
        (Err(sig), _) => fail(
            &mut row,
            "crashed",
            format!("killed by signal {sig}; log: {}", log.display()),
        ),
        (Ok(code), _) => fail(
            &mut row,
            "crashed",
            format!("exit code {code} without a result: {}", last_line(&log)),
        ),
    }
    row
}

/// `[3/9] 002 n=32 g2p=divfree: succeeded error ...`: one line per finished variant.
pub fn progress_line(done: usize, total: usize, r: &Row) -> String {
    let what = match r.status {
        Outcome::Succeeded => format!(
            "error {}, {} CPU s, {} steps",
            fmt_num(r.error),
            r.cpu_s.map_or("-".into(), |c| format!("{c:.2}")),
            r.steps.map_or("-".into(), |s| s.to_string())
        ),
        _ => match r.reason.as_deref() {
            Some(reason) if reason != r.status.as_str() => format!("({reason}): {}", r.message),
            _ => format!(": {}", r.message),
        },
    };
    format!(
        "[{done}/{total}] {} {}: {}{}{what}",
        r.id,
        r.label,
        r.status.as_str(),
        if r.status == Outcome::Succeeded {
            " "
        } else {
            ""
        }
    )
}

/// Write to stdout; a closed pipe (`| head`) ends the output quietly.
pub fn emit(text: &str) {
    use std::io::Write;
    let mut so = std::io::stdout().lock();
    let _ = so.write_all(text.as_bytes()).and_then(|()| so.flush());
}

/// Run the variants locally, `jobs` at a time.
pub fn run_all_local(
    study: &Study,
    variants: &[Variant],
    runs: &Path,
    jobs: usize,
    threads: usize,
) -> Vec<Row> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let rows: Mutex<Vec<Option<Row>>> = Mutex::new(vec![None; variants.len()]);
    std::thread::scope(|sc| {
        for _ in 0..jobs.clamp(1, variants.len().max(1)) {
            sc.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(v) = variants.get(k) else { break };
                    let row = run_local(study, v, runs, threads);
                    let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                    eprintln!("{}", progress_line(n, variants.len(), &row));
                    if let Ok(mut g) = rows.lock() {
                        g[k] = Some(row);
                    }
                }
            });
        }
    });
    rows.into_inner()
        .unwrap_or_default()
        .into_iter()
        .flatten()
        .collect()
}
