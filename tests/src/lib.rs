//! Shared support for the end-to-end tests in `tests/tests/`, one concept per module:
//!
//! * [`scenes`]: the workspace root and small scenes built from the shipped cases,
//! * [`server`]: a server on 127.0.0.1:0 with its own data directory, and the HTTP / websocket
//!   calls the tests make against it (submit, poll, cancel, delete, read events),
//! * [`local`]: the in-process reference run and run-directory comparisons without timings,
//! * [`postgres`]: throw-away PostgreSQL databases and server / worker processes on them.
//!
//! Everything is re-exported here, so a test writes `use mlemp_tests::{TestServer, cavity}`.

pub mod local;
pub mod postgres;
pub mod scenes;
pub mod server;

pub use local::{csv_sans_timing, local_run, result_sans_timing};
pub use scenes::{cavity, diverging, workspace};
pub use server::{THREADS, TestServer};
