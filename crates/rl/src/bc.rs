//! Behavioural cloning of the prior (paper: "Behavioural Cloning + RL", θ* = argmin
//! E_p(s)[KL(π_q(a|s) || π_θ(a|s))]). For the Gaussian actor π_θ = N(μ_θ(s), diag σ²) and a
//! prior of mean m(s) and per-dimension variance v(s) (cep's `Prior::moments`),
//!
//! KL(π_q ‖ π_θ) = Σ_j [(v_j + (m_j − μ_j)²) / (2σ_j²) + log σ_j] + terms free of θ,
//!
//! which is exact for a Gaussian π_q and the moment-matching fit (the best Gaussian) for any
//! other: both the mean and the state-independent σ are fitted (`objective = "kl"`, the
//! default). `objective = "mse"` fits the mean to the prior's argmax a* and keeps σ at std0.

use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use crate::error::RlError;
use crate::policy::Actor;

/// What behavioural cloning minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BcObjective {
    /// E_s KL(π_q ‖ π_θ) over the prior's moments: mean and σ (the paper's).
    Kl,
    /// The squared error between μ_θ(s) and the prior's argmax a*; σ stays at std0.
    Mse,
}

/// Behavioural-cloning settings (`[bc]` in a run config).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BcConfig {
    /// "kl" (default; the paper's KL(π_q ‖ π_θ), fitting mean and σ) or "mse" (the mean to a*).
    pub objective: BcObjective,
    /// Draws of π_q per state for its moments, with `objective = "kl"` (default: 256; ours).
    pub samples: usize,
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
            objective: BcObjective::Kl,
            samples: 256,
            episodes: 30,
            epochs: 20,
            batch: 256,
            lr: 1e-3,
        }
    }
}

/// Fits the actor to `actions` at `obs` (row-major): with `variances` (the prior's per-state,
/// per-dimension variance beside its mean `actions`), mean and σ by the KL of the module docs;
/// without, the mean alone by mean squared error. Returns the fitted actor and the mean loss of
/// each epoch.
#[allow(clippy::too_many_arguments)]
pub fn behaviour_clone(
    mut actor: Actor,
    obs: &[f64],
    actions: &[f64],
    variances: Option<&[f64]>,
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
            // Rows `mb` of a row-major array of `width` columns, as a [b, width] tensor.
            let rows = |data: &[f64], width: usize| {
                let v: Vec<f32> = mb
                    .iter()
                    .flat_map(|&k| data[k * width..(k + 1) * width].iter().map(|&v| v as f32))
                    .collect();
                Tensor::<2>::from_data(TensorData::new(v, [b, width]), device)
            };
            let (x, y) = (rows(obs, obs_dim), rows(actions, act_dim));
            let error = (actor.mean.forward(x) - y).square();
            let loss = match variances {
                None => error.mean(),
                Some(var) => {
                    let v = rows(var, act_dim);
                    let log_std = actor.log_std.val().unsqueeze::<2>().expand([b, act_dim]);
                    let two_var = log_std.clone().mul_scalar(2.0).exp().mul_scalar(2.0);
                    ((v + error) / two_var + log_std).sum_dim(1).mean()
                }
            };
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
