//! PPO's hyperparameters and their ranges.

use serde::{Deserialize, Serialize};

use crate::error::RlError;

/// PPO hyperparameters (`[ppo]` in a run config). Defaults are the paper's table
/// ("Hyperparameters for the PPO in Mushroom-RL") where it gives one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Env steps collected per fit (default: 42 000 = horizon 1400 × 30; paper).
    pub steps_per_fit: usize,
    /// Parallel envs; `steps_per_fit` must be a multiple (default: 30, one episode each; ours).
    pub num_envs: usize,
    /// Worker threads for the envs, 0 = all cores (default: 0). Results do not depend on it.
    pub env_threads: usize,
    /// Hidden layers of the actor (default: [128, 128]; paper).
    pub actor_hidden: Vec<usize>,
    /// Hidden layers of the critic (default: [256, 256]; paper).
    pub critic_hidden: Vec<usize>,
    /// Initial policy standard deviation (default: 1.0; paper "std0").
    pub std0: f64,
    /// Gain of the actor's orthogonal output layer (default: 0.01; CleanRL). A residual PPO run
    /// config defaults to 0 instead (the residual mean starts at exactly zero; the run's
    /// config.toml records it).
    pub actor_out_gain: f64,
    /// Adam learning rate of the actor (default: 1e-4; paper).
    pub lr_actor: f64,
    /// Adam learning rate of the critic (default: 3e-4; paper).
    pub lr_critic: f64,
    /// Actor minibatch size (default: 256; paper).
    pub batch_actor: usize,
    /// Critic minibatch size (default: 256; paper).
    pub batch_critic: usize,
    /// Actor epochs per fit (default: 2; paper).
    pub epochs_actor: usize,
    /// Critic epochs per fit (default: 10; Mushroom-RL's PPO example).
    pub epochs_critic: usize,
    /// Discount γ (default: 0.997; paper).
    pub gamma: f64,
    /// GAE λ (default: 0.95; Schulman et al. 2016, Mushroom-RL's default).
    pub lambda: f64,
    /// Clipping ε of the surrogate (default: 0.2; Schulman et al. 2017).
    pub clip: f64,
    /// Entropy bonus coefficient (default: 0.0; CleanRL's continuous default).
    pub ent_coef: f64,
    /// Per-parameter gradient-norm clipping of both networks, 0 = off (default: 0.5; CleanRL's
    /// max_grad_norm, applied per tensor by burn's clipping).
    pub max_grad_norm: f64,
    /// Normalise advantages per minibatch (default: true; CleanRL, SB3).
    pub normalize_advantages: bool,
    /// Rewards are multiplied by this before GAE and the critic; the logged returns stay raw
    /// (default: 1.0, raw rewards as in Mushroom-RL's PPO, the paper's). With the puck task's
    /// −1000 table penalty next to a distance term below 4, raw returns reach −4·10⁴ and the
    /// critic's loss 10⁶; 1e-3 brings both to order one. The actor does not see the scale
    /// (advantages are normalised per minibatch); the critic's Adam steps are scale-free too,
    /// but its output layer has to grow to the returns' size, which the scale spares it.
    pub reward_scale: f64,
    /// Run the actor's and the critic's epochs concurrently, one per core (default: true; ours).
    /// They are independent given the rollout, so the numbers are the same bits either way.
    pub concurrent_update: bool,
    /// PPO learns σ (default: true); false keeps it at `std0`. Not a key of its own: set from
    /// the method (`cep_ppo_policy_sigma_fixed` freezes it).
    #[serde(skip)]
    pub learn_std: bool,
    /// The env's action is the sample a_H followed by the policy's log σ, so that the
    /// composer uses the policy's own Σ_H (`cep_ppo_policy_sigma*`); the actor then has half
    /// the env's action dimension. Not a key of its own: set from the method.
    #[serde(skip)]
    pub std_in_action: bool,
    /// The last half of the actor's output is a log σ_H head whose zero means this σ_H
    /// (`cep_ppo_learned`'s `sigma_h0`): each fit then logs the deterministic policy's σ_H,
    /// σ_H0 · exp(the head's mean), as the named scalar `policy_sigma_h` (for the policy-σ
    /// kinds, σ itself). Not a key of its own: set from the method.
    #[serde(skip)]
    pub sigma_head0: Option<f64>,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            steps_per_fit: 42_000,
            num_envs: 30,
            env_threads: 0,
            actor_hidden: vec![128, 128],
            critic_hidden: vec![256, 256],
            std0: 1.0,
            actor_out_gain: 0.01,
            lr_actor: 1e-4,
            lr_critic: 3e-4,
            batch_actor: 256,
            batch_critic: 256,
            epochs_actor: 2,
            epochs_critic: 10,
            gamma: 0.997,
            lambda: 0.95,
            clip: 0.2,
            ent_coef: 0.0,
            max_grad_norm: 0.5,
            normalize_advantages: true,
            reward_scale: 1.0,
            concurrent_update: true,
            learn_std: true,
            std_in_action: false,
            sigma_head0: None,
        }
    }
}

impl PpoConfig {
    /// Checks every key against its range.
    pub fn validate(&self) -> Result<(), RlError> {
        let err = |key, reason: String| Err(RlError::Config { key, reason });
        let positive = [
            ("steps_per_fit", self.steps_per_fit),
            ("num_envs", self.num_envs),
            ("batch_actor", self.batch_actor),
            ("batch_critic", self.batch_critic),
        ];
        for (key, v) in positive {
            if v == 0 {
                return err(key, "must be at least 1".into());
            }
        }
        if !self.steps_per_fit.is_multiple_of(self.num_envs) {
            return err(
                "steps_per_fit",
                format!("must be a multiple of num_envs = {}", self.num_envs),
            );
        }
        for (key, v, lo, hi) in [
            ("std0", self.std0, 0.0, f64::INFINITY),
            ("lr_actor", self.lr_actor, 0.0, 1.0),
            ("lr_critic", self.lr_critic, 0.0, 1.0),
            ("clip", self.clip, 0.0, 1.0),
            ("reward_scale", self.reward_scale, 0.0, f64::INFINITY),
        ] {
            if !(v.is_finite() && v > lo && v <= hi) {
                return err(key, format!("{v} is outside ({lo}, {hi}]"));
            }
        }
        for (key, v) in [("gamma", self.gamma), ("lambda", self.lambda)] {
            if !(0.0..=1.0).contains(&v) {
                return err(key, format!("{v} is outside [0, 1]"));
            }
        }
        for (key, v) in [
            ("ent_coef", self.ent_coef),
            ("max_grad_norm", self.max_grad_norm),
            ("actor_out_gain", self.actor_out_gain),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return err(key, format!("{v} must be a finite number >= 0"));
            }
        }
        if self.actor_hidden.contains(&0) || self.critic_hidden.contains(&0) {
            return err(
                "actor_hidden",
                "hidden layers need at least one unit".into(),
            );
        }
        Ok(())
    }
}
