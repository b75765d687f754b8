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
    // the reading end is closed before the child starts: its first write meets no reader
    // (closing it after spawn raced a child that could finish first on a loaded machine)
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let mut child = support::bin()
        .args(["interp-study", "--function", "f", "--n", "9,17"])
        .stdout(writer)
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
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
