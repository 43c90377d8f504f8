//! The arm's rollout as CEP-PPO sees it: env steps per second of PuckHit on the iiwa seen through
//! the learned-Σ_H composer (every step composes the agent's Gaussian with the prior by the
//! cross-entropy search, then steps the arm), with random agent actions. One env on one thread,
//! then `VecEnv` with 32 envs on 1 and 2 threads, over the same episodes; then the same again
//! with the other core kept busy by a CPU-bound process (this bench's own binary, spinning), as
//! on a shared machine or a Slurm node that packs tasks onto cores.
//! `cargo bench -p rl --bench rollout` (`BENCH_SKIP=busy` or `idle` leaves a case out).

#[path = "../../env/benches/shared/busy.rs"]
mod busy;

use std::sync::Arc;
use std::time::Instant;

use busy::{Spinner, median, spin_if_asked};
use env::puck_hit::{EnvConfig, PuckHit, PuckHitPrior, PuckHitPriorConfig};
use env::{Env, VecEnv};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rl::{Composed, Method};

const ENVS: usize = 32;
/// Steps of each env per variant: the first 300 of its episode (of 1400), so that a variant takes
/// about a second.
const STEPS: usize = 300;
/// a_H = (μ_H, log σ_H).
const AGENT_DIM: usize = 6;

fn composed(prior: &Arc<PuckHitPrior>) -> Composed<PuckHit> {
    let env = PuckHit::new(EnvConfig::default(), 0).unwrap();
    Composed::new(
        env,
        Method::CEP_PPO_LEARNED,
        Some(prior.clone() as Arc<dyn cep::Prior>),
        7,
    )
}

/// Env i's agent actions come from its own RNG, so every variant runs the same episodes.
fn action_rngs() -> Vec<StdRng> {
    (0..ENVS)
        .map(|i| StdRng::seed_from_u64(1000 + i as u64))
        .collect()
}

fn agent_action(rng: &mut StdRng, a: &mut [f64]) {
    let (mu, log_sigma) = a.split_at_mut(AGENT_DIM / 2);
    mu.iter_mut().for_each(|x| *x = rng.random_range(-0.5..0.5));
    log_sigma
        .iter_mut()
        .for_each(|x| *x = rng.random_range(-1.0..0.5));
}

/// The envs' steps one env after the other, on one thread.
fn single(prior: &Arc<PuckHitPrior>) -> f64 {
    let mut env = composed(prior);
    let mut rngs = action_rngs();
    let mut a = [0.0; AGENT_DIM];
    let start = Instant::now();
    for (i, rng) in rngs.iter_mut().enumerate() {
        env.reset(Some(i as u64));
        for _ in 0..STEPS {
            agent_action(rng, &mut a);
            if env.step(&a).unwrap().done() {
                env.reset(None);
            }
        }
    }
    (ENVS * STEPS) as f64 / start.elapsed().as_secs_f64()
}

/// The same steps, all envs side by side in the vectorised runner.
fn vectorised(prior: &Arc<PuckHitPrior>, threads: usize) -> f64 {
    let envs = (0..ENVS).map(|_| composed(prior)).collect();
    let mut venv = VecEnv::new(envs, threads).unwrap();
    venv.reset(0);
    let mut rngs = action_rngs();
    let mut actions = vec![0.0; ENVS * AGENT_DIM];
    let start = Instant::now();
    for _ in 0..STEPS {
        for (a, rng) in actions.chunks_exact_mut(AGENT_DIM).zip(&mut rngs) {
            agent_action(rng, a);
        }
        venv.step(&actions).unwrap();
    }
    (ENVS * STEPS) as f64 / start.elapsed().as_secs_f64()
}

fn bench(prior: &Arc<PuckHitPrior>, rounds: usize, beside: &str) {
    // This VM's speed drifts by tens of percent over seconds, so the variants take turns within
    // each round and each figure is the median over the rounds.
    let (mut one, mut vec1, mut vec2) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..rounds {
        one.push(single(prior));
        vec1.push(vectorised(prior, 1));
        vec2.push(vectorised(prior, 2));
    }
    let ratios: Vec<f64> = vec2.iter().zip(&one).map(|(v, o)| v / o).collect();
    let (one, vec1, vec2) = (median(one), median(vec1), median(vec2));
    println!(
        "CEP-PPO rollout on the iiwa (learned Σ_H composed with the prior, then the arm's step), \
         {ENVS} envs × {STEPS} steps of random a_H per variant, median of {rounds} interleaved \
         rounds{beside}"
    );
    println!("  single env, 1 thread:        {one:>8.0} env steps/s");
    println!(
        "  VecEnv {ENVS} envs, 1 thread:   {vec1:>8.0} env steps/s ({:.2}× single)",
        vec1 / one
    );
    println!(
        "  VecEnv {ENVS} envs, 2 threads:  {vec2:>8.0} env steps/s ({:.2}× single)",
        vec2 / one
    );
    println!(
        "  2 threads / single, per round: median {:.2}×, range {:.2}–{:.2}×",
        median(ratios.clone()),
        ratios.iter().copied().fold(f64::INFINITY, f64::min),
        ratios.iter().copied().fold(0.0, f64::max),
    );
}

fn main() {
    spin_if_asked();
    let skip = std::env::var("BENCH_SKIP").unwrap_or_default();
    let rounds = std::env::var("BENCH_ROUNDS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(5);
    let prior = Arc::new(PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap());
    if !skip.contains("idle") {
        bench(&prior, rounds, "");
    }
    if !skip.contains("busy") {
        match Spinner::start() {
            Ok(_spinner) => bench(&prior, rounds, ", a CPU-bound process beside it"),
            Err(e) => println!("busy-core case skipped: cannot start the spinner: {e}"),
        }
    }
}
