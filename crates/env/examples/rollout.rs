//! Rolls out PuckHit episodes with random actions and with a scripted pusher and prints a summary.
//!
//! `cargo run --release -p env --example rollout -- [--config FILE] [--episodes N] [--seed S]`
//!
//! `--config` reads the `[env]` table of a TOML file (configs/env_demo.toml documents every key).

use std::time::Instant;

use env::Env;
use env::puck_hit::{EnvConfig, PuckHit, obs_index};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// Drives the end effector behind the puck (on the far side from the target), then through it.
fn pusher(obs: &[f64]) -> [f64; 3] {
    let ee = &obs[obs_index::EE_POS..obs_index::EE_POS + 3];
    let puck = &obs[obs_index::PUCK_POS..obs_index::PUCK_POS + 3];
    let target = &obs[obs_index::TARGET..obs_index::TARGET + 3];
    let (dx, dy) = (target[0] - puck[0], target[1] - puck[1]);
    let norm = dx.hypot(dy).max(1e-9);
    let (ux, uy) = (dx / norm, dy / norm);
    let behind = [puck[0] - 0.12 * ux, puck[1] - 0.12 * uy];
    let (rx, ry) = (ee[0] - puck[0], ee[1] - puck[1]);
    let along = rx * ux + ry * uy;
    let lateral = (rx * uy - ry * ux).abs();
    let (goal, height, gain) = if along < -0.03 && lateral < 0.015 && ee[2] < 0.036 {
        ([puck[0] + 0.3 * ux, puck[1] + 0.3 * uy], 0.032, 3.0)
    } else if along < -0.03 && lateral < 0.015 {
        (behind, 0.032, 4.0)
    } else {
        (behind, 0.06, 4.0)
    };
    [
        gain * (goal[0] - ee[0]),
        gain * (goal[1] - ee[1]),
        6.0 * (height - ee[2]),
    ]
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct DemoConfig {
    #[serde(default)]
    env: EnvConfig,
}

fn usage(problem: &str) -> ! {
    eprintln!("error: {problem}");
    eprintln!("usage: rollout [--config FILE] [--episodes N] [--seed S]");
    std::process::exit(2);
}

fn main() {
    let (mut episodes, mut seed, mut cfg) = (5usize, 0u64, EnvConfig::default());
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut value = || {
            args.next()
                .unwrap_or_else(|| usage(&format!("{flag} needs a value")))
        };
        match flag.as_str() {
            "--episodes" => {
                let v = value();
                episodes = v
                    .parse()
                    .unwrap_or_else(|_| usage(&format!("--episodes {v}: expected a whole number")));
            }
            "--seed" => {
                let v = value();
                seed = v
                    .parse()
                    .unwrap_or_else(|_| usage(&format!("--seed {v}: expected a whole number")));
            }
            "--config" => {
                let path = value();
                let text = std::fs::read_to_string(&path)
                    .unwrap_or_else(|e| usage(&format!("cannot read {path}: {e}")));
                let demo: DemoConfig =
                    toml::from_str(&text).unwrap_or_else(|e| usage(&format!("{path}: {e}")));
                cfg = demo.env;
            }
            other => usage(&format!("unknown argument `{other}`")),
        }
    }
    if let Err(e) = cfg.validate() {
        usage(&e.to_string());
    }
    let bound = cfg.ee_max_speed;
    let mut env = PuckHit::new(cfg, seed).expect("validated above");
    let mut rng = StdRng::seed_from_u64(seed);
    println!("PuckHit, {episodes} episodes per policy, seed {seed}");
    println!(
        "{:<8} {:>4} {:>12} {:>11} {:>15}",
        "policy", "ep", "return", "collisions", "final dist (m)"
    );
    for policy in ["random", "pusher"] {
        let start = Instant::now();
        let mut steps = 0usize;
        for ep in 0..episodes {
            let mut obs = env.reset(Some(seed + ep as u64));
            let (mut ret, mut collisions) = (0.0, 0usize);
            loop {
                let action = match policy {
                    "random" => [0; 3].map(|_| rng.random_range(-bound..bound)),
                    _ => pusher(&obs),
                };
                let step = env.step(&action).expect("finite action of length 3");
                steps += 1;
                ret += step.reward;
                collisions += usize::from(step.info.table_collision);
                if step.done() {
                    println!(
                        "{policy:<8} {ep:>4} {ret:>12.1} {collisions:>11} {:>15.3}",
                        step.info.puck_target_distance
                    );
                    break;
                }
                obs = step.obs;
            }
        }
        let sps = steps as f64 / start.elapsed().as_secs_f64();
        println!("{policy}: {steps} steps, {sps:.0} steps/s");
    }
}
