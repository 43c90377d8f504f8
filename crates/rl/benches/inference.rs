//! Rollout inference: the actor's mean and the critic's value for a batch of 30 observations (one
//! per env), through burn's flex backend and through the plain-Rust copy of the weights.
//! `cargo bench -p rl`

use std::time::Instant;

use burn::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rl::{Actor, Critic};

fn per_call(mut f: impl FnMut(), budget_s: f64) -> f64 {
    f();
    (0..5)
        .map(|_| {
            let start = Instant::now();
            let mut calls = 0u32;
            while start.elapsed().as_secs_f64() < budget_s / 5.0 {
                f();
                calls += 1;
            }
            start.elapsed().as_secs_f64() / calls as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let device = Device::flex().autodiff();
    let mut rng = StdRng::seed_from_u64(0);
    let actor = Actor::new(18, &[128, 128], 3, 1.0, 0.01, &mut rng, &device);
    let critic = Critic::new(18, &[256, 256], &mut rng, &device);
    println!("actor 18-128-128-3 mean + critic 18-256-256-1 value, per call:");
    for batch in [1, 30] {
        let x: Vec<f32> = (0..batch * 18)
            .map(|i| ((i * 7 % 13) as f32) / 13.0)
            .collect();
        let (actor_v, critic_v) = (actor.valid(), critic.valid());
        let inner = actor_v
            .mean
            .forward(Tensor::<2>::zeros([1, 18], &Device::flex()))
            .device();
        let burn_t = per_call(
            || {
                let t = Tensor::<2>::from_data(TensorData::new(x.clone(), [batch, 18]), &inner);
                let mu = actor_v.mean.forward(t.clone()).into_data();
                let v = critic_v.value.forward(t).into_data();
                std::hint::black_box((mu, v));
            },
            1.0,
        );
        let (pa, pc) = (actor.mean.to_plain(), critic.value.to_plain());
        let plain_t = per_call(
            || {
                std::hint::black_box((pa.forward(&x, batch), pc.forward(&x, batch)));
            },
            1.0,
        );
        println!(
            "  batch {batch:>2}: burn (flex, no autodiff) {:>7.1} µs, plain Rust {:>7.1} µs",
            burn_t * 1e6,
            plain_t * 1e6
        );
    }
}
