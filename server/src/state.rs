//! The state shared by the handlers (`routes/` depends on it; `app` assembles the router from
//! `routes/` and this state, so the dependency goes one way: app -> routes -> state).

use crate::config::Config;
use crate::jobs::JobManager;
use std::sync::Arc;

/// State shared by the handlers.
#[derive(Clone)]
pub struct AppState {
    /// The job manager.
    pub jobs: Arc<JobManager>,
    /// The server configuration.
    pub cfg: Arc<Config>,
    /// Flips to true when the server starts shutting down (websockets close with 1001).
    pub shutdown: tokio::sync::watch::Receiver<bool>,
}
