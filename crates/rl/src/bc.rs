//! Behavioural cloning of the prior (paper: "Behavioural Cloning + RL", θ* = argmin
//! E_p(s)[KL(π_q(a|s) || π_θ(a|s))]): with the prior's deterministic optimum as its action and
//! the actor's σ held at std0, the KL reduces to the squared error of the actor's mean.

use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use crate::error::RlError;
use crate::policy::Actor;

/// Behavioural-cloning settings (`[bc]` in a run config).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BcConfig {
    /// Prior episodes whose states form the data set (default: 30, one fit's worth; ours).
    pub episodes: usize,
    /// Passes over the data (default: 20; ours).
    pub epochs: usize,
    /// Minibatch size (default: 256, as PPO's).
    pub batch: usize,
    /// Adam learning rate (default: 1e-3; ours).
    pub lr: f64,
}

impl Default for BcConfig {
    fn default() -> Self {
        Self {
            episodes: 30,
            epochs: 20,
            batch: 256,
            lr: 1e-3,
        }
    }
}

/// Fits the actor's mean to `actions` at `obs` (row-major) by mean squared error; returns the
/// fitted actor and the mean loss of each epoch.
pub fn behaviour_clone(
    mut actor: Actor,
    obs: &[f64],
    actions: &[f64],
    obs_dim: usize,
    cfg: &BcConfig,
    seed: u64,
    device: &Device,
) -> Result<(Actor, Vec<f64>), RlError> {
    let act_dim = actor.log_std.val().dims()[0];
    let n = obs.len() / obs_dim;
    let mut opt = AdamConfig::new().with_epsilon(1e-8).init();
    let mut rng = StdRng::seed_from_u64(seed);
    let mut order: Vec<usize> = (0..n).collect();
    let mut losses = Vec::with_capacity(cfg.epochs);
    for epoch in 0..cfg.epochs {
        order.shuffle(&mut rng);
        let (mut sum, mut batches) = (0.0, 0);
        for mb in order.chunks(cfg.batch.max(1)) {
            let b = mb.len();
            let x: Vec<f32> = mb
                .iter()
                .flat_map(|&k| {
                    obs[k * obs_dim..(k + 1) * obs_dim]
                        .iter()
                        .map(|&v| v as f32)
                })
                .collect();
            let y: Vec<f32> = mb
                .iter()
                .flat_map(|&k| {
                    actions[k * act_dim..(k + 1) * act_dim]
                        .iter()
                        .map(|&v| v as f32)
                })
                .collect();
            let x = Tensor::<2>::from_data(TensorData::new(x, [b, obs_dim]), device);
            let y = Tensor::<2>::from_data(TensorData::new(y, [b, act_dim]), device);
            let loss = (actor.mean.forward(x) - y).square().mean();
            let value = loss.clone().into_scalar::<f32>() as f64;
            if !value.is_finite() {
                return Err(RlError::NonFinite {
                    what: "behavioural-cloning loss",
                    fit: epoch,
                    value,
                });
            }
            sum += value;
            batches += 1;
            let grads = GradientsParams::from_grads(loss.backward(), &actor);
            actor = opt.step(cfg.lr, actor, grads);
        }
        losses.push(sum / batches.max(1) as f64);
    }
    Ok((actor, losses))
}
