//! PPO's update given a rollout: actor epochs on the clipped surrogate and critic epochs on the
//! value targets. The two are independent given the rollout (each reads only the batch and its
//! own minibatch order), so they run concurrently, one per core, with the same bits as one after
//! the other.
//!
//! The batch is uploaded once; each minibatch is gathered on the device by an index tensor, and
//! the losses, KL and clip fraction are summed on the device and read back once per update.

use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand::seq::SliceRandom;

use crate::config::PpoConfig;
use crate::error::RlError;
use crate::policy::{Actor, Critic, clipped_surrogate, entropy, log_prob};

/// The rollout as the update reads it: one row per env step, in f32 like the networks.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UpdateBatch {
    /// Observations, row-major `[rows, obs_dim]`.
    pub obs: Vec<f32>,
    /// The agent's actions a_H, row-major `[rows, act_dim]`.
    pub actions: Vec<f32>,
    /// log π_old(a_H | s) of each row.
    pub log_probs: Vec<f32>,
    /// GAE advantages (not normalised).
    pub advantages: Vec<f32>,
    /// The critic's targets (advantage + value).
    pub returns: Vec<f32>,
    /// Observation width.
    pub obs_dim: usize,
    /// Action width.
    pub act_dim: usize,
}

impl UpdateBatch {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.log_probs.len()
    }
}

/// The networks and their optimisers: everything the update changes.
#[derive(Clone)]
pub struct ActorCritic {
    /// π_θ.
    pub actor: Actor,
    /// V_φ.
    pub critic: Critic,
    /// Adam state of the actor.
    pub actor_opt: ModuleOptimizer,
    /// Adam state of the critic.
    pub critic_opt: ModuleOptimizer,
}

/// What the update measured, means over its minibatches.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UpdateStats {
    /// Clipped-surrogate loss.
    pub policy_loss: f64,
    /// Approximate KL, mean((ρ - 1) - log ρ) (CleanRL).
    pub approx_kl: f64,
    /// Fraction of samples whose ratio was clipped.
    pub clip_fraction: f64,
    /// Critic loss, mean((V - R)²).
    pub value_loss: f64,
}

/// The seeds of the two minibatch orders: the actor's and the critic's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UpdateSeeds {
    /// Shuffles the actor's epochs.
    pub actor: u64,
    /// Shuffles the critic's epochs.
    pub critic: u64,
}

/// Runs `cfg.epochs_actor` epochs of the actor and `cfg.epochs_critic` of the critic on
/// `batch`, concurrently when `concurrent`, and replaces `learner` only if every loss and
/// parameter stayed finite. `fit` labels errors.
pub fn update(
    learner: &mut ActorCritic,
    batch: &UpdateBatch,
    cfg: &PpoConfig,
    seeds: UpdateSeeds,
    concurrent: bool,
    fit: usize,
) -> Result<UpdateStats, RlError> {
    update_then(learner, batch, cfg, seeds, concurrent, fit, |_| ()).0
}

/// [`update`], running `between` with the updated actor once the actor's epochs are done and
/// found finite, while the critic's finish (on their own thread when `concurrent`); its result
/// is `None` when the actor's update failed.
pub fn update_then<R>(
    learner: &mut ActorCritic,
    batch: &UpdateBatch,
    cfg: &PpoConfig,
    seeds: UpdateSeeds,
    concurrent: bool,
    fit: usize,
    between: impl FnOnce(&Actor) -> R,
) -> (Result<UpdateStats, RlError>, Option<R>) {
    let device = learner.actor.log_std.val().device();
    let (actor, actor_opt) = (learner.actor.clone(), learner.actor_opt.clone());
    let (critic, critic_opt) = (learner.critic.clone(), learner.critic_opt.clone());
    let fit_actor = || {
        let (actor, opt, stats) = update_actor(actor, actor_opt, batch, cfg, seeds.actor, &device);
        check_actor(&actor, stats.0, fit).map(|()| (actor, opt, stats))
    };
    let fit_critic = || update_critic(critic, critic_opt, batch, cfg, seeds.critic, &device);
    let ((actor, during), critic) = if concurrent {
        std::thread::scope(|s| {
            let critic = s.spawn(fit_critic);
            let actor = fit_actor();
            let during = actor.as_ref().ok().map(|(a, _, _)| between(a));
            (
                (actor, during),
                critic.join().expect("the critic's update thread panicked"),
            )
        })
    } else {
        let actor = fit_actor();
        let during = actor.as_ref().ok().map(|(a, _, _)| between(a));
        ((actor, during), fit_critic())
    };
    let result = actor.and_then(|actor| {
        let (critic, critic_opt, value_loss) = critic;
        finite("value loss", value_loss, fit)?;
        check_params("critic parameter", &critic.value, fit)?;
        Ok((actor, (critic, critic_opt, value_loss)))
    });
    match result {
        Ok(((actor, actor_opt, stats), critic)) => {
            (Ok(commit(learner, actor, actor_opt, stats, critic)), during)
        }
        Err(e) => (Err(e), during),
    }
}

/// `value` of `what` in fit `fit` is finite, or the error names it.
fn finite(what: &'static str, value: f64, fit: usize) -> Result<(), RlError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(RlError::NonFinite { what, fit, value })
    }
}

/// The actor's update is kept only if its loss, parameters and log σ stayed finite.
fn check_actor(actor: &Actor, policy_loss: f64, fit: usize) -> Result<(), RlError> {
    finite("policy loss", policy_loss, fit)?;
    check_params("actor parameter", &actor.mean, fit)?;
    actor
        .log_std_values()
        .into_iter()
        .try_for_each(|l| finite("actor log-std", l, fit))
}

/// Replaces `learner` with both updated networks (nothing from a poisoned update is kept: this
/// runs only when both were found finite).
fn commit(
    learner: &mut ActorCritic,
    actor: Actor,
    actor_opt: ModuleOptimizer,
    (policy_loss, approx_kl, clip_fraction): (f64, f64, f64),
    (critic, critic_opt, value_loss): (Critic, ModuleOptimizer, f64),
) -> UpdateStats {
    *learner = ActorCritic {
        actor,
        critic,
        actor_opt,
        critic_opt,
    };
    UpdateStats {
        policy_loss,
        approx_kl,
        clip_fraction,
        value_loss,
    }
}

/// A zero observation through the network: finite iff its parameters are (tanh saturates, so
/// a finite network never gives a non-finite output).
fn check_params(what: &'static str, net: &crate::policy::Mlp, fit: usize) -> Result<(), RlError> {
    let probe = net.to_plain();
    let out = probe.forward(&vec![0.0; probe.input_dim()], 1);
    match out.iter().find(|v| !v.is_finite()) {
        Some(&v) => Err(RlError::NonFinite {
            what,
            fit,
            value: v as f64,
        }),
        None => Ok(()),
    }
}

/// One epoch's minibatches: a permutation of the rows drawn from `rng`, uploaded once, sliced
/// into index tensors of `size` rows (the last one shorter).
fn minibatches(
    rows: usize,
    size: usize,
    rng: &mut StdRng,
    device: &Device,
) -> impl Iterator<Item = (usize, Tensor<1, Int>)> {
    let mut order: Vec<i64> = (0..rows as i64).collect();
    order.shuffle(rng);
    let order = Tensor::<1, Int>::from_data(TensorData::new(order, [rows]), device);
    let size = size.min(rows);
    (0..rows.div_ceil(size)).map(move |k| {
        let (lo, hi) = (k * size, ((k + 1) * size).min(rows));
        (hi - lo, order.clone().slice(lo..hi))
    })
}

fn upload<const D: usize>(data: &[f32], shape: [usize; D], device: &Device) -> Tensor<D> {
    Tensor::from_data(TensorData::new(data.to_vec(), shape), device)
}

fn read(t: Tensor<1>) -> f64 {
    t.into_scalar::<f32>() as f64
}

type ActorResult = (Actor, ModuleOptimizer, (f64, f64, f64));

/// The actor's epochs; returns the new actor, its optimiser, and the mean policy loss, approx
/// KL and clip fraction.
fn update_actor(
    mut actor: Actor,
    mut opt: ModuleOptimizer,
    batch: &UpdateBatch,
    cfg: &PpoConfig,
    seed: u64,
    device: &Device,
) -> ActorResult {
    let rows = batch.rows();
    let mut rng = StdRng::seed_from_u64(seed);
    let obs = upload(&batch.obs, [rows, batch.obs_dim], device);
    let actions = upload(&batch.actions, [rows, batch.act_dim], device);
    let old_log_probs = upload(&batch.log_probs, [rows], device);
    let advantages = upload(&batch.advantages, [rows], device);
    let zero = || Tensor::<1>::zeros([1], device);
    let (mut loss_sum, mut kl_sum, mut clipped_sum) = (zero(), zero(), zero());
    let mut batches = 0usize;
    for _ in 0..cfg.epochs_actor {
        for (b, idx) in minibatches(rows, cfg.batch_actor, &mut rng, device) {
            let x = obs.clone().select(0, idx.clone());
            let a = actions.clone().select(0, idx.clone());
            let old = old_log_probs.clone().select(0, idx.clone());
            let mut adv = advantages.clone().select(0, idx);
            if cfg.normalize_advantages && b > 1 {
                let mean = adv.clone().mean();
                let centred = adv - mean.expand([b]);
                let std = centred.clone().square().mean().sqrt().add_scalar(1e-8);
                adv = centred / std.expand([b]);
            }
            // A frozen σ (`learn_std = false`) is kept out of the graph: Adam gets no gradient
            // for it and leaves it at std0.
            let log_std = match cfg.learn_std {
                true => actor.log_std.val(),
                false => actor.log_std.val().detach(),
            };
            let new = log_prob(actor.mean.forward(x), log_std.clone(), a);
            let log_ratio = (new.clone() - old.clone()).detach();
            let surrogate = clipped_surrogate(new, old, adv, cfg.clip);
            let loss = surrogate.clone() - entropy(log_std).mul_scalar(cfg.ent_coef);
            let ratio_m1 = log_ratio.clone().exp().sub_scalar(1.0);
            kl_sum = kl_sum + (ratio_m1.clone() - log_ratio).mean();
            clipped_sum = clipped_sum + ratio_m1.abs().greater_elem(cfg.clip).float().mean();
            loss_sum = loss_sum + surrogate.detach();
            batches += 1;
            let grads = GradientsParams::from_grads(loss.backward(), &actor);
            actor = opt.step(cfg.lr_actor, actor, grads);
        }
    }
    let n = batches.max(1) as f64;
    let stats = (read(loss_sum) / n, read(kl_sum) / n, read(clipped_sum) / n);
    (actor, opt, stats)
}

/// The critic's epochs on mean((V(s) - R)²); returns the new critic, its optimiser and the
/// mean loss.
fn update_critic(
    mut critic: Critic,
    mut opt: ModuleOptimizer,
    batch: &UpdateBatch,
    cfg: &PpoConfig,
    seed: u64,
    device: &Device,
) -> (Critic, ModuleOptimizer, f64) {
    let rows = batch.rows();
    let mut rng = StdRng::seed_from_u64(seed);
    let obs = upload(&batch.obs, [rows, batch.obs_dim], device);
    let returns = upload(&batch.returns, [rows, 1], device);
    let mut loss_sum = Tensor::<1>::zeros([1], device);
    let mut batches = 0usize;
    for _ in 0..cfg.epochs_critic {
        for (_, idx) in minibatches(rows, cfg.batch_critic, &mut rng, device) {
            let x = obs.clone().select(0, idx.clone());
            let target = returns.clone().select(0, idx);
            let loss = (critic.value.forward(x) - target).square().mean();
            loss_sum = loss_sum + loss.clone().detach();
            batches += 1;
            let grads = GradientsParams::from_grads(loss.backward(), &critic);
            critic = opt.step(cfg.lr_critic, critic, grads);
        }
    }
    (critic, opt, read(loss_sum) / batches.max(1) as f64)
}
