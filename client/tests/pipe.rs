//! A local command whose reader has gone away (`| head`) ends quietly by SIGPIPE, like a
//! Unix filter, instead of panicking on the broken pipe.

mod support;

use std::io::Read;
use std::os::unix::process::ExitStatusExt;
use std::process::Stdio;

/// SIGPIPE on Linux.
const SIGPIPE: i32 = 13;

#[test]
fn interp_study_into_a_closed_pipe_ends_by_sigpipe_without_a_panic() {
    let mut child = support::bin()
        .args(["interp-study", "--function", "f", "--n", "9,17"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    // close the reading end before the child prints anything
    drop(child.stdout.take());
    let status = child.wait().expect("wait");
    let mut err = String::new();
    child
        .stderr
        .take()
        .expect("stderr")
        .read_to_string(&mut err)
        .expect("stderr");
    assert!(!err.contains("panicked"), "stderr: {err}");
    assert_eq!(status.signal(), Some(SIGPIPE), "{status:?}, stderr: {err}");
}
