//! What Gaussian exploration does on each robot: 10 episodes (seeds 0–9) of a* + N(0, σ² I),
//! the prior's optimum plus the noise residual PPO explores with at its first fit (σ = std0),
//! and of N(0, σ² I) alone (plain PPO's first fit), for σ ∈ {0, 0.1, 0.3, 1} m/s. Per row: the
//! mean striker height, the share of steps with the striker above 0.1 m, striker–table
//! contact steps per episode, and how far the puck ended from where it started.
//!
//! `cargo run --release -p env --example exploration_on_arm [-- <control rate in Hz> [<τ in s>]]`
//!
//! The control rate (default 240, the paper's) sets `env.ctrl_dt`; the episode keeps its
//! length in seconds (`episode_steps` scaled), the physics stays at 240 Hz, and each noise draw
//! is held for one control period. With τ > 0 (default 0, white) the noise is temporally
//! correlated with the same marginal σ: n_t = ρ n_{t−1} + √(1 − ρ²) σ ε_t, ρ = exp(−ctrl_dt/τ)
//! (an Ornstein–Uhlenbeck process sampled at the control rate).

use cep::Prior;
use env::Env;
use env::puck_hit::{EnvConfig, PuckHit, Robot};
use env::puck_hit::{PuckHitPrior, PuckHitPriorConfig};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};

fn main() {
    let rate = argument(
        1,
        240.0,
        "control rate",
        "a rate in Hz above 0, e.g. 60",
        |hz| hz > 0.0,
    );
    let tau = argument(2, 0.0, "τ", "a correlation time in s, 0 or above", |t| {
        t >= 0.0
    });
    let rho = if tau > 0.0 {
        (-1.0 / (rate * tau)).exp()
    } else {
        0.0
    };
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
                let default = EnvConfig::default();
                let cfg = EnvConfig {
                    robot,
                    ctrl_dt: 1.0 / rate,
                    episode_steps: (default.episode_steps as f64 * default.ctrl_dt * rate).round()
                        as usize,
                    ..default
                };
                let mut env = match PuckHit::new(cfg, 0) {
                    Ok(env) => env,
                    Err(e) => {
                        eprintln!("control rate {rate} Hz: {e}");
                        std::process::exit(2);
                    }
                };
                let noise = Normal::new(0.0, sigma.max(1e-12)).expect("σ >= 0");
                let (mut z_sum, mut high, mut contacts, mut moved, mut steps) = (0.0, 0, 0, 0.0, 0);
                for episode in 0..10u64 {
                    let mut rng = StdRng::seed_from_u64(episode);
                    let mut n = [0.0f64; 3];
                    let mut first = true;
                    let mut obs = env.reset(Some(episode));
                    let start = [obs[3], obs[4]];
                    loop {
                        let base = if with_prior {
                            prior.optimum(&obs, 0).expect("finite observation").action
                        } else {
                            vec![0.0; 3]
                        };
                        for n in &mut n {
                            let e = noise.sample(&mut rng);
                            *n = if first {
                                e
                            } else {
                                rho * *n + (1.0 - rho * rho).sqrt() * e
                            };
                        }
                        first = false;
                        let a: Vec<f64> = base.iter().zip(&n).map(|(b, n)| b + n).collect();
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

/// The `index`-th command-line argument as a number, `default` when absent; exits with a message
/// naming `what` and what is `expected` when it does not parse or `valid` rejects it.
fn argument(index: usize, default: f64, what: &str, expected: &str, valid: fn(f64) -> bool) -> f64 {
    match std::env::args().nth(index) {
        None => default,
        Some(arg) => match arg.parse::<f64>() {
            Ok(x) if valid(x) => x,
            _ => {
                eprintln!("{what} `{arg}`: expected {expected}");
                std::process::exit(2);
            }
        },
    }
}
