//! The local in-process reference run and run-directory comparisons that leave out what
//! measures the machine (wall-clock times).

use crate::server::THREADS;
use mlemp_core::{Diagnostics, Monitor, Scene, Simulation};
use serde_json::Value;

struct Records(Vec<Diagnostics>);
impl Monitor for Records {
    fn on_record(&mut self, d: &Diagnostics) {
        self.0.push(*d);
    }
}

/// Run `scene` in-process on a pool of [`THREADS`] threads; the run directory as (name, bytes).
pub fn local_run(
    scene: &Value,
) -> (
    Vec<(&'static str, Vec<u8>)>,
    mlemp_core::particles::Particles,
) {
    let scene = Scene::from_value(scene).expect("valid scene");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .build()
        .expect("pool");
    pool.install(|| {
        let mut sim = Simulation::new(&scene).expect("setup");
        let mut rec = Records(Vec::new());
        let summary = sim.run(&mut rec);
        let result = sim.result(&summary, None);
        let files =
            mlemp_core::output::run_directory(sim.scene(), &result, &rec.0, &sim.output_fields());
        (files, sim.particles().clone())
    })
}

/// result.json without what measures the machine (wall_s, cpu_s, the `ms_*` of `last`).
pub fn result_sans_timing(bytes: &[u8]) -> Value {
    let mut v: Value = serde_json::from_slice(bytes).expect("result.json");
    if let Some(o) = v.as_object_mut() {
        o.remove("wall_s");
        o.remove("cpu_s");
        if let Some(last) = o.get_mut("last").and_then(Value::as_object_mut) {
            last.retain(|k, _| !k.starts_with("ms_"));
        }
    }
    v
}

/// diagnostics.csv without the wall-clock `ms_*` columns.
pub fn csv_sans_timing(bytes: &[u8]) -> Vec<String> {
    let text = String::from_utf8_lossy(bytes);
    let header: Vec<&str> = text.lines().next().unwrap_or("").split(',').collect();
    text.lines()
        .map(|l| {
            l.split(',')
                .zip(&header)
                .filter(|(_, h)| !h.starts_with("ms_"))
                .map(|(c, _)| c)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}
