//! The PuckHit prior on the iiwa (`prior_on_arm` measures it over 100 episodes): alone it moves
//! the puck towards the target without touching the table, the declared form decides the same,
//! and an untrained CEP-PPO agent exploring through it does not touch the table either.

use cep::{ExpertsPrior, Prior};
use env::Env;
use env::puck_hit::{EnvConfig, PuckHit};
use env::puck_hit::{PuckHitPrior, PuckHitPriorConfig};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rl::{Method, PpoConfig, UntrainedAgent, compose};

const EPISODES: u64 = 6;

/// Per episode: (untouched distance, final distance, striker–table contact steps).
fn episodes(prior: &dyn Prior, method: Method) -> Vec<(f64, f64, usize)> {
    let ppo = PpoConfig::default();
    let mut env = PuckHit::new(EnvConfig::default(), 0).unwrap();
    (0..EPISODES)
        .map(|episode| {
            let mut rng = StdRng::seed_from_u64(episode);
            let agent = UntrainedAgent::new(18, method.agent_dim(3), &ppo, &mut rng);
            let mut obs = env.reset(Some(episode));
            let untouched = (obs[3] - obs[15]).hypot(obs[4] - obs[16]);
            let mut contacts = 0;
            loop {
                let action = if method == Method::Prior {
                    prior.optimum(&obs, 0).unwrap().action
                } else {
                    let a_h = agent.sample(&obs, &mut rng);
                    compose(method, Some(prior), &obs, &a_h, 0).unwrap()
                };
                let step = env.step(&action).unwrap();
                contacts += usize::from(step.info.table_collision || step.info.link_collision());
                if step.done() {
                    return (untouched, step.info.puck_target_distance, contacts);
                }
                obs = step.obs;
            }
        })
        .collect()
}

#[test]
fn the_prior_hits_the_puck_towards_the_target_without_touching_the_table() {
    let cfg = PuckHitPriorConfig::default();
    let coded = PuckHitPrior::new(cfg.clone()).unwrap();
    let declared = ExpertsPrior::new(cfg.as_experts(), 18).unwrap();
    let alone = episodes(&coded, Method::Prior);
    assert_eq!(alone, episodes(&declared, Method::Prior));
    let gain: f64 = alone.iter().map(|(u, f, _)| u - f).sum::<f64>() / EPISODES as f64;
    eprintln!("prior alone: {alone:?}, the puck {gain:.3} m closer on average");
    assert!(alone.iter().all(|e| e.2 == 0), "table contacts: {alone:?}");
    assert!(gain > 0.2, "the puck only {gain:.3} m closer to the target");
    // The straight strike of the point model does much less on the arm.
    let mut straight = cfg;
    (straight.strike.launch_angle, straight.strike.swing_angle) = (0.0, 0.0);
    let straight = PuckHitPrior::new(straight).unwrap();
    let plain = episodes(&straight, Method::Prior);
    let plain_gain: f64 = plain.iter().map(|(u, f, _)| u - f).sum::<f64>() / EPISODES as f64;
    assert!(
        plain_gain < 0.6 * gain,
        "straight {plain_gain:.3} vs glancing {gain:.3}"
    );
}

#[test]
fn an_untrained_cep_ppo_agent_explores_without_touching_the_table() {
    let prior = PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap();
    for method in [
        Method::CEP_PPO_LEARNED,
        Method::CepPpoFixed { sigma_h: 0.3 },
    ] {
        let runs = episodes(&prior, method);
        assert!(runs.iter().all(|e| e.2 == 0), "{method:?}: {runs:?}");
    }
    // The count is not blind: pressing the striker down onto the table makes contacts.
    let mut env = PuckHit::new(EnvConfig::default(), 0).unwrap();
    env.reset(Some(0));
    env.set_ee([-0.6, 0.0, 0.05]);
    let mut contacts = 0;
    for _ in 0..240 {
        contacts += usize::from(env.step(&[0.0, 0.0, -1.0]).unwrap().info.table_collision);
    }
    assert!(contacts > 100, "{contacts} contact steps pressing down");
}
