//! Behavioural cloning fits the actor to the prior: its loss falls, and on held-out prior states
//! the cloned mean is far closer to the prior's action than the initial actor's.

use burn::prelude::*;
use cep::Prior;
use env::puck_hit::{EnvConfig, PuckHit};
use env::puck_hit::{PuckHitPrior, PuckHitPriorConfig};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rl::{Actor, BcConfig, behaviour_clone, roll_out};

fn mse(actor: &Actor, obs: &[f64], actions: &[f64]) -> f64 {
    let net = actor.mean.to_plain();
    let x: Vec<f32> = obs.iter().map(|&v| v as f32).collect();
    let out = net.forward(&x, obs.len() / 18);
    out.iter()
        .zip(actions)
        .map(|(o, a)| (*o as f64 - a).powi(2))
        .sum::<f64>()
        / actions.len() as f64
}

#[test]
fn cloning_fits_the_prior() {
    let prior = PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap();
    let mut env = PuckHit::new(
        // The point robot, which follows a* exactly: on the iiwa the prior's striker rides the
        // table (docs/results.md), and this test is about cloning, not contacts.
        EnvConfig {
            episode_steps: 700,
            robot: env::puck_hit::Robot::Point,
            ..EnvConfig::default()
        },
        0,
    )
    .unwrap();
    let policy = |obs: &[f64]| prior.optimum(obs, 0).unwrap().action.to_vec();
    let train = roll_out(&mut env, policy, 4, 100);
    let held_out = roll_out(&mut env, policy, 1, 200);
    assert_eq!(train.metrics.collisions_per_episode, 0.0);
    let device = Device::flex().autodiff();
    let actor = Actor::new(
        18,
        &[128, 128],
        3,
        1.0,
        0.01,
        &mut StdRng::seed_from_u64(1),
        &device,
    );
    let before = mse(&actor, &held_out.obs, &held_out.actions);
    let cfg = BcConfig {
        epochs: 15,
        ..BcConfig::default()
    };
    let (cloned, losses) = behaviour_clone(
        actor,
        &train.obs,
        &train.actions,
        None,
        18,
        &cfg,
        2,
        &device,
    )
    .unwrap();
    let after = mse(&cloned, &held_out.obs, &held_out.actions);
    assert_eq!(losses.len(), 15);
    assert!(losses[14] < 0.3 * losses[0], "loss {:?}", losses);
    assert!(after < 0.3 * before, "held-out MSE {before} -> {after}");
}
