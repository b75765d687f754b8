//! eps -> 0 end to end: `rbf_mq` with a fixed eps tends to the bilinear run; eps beyond the
//! series radius is refused with a pointer.

use super::check;
use crate::support::cavity;
use mlemp_core::scene::{EpsSpec, G2pScheme, TransferScheme};
use mlemp_core::{Scene, Simulation, Status};

#[test]
fn rbf_mq_with_eps_to_zero_equals_the_bilinear_run() {
    // rbf_mq is P0 + eps P1 + eps^2 P2 with P0 the bilinear interpolant, so a fixed eps gives the
    // bilinear run plus O(eps). Measured on the 16^2 cavity to t = 2 (64 steps), max relative
    // field difference (u, v, p): 3.9e-15 / 1.1e-14 / 1.2e-14 at eps = 0 (same formula, other
    // operation order), 2.3e-13 at +1e-14, 5.8e-14 at -1e-14, and 1.1e-5 (v) at -1e-6: linear in
    // eps with coefficient ~11, so the bilinear limit is reached continuously, without NaN.
    // (plain FLIP transfer: apic needs bilinear G2P)
    let mut base = cavity(16, 2.0);
    base.schemes.transfer = TransferScheme::Flip;
    let mut b = Simulation::new(&base).unwrap();
    assert_eq!(b.run(&mut mlemp_core::NoMonitor).status, Status::Succeeded);
    let fb = b.fields();
    for value in [1e-14, 0.0, -0.0, -1e-14, -1e-6] {
        let mut s = base.clone();
        s.schemes.g2p = G2pScheme::RbfMq;
        s.schemes.eps = EpsSpec::Fixed { value };
        let mut sim = Simulation::new(&s).unwrap();
        let r = sim.run(&mut mlemp_core::NoMonitor);
        assert_eq!(r.status, Status::Succeeded, "eps {value}: {}", r.message);
        assert_eq!(r.steps, b.clock().iteration, "eps {value}");
        let d = sim.last_diagnostics().unwrap();
        assert!(d.div_particle_max.is_finite() && d.kinetic_energy.is_finite());
        assert_eq!(
            d.eps_fallback_fraction,
            Some(0.0),
            "fixed eps never falls back"
        );
        assert_eq!(sim.particles().len(), b.particles().len());
        let f = sim.fields();
        let tol = 1e-10 + 100.0 * value.abs();
        for name in ["u", "v", "p"] {
            let a = fb.fields.get(name).unwrap();
            let c = f.fields.get(name).unwrap();
            assert!(c.iter().all(|x| x.is_finite()), "eps {value}: {name} NaN");
            let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let diff = a
                .iter()
                .zip(c)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            println!(
                "eps {value:e}: {name} relative difference {:.2e}",
                diff / scale
            );
            assert!(
                diff <= tol * scale,
                "eps {value}: {name} differs by {diff:e}"
            );
        }
    }
}

#[test]
fn eps_beyond_the_series_radius_is_rejected_with_a_pointer() {
    // scene.rs validates |eps| <= 1/8 (the radius of convergence of the eps series, branch point
    // of sqrt(1 + 8 eps)); it rejects rather than clamps.
    for value in ["0.5", "-0.2", "0.12500001"] {
        let text = format!(
            r#"{{"schemes": {{"g2p": "rbf_mq", "transfer": "flip", "eps": {{"policy": "fixed", "value": {value}}}}}}}"#
        );
        let errs = Scene::from_json(&text).unwrap_err();
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert_eq!(errs[0].pointer, "/schemes/eps/value");
        assert_eq!(errs[0].value.as_f64(), value.parse::<f64>().ok());
        assert!(errs[0].message.contains("0.125"), "{}", errs[0].message);
    }
    // the radius itself is accepted and runs
    let mut s = cavity(8, 0.5);
    s.schemes.g2p = G2pScheme::RbfMq;
    s.schemes.transfer = TransferScheme::Flip;
    s.schemes.eps = EpsSpec::Fixed { value: -0.125 };
    check(&s);
    s.schemes.eps = EpsSpec::Fixed { value: f64::NAN };
    let errs = s.validate();
    assert_eq!(errs.len(), 1);
    assert_eq!(errs[0].pointer, "/schemes/eps/value");
    assert!(matches!(
        Simulation::new(&s),
        Err(mlemp_core::simulation::SetupError::Invalid(_))
    ));
}
