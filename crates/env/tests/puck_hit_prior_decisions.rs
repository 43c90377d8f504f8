//! The PuckHit prior's decisions: the same bits on one thread or two, and the exact argmax of
//! its tree never worse than the sampler's (cep's optimiser tests, on the task's own tree).

use cep::Prior;
use cep::{Energy, Gaussian, Solver};
use env::puck_hit::{PuckHitPrior, PuckHitPriorConfig};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

#[test]
fn prior_decisions_are_reproducible() {
    let prior = PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap();
    let mut obs = vec![0.0; 18];
    obs[0..3].copy_from_slice(&[-0.7, 0.1, 0.04]);
    obs[3..6].copy_from_slice(&[-0.4, 0.0, 0.00245]);
    obs[15..18].copy_from_slice(&[0.6, 0.2, 0.00245]);
    // Pulls hard into the table, so the constraint is active and the answer depends on the samples.
    let high = Gaussian::isotropic(&[0.5, 0.5, -1.0], 0.01).unwrap();
    let a = prior.compose(&obs, &high, 7).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let b = pool.install(|| prior.compose(&obs, &high, 7).unwrap());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.action), bits(&b.action));
    assert_ne!(a.action, prior.compose(&obs, &high, 8).unwrap().action);
}

#[test]
fn the_rl_prior_decides_exactly() {
    let sampled = PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap();
    let mut cfg = PuckHitPriorConfig::default();
    cfg.optimizer.solver = Solver::Exact;
    let exact = PuckHitPrior::new(cfg).unwrap();
    let mut rng = StdRng::seed_from_u64(11);
    for k in 0..200 {
        let mut obs = vec![0.0; 18];
        obs[0] = rng.random_range(-0.9..0.0);
        obs[1] = rng.random_range(-0.4..0.4);
        obs[2] = rng.random_range(0.031..0.1);
        obs[3] = rng.random_range(-0.6..0.2);
        obs[4] = rng.random_range(-0.3..0.3);
        obs[15] = 0.6;
        let mean: Vec<f64> = (0..3).map(|_| rng.random_range(-2.0..2.0)).collect();
        let h = Gaussian::isotropic(&mean, rng.random_range(0.001..1.0)).unwrap();
        let tree = sampled.tree(&obs, Some(&h)).unwrap();
        let a = sampled.compose(&obs, &h, k).unwrap();
        let b = exact.compose(&obs, &h, k).unwrap();
        assert!(!b.fallback);
        let (ea, eb) = (tree.energy(&a.action), tree.energy(&b.action));
        assert!(
            eb.is_finite() && eb >= ea - 1e-9,
            "obs {k}: exact {eb} < sampled {ea}"
        );
    }
}
