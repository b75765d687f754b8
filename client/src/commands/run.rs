//! `mlemp-client run SCENE --out DIR`: an in-process run with a progress bar on a terminal and
//! plain progress lines otherwise.

use crate::rundir;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use mlemp_core::scene::apply_override;
use mlemp_core::{Diagnostics, Monitor, Scene, Simulation, Status};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Args)]
pub struct RunArgs {
    /// Scene file (JSON).
    pub scene: PathBuf,
    /// Output run directory.
    #[arg(long, short, default_value = "runs/latest")]
    pub out: PathBuf,
    /// Override a scene value: `--set grid.nx=32` (dotted path, JSON value). Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Solver threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Read a scene file, apply overrides, parse and validate; the error text lists every problem.
pub fn load_scene(path: &Path, set: &[String]) -> Result<Scene, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}\n", path.display()))?;
    let report = |errs: Vec<mlemp_core::SceneError>| {
        let mut out = format!("{}: {} error(s)\n", path.display(), errs.len());
        for e in errs {
            out.push_str(&format!(
                "  {}: {} (got {})\n",
                e.pointer, e.message, e.value
            ));
        }
        out
    };
    // The core's text scan, as `POST /v1/jobs` does: NaN / Infinity literals and duplicate keys
    // are reported with the pointer of their field, and the rest is still checked.
    let mut scene_text = mlemp_core::scene::text::read(&text).map_err(report)?;
    for s in set {
        apply_override(&mut scene_text.value, s).map_err(|e| format!("{e}\n"))?;
    }
    Scene::from_text(scene_text).map_err(report)
}

struct Progress {
    bar: Option<ProgressBar>,
    plain: bool,
    records: Vec<Diagnostics>,
    t_end: f64,
    start: Instant,
    last_line: Instant,
}

impl Monitor for Progress {
    fn on_record(&mut self, d: &Diagnostics) {
        self.records.push(*d);
        let frac = (d.t / self.t_end).clamp(0.0, 1.0);
        if let Some(bar) = &self.bar {
            bar.set_position((frac * 1000.0) as u64);
            bar.set_message(format!(
                "step {} t {:.3}/{} cfl {:.2} res {:.2e} n {}",
                d.step, d.t, self.t_end, d.cfl, d.steady_residual, d.particles
            ));
        } else if self.plain && self.last_line.elapsed().as_secs_f64() >= 1.0 {
            self.last_line = Instant::now();
            let el = self.start.elapsed().as_secs_f64();
            let eta = if frac > 0.0 {
                el * (1.0 - frac) / frac
            } else {
                f64::NAN
            };
            println!(
                "step {} t {:.4}/{} ({:.1}%) cfl {:.3} residual {:.3e} particles {} eta {:.0}s",
                d.step,
                d.t,
                self.t_end,
                100.0 * frac,
                d.cfl,
                d.steady_residual,
                d.particles,
                eta
            );
        }
    }
}

/// Load the scene (printing every error, exit code 2) and size the global rayon pool.
pub fn prepare(path: &Path, set: &[String], threads: Option<usize>) -> Result<Scene, ExitCode> {
    let scene = load_scene(path, set).map_err(|e| {
        eprint!("{e}");
        ExitCode::from(2)
    })?;
    if let Some(n) = threads {
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global();
    }
    Ok(scene)
}

pub fn run(args: &RunArgs) -> ExitCode {
    let scene = match prepare(&args.scene, &args.set, args.threads) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let mut sim = match Simulation::new(&scene) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{}: cannot set up: {e}", args.scene.display());
            if let mlemp_core::SetupError::Invalid(errs) = &e {
                for er in errs {
                    eprintln!("  {er}");
                }
            }
            return ExitCode::from(2);
        }
    };
    let tty = std::io::stderr().is_terminal() && !args.quiet;
    let bar = tty.then(|| {
        let b = ProgressBar::new(1000);
        b.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {percent:>3}% eta {eta} {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    });
    let mut mon = Progress {
        bar,
        plain: !tty && !args.quiet,
        records: Vec::new(),
        t_end: scene.stop.t_end,
        start: Instant::now(),
        last_line: Instant::now(),
    };
    let summary = sim.run(&mut mon);
    if let Some(b) = &mon.bar {
        b.finish_and_clear();
    }
    let result = sim.result(&summary, rundir::cpu_seconds());
    let fields = sim.output_fields();
    if let Err(e) = rundir::write(&args.out, sim.scene(), &result, &mon.records, &fields) {
        eprintln!("error: {e:#}");
        return ExitCode::from(1);
    }
    if !args.quiet {
        println!(
            "{}: {:?} after {} steps, t = {:.4}, {:.2} s wall{} -> {}",
            scene.name,
            summary.status,
            summary.steps,
            summary.t,
            summary.wall_s,
            result
                .cpu_s
                .map(|c| format!(", {c:.2} s CPU"))
                .unwrap_or_default(),
            args.out.display()
        );
        println!("  {}", summary.message);
        for (k, v) in &result.metrics {
            println!("  {k} = {v:.5}");
        }
    }
    if summary.status == Status::Succeeded {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
