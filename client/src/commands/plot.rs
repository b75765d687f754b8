//! `mlemp-client plot DIR`: a PNG of a run directory (see [`crate::plot`]).

use crate::plot::{FieldChoice, PlotOptions, default_size, render, write_png};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub struct PlotArgs {
    /// Run directory (fields.json, result.json, scene.json).
    pub dir: PathBuf,
    /// PNG to write. Default: DIR/plot.png (DIR/plot-FIELD.png for other fields than speed).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Field to map.
    #[arg(long, value_enum, default_value = "speed")]
    pub field: FieldChoice,
    /// Draw streamlines (RK2 through the bilinear-sampled velocity) instead of arrows.
    #[arg(long)]
    pub streamlines: bool,
    /// Image width, pixels. Default: 1400 (1800 with --field all).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height, pixels. Default: 700 (1100 with --field all).
    #[arg(long)]
    pub height: Option<u32>,
}

pub fn plot(a: &PlotArgs) -> ExitCode {
    let (dw, dh) = default_size(a.field);
    let (width, height) = (a.width.unwrap_or(dw), a.height.unwrap_or(dh));
    if !(64..=8192).contains(&width) || !(64..=8192).contains(&height) {
        eprintln!("error: --width and --height must be 64-8192 pixels");
        return ExitCode::from(6);
    }
    let out = a.out.clone().unwrap_or_else(|| {
        a.dir.join(match a.field {
            FieldChoice::Speed => "plot.png",
            FieldChoice::Vorticity => "plot-vorticity.png",
            FieldChoice::Pressure => "plot-pressure.png",
            FieldChoice::All => "plot-all.png",
        })
    });
    let opt = PlotOptions {
        field: a.field,
        streamlines: a.streamlines,
    };
    match render(&a.dir, width, height, opt).and_then(|px| write_png(&out, width, height, &px)) {
        Ok(()) => {
            println!("{}", out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(6)
        }
    }
}
