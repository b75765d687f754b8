//! The types that cross the wire between `mlemp-server` and its clients, defined once: the job
//! resource, websocket events and RFC 9457 problems. The scene, diagnostics and run result are
//! the core's own types, re-exported here. With the `openapi` feature every type derives its
//! OpenAPI schema, so the server's document, `openapi/openapi.json` and the client cannot drift.
//!
//! Must not depend on: HTTP, async runtimes, storage.
#![warn(missing_docs)]

pub mod job;
pub mod problem;

pub use job::{
    Event, FileList, Job, JobLinks, JobPage, JobReason, JobStatus, ProgressView, RestartFrom,
    RestartView,
};
pub use mlemp_core::{Diagnostics, Reason, RunResult, Scene, SceneError, Status, StopCause};
pub use problem::{ErrorCode, FieldError, Problem};
