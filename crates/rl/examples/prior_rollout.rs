//! Rolls out the CEP prior alone (a = argmax π_q(a | s)) on PuckHit and reports how often it hits
//! the puck towards the target. `cargo run --release -p rl --example prior_rollout -- [episodes]`
//!
//! A hit towards the target: the puck was set moving (faster than 0.1 m/s) and ends the episode
//! closer to the target than it started.

use cep::Prior;
use env::Env;
use env::puck_hit::{EnvConfig, PuckHit};
use env::puck_hit::{PuckHitPrior, PuckHitPriorConfig};

fn main() {
    let episodes: u64 = std::env::args()
        .nth(1)
        .map_or(100, |a| a.parse().expect("episodes: a whole number"));
    let mut env = PuckHit::new(EnvConfig::default(), 0).expect("default config is valid");
    let prior = PuckHitPrior::new(PuckHitPriorConfig::default()).expect("default prior is valid");
    let (mut hits, mut collisions, mut fallbacks) = (0, 0, 0);
    let (mut start_sum, mut final_sum, mut return_sum) = (0.0, 0.0, 0.0);
    let start = std::time::Instant::now();
    for ep in 0..episodes {
        let mut obs = env.reset(Some(ep));
        let d0 = (0..3)
            .map(|i| (env.puck_position()[i] - env.target()[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let (mut moved, mut ret) = (false, 0.0);
        loop {
            let decision = prior.optimum(&obs, 0).expect("finite observation");
            fallbacks += usize::from(decision.fallback);
            let step = env.step(&decision.action).expect("finite action");
            ret += step.reward;
            collisions += usize::from(step.info.table_collision);
            let v = env.puck_velocity();
            moved |= v[0].hypot(v[1]) > 0.1;
            if step.done() {
                let d = step.info.puck_target_distance;
                hits += usize::from(moved && d < d0);
                start_sum += d0;
                final_sum += d;
                return_sum += ret;
                break;
            }
            obs = step.obs;
        }
    }
    let n = episodes as f64;
    println!(
        "prior alone, {episodes} episodes (seeds 0..{episodes}), default env and prior configs"
    );
    println!(
        "hits towards the target: {hits} ({:.0} %)",
        100.0 * hits as f64 / n
    );
    println!(
        "mean puck–target distance: start {:.3} m, end {:.3} m",
        start_sum / n,
        final_sum / n
    );
    println!(
        "mean return {:.1}, table collisions {collisions}, optimiser fallbacks {fallbacks}",
        return_sum / n
    );
    println!("{:.1} s", start.elapsed().as_secs_f64());
}
