//! What Gaussian exploration does on each robot: 10 episodes (seeds 0–9) of a* + N(0, σ² I),
//! the prior's optimum plus the noise residual PPO explores with at its first fit (σ = std0),
//! and of N(0, σ² I) alone (plain PPO's first fit), for σ ∈ {0, 0.1, 0.3, 1} m/s. Per row: the
//! mean striker height, the share of steps with the striker above 0.1 m, striker–table
//! contact steps per episode, and how far the puck ended from where it started.
//!
//! `cargo run --release -p rl --example exploration_on_arm`

use cep::{PuckHitPrior, PuckHitPriorConfig};
use env::{Env, EnvConfig, PuckHit, Robot};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};

fn main() {
    let prior = PuckHitPrior::new(PuckHitPriorConfig::default()).expect("default prior");
    println!(
        "| robot | policy | σ [m/s] | mean striker height [m] | steps above 0.1 m | contacts / episode | puck moved [m] |"
    );
    println!("|---|---|---|---|---|---|---|");
    for robot in [Robot::Iiwa, Robot::Point] {
        for with_prior in [true, false] {
            for sigma in [0.0f64, 0.1, 0.3, 1.0] {
                if !with_prior && sigma == 0.0 {
                    continue;
                }
                let cfg = EnvConfig {
                    robot,
                    ..EnvConfig::default()
                };
                let mut env = PuckHit::new(cfg, 0).expect("a reachable start region");
                let noise = Normal::new(0.0, sigma.max(1e-12)).expect("σ >= 0");
                let (mut z_sum, mut high, mut contacts, mut moved, mut steps) = (0.0, 0, 0, 0.0, 0);
                for episode in 0..10u64 {
                    let mut rng = StdRng::seed_from_u64(episode);
                    let mut obs = env.reset(Some(episode));
                    let start = [obs[3], obs[4]];
                    loop {
                        let base = if with_prior {
                            prior.optimum(&obs, 0).expect("finite observation").action
                        } else {
                            vec![0.0; 3]
                        };
                        let a: Vec<f64> = base.iter().map(|b| b + noise.sample(&mut rng)).collect();
                        let step = env.step(&a).expect("a valid action");
                        let z = env.ee_position()[2];
                        z_sum += z;
                        high += usize::from(z > 0.1);
                        contacts += usize::from(step.info.striker_contact);
                        steps += 1;
                        obs = step.obs.clone();
                        if step.done() {
                            moved += (obs[3] - start[0]).hypot(obs[4] - start[1]);
                            break;
                        }
                    }
                }
                println!(
                    "| {robot:?} | {} | {sigma} | {:.3} | {:.0} % | {:.1} | {:.3} |",
                    if with_prior { "a* + noise" } else { "noise" },
                    z_sum / steps as f64,
                    100.0 * high as f64 / steps as f64,
                    contacts as f64 / 10.0,
                    moved / 10.0
                );
            }
        }
    }
}
