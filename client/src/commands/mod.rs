//! One module per subcommand: its clap arguments and the function `main` dispatches to.
//! Shared here: running a server command on a fresh runtime and printing server JSON.

pub mod bench;
pub mod cancel;
pub mod compare;
pub mod completions;
pub mod delete;
pub mod fields;
pub mod interp_study;
pub mod list;
pub mod plot;
pub mod result;
pub mod run;
pub mod status;
pub mod study;
pub mod submit;
pub mod validate;
pub mod watch;

use crate::http::{self, Api, ApiError, ServerArgs};
use clap::Args;
use std::process::ExitCode;

/// A job id and the server (`status`, `cancel`, `delete`, `result`).
#[derive(Args)]
pub struct IdArgs {
    /// Job id.
    pub id: String,
    /// Print the server's JSON instead of a summary.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub srv: ServerArgs,
}

/// Run `f` on a fresh runtime and report its error.
pub fn block<F>(srv: &ServerArgs, f: impl FnOnce(Api) -> F) -> ExitCode
where
    F: std::future::Future<Output = Result<ExitCode, ApiError>>,
{
    let rt = match http::runtime() {
        Ok(r) => r,
        Err(e) => return e.report(&srv.server),
    };
    let res = rt.block_on(async {
        let api = Api::new(srv)?;
        f(api).await
    });
    res.unwrap_or_else(|e| e.report(&srv.server))
}

/// Print JSON text from the server pretty-printed (as it came when it is not JSON).
pub fn print_json_text(text: &str) {
    match serde_json::from_str::<serde_json::Value>(text) {
        Ok(v) => print_json(&v),
        Err(_) => println!("{text}"),
    }
}

/// Print a value as pretty JSON.
pub fn print_json<T: serde::Serialize>(v: &T) {
    println!("{}", serde_json::to_string_pretty(v).unwrap_or_default());
}

/// Remove control characters line by line (text from the server).
pub fn clean_lines(t: &str) -> String {
    t.lines().map(|l| http::clean(l) + "\n").collect()
}
