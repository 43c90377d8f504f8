//! How far a trained CEP-PPO policy's actions are from the prior's, and what its strike does:
//! the measurement behind docs/archive.md's "why" of the σ_H ablation on the arm.
//!
//! ```sh
//! cargo run --release -p train --example composed_actions -- RUN_DIR... [--episodes N]
//! ```
//!
//! Each PuckHit run's newest intact checkpoint runs its deterministic policy (a_H = μ_θ(s),
//! `train::eval_policy`) through the run's composer on the evaluation episodes `train eval`
//! uses (seeds 1 000 000 + k). Per step it records the env action a, the prior's optimum a* on
//! the same observation (the run's prior and seed, as the composer has it), σ_H where learned,
//! and the puck. One row per run, the means over its episodes:
//! - return and final puck–target distance;
//! - ‖a − a*‖, m/s, over all steps and over the steps before the puck first moves (the
//!   run-up, where the strike is shaped);
//! - the step the puck first moves (speed above 0.05 m/s), the puck's peak speed, and the
//!   angle between its direction at that peak and the puck–target line (how well the strike is
//!   aimed);
//! - the striker's speed when the puck first moves;
//! - the mean σ_H (learned Σ_H only).

use std::path::{Path, PathBuf};

use env::Env;
use env::puck_hit::obs_index::{EE_VEL, PUCK_POS, PUCK_VEL, TARGET};

/// A puck slower than this is at rest.
const MOVING: f64 = 0.05;

#[derive(Default)]
struct Episode {
    ret: f64,
    final_distance: f64,
    deviation: (f64, usize),
    run_up: (f64, usize),
    first_move: Option<usize>,
    strike_speed: f64,
    peak: (f64, f64),
    sigma_h: (f64, usize),
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn run(dir: &Path, episodes: usize) -> Result<Vec<Episode>, train::TrainError> {
    let (cfg, mut env, policy) = train::eval_policy(dir)?;
    let prior = cfg.resolve()?.prior()?;
    let seed = cfg.run.seed;
    let mut out = Vec::new();
    for k in 0..episodes {
        let mut obs = env.reset(Some(train::EVAL_SEED + k as u64));
        let mut e = Episode::default();
        let start = [obs[PUCK_POS], obs[PUCK_POS + 1]];
        let aim = [obs[TARGET] - start[0], obs[TARGET + 1] - start[1]];
        loop {
            let optimum = prior
                .optimum(&obs, seed)
                .map_err(|err| train::TrainError::Build(err.to_string()))?;
            let step = env.step(&policy(&obs)).expect("a finite policy action");
            let a = &step.info.env_action;
            let d = norm(&[0, 1, 2].map(|i| a[i] - optimum.action[i]));
            e.deviation = (e.deviation.0 + d, e.deviation.1 + 1);
            let puck_v = &step.obs[PUCK_VEL..PUCK_VEL + 2];
            let speed = norm(puck_v);
            if e.first_move.is_none() {
                if speed > MOVING {
                    e.first_move = Some(e.deviation.1 - 1);
                    e.strike_speed = norm(&obs[EE_VEL..EE_VEL + 3]);
                } else {
                    e.run_up = (e.run_up.0 + d, e.run_up.1 + 1);
                }
            }
            if speed > e.peak.0 {
                let cos = (puck_v[0] * aim[0] + puck_v[1] * aim[1]) / (speed * norm(&aim));
                e.peak = (speed, cos.clamp(-1.0, 1.0).acos());
            }
            if let Some(s) = step.info.sigma_h {
                e.sigma_h = (e.sigma_h.0 + s, e.sigma_h.1 + 1);
            }
            e.ret += step.reward;
            if step.done() {
                e.final_distance = step.info.inner.distance.unwrap_or(f64::NAN);
                break;
            }
            obs = step.obs;
        }
        out.push(e);
    }
    Ok(out)
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values
        .filter(|v| v.is_finite())
        .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut episodes = 10;
    if let Some(i) = args.iter().position(|a| a == "--episodes") {
        episodes = args
            .get(i + 1)
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| {
                eprintln!("--episodes takes a count, e.g. --episodes 10");
                std::process::exit(2)
            });
        args.drain(i..i + 2);
    }
    if args.is_empty() {
        eprintln!("usage: composed_actions RUN_DIR... [--episodes N]");
        std::process::exit(2);
    }
    println!(
        "{episodes} evaluation episodes per run (seeds {}..), deterministic policy\n",
        train::EVAL_SEED
    );
    println!(
        "| run | return | final distance [m] | ‖a − a*‖ all steps [m/s] | ‖a − a*‖ run-up [m/s] | puck first moves [step] | striker speed then [m/s] | peak puck speed [m/s] | its angle off the target line [rad] | mean σ_H |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for dir in args.iter().map(PathBuf::from) {
        let eps = match run(&dir, episodes) {
            Ok(eps) => eps,
            Err(e) => {
                eprintln!("{}: {e}", dir.display());
                std::process::exit(1);
            }
        };
        let avg = |f: &dyn Fn(&Episode) -> f64| mean(eps.iter().map(f));
        let ratio = |(s, n): (f64, usize)| if n > 0 { s / n as f64 } else { f64::NAN };
        let name = dir.file_name().map_or(String::new(), |n| {
            n.to_string_lossy()
                .split("__")
                .take(2)
                .collect::<Vec<_>>()
                .join(" ")
        });
        println!(
            "| {name} | {:.1} | {:.3} | {:.3} | {:.3} | {:.0} | {:.2} | {:.2} | {:.3} | {:.3} |",
            avg(&|e| e.ret),
            avg(&|e| e.final_distance),
            avg(&|e| ratio(e.deviation)),
            avg(&|e| ratio(e.run_up)),
            avg(&|e| e.first_move.map_or(f64::NAN, |s| s as f64)),
            avg(&|e| if e.first_move.is_some() {
                e.strike_speed
            } else {
                f64::NAN
            }),
            avg(&|e| e.peak.0),
            avg(&|e| if e.peak.0 > MOVING {
                e.peak.1
            } else {
                f64::NAN
            }),
            avg(&|e| ratio(e.sigma_h)),
        );
    }
}
