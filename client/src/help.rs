//! `--help` epilogues: examples for every subcommand, and the exit-code table of the
//! server-facing commands appended where it applies.

use crate::http::EXIT_CODES_HELP;

/// An epilogue: the examples, then the server commands' exit-code table.
pub fn with_exit_codes(examples: &str) -> String {
    format!("{examples}\n\n{EXIT_CODES_HELP}")
}

pub const RUN: &str = "Examples:
  mlemp-client run cases/cavity.json --out runs/cavity
  mlemp-client run cases/cavity-re100.json --set grid.nx=32 --set grid.ny=32 --out runs/c32
  mlemp-client run cases/couette-re100.json --threads 1 --quiet --out runs/couette

Exit codes: 0 succeeded, 1 the run failed (diverged, deadline exceeded), 2 invalid scene.";

pub const BENCH: &str = "Examples:
  mlemp-client bench
  mlemp-client bench cases/cavity-re100.json --runs 5 --threads 1
  mlemp-client bench cases/cavity-re100.json --set schemes.g2p=divfree --set grid.nx=32 --set grid.ny=32";

pub const INTERP_STUDY: &str = "Examples:
  mlemp-client interp-study --function f
  mlemp-client interp-study --function f1 --n 9,17,33 --offset 10
  mlemp-client interp-study --function f3 --json > interp-f3.json";

pub const VALIDATE: &str = "Examples:
  mlemp-client validate cases/cavity-re100.json
  mlemp-client validate cases/cavity-re100.json --set grid.nx=0 --set schemes.flip=2

Exit codes: 0 valid, 2 invalid (every error printed with its JSON pointer).";

pub const WATCH: &str = "Examples:
  mlemp-client watch 01J9Z3K8Q2
  mlemp-client watch 01J9Z3K8Q2 --out runs/job --cancel-on-interrupt";

pub const STATUS: &str = "Examples:
  mlemp-client status 01J9Z3K8Q2
  mlemp-client status 01J9Z3K8Q2 --json --server http://host:8080";

pub const LIST: &str = "Examples:
  mlemp-client list
  mlemp-client list --status running --limit 10
  mlemp-client list --json";

pub const CANCEL: &str = "Examples:
  mlemp-client cancel 01J9Z3K8Q2
  MLEMP_TOKEN=secret mlemp-client cancel 01J9Z3K8Q2 --server http://host:8080

Sends POST /v1/jobs/{id}/cancel (DELETE /v1/jobs/{id} on servers that predate it).";

pub const DELETE: &str = "Examples:
  mlemp-client delete 01J9Z3K8Q2
  mlemp-client cancel 01J9Z3K8Q2 && mlemp-client delete 01J9Z3K8Q2

Removes a finished job and its stored files from the server (DELETE /v1/jobs/{id}); a queued or
running job is refused (409): cancel it first.";

pub const FIELDS: &str = "Examples:
  mlemp-client fields 01J9Z3K8Q2 > fields.json
  mlemp-client fields 01J9Z3K8Q2 --format npy --name vorticity -o w.npy
  mlemp-client fields 01J9Z3K8Q2 --format vtk -o fields.vtk";

pub const RESULT: &str = "Examples:
  mlemp-client result 01J9Z3K8Q2
  mlemp-client result 01J9Z3K8Q2 --json";

pub const COMPARE: &str = "Examples:
  mlemp-client compare runs/c32
  mlemp-client compare runs/c32 --tolerance 0.02 --json

Exit codes: 0 every checked metric within the tolerance, 1 beyond it, 6 unreadable run directory.";

pub const PLOT: &str = "Examples:
  mlemp-client plot runs/c32
  mlemp-client plot runs/c32 --field vorticity --out c32-w.png
  mlemp-client plot runs/c32 --field all --streamlines --width 1800 --height 1000";

pub const STUDY: &str = "Examples:
  mlemp-client study cases/studies/cavity-re100.json --out runs/re100
  mlemp-client study cases/studies/cavity-re100.json --jobs 2 --only grid.nx=32 --out runs/re100-32
  mlemp-client study my-study.json --check
  mlemp-client study my-study.json --server http://host:8080 --json

The study file format is described in cases/studies/README.md.

Exit codes: 0 the study ran (failed or diverged variants are rows of the table), 2 invalid
study file (every error printed with its JSON pointer), 4 / 5 with --server: the server cannot
be reached / refuses the token (nothing is run or written), 6 I/O errors (cannot write --out).";

pub const COMPLETIONS: &str = "Examples:
  mlemp-client completions bash > ~/.local/share/bash-completion/completions/mlemp-client
  mlemp-client completions zsh > ~/.zfunc/_mlemp-client
  mlemp-client completions fish > ~/.config/fish/completions/mlemp-client.fish
  mlemp-client completions powershell >> $PROFILE";

pub const SUBMIT: &str = "Examples:
  mlemp-client submit cases/cavity-re100.json
  mlemp-client submit cases/cavity-re100.json --set grid.nx=32 --set grid.ny=32 --wait --out runs/c32
  MLEMP_SERVER=http://host:8080 MLEMP_TOKEN=secret mlemp-client submit cases/couette-re100.json --wait

Ctrl-C while waiting asks (on a terminal) whether to cancel the job; --cancel-on-interrupt
cancels without asking; on a non-terminal the job is left running (exit 130).

Exit codes:
  0    the job succeeded (or, without --wait, was accepted)
  1    the job failed (diverged, deadline exceeded, unsupported, internal)
  2    invalid scene (checked locally, or 422 from the server)
  3    the job was cancelled
  4    the server could not be reached
  5    401/403: missing or wrong token (--token / MLEMP_TOKEN)
  6    other errors: queue full, bad response, I/O
  130  interrupted (Ctrl-C); the job keeps running on the server";
