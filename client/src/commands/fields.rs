//! `mlemp-client fields ID --format json|npy|vtk [--name u] [-o FILE]`.

use crate::http::{self, Api, ApiError, ServerArgs, job_path};
use clap::{Args, ValueEnum};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Format {
    Json,
    Npy,
    Vtk,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Name {
    U,
    V,
    P,
    Speed,
    Vorticity,
}

#[derive(Args)]
pub struct FieldsArgs {
    /// Job id.
    pub id: String,
    /// json (all fields, or --name), npy (one field: needs --name), vtk (legacy, for ParaView).
    #[arg(long, value_enum, default_value = "json")]
    pub format: Format,
    /// One field.
    #[arg(long, value_enum)]
    pub name: Option<Name>,
    /// Write to this file (default: stdout; binary npy is not written to a terminal).
    #[arg(long, short)]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub srv: ServerArgs,
}

pub fn fields(a: &FieldsArgs) -> ExitCode {
    let fmt = match a.format {
        Format::Json => "json",
        Format::Npy => "npy",
        Format::Vtk => "vtk",
    };
    let name = a.name.map(|n| match n {
        Name::U => "u",
        Name::V => "v",
        Name::P => "p",
        Name::Speed => "speed",
        Name::Vorticity => "vorticity",
    });
    if fmt == "npy" && name.is_none() {
        eprintln!("error: --format npy needs --name u|v|p|speed|vorticity");
        return ExitCode::from(http::code::OTHER);
    }
    if fmt == "npy" && a.output.is_none() && std::io::stdout().is_terminal() {
        eprintln!("error: npy is binary: write it to a file with -o FILE (or redirect stdout)");
        return ExitCode::from(http::code::OTHER);
    }
    let mut path = format!("{}/fields?format={fmt}", job_path(&a.id));
    if let Some(n) = name {
        path.push_str(&format!("&name={n}"));
    }
    let rt = match http::runtime() {
        Ok(r) => r,
        Err(e) => return e.report(&a.srv.server),
    };
    let res: Result<Vec<u8>, ApiError> = rt.block_on(async {
        let api = Api::new(&a.srv)?;
        api.get_bytes(&path).await
    });
    let bytes = match res {
        Ok(b) => b,
        Err(e) => return e.report(&a.srv.server),
    };
    let written = match &a.output {
        Some(p) => std::fs::write(p, &bytes).map_err(|e| format!("writing {}: {e}", p.display())),
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(&bytes)
                .and_then(|()| out.flush())
                .map_err(|e| format!("writing stdout: {e}"))
        }
    };
    match written {
        Ok(()) => {
            if let Some(p) = &a.output {
                eprintln!("{} bytes -> {}", bytes.len(), p.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(http::code::OTHER)
        }
    }
}
