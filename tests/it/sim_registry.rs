//! The model registry (issue 10): every registered model is found by its name, builds from
//! a design's system as itself, and the discrete loop its simulation hands out
//! (`&dyn DiscreteLoop`) agrees with its continuous loop well below its sample rate.

use armlock::design::Design;
use armlock::sim::{model_named, Simulation, MODELS};
use armlock::system::System;
use std::f64::consts::PI;

#[test]
fn every_registered_model_builds_and_its_discrete_loop_matches_the_continuous_one() {
    let sys = System::from_design(&Design::load("grace-fo").unwrap()).unwrap();
    assert!(MODELS.len() >= 3);
    for e in MODELS {
        assert_eq!(model_named(e.name).map(|m| m.model), Some(e.model));
        assert_eq!(e.model.name(), e.name);
        let cfg = sys.sim_config(e.model, 1.0, 1).unwrap();
        assert_eq!(
            cfg.model, e.model,
            "a one-arm design runs {} as itself",
            e.name
        );
        let fs = cfg.sample_rate_hz;
        assert_eq!(fs, e.model.sample_rate_hz(&sys.design.sim));
        let sim = Simulation::new(&cfg).unwrap();
        let dl = sim.discrete_loop();
        for f in [0.01, 0.1, 1.0] {
            let (d, c) = (dl.open_loop(f), e.model.continuous_open_loop(&cfg, f));
            // The discrete loop differs by the bilinear map's warping, a relative frequency
            // error (pi f / fs)^2 / 3 times the loop's log-slope (under 10 here), and, for
            // the two-arm model, by at most its one-sample minimum loop delay,
            // |1 - exp(-2 pi i f / fs)| <= 2 pi f / fs.
            let x = PI * f / fs;
            let tol = 2.0 * x + 10.0 * x * x / 3.0;
            let rel = ((d - c) / c).norm();
            assert!(
                rel <= tol,
                "{} at {f} Hz: {d} vs {c} ({rel:e} > {tol:e})",
                e.name
            );
            let cl = dl.closed_loop(f);
            assert!((cl - 1.0 / (1.0 + d)).norm() <= 1e-12 * cl.norm());
            assert_eq!(dl.paths(f).master_laser, cl, "{}", e.name);
        }
    }
}
