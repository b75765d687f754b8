//! `mlemp-client plot DIR [--field speed|vorticity|pressure|all] [--streamlines] [--out FILE.png]`:
//! a heat map of one cell-centred field from `fields.json` (or all three side by side) with its
//! colour bar, the scene's solids in grey and, where result.json has line probes, the probe
//! profiles (with Ghia et al. 1982 points for cavity runs). PNG via plotters on a pixel buffer,
//! text in the embedded DejaVu Sans (no system fonts needed).
//!
//! - speed |u| (L/T): sequential (viridis-like) map from 0 to max |u|, velocity arrows;
//! - vorticity omega = dv/dx - du/dy (1/T): diverging map symmetric about 0. The core's
//!   vorticity in fields.json (corner differences with the wall ghosts) is used; older run
//!   directories without it get [`centre_field::vorticity`] of the cell-centred u, v;
//! - pressure p - mean(p) over the fluid cells (M/T^2 in 2-D: rho in M/L^2): diverging map.
//!
//! Streamline colour: white on the sequential map, black on the diverging ones.
//!
//! The diverging maps span +-(95th percentile of |value|) so the lid-corner singularities do not
//! wash out the rest; the colour bar says so ("clipped") when values lie beyond it.
//! `--streamlines` draws streamlines ([`streamlines`]) instead of arrows. Solids are drawn as
//! they are (circles and polygons, not their staircase); a run with solids gets its force
//! coefficients against time ([`forces`], from diagnostics.csv) in a strip along the bottom.

pub mod centre_field;
mod colour;
pub mod forces;
mod heat_map;
mod png;
mod profiles;
mod run_data;
pub mod streamlines;

use heat_map::{DrawResult, Map, heat_map, signed_map};
use plotters::coord::Shift;
use plotters::prelude::*;
use profiles::profile_chart;
use run_data::{RunData, load};
use std::path::Path;

pub use png::{register_font, write_png};

/// Which field the heat map shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FieldChoice {
    /// |u| with velocity arrows.
    Speed,
    /// omega = dv/dx - du/dy.
    Vorticity,
    /// p - mean(p).
    Pressure,
    /// Speed, vorticity and pressure side by side.
    All,
}

/// What the image shows.
#[derive(Clone, Copy, Debug)]
pub struct PlotOptions {
    pub field: FieldChoice,
    pub streamlines: bool,
}

fn maps(d: &RunData, choice: FieldChoice) -> Vec<Map> {
    let when = format!(
        "t = {:.3}{}",
        d.t,
        if d.averaged { " (window mean)" } else { "" }
    );
    let speed = || {
        let hi = d
            .speed
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(0.0f64, f64::max)
            .max(1e-300);
        Map {
            title: format!("{}: speed, {when}", d.name),
            label: "|u| [L/T]",
            values: d.speed.clone(),
            lo: 0.0,
            hi,
            cmap: colour::Cmap::Sequential,
            clipped: false,
            arrows: true,
        }
    };
    let vorticity = || {
        signed_map(
            format!("{}: vorticity, {when}", d.name),
            "ω [1/T]",
            d.vorticity.clone(),
        )
    };
    let pressure = || {
        let fluid: Vec<f64> = d.p.iter().copied().filter(|x| x.is_finite()).collect();
        let mean = fluid.iter().sum::<f64>() / fluid.len().max(1) as f64;
        signed_map(
            format!("{}: pressure, {when}", d.name),
            "p − mean(p) [M/T²]",
            d.p.iter().map(|x| x - mean).collect(),
        )
    };
    match choice {
        FieldChoice::Speed => vec![speed()],
        FieldChoice::Vorticity => vec![vorticity()],
        FieldChoice::Pressure => vec![pressure()],
        FieldChoice::All => vec![speed(), vorticity(), pressure()],
    }
}

/// Default image size for a choice of field.
pub fn default_size(field: FieldChoice) -> (u32, u32) {
    match field {
        FieldChoice::All => (1800, 1100),
        _ => (1400, 700),
    }
}

/// Render the plot of run directory `dir` to RGB pixels (`width * height * 3` bytes).
pub fn render(dir: &Path, width: u32, height: u32, opt: PlotOptions) -> Result<Vec<u8>, String> {
    let (d, profiles) = load(dir)?;
    let force_series = forces::load(dir);
    let panels = maps(&d, opt.field);
    let lines = if opt.streamlines {
        streamlines::trace(&d.g, &d.u, &d.v, &streamlines::Params::default())
    } else {
        Vec::new()
    };

    register_font()?;
    let mut buf = vec![0u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        let draw = || -> DrawResult<()> {
            root.fill(&WHITE)?;
            // a run with solids gets its force history in a strip along the bottom
            let (root, height) = match &force_series {
                Some(f) => {
                    let (top, strip) = root.split_vertically(height * 68 / 100);
                    forces::force_chart(&strip, f)?;
                    (top, height * 68 / 100)
                }
                None => (root.clone(), height),
            };
            let profile_row = |area: &DrawingArea<_, Shift>, vertical: bool| -> DrawResult<()> {
                let n = profiles.len().min(3);
                let areas = if vertical {
                    area.split_evenly((n, 1))
                } else {
                    area.split_evenly((1, n))
                };
                for (a, p) in areas.iter().zip(&profiles) {
                    profile_chart(a, p)?;
                }
                Ok(())
            };
            if panels.len() == 1 {
                if profiles.is_empty() {
                    heat_map(&root, &d, &panels[0], &lines)?;
                } else {
                    let (left, right) = root.split_horizontally(width * 55 / 100);
                    heat_map(&left, &d, &panels[0], &lines)?;
                    profile_row(&right, true)?;
                }
            } else {
                let (top, bottom) = if profiles.is_empty() {
                    (root.clone(), None)
                } else {
                    let (t, b) = root.split_vertically(height * 58 / 100);
                    (t, Some(b))
                };
                for (a, m) in top.split_evenly((1, panels.len())).iter().zip(&panels) {
                    heat_map(a, &d, m, &lines)?;
                }
                if let Some(b) = bottom {
                    profile_row(&b, false)?;
                }
            }
            root.present()?;
            Ok(())
        };
        draw().map_err(|e| format!("drawing: {e}"))?;
    }
    Ok(buf)
}
