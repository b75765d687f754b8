//! `mlemp-client bench`: time a scene to its stop criterion (default: cavity Re 100 at 64^2 to
//! steady state) over repeated in-process runs and print the median CPU seconds beside the error.

use super::run::prepare;
use crate::rundir::cpu_seconds;
use clap::Args;
use mlemp_core::{Diagnostics, Monitor, Simulation, Status};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub struct BenchArgs {
    /// Scene to time.
    #[arg(default_value = "cases/cavity-re100.json")]
    pub scene: PathBuf,
    /// Number of repeated runs (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
    /// Override a scene value (as for `run`).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Solver threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

#[derive(Default)]
struct Phases {
    n: f64,
    sums: [f64; 5],
}

impl Monitor for Phases {
    fn on_record(&mut self, d: &Diagnostics) {
        self.n += 1.0;
        for (s, v) in self.sums.iter_mut().zip([
            d.ms_viscous,
            d.ms_p2g,
            d.ms_pressure,
            d.ms_g2p,
            d.ms_particles,
        ]) {
            *s += v;
        }
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

pub fn bench(args: &BenchArgs) -> ExitCode {
    let scene = match prepare(&args.scene, &args.set, args.threads) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let (mut cpu, mut wall) = (Vec::new(), Vec::new());
    println!(
        "{}: {}x{} cells, {} particles/cell, {} run(s)",
        scene.name, scene.grid.nx, scene.grid.ny, scene.particles.per_cell, args.runs
    );
    for k in 0..args.runs.max(1) {
        let mut sim = match Simulation::new(&scene) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("cannot set up: {e}");
                return ExitCode::from(2);
            }
        };
        let mut ph = Phases::default();
        let c0 = cpu_seconds().unwrap_or(f64::NAN);
        let s = sim.run(&mut ph);
        let c = cpu_seconds().unwrap_or(f64::NAN) - c0;
        if s.status != Status::Succeeded {
            eprintln!("run {k}: {:?}: {}", s.status, s.message);
            return ExitCode::from(1);
        }
        let m = sim.metrics();
        let err: Vec<String> = m
            .iter()
            .filter(|(k, _)| k.contains("max"))
            .map(|(k, v)| format!("{k} {v:.4}"))
            .collect();
        let p: Vec<String> = ["viscous", "p2g", "pressure", "g2p", "particles"]
            .iter()
            .zip(ph.sums)
            .map(|(n, s)| format!("{n} {:.3}", s / ph.n.max(1.0)))
            .collect();
        println!(
            "run {}: {} steps to t = {:.3} ({:?}), {:.2} CPU s, {:.2} wall s, {:.2e} particle-steps/CPU s; {}; ms/step: {}",
            k + 1,
            s.steps,
            s.t,
            s.stopped_by,
            c,
            s.wall_s,
            sim.particles().len() as f64 * s.steps as f64 / c,
            err.join(", "),
            p.join(", ")
        );
        cpu.push(c);
        wall.push(s.wall_s);
    }
    println!(
        "median: {:.2} CPU s, {:.2} wall s",
        median(&mut cpu),
        median(&mut wall)
    );
    ExitCode::SUCCESS
}
