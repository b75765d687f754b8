//! Point probes (`output.points`): one row of p, u, v per reported record, equal to the fields
//! sampled at the end, carried through a checkpoint, written as points.csv; bad probes refused
//! with their pointers.

mod support;

use mlemp_core::output::run_directory;
use mlemp_core::{NoMonitor, Scene, Simulation, Status};

fn cavity_with_points() -> Scene {
    let mut s = support::cavity(16, 0.5);
    s.output.every = 5;
    s.output.points = serde_json::from_str(
        r#"[{"name": "centre", "at": [0.5, 0.5]}, {"name": "lid_corner", "at": [0.95, 0.95]}]"#,
    )
    .expect("points");
    s
}

#[test]
fn points_have_one_row_per_record_and_match_the_final_fields() {
    let s = cavity_with_points();
    assert!(s.validate().is_empty(), "{:?}", s.validate());
    let (r, records) = support::run_recorded(&s);
    let pts = r.points.as_ref().expect("a point series");
    assert_eq!(pts.names, ["centre", "lid_corner"]);
    assert_eq!(pts.step, records.iter().map(|d| d.step).collect::<Vec<_>>());
    assert_eq!(pts.t, records.iter().map(|d| d.t).collect::<Vec<_>>());
    // the last row is the final fields sampled at the points (bilinear, away from solids)
    let mut sim = Simulation::new(&s).expect("setup");
    sim.run(&mut NoMonitor);
    let f = sim.fields();
    let sampler = mlemp_core::fields::CentreSampler::new(sim.grid(), &f.fields);
    let last = pts.values.last().expect("rows");
    for (k, at) in [[0.5, 0.5], [0.95, 0.95]].iter().enumerate() {
        for (c, name) in ["p", "u", "v"].iter().enumerate() {
            let want = sampler.sample(name, at[0], at[1]);
            let got = last[3 * k + c].expect("finite");
            assert!(
                (got - want).abs() <= 1e-15 * want.abs().max(1.0),
                "{name}: {got} vs {want}"
            );
        }
    }
    // under the lid the flow follows the lid
    assert!(last[3 + 1].expect("u") > 0.0, "{last:?}");
    // points.csv in the run directory: header + one line per record
    let files = run_directory(&s, &r, &records, &f);
    let csv = files
        .iter()
        .find(|(n, _)| *n == "points.csv")
        .map(|(_, b)| String::from_utf8(b.clone()).expect("utf-8"))
        .expect("points.csv");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("step,t,p_centre,u_centre,v_centre,p_lid_corner,u_lid_corner,v_lid_corner")
    );
    assert_eq!(lines.count(), records.len());
}

#[test]
fn a_run_without_points_writes_no_points_file() {
    let s = support::cavity(8, 0.1);
    let (r, records) = support::run_recorded(&s);
    assert!(r.points.is_none());
    let sim = Simulation::new(&s).expect("setup");
    let files = run_directory(&s, &r, &records, &sim.fields());
    assert!(files.iter().all(|(n, _)| *n != "points.csv"));
}

#[test]
fn the_point_series_survives_a_checkpoint() {
    let s = cavity_with_points();
    let mut whole = Simulation::new(&s).expect("setup");
    let r = whole.run(&mut NoMonitor);
    assert_eq!(r.status, Status::Succeeded);
    // stop the first part on a reported step (a max_steps stop reports its last step)
    let mut half = s.clone();
    half.stop.max_steps = 2 * s.output.every;
    assert!(half.stop.max_steps < r.steps);
    let mut a = Simulation::new(&half).expect("setup");
    a.run(&mut NoMonitor);
    let mut cp = a.checkpoint();
    cp.scene.stop.max_steps = s.stop.max_steps;
    let mut b = Simulation::restore(&cp).expect("restore");
    b.run(&mut NoMonitor);
    assert_eq!(b.point_series(), whole.point_series());
    // a checkpoint whose series names other points is refused
    let mut other = a.checkpoint();
    if let Some(p) = other.points.as_mut() {
        p.names[0] = "elsewhere".into();
    }
    assert!(Simulation::restore(&other).is_err());
}

#[test]
fn bad_points_are_refused_with_their_pointers() {
    let text = r#"{"output": {"points": [
        {"name": "a b", "at": [0.5, 0.5]},
        {"name": "ok", "at": [1.5, 0.5]},
        {"name": "ok", "at": [0.5, 0.5]},
        {"name": "", "at": [0.1, 0.1]}
    ]}}"#;
    let errs = Scene::from_json(text).expect_err("refused");
    let ptrs: Vec<&str> = errs.iter().map(|e| e.pointer.as_str()).collect();
    for p in [
        "/output/points/0/name",
        "/output/points/1/at",
        "/output/points/2/name",
        "/output/points/3/name",
    ] {
        assert!(ptrs.contains(&p), "{p} missing from {ptrs:?}");
    }
    assert_eq!(errs.len(), 4, "{errs:?}");
    // an unknown key is refused by name
    let errs =
        Scene::from_json(r#"{"output": {"points": [{"name": "a", "at": [0.5, 0.5], "x": 1}]}}"#)
            .expect_err("refused");
    assert!(
        errs.iter()
            .any(|e| e.pointer.starts_with("/output/points/0")),
        "{errs:?}"
    );
}
