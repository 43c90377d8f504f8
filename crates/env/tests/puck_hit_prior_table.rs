//! The PuckHit prior never drives the end effector into the table: from 10 000 random states near
//! it, the prior optimum and the composition with random high-level Gaussians keep the sphere
//! above the contact tolerance after one 1/240 s control step.

use cep::Gaussian;
use cep::Prior;
use env::puck_hit::{PuckHitPrior, PuckHitPriorConfig};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

const CTRL_DT: f64 = 1.0 / 240.0;
/// env's `table_contact_tolerance`.
const CONTACT_TOL: f64 = 1e-4;

#[test]
fn prior_actions_never_reach_the_table() {
    let cfg = PuckHitPriorConfig {
        optimizer: cep::OptimizerConfig {
            samples: 200,
            ..cep::OptimizerConfig::default()
        },
        ..PuckHitPriorConfig::default()
    };
    let r = cfg.ee_radius;
    let prior = PuckHitPrior::new(cfg).unwrap();
    let mut rng = StdRng::seed_from_u64(77);
    let mut fallbacks = 0;
    for case in 0..10_000u64 {
        let gap = rng.random_range(1.01 * CONTACT_TOL..0.06);
        let mut obs = vec![0.0; 18];
        let ee = [
            rng.random_range(-0.9..0.9),
            rng.random_range(-0.45..0.45),
            r + gap,
        ];
        let puck = [
            rng.random_range(-0.9..0.9),
            rng.random_range(-0.45..0.45),
            0.00245,
        ];
        obs[0..3].copy_from_slice(&ee);
        obs[3..6].copy_from_slice(&puck);
        for i in 0..3 {
            obs[6 + i] = ee[i] - puck[i];
            obs[12 + i] = rng.random_range(-2.0..2.0);
        }
        obs[15..18].copy_from_slice(&[
            rng.random_range(0.4..0.8),
            rng.random_range(-0.35..0.35),
            0.00245,
        ]);
        // Half the cases compose with a high-level Gaussian that pulls straight into the table.
        let decision = if case % 2 == 0 {
            prior.optimum(&obs, case).unwrap()
        } else {
            let mu = [
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..-0.5),
            ];
            let var = rng.random_range(1e-4..1.0);
            prior
                .compose(&obs, &Gaussian::isotropic(&mu, var).unwrap(), case)
                .unwrap()
        };
        fallbacks += usize::from(decision.fallback);
        let next_gap = gap + decision.action[2] * CTRL_DT;
        assert!(
            next_gap > CONTACT_TOL,
            "case {case}: gap {gap} -> {next_gap} with action {:?}",
            decision.action
        );
        assert!(
            decision
                .action
                .iter()
                .all(|v| v.is_finite() && v.abs() <= 2.0)
        );
    }
    assert!(fallbacks < 100, "the optimiser fell back {fallbacks} times");
}
