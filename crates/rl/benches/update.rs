//! The PPO update alone, on synthetic rollout data with a fixed seed: the paper's update for one
//! fit (42 000 samples; actor 18-128-128-3, 2 epochs; critic 18-256-256-1, 10 epochs; minibatch
//! 256; Adam), concurrent (one network per core) and sequential; the rollout's inference of 30
//! observations through both networks; and one CEP-PPO fit (learned Σ_H) on PuckHit.
//!
//! `cargo bench -p rl --bench update` prints seconds per update and µs per inference. With the
//! PyTorch anchor set up (`crates/env/benches/anchors/setup.sh`, or just `python3 -m venv /tmp/anchors/venv
//! && /tmp/anchors/venv/bin/pip install mushroom-rl`), it also runs
//! `crates/rl/benches/anchors/mushroom_ppo_fit.py 2 2` (Mushroom-RL's PPO, 2 threads, 2 fits) right
//! after, and prints the ratios against its targets. `ANCHORS_VENV` names another
//! virtualenv; `BENCH_SKIP=anchor,fit` skips parts.
//!
//! It also states the limit the update is measured against: the critic's multiply-adds per fit
//! (forward, and twice that backward) at the rate burn's matrix product reaches on one core at
//! the critic's 256 × 256 × 256 minibatch product. The critic runs on its own thread beside the
//! actor and is most of the update, so that is the update's floor on 2 cores.

use std::process::Command;
use std::time::Instant;

use burn::optim::AdamConfig;
use burn::prelude::*;
use env::puck_hit::{EnvConfig, PuckHit};
use env::puck_hit::{PuckHitPrior, PuckHitPriorConfig};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rl::{
    Actor, ActorCritic, Composed, Critic, Method, Ppo, PpoConfig, UpdateBatch, UpdateSeeds, update,
};

const ROWS: usize = 42_000;
const OBS: usize = 18;
const ACT: usize = 3;

fn learner(cfg: &PpoConfig, device: &Device) -> ActorCritic {
    let mut rng = StdRng::seed_from_u64(0);
    let adam = || {
        AdamConfig::new()
            .with_epsilon(1e-8)
            .with_grad_clipping(Some(burn::grad_clipping::GradientClippingConfig::Norm(
                cfg.max_grad_norm as f32,
            )))
            .init()
    };
    ActorCritic {
        actor: Actor::new(
            OBS,
            &cfg.actor_hidden,
            ACT,
            cfg.std0,
            0.01,
            &mut rng,
            device,
        ),
        critic: Critic::new(OBS, &cfg.critic_hidden, &mut rng, device),
        actor_opt: adam(),
        critic_opt: adam(),
    }
}

/// Observations in [-1, 1], actions ~ N(0, 1) with their log-likelihood under N(0, I),
/// advantages and returns ~ N(0, 1).
fn batch() -> UpdateBatch {
    let mut rng = StdRng::seed_from_u64(7);
    let mut normal = |k: usize| -> Vec<f32> {
        (0..k)
            .map(|_| StandardNormal.sample(&mut rng))
            .map(|v: f64| v as f32)
            .collect()
    };
    let actions = normal(ROWS * ACT);
    let advantages = normal(ROWS);
    let returns = normal(ROWS);
    let log_probs = actions
        .chunks(ACT)
        .map(|a| {
            a.iter()
                .map(|&v| -0.5 * v * v - 0.5 * (2.0 * std::f32::consts::PI).ln())
                .sum()
        })
        .collect();
    let mut rng = StdRng::seed_from_u64(8);
    UpdateBatch {
        obs: (0..ROWS * OBS)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect(),
        actions,
        log_probs,
        advantages,
        returns,
        obs_dim: OBS,
        act_dim: ACT,
    }
}

/// Best of `reps` timed updates (the first, warm-up, not counted).
fn time_update(cfg: &PpoConfig, concurrent: bool, reps: usize) -> f64 {
    let device = Device::flex().autodiff();
    let data = batch();
    let mut l = learner(cfg, &device);
    let mut best = f64::INFINITY;
    for k in 0..=reps {
        let seeds = UpdateSeeds {
            actor: k as u64,
            critic: 1000 + k as u64,
        };
        let start = Instant::now();
        update(&mut l, &data, cfg, seeds, concurrent, k).expect("finite update");
        if k > 0 {
            best = best.min(start.elapsed().as_secs_f64());
        }
    }
    best
}

/// Best mean over 5 rounds of ~0.2 s of one call of `f`.
fn per_call(mut f: impl FnMut()) -> f64 {
    f();
    (0..5)
        .map(|_| {
            let start = Instant::now();
            let mut calls = 0u32;
            while start.elapsed().as_secs_f64() < 0.2 {
                f();
                calls += 1;
            }
            start.elapsed().as_secs_f64() / calls as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// The actor's mean and the critic's value of 30 observations, without autodiff.
fn inference(cfg: &PpoConfig) -> (f64, f64) {
    let l = learner(cfg, &Device::flex().autodiff());
    let (actor, critic) = (l.actor.valid().mean, l.critic.valid().value);
    let device = Device::flex();
    let x: Vec<f32> = (0..30 * OBS)
        .map(|i| ((i * 7 % 13) as f32) / 13.0)
        .collect();
    let input = || Tensor::<2>::from_data(TensorData::new(x.clone(), [30, OBS]), &device);
    let both = per_call(|| {
        let mu = actor.forward(input()).into_data();
        let v = critic.forward(input()).into_data();
        std::hint::black_box((mu, v));
    });
    let actor_only = per_call(|| {
        std::hint::black_box(actor.forward(input()).into_data());
    });
    (both, actor_only)
}

/// Env steps per second of one CEP-PPO (learned Σ_H) fit of 42 000 steps over 30 envs (the
/// second of two, so the first's warm-up is not counted).
fn cep_fit() -> f64 {
    let envs = (0..30)
        .map(|i| {
            let prior = PuckHitPrior::new(PuckHitPriorConfig::default()).expect("default prior");
            let env = PuckHit::new(EnvConfig::default(), i).expect("default env");
            Composed::new(
                env,
                Method::CEP_PPO_LEARNED,
                Some(std::sync::Arc::new(prior)),
                0,
            )
        })
        .collect();
    let mut ppo = Ppo::new(envs, PpoConfig::default(), 1).expect("default config");
    ppo.fit().expect("fit 0");
    ppo.fit().expect("fit 1").steps_per_second
}

/// Mushroom-RL's update seconds per fit, if the anchor's virtualenv is there.
fn anchor() -> Option<f64> {
    let venv = std::env::var("ANCHORS_VENV").unwrap_or_else(|_| "/tmp/anchors/venv".into());
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/benches/anchors/mushroom_ppo_fit.py"
    );
    let out = Command::new(format!("{venv}/bin/python"))
        .args([script, "2", "2"])
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    print!("  anchor: {text}");
    let total: f64 = text
        .split("fit (update) ")
        .nth(1)?
        .split(' ')
        .next()?
        .parse()
        .ok()?;
    Some(total / 2.0)
}

/// Multiply-adds of one forward pass of one sample through layers `sizes` (weights only).
fn macs(sizes: &[usize]) -> usize {
    sizes.windows(2).map(|w| w[0] * w[1]).sum()
}

/// FLOP/s of burn's matrix product on one core at an n × n × n product.
fn gemm_rate(n: usize) -> f64 {
    let device = Device::flex();
    let a = Tensor::<2>::random([n, n], burn::tensor::Distribution::Default, &device);
    let b = Tensor::<2>::random([n, n], burn::tensor::Distribution::Default, &device);
    std::hint::black_box(a.clone().matmul(b.clone()).into_data());
    let reps = 200;
    let best = (0..5)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..reps {
                std::hint::black_box(a.clone().matmul(b.clone()).into_data());
            }
            start.elapsed().as_secs_f64() / reps as f64
        })
        .fold(f64::INFINITY, f64::min);
    2.0 * (n * n * n) as f64 / best
}

fn main() {
    let skip = std::env::var("BENCH_SKIP").unwrap_or_default();
    let cfg = PpoConfig::default();
    println!(
        "PPO update, {ROWS} samples: actor {OBS}-128-128-{ACT} × {} epochs, critic {OBS}-256-256-1 × {} epochs, minibatch {}",
        cfg.epochs_actor, cfg.epochs_critic, cfg.batch_actor
    );
    let concurrent = time_update(&cfg, true, 2);
    println!("  update, concurrent (actor ∥ critic): {concurrent:.2} s");
    let sequential = time_update(&cfg, false, 1);
    println!("  update, sequential:                  {sequential:.2} s");
    let (both, actor_only) = inference(&cfg);
    println!(
        "  inference of 30 observations: actor + critic {:.1} µs, actor alone (what the rollout runs per step) {:.1} µs",
        both * 1e6,
        actor_only * 1e6
    );
    let rate = gemm_rate(cfg.batch_critic);
    // Forward 2 FLOPs per multiply-add, backward twice the forward (input and weight gradients).
    let critic_flops = (6 * macs(&[OBS, 256, 256, 1]) * ROWS * cfg.epochs_critic) as f64;
    let actor_flops = (6 * macs(&[OBS, 128, 128, ACT]) * ROWS * cfg.epochs_actor) as f64;
    println!(
        "  limit: critic {:.0} GFLOP + actor {:.1} GFLOP per fit; burn's {n}³ product on one core \
         {:.1} GFLOP/s, so the critic alone needs {:.2} s (update / limit {:.2})",
        critic_flops / 1e9,
        actor_flops / 1e9,
        rate / 1e9,
        critic_flops / rate,
        concurrent / (critic_flops / rate),
        n = cfg.batch_critic,
    );
    let fit = (!skip.contains("fit")).then(cep_fit);
    if let Some(sps) = fit {
        println!("  CEP-PPO fit (learned Σ_H, 42 000 steps, 30 envs): {sps:.0} env steps/s");
    }
    let torch = if skip.contains("anchor") {
        None
    } else {
        anchor()
    };
    println!("targets:");
    match torch {
        Some(t) => println!(
            "  update / PyTorch 2-thread update ({t:.2} s): {:.2} (target ≤ 0.80)",
            concurrent / t
        ),
        None => println!("  update / PyTorch: anchor not run (no virtualenv, or BENCH_SKIP)"),
    }
    println!("  inference / 60 µs: {:.2} (target ≤ 1.00)", both / 60e-6);
    if let Some(sps) = fit {
        println!(
            "  CEP-PPO fit / 8000 steps/s: {:.2} (target ≥ 1.00)",
            sps / 8000.0
        );
    }
}
