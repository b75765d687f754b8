//! `mlemp-client completions SHELL`: a shell completion script on stdout.

use clap::{Args, CommandFactory};
use clap_complete::Shell;
use std::process::ExitCode;

#[derive(Args)]
pub struct CompletionsArgs {
    /// Shell to generate the completion script for.
    #[arg(value_enum)]
    pub shell: Shell,
}

/// The completion script of `cmd` for `shell`, as text.
pub fn completion_script(shell: Shell, cmd: &mut clap::Command) -> Vec<u8> {
    let mut out = Vec::new();
    let name = cmd.get_name().to_string();
    clap_complete::generate(shell, cmd, name, &mut out);
    out
}

pub fn completions<C: CommandFactory>(a: &CompletionsArgs) -> ExitCode {
    use std::io::Write;
    let script = completion_script(a.shell, &mut C::command());
    let mut so = std::io::stdout().lock();
    match so.write_all(&script).and_then(|()| so.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        // a closed pipe (`| head`) is not worth a message
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: writing the completion script: {e}");
            ExitCode::from(6)
        }
    }
}
