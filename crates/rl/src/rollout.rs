//! One fit's transitions and their advantages: what `collect` gathers and `advantages` turns
//! into the update's [`UpdateBatch`].
//!
//! The rollout stores observations, not values: the critic runs once over the whole rollout
//! after it (one large batched forward instead of two small ones per step), and V(s_{t+1}) is
//! the value of the next row of the same env, or of the final observation on truncation.

use burn::prelude::*;

use crate::gae::{Transition, gae};
use crate::policy::Mlp;
use crate::update::UpdateBatch;

/// One fit's transitions, time-major: row `t * envs + i` is env i at step t.
#[derive(Debug, Clone, Default)]
pub(crate) struct Rollout {
    /// Parallel envs.
    pub envs: usize,
    /// Observations s_t, `[rows, obs_dim]`.
    pub obs: Vec<f32>,
    /// Actions a_H, `[rows, act_dim]`.
    pub actions: Vec<f32>,
    /// log π_old(a_H | s_t).
    pub log_probs: Vec<f32>,
    /// Rewards, already scaled by `reward_scale`.
    pub rewards: Vec<f64>,
    /// The MDP ended at this row (no bootstrap).
    pub terminated: Vec<bool>,
    /// The episode ended at this row (terminated or truncated).
    pub ended: Vec<bool>,
    /// The final observation of every truncated row, by row.
    pub finals: Vec<(usize, Vec<f32>)>,
    /// The observations after the last step, `[envs, obs_dim]`.
    pub last_obs: Vec<f32>,
    /// Observation width.
    pub obs_dim: usize,
    /// Action width.
    pub act_dim: usize,
}

impl Rollout {
    /// An empty rollout with room for `steps` steps of `envs` envs.
    pub fn with_capacity(envs: usize, steps: usize, obs_dim: usize, act_dim: usize) -> Self {
        let rows = steps * envs;
        Self {
            envs,
            obs: Vec::with_capacity(rows * obs_dim),
            actions: Vec::with_capacity(rows * act_dim),
            log_probs: Vec::with_capacity(rows),
            rewards: Vec::with_capacity(rows),
            terminated: Vec::with_capacity(rows),
            ended: Vec::with_capacity(rows),
            finals: Vec::new(),
            last_obs: Vec::new(),
            obs_dim,
            act_dim,
        }
    }
}

/// Rows per critic forward when valuing a rollout (bounds the activations' memory).
const VALUE_CHUNK: usize = 8192;

/// V(s) of every row of `obs` (row-major `[rows, obs_dim]`), without autodiff.
pub(crate) fn values(critic: &Mlp, obs: &[f32], obs_dim: usize, device: &Device) -> Vec<f32> {
    obs.chunks(VALUE_CHUNK * obs_dim)
        .flat_map(|chunk| {
            let rows = chunk.len() / obs_dim;
            let x =
                Tensor::<2>::from_data(TensorData::new(chunk.to_vec(), [rows, obs_dim]), device);
            critic
                .forward(x)
                .into_data()
                .try_to_vec::<f32>()
                .expect("f32 values")
        })
        .collect()
}

/// GAE advantages and value targets of `rollout` under the critic `value` (on a device without
/// autodiff), as the update's batch; also returns the explained variance 1 - Var(R - V) / Var(R).
pub(crate) fn advantages(
    rollout: Rollout,
    value: &Mlp,
    gamma: f64,
    lambda: f64,
    device: &Device,
) -> (UpdateBatch, f64) {
    let (n, d) = (rollout.envs, rollout.obs_dim);
    let rows = rollout.log_probs.len();
    let steps = rows / n;
    let v = values(value, &rollout.obs, d, device);
    let v_last = values(value, &rollout.last_obs, d, device);
    let final_obs: Vec<f32> = rollout.finals.iter().flat_map(|(_, o)| o.clone()).collect();
    let v_final = values(value, &final_obs, d, device);
    let mut next = vec![0.0f32; rows];
    for row in 0..rows {
        next[row] = if row + n < rows {
            v[row + n]
        } else {
            v_last[row % n]
        };
    }
    for ((row, _), &vf) in rollout.finals.iter().zip(&v_final) {
        next[*row] = vf;
    }
    let mut adv = vec![0.0f32; rows];
    let mut ret = vec![0.0f32; rows];
    let mut transitions = Vec::with_capacity(steps);
    for i in 0..n {
        transitions.clear();
        transitions.extend((0..steps).map(|t| {
            let row = t * n + i;
            Transition {
                reward: rollout.rewards[row],
                value: v[row] as f64,
                next_value: next[row] as f64,
                terminated: rollout.terminated[row],
                episode_end: rollout.ended[row],
            }
        }));
        let (a, r) = gae(&transitions, gamma, lambda);
        for t in 0..steps {
            adv[t * n + i] = a[t] as f32;
            ret[t * n + i] = r[t] as f32;
        }
    }
    let var = |xs: &mut dyn Iterator<Item = f64>| {
        let xs: Vec<f64> = xs.collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64
    };
    let var_ret = var(&mut ret.iter().map(|&r| r as f64));
    let var_resid = var(&mut ret.iter().zip(&v).map(|(&r, &v)| r as f64 - v as f64));
    let explained_variance = if var_ret > 0.0 {
        1.0 - var_resid / var_ret
    } else {
        f64::NAN
    };
    let batch = UpdateBatch {
        obs: rollout.obs,
        actions: rollout.actions,
        log_probs: rollout.log_probs,
        advantages: adv,
        returns: ret,
        obs_dim: d,
        act_dim: rollout.act_dim,
    };
    (batch, explained_variance)
}
