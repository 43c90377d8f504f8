//! How good can a strike be? For each evaluation start, the best return a cross-entropy search
//! over the prior's own strike parameters finds, with the true state: the ceiling that the arm
//! comparison reports each method's share of (docs/tuning.md).
//!
//! ```sh
//! cargo run --release -p train --example ceiling -- [--episodes 30] [--threads 2] > docs/results/tuning/ceiling.csv
//! ```
//!
//! The episodes are `train eval`'s (seeds 1 000 000 + k) on the arm of configs/prior.toml. Per
//! start, the search draws `POPULATION` parameter vectors from a Gaussian over (gain,
//! behind_distance, follow_through, launch_angle, swing_angle), runs the prior with each for one
//! whole episode, refits the Gaussian to the best `ELITES`, for `ITERATIONS` rounds, starting
//! at the prior's defaults (which are scored too). Every draw comes from an RNG seeded by the
//! start's index. The best return found is a lower bound on what the simulator allows (a
//! search over the prior's parameters, not over every velocity sequence): the gap a method
//! closes is measured against it.

use std::path::Path;

use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

const POPULATION: usize = 16;
const ELITES: usize = 4;
const ITERATIONS: usize = 6;
/// (key under `[prior]`, default, search std at the start, lower bound, upper bound).
const PARAMETERS: [(&str, f64, f64, f64, f64); 5] = [
    ("gain", 4.0, 2.0, 0.5, 16.0),
    ("behind_distance", 0.12, 0.05, 0.02, 0.3),
    ("follow_through", 0.3, 0.15, 0.0, 0.8),
    ("launch_angle", 0.4, 0.3, -1.4, 1.4),
    ("swing_angle", 0.8, 0.3, -1.4, 1.4),
];

/// The return, table contacts and final distance of the prior with `theta` on evaluation
/// episode `k`.
fn episode(theta: &[f64], k: u64) -> Result<(f64, f64, f64), String> {
    let overrides: Vec<String> = PARAMETERS
        .iter()
        .zip(theta)
        .map(|(p, v)| format!("prior.{}={v}", p.0))
        .collect();
    let run = train::RunConfig::load(Path::new("configs/prior.toml"), &overrides)
        .map_err(|e| e.to_string())?;
    let mut env = run.composed_env(0)?;
    let dim = env::Env::action_space(&env).dim();
    let r = rl::try_roll_out(&mut env, |_| Ok(vec![0.0; dim]), 1, train::EVAL_SEED + k)
        .map_err(|e| e.to_string())?;
    let m = r.metrics;
    Ok((
        m.episodic_return,
        m.collisions_per_episode,
        m.final_distance,
    ))
}

/// The search on start `k`: the defaults' episode and the best one found.
type Found = ((f64, f64, f64), (f64, f64, f64), Vec<f64>);

fn search(k: u64) -> Result<Found, String> {
    let defaults: Vec<f64> = PARAMETERS.iter().map(|p| p.1).collect();
    let first = episode(&defaults, k)?;
    let mut best = (first, defaults.clone());
    let mut mean = defaults;
    let mut std: Vec<f64> = PARAMETERS.iter().map(|p| p.2).collect();
    let mut rng = StdRng::seed_from_u64(k);
    for _ in 0..ITERATIONS {
        let mut scored = Vec::with_capacity(POPULATION);
        for _ in 0..POPULATION {
            let theta: Vec<f64> = PARAMETERS
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    (mean[i] + std[i] * z).clamp(p.3, p.4)
                })
                .collect();
            let e = episode(&theta, k)?;
            if e.0 > best.0.0 {
                best = (e, theta.clone());
            }
            scored.push((e.0, theta));
        }
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        let elites = &scored[..ELITES];
        for i in 0..PARAMETERS.len() {
            let m = elites.iter().map(|e| e.1[i]).sum::<f64>() / ELITES as f64;
            let v = elites.iter().map(|e| (e.1[i] - m).powi(2)).sum::<f64>() / ELITES as f64;
            mean[i] = m;
            std[i] = v.sqrt().max(0.1 * PARAMETERS[i].2);
        }
    }
    Ok((first, best.0, best.1))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let flag = |name: &str, default: u64| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .map_or(default, |v| v.parse().expect("a whole number"))
    };
    let (episodes, threads) = (flag("--episodes", 30), flag("--threads", 2).max(1));
    let next = std::sync::atomic::AtomicU64::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    if k >= episodes {
                        break;
                    }
                    let found = search(k).unwrap_or_else(|e| panic!("start {k}: {e}"));
                    eprintln!("start {k}: prior {:.1}, best {:.1}", found.0.0, found.1.0);
                    results.lock().unwrap().push((k, found));
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|r| r.0);
    let names: Vec<&str> = PARAMETERS.iter().map(|p| p.0).collect();
    println!(
        "episode,prior_return,best_return,best_collisions,best_final_distance,{}",
        names.join(",")
    );
    for (k, (first, best, theta)) in results {
        let theta: Vec<String> = theta.iter().map(|v| format!("{v:.4}")).collect();
        println!(
            "{k},{:.3},{:.3},{},{:.4},{}",
            first.0,
            best.0,
            best.1,
            best.2,
            theta.join(",")
        );
    }
}
