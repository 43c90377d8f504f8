//! The PPO update alone, on synthetic rollout data with a fixed seed: the paper's update for one
//! fit (42 000 samples; actor 18-128-128-3, 2 epochs; critic 18-256-256-1, 10 epochs; minibatch
//! 256; Adam), concurrent (one network per core) and sequential; the inference of 30
//! observations through both networks; and CEP-PPO fits (learned Σ_H) on PuckHit.
//!
//! `cargo bench -p rl --bench update` prints seconds per update and µs per inference, and each
//! against its limit: the update against its FLOP floor (below), the inference against the same
//! floor for 30 observations, and a whole fit against its two-core bound (the fit's core-seconds,
//! its envs' physics and composers, its inference and the update run sequentially, over two
//! cores). With the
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

/// Seconds per call of the actor's mean and the critic's value of 30 observations: through burn
/// without autodiff (what the rollout runs), and through the plain-Rust copy of the weights that
/// `train eval` and the viewer run (both networks, and the actor alone).
struct Inference {
    burn_both: f64,
    burn_actor: f64,
    plain_both: f64,
    plain_actor: f64,
}

fn inference(cfg: &PpoConfig) -> Inference {
    let l = learner(cfg, &Device::flex().autodiff());
    let (actor, critic) = (l.actor.valid().mean, l.critic.valid().value);
    let device = Device::flex();
    let x: Vec<f32> = (0..30 * OBS)
        .map(|i| ((i * 7 % 13) as f32) / 13.0)
        .collect();
    let input = || Tensor::<2>::from_data(TensorData::new(x.clone(), [30, OBS]), &device);
    let burn_both = per_call(|| {
        let mu = actor.forward(input()).into_data();
        let v = critic.forward(input()).into_data();
        std::hint::black_box((mu, v));
    });
    let burn_actor = per_call(|| {
        std::hint::black_box(actor.forward(input()).into_data());
    });
    let (pa, pc) = (l.actor.mean.to_plain(), l.critic.value.to_plain());
    let plain_both = per_call(|| {
        std::hint::black_box((pa.forward(&x, 30), pc.forward(&x, 30)));
    });
    let plain_actor = per_call(|| {
        std::hint::black_box(pa.forward(&x, 30));
    });
    Inference {
        burn_both,
        burn_actor,
        plain_both,
        plain_actor,
    }
}

/// CEP-PPO (learned Σ_H) fits of 42 000 steps over 30 envs: one whose rollout runs alone, for
/// the rollout's core-seconds, then steady-state fits whose rollouts are collected during the
/// update before (as `train` runs them), for the wall time.
struct FitTimes {
    /// Wall seconds per fit, over [`TIMED_FITS`] overlapped fits.
    wall: f64,
    /// Core-seconds of a rollout run alone: the envs' physics and composers (summed over envs)
    /// and the policy's inference.
    rollout_core: f64,
}

const TIMED_FITS: usize = 3;

fn cep_fits() -> FitTimes {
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
    // Fit 0 warms up; fit 1's rollout runs alone (nothing planned yet, so nothing overlaps).
    ppo.fit().expect("fit 0");
    let m = ppo.fit().expect("fit 1");
    let rollout_core = m.physics_cpu_seconds + m.composer_cpu_seconds + m.inference_seconds;
    // From fit 2 on each update overlaps the next fit's rollout; the timed fits' rollouts were
    // all collected during the update before, and more fits are planned than run.
    ppo.plan(TIMED_FITS + 4);
    ppo.fit().expect("fit 2");
    let start = Instant::now();
    for k in 3..3 + TIMED_FITS {
        ppo.fit().unwrap_or_else(|e| panic!("fit {k}: {e}"));
    }
    FitTimes {
        wall: start.elapsed().as_secs_f64() / TIMED_FITS as f64,
        rollout_core,
    }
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
    let inf = inference(&cfg);
    println!(
        "  inference of 30 observations through burn: actor + critic {:.1} µs, actor alone (what the rollout runs per step) {:.1} µs",
        inf.burn_both * 1e6,
        inf.burn_actor * 1e6
    );
    println!(
        "  inference of 30 observations in plain Rust (train eval, the viewer): actor + critic {:.1} µs, actor alone {:.1} µs",
        inf.plain_both * 1e6,
        inf.plain_actor * 1e6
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
    // The forward of 30 observations, 2 FLOPs per multiply-add, at the same one-core rate.
    let inference_floor =
        (2 * 30 * (macs(&[OBS, 256, 256, 1]) + macs(&[OBS, 128, 128, ACT]))) as f64 / rate;
    println!(
        "  limit: actor + critic of 30 observations at that rate on one core: {:.1} µs",
        inference_floor * 1e6
    );
    let fit = (!skip.contains("fit")).then(cep_fits);
    if let Some(f) = &fit {
        let core = f.rollout_core + sequential;
        println!(
            "  CEP-PPO fit (learned Σ_H, 42 000 steps, 30 envs, rollout during the last update): \
             {:.2} s a fit, {:.0} env steps/s",
            f.wall,
            ROWS as f64 / f.wall
        );
        println!(
            "  limit: {:.2} core-s a fit (physics, composers and inference of a rollout run alone \
             {:.2}, the sequential update {sequential:.2}) over 2 cores: {:.2} s (fit / limit {:.2})",
            core,
            f.rollout_core,
            core / 2.0,
            f.wall / (core / 2.0)
        );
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
    println!(
        "  plain-Rust inference of actor + critic / 60 µs: {:.2} (target ≤ 1.00)",
        inf.plain_both / 60e-6
    );
}
