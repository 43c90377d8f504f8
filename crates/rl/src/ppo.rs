//! PPO (Schulman et al. 2017) on burn, read top to bottom: collect a rollout of `steps_per_fit`
//! env steps over N parallel envs → advantages by GAE → actor and critic updates.
//! Bootstraps with V(s') on truncation, not on termination (Stable-Baselines3, not CleanRL).

use std::time::Instant;

use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use env::{Env, VecEnv};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::gae::{Transition, gae};
use crate::policy::{Actor, Critic, clipped_surrogate, entropy, log_prob};
use crate::stats::StepStats;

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
    /// Gain of the actor's orthogonal output layer (default: 0.01; CleanRL). Residual PPO uses
    /// 0: its residual mean starts at exactly zero.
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
        }
    }
}

/// Why training stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RlError {
    /// A config value is out of range.
    #[error("invalid ppo config `{key}`: {reason}")]
    Config {
        /// The key.
        key: &'static str,
        /// What is wrong and what is accepted.
        reason: String,
    },
    /// NaN or inf appeared; nothing from the poisoned step was kept.
    #[error("non-finite {what} at fit {fit}: {value}")]
    NonFinite {
        /// Where it appeared (a loss, a parameter, an observation).
        what: &'static str,
        /// Fit index.
        fit: usize,
        /// The value.
        value: f64,
    },
    /// The env refused an action.
    #[error("env step failed: {0}")]
    Env(String),
    /// A checkpoint cannot be taken or read.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
}

/// Everything a learner needs to continue exactly: both networks, both optimisers' states and
/// the counters. The learner's random streams are derived from (seed, fit), so no RNG state is
/// stored.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// The run's seed.
    pub seed: u64,
    /// Fits completed.
    pub fit: usize,
    /// Env steps so far.
    pub env_steps: usize,
    actor: Vec<u8>,
    critic: Vec<u8>,
    actor_opt: Vec<u8>,
    critic_opt: Vec<u8>,
}

const CHECKPOINT_MAGIC: &[u8; 8] = b"CEPRLCK1";

impl Checkpoint {
    /// One self-describing byte blob: magic, counters, then four length-prefixed parts.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = CHECKPOINT_MAGIC.to_vec();
        for v in [self.seed, self.fit as u64, self.env_steps as u64] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for part in [&self.actor, &self.critic, &self.actor_opt, &self.critic_opt] {
            out.extend_from_slice(&(part.len() as u64).to_le_bytes());
            out.extend_from_slice(part);
        }
        out
    }

    /// Parses [`Checkpoint::to_bytes`]; a truncated or foreign blob is an error, never a panic.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, RlError> {
        let bad = |why: &str| RlError::Checkpoint(format!("not a cep-rl checkpoint: {why}"));
        if bytes.get(..8) != Some(CHECKPOINT_MAGIC.as_slice()) {
            return Err(bad("wrong magic bytes"));
        }
        let mut at = 8;
        let mut word = || -> Result<u64, RlError> {
            let w = bytes
                .get(at..at + 8)
                .ok_or_else(|| bad("truncated header"))?;
            at += 8;
            Ok(u64::from_le_bytes(w.try_into().expect("8 bytes")))
        };
        let (seed, fit, env_steps) = (word()?, word()? as usize, word()? as usize);
        let mut parts = Vec::new();
        for _ in 0..4 {
            let len = bytes
                .get(at..at + 8)
                .ok_or_else(|| bad("truncated part length"))?;
            let len = u64::from_le_bytes(len.try_into().expect("8 bytes")) as usize;
            at += 8;
            let part = bytes
                .get(at..at.saturating_add(len))
                .ok_or_else(|| bad("truncated part"))?;
            parts.push(part.to_vec());
            at += len;
        }
        if at != bytes.len() {
            return Err(bad("trailing bytes"));
        }
        let critic_opt = parts.pop().expect("4 parts");
        let actor_opt = parts.pop().expect("4 parts");
        let critic = parts.pop().expect("4 parts");
        let actor = parts.pop().expect("4 parts");
        Ok(Self {
            seed,
            fit,
            env_steps,
            actor,
            critic,
            actor_opt,
            critic_opt,
        })
    }
}

/// The seed of stream `stream` of fit `fit` (SplitMix64 finaliser over the mixed inputs).
fn stream_seed(seed: u64, fit: usize, stream: u64) -> u64 {
    let mut z = seed
        ^ (fit as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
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

/// What one fit measured (the train crate logs these under CleanRL's names).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct FitMetrics {
    /// Fit index, from 0.
    pub fit: usize,
    /// Env steps so far, this fit included.
    pub env_steps: usize,
    /// Episodes that ended during this fit.
    pub episodes: usize,
    /// Mean undiscounted return of those episodes.
    pub episodic_return: f64,
    /// Mean discounted return (γ of the config).
    pub discounted_return: f64,
    /// Mean collisions per episode.
    pub collisions_per_episode: f64,
    /// Mean final task distance (PuckHit: puck to target, m); NaN when the env has none.
    pub final_distance: f64,
    /// Mean clipped-surrogate loss.
    pub policy_loss: f64,
    /// Mean critic loss, mean((V - R)²).
    pub value_loss: f64,
    /// Policy entropy after the update.
    pub entropy: f64,
    /// Mean approximate KL, mean((ρ - 1) - log ρ) (CleanRL).
    pub approx_kl: f64,
    /// Fraction of samples whose ratio was clipped.
    pub clip_fraction: f64,
    /// 1 - Var(R - V) / Var(R) over the fit's data.
    pub explained_variance: f64,
    /// Mean of the policy's σ over action dimensions.
    pub mean_std: f64,
    /// Mean σ_H of the composed actions (learned Σ_H); NaN for the other methods.
    pub mean_sigma_h: f64,
    /// Env steps per second over the whole fit.
    pub steps_per_second: f64,
    /// Wall seconds: stepping the envs (physics and composers, in parallel).
    pub env_seconds: f64,
    /// CPU seconds summed over envs inside composers.
    pub composer_cpu_seconds: f64,
    /// CPU seconds summed over envs inside the physics.
    pub physics_cpu_seconds: f64,
    /// Wall seconds of policy inference during the rollout.
    pub inference_seconds: f64,
    /// Wall seconds of the actor and critic updates.
    pub update_seconds: f64,
}

/// Running statistics of each env's current episode.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Episode {
    ret: f64,
    discounted: f64,
    discount: f64,
    collisions: usize,
}

/// A PPO learner over `VecEnv<E>`.
pub struct Ppo<E: Env + Send + 'static> {
    cfg: PpoConfig,
    venv: VecEnv<E>,
    actor: Actor,
    critic: Critic,
    actor_opt: ModuleOptimizer,
    critic_opt: ModuleOptimizer,
    rng: StdRng,
    seed: u64,
    device: Device,
    obs: Vec<f64>,
    episodes: Vec<Episode>,
    fit: usize,
    env_steps: usize,
}

fn to_f32(xs: &[f64]) -> Vec<f32> {
    xs.iter().map(|&x| x as f32).collect()
}

fn check_finite(what: &'static str, fit: usize, xs: &[f64]) -> Result<(), RlError> {
    match xs.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(RlError::NonFinite { what, fit, value }),
        None => Ok(()),
    }
}

impl<E: Env + Send + 'static> Ppo<E>
where
    E::Info: StepStats,
{
    /// A learner over `envs` (`cfg.num_envs` of them), everything seeded from `seed`: network
    /// initialisation, action noise, minibatch shuffling and env i's resets (seed + i).
    pub fn new(envs: Vec<E>, cfg: PpoConfig, seed: u64) -> Result<Self, RlError> {
        cfg.validate()?;
        if envs.len() != cfg.num_envs {
            return Err(RlError::Config {
                key: "num_envs",
                reason: format!("{} envs given, config says {}", envs.len(), cfg.num_envs),
            });
        }
        let device = Device::flex().autodiff();
        let mut rng = StdRng::seed_from_u64(seed);
        let obs_dim = envs[0].observation_space().dim();
        let act_dim = envs[0].action_space().dim();
        let actor = Actor::new(
            obs_dim,
            &cfg.actor_hidden,
            act_dim,
            cfg.std0,
            cfg.actor_out_gain,
            &mut rng,
            &device,
        );
        let critic = Critic::new(obs_dim, &cfg.critic_hidden, &mut rng, &device);
        let clipping = (cfg.max_grad_norm > 0.0).then_some(
            burn::grad_clipping::GradientClippingConfig::Norm(cfg.max_grad_norm as f32),
        );
        let adam = || {
            AdamConfig::new()
                .with_epsilon(1e-8)
                .with_grad_clipping(clipping.clone())
                .init()
        };
        let mut venv =
            VecEnv::new(envs, cfg.env_threads).map_err(|e| RlError::Env(e.to_string()))?;
        let obs = venv.reset(seed.wrapping_mul(1_000_003));
        let episodes = vec![
            Episode {
                discount: 1.0,
                ..Episode::default()
            };
            cfg.num_envs
        ];
        Ok(Self {
            actor_opt: adam(),
            critic_opt: adam(),
            cfg,
            venv,
            actor,
            critic,
            rng,
            seed,
            device,
            obs,
            episodes,
            fit: 0,
            env_steps: 0,
        })
    }

    /// The config.
    pub fn config(&self) -> &PpoConfig {
        &self.cfg
    }

    /// The actor.
    pub fn actor(&self) -> &Actor {
        &self.actor
    }

    /// Behavioural cloning before PPO (`bc_ppo`): fits the actor's mean to `actions` at `obs`
    /// (row-major, e.g. from [`roll_out`](crate::roll_out) of the prior) and returns the loss of
    /// each epoch.
    pub fn clone_policy(
        &mut self,
        obs: &[f64],
        actions: &[f64],
        cfg: &crate::bc::BcConfig,
        seed: u64,
    ) -> Result<Vec<f64>, RlError> {
        let obs_dim = self.venv.obs_dim();
        let (actor, losses) = crate::bc::behaviour_clone(
            self.actor.clone(),
            obs,
            actions,
            obs_dim,
            cfg,
            seed,
            &self.device,
        )?;
        self.actor = actor;
        Ok(losses)
    }

    /// The burn device the networks live on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Every env is at the start of an episode (true between fits when `steps_per_fit` is a
    /// multiple of `num_envs` × the episode length, as the paper's 42 000 = 30 × 1400).
    pub fn at_episode_boundary(&self) -> bool {
        let fresh = Episode {
            discount: 1.0,
            ..Episode::default()
        };
        self.episodes.iter().all(|e| *e == fresh)
    }

    /// The learner's state between fits. Only at an episode boundary: the envs' state is then
    /// fixed by the per-fit reset seeds, so resuming reproduces the uninterrupted run.
    pub fn checkpoint(&self) -> Result<Checkpoint, RlError> {
        if !self.at_episode_boundary() {
            return Err(RlError::Checkpoint(format!(
                "envs are mid-episode after fit {}: choose steps_per_fit as a multiple of num_envs × episode length",
                self.fit
            )));
        }
        let err = |e: burn::store::RecordError| RlError::Checkpoint(e.to_string());
        Ok(Checkpoint {
            seed: self.seed,
            fit: self.fit,
            env_steps: self.env_steps,
            actor: self
                .actor
                .clone()
                .into_record()
                .into_bytes()
                .map_err(err)?
                .to_vec(),
            critic: self
                .critic
                .clone()
                .into_record()
                .into_bytes()
                .map_err(err)?
                .to_vec(),
            actor_opt: self.actor_opt.into_bytes().map_err(err)?.to_vec(),
            critic_opt: self.critic_opt.into_bytes().map_err(err)?.to_vec(),
        })
    }

    /// Continues from `ckpt`, taken from a learner with the same config and seed.
    pub fn restore(&mut self, ckpt: &Checkpoint) -> Result<(), RlError> {
        if ckpt.seed != self.seed {
            return Err(RlError::Checkpoint(format!(
                "checkpoint seed {} differs from this run's {}",
                ckpt.seed, self.seed
            )));
        }
        let err = |e: burn::store::RecordError| RlError::Checkpoint(e.to_string());
        let bytes = |v: &[u8]| burn::tensor::Bytes::from_bytes_vec(v.to_vec());
        let record = |v: &[u8]| burn::store::ModuleRecord::from_bytes(bytes(v)).map_err(err);
        self.actor = self
            .actor
            .clone()
            .try_load_record(record(&ckpt.actor)?)
            .map_err(err)?;
        self.critic = self
            .critic
            .clone()
            .try_load_record(record(&ckpt.critic)?)
            .map_err(err)?;
        self.actor_opt = self
            .actor_opt
            .clone()
            .from_bytes(bytes(&ckpt.actor_opt))
            .map_err(err)?;
        self.critic_opt = self
            .critic_opt
            .clone()
            .from_bytes(bytes(&ckpt.critic_opt))
            .map_err(err)?;
        self.fit = ckpt.fit;
        self.env_steps = ckpt.env_steps;
        Ok(())
    }

    /// Collects one rollout and updates actor and critic: one PPO iteration.
    ///
    /// Fit k draws its action noise and minibatch order from a stream seeded by (seed, k), and,
    /// when every env is at an episode boundary, resets env i with a seed from (seed, k, i).
    pub fn fit(&mut self) -> Result<FitMetrics, RlError> {
        let start = Instant::now();
        self.rng = StdRng::seed_from_u64(stream_seed(self.seed, self.fit, 0));
        if self.at_episode_boundary() {
            self.obs = self.venv.reset(stream_seed(self.seed, self.fit, 1));
        }
        let cfg = self.cfg.clone();
        let (n, t_max) = (cfg.num_envs, cfg.steps_per_fit / cfg.num_envs);
        let obs_dim = self.venv.obs_dim();
        let act_dim = self.venv.act_dim();
        let mut m = FitMetrics {
            fit: self.fit,
            ..FitMetrics::default()
        };

        // ---- collect: batched burn inference without autodiff, actions from our RNG ----
        // (benches/inference.rs: 30 observations through both networks take ~580 µs in burn's
        // flex backend against ~860 µs for the plain-Rust forward, equal at batch 1.)
        let inner = Device::flex();
        let (actor_v, critic_v) = (self.actor.valid(), self.critic.valid());
        let run = |net: &crate::policy::Mlp, x: &[f32], rows: usize| -> Vec<f32> {
            let t = Tensor::<2>::from_data(TensorData::new(x.to_vec(), [rows, obs_dim]), &inner);
            net.forward(t).into_data().try_to_vec::<f32>().expect("f32")
        };
        let log_std = self.actor.log_std_values();
        let std: Vec<f64> = log_std.iter().map(|l| l.exp()).collect();
        let mut obs_buf = Vec::with_capacity(t_max * n * obs_dim);
        let mut act_buf = Vec::with_capacity(t_max * n * act_dim);
        let mut logp_buf = Vec::with_capacity(t_max * n);
        let mut transitions: Vec<Vec<Transition>> = vec![Vec::with_capacity(t_max); n];
        let (mut sigma_sum, mut sigma_count) = (0.0, 0usize);
        let (mut ret_sum, mut disc_sum, mut coll_sum, mut dist_sum, mut dist_count) =
            (0.0, 0.0, 0usize, 0.0, 0usize);
        for _ in 0..t_max {
            check_finite("observation", self.fit, &self.obs)?;
            let t0 = Instant::now();
            let x = to_f32(&self.obs);
            let mu = run(&actor_v.mean, &x, n);
            let values = run(&critic_v.value, &x, n);
            m.inference_seconds += t0.elapsed().as_secs_f64();
            let mut actions = Vec::with_capacity(n * act_dim);
            let mut logps = Vec::with_capacity(n);
            for i in 0..n {
                let mut lp = 0.0;
                for j in 0..act_dim {
                    let eps: f64 = StandardNormal.sample(&mut self.rng);
                    actions.push(mu[i * act_dim + j] as f64 + std[j] * eps);
                    lp += -0.5 * eps * eps - log_std[j] - 0.5 * (2.0 * std::f64::consts::PI).ln();
                }
                logps.push(lp);
            }
            let t1 = Instant::now();
            let step = self
                .venv
                .step(&actions)
                .map_err(|e| RlError::Env(e.to_string()))?;
            m.env_seconds += t1.elapsed().as_secs_f64();

            // V(s') for bootstrapping: the next observation, or the final one on truncation.
            let t2 = Instant::now();
            let next_values = run(&critic_v.value, &to_f32(&step.obs), n);
            let finals: Vec<f32> = step
                .final_obs
                .iter()
                .flatten()
                .flat_map(|o| to_f32(o))
                .collect();
            let mut final_iter = if finals.is_empty() {
                Vec::new()
            } else {
                run(&critic_v.value, &finals, finals.len() / obs_dim)
            }
            .into_iter();
            let final_values: Vec<Option<f32>> = step
                .final_obs
                .iter()
                .map(|f| f.as_ref().and_then(|_| final_iter.next()))
                .collect();
            m.inference_seconds += t2.elapsed().as_secs_f64();
            for i in 0..n {
                let info = &step.infos[i];
                if let Some((c, p)) = info.timings() {
                    m.composer_cpu_seconds += c;
                    m.physics_cpu_seconds += p;
                }
                if let Some(s) = info.sigma_h() {
                    sigma_sum += s;
                    sigma_count += 1;
                }
                let reward = step.rewards[i] * cfg.reward_scale;
                let ended = step.terminated[i] || step.truncated[i];
                transitions[i].push(Transition {
                    reward,
                    value: values[i] as f64,
                    next_value: final_values[i].unwrap_or(next_values[i]) as f64,
                    terminated: step.terminated[i],
                    episode_end: ended,
                });
                let ep = &mut self.episodes[i];
                ep.ret += step.rewards[i];
                ep.discounted += ep.discount * step.rewards[i];
                ep.discount *= cfg.gamma;
                ep.collisions += usize::from(info.collision());
                if ended {
                    m.episodes += 1;
                    ret_sum += ep.ret;
                    disc_sum += ep.discounted;
                    coll_sum += ep.collisions;
                    if let Some(d) = info.distance() {
                        dist_sum += d;
                        dist_count += 1;
                    }
                    *ep = Episode {
                        discount: 1.0,
                        ..Episode::default()
                    };
                }
            }
            obs_buf.extend(x);
            act_buf.extend(actions.iter().map(|&a| a as f32));
            logp_buf.extend(logps);
            self.obs = step.obs;
        }
        self.env_steps += t_max * n;
        m.mean_sigma_h = if sigma_count > 0 {
            sigma_sum / sigma_count as f64
        } else {
            f64::NAN
        };
        m.env_steps = self.env_steps;
        let episodes = m.episodes.max(1) as f64;
        m.episodic_return = if m.episodes > 0 {
            ret_sum / episodes
        } else {
            f64::NAN
        };
        m.discounted_return = if m.episodes > 0 {
            disc_sum / episodes
        } else {
            f64::NAN
        };
        m.collisions_per_episode = if m.episodes > 0 {
            coll_sum as f64 / episodes
        } else {
            f64::NAN
        };
        m.final_distance = if dist_count > 0 {
            dist_sum / dist_count as f64
        } else {
            f64::NAN
        };

        // ---- advantages: GAE per env, flattened time-major like the buffers ----
        let mut adv = vec![0.0; t_max * n];
        let mut ret = vec![0.0; t_max * n];
        let mut val = vec![0.0; t_max * n];
        for (i, tr) in transitions.iter().enumerate() {
            let (a, r) = gae(tr, cfg.gamma, cfg.lambda);
            for t in 0..t_max {
                adv[t * n + i] = a[t];
                ret[t * n + i] = r[t];
                val[t * n + i] = tr[t].value;
            }
        }
        check_finite("advantage", self.fit, &adv)?;
        let var = |xs: &[f64]| {
            let mean = xs.iter().sum::<f64>() / xs.len() as f64;
            xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64
        };
        let resid: Vec<f64> = ret.iter().zip(&val).map(|(r, v)| r - v).collect();
        let var_ret = var(&ret);
        m.explained_variance = if var_ret > 0.0 {
            1.0 - var(&resid) / var_ret
        } else {
            f64::NAN
        };

        // ---- update: actor epochs on the clipped surrogate, then critic epochs on the targets ----
        let t3 = Instant::now();
        let total = t_max * n;
        let (mut pl_sum, mut kl_sum, mut cf_sum, mut batches) = (0.0, 0.0, 0.0, 0usize);
        let mut actor = self.actor.clone();
        let mut actor_opt = self.actor_opt.clone();
        let mut indices: Vec<usize> = (0..total).collect();
        for _ in 0..cfg.epochs_actor {
            indices.shuffle(&mut self.rng);
            for mb in indices.chunks(cfg.batch_actor) {
                let b = mb.len();
                let gather = |buf: &[f32], d: usize| {
                    mb.iter()
                        .flat_map(|&k| buf[k * d..(k + 1) * d].iter().copied())
                        .collect::<Vec<f32>>()
                };
                let x = Tensor::<2>::from_data(
                    TensorData::new(gather(&obs_buf, obs_dim), [b, obs_dim]),
                    &self.device,
                );
                let a = Tensor::<2>::from_data(
                    TensorData::new(gather(&act_buf, act_dim), [b, act_dim]),
                    &self.device,
                );
                let old: Vec<f32> = mb.iter().map(|&k| logp_buf[k] as f32).collect();
                let mut mb_adv: Vec<f64> = mb.iter().map(|&k| adv[k]).collect();
                if cfg.normalize_advantages && b > 1 {
                    let mean = mb_adv.iter().sum::<f64>() / b as f64;
                    let std =
                        (mb_adv.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / b as f64).sqrt();
                    mb_adv
                        .iter_mut()
                        .for_each(|v| *v = (*v - mean) / (std + 1e-8));
                }
                let old = Tensor::<1>::from_data(TensorData::new(old, [b]), &self.device);
                let adv_t =
                    Tensor::<1>::from_data(TensorData::new(to_f32(&mb_adv), [b]), &self.device);
                let new = log_prob(actor.mean.forward(x), actor.log_std.val(), a);
                let log_ratio = new.clone() - old.clone();
                let surrogate = clipped_surrogate(new, old, adv_t, cfg.clip);
                let loss =
                    surrogate.clone() - entropy(actor.log_std.val()).mul_scalar(cfg.ent_coef);
                let loss_value: f64 = surrogate.clone().into_scalar::<f32>() as f64;
                if !loss_value.is_finite() {
                    return Err(RlError::NonFinite {
                        what: "policy loss",
                        fit: self.fit,
                        value: loss_value,
                    });
                }
                let lr = log_ratio
                    .detach()
                    .into_data()
                    .try_to_vec::<f32>()
                    .expect("f32");
                kl_sum += lr
                    .iter()
                    .map(|&l| (l as f64).exp_m1() - l as f64)
                    .sum::<f64>()
                    / b as f64;
                cf_sum += lr
                    .iter()
                    .filter(|&&l| ((l as f64).exp() - 1.0).abs() > cfg.clip)
                    .count() as f64
                    / b as f64;
                pl_sum += loss_value;
                batches += 1;
                let grads = GradientsParams::from_grads(loss.backward(), &actor);
                actor = actor_opt.step(cfg.lr_actor, actor, grads);
            }
        }
        let mut critic = self.critic.clone();
        let mut critic_opt = self.critic_opt.clone();
        let (mut vl_sum, mut vbatches) = (0.0, 0usize);
        for _ in 0..cfg.epochs_critic {
            indices.shuffle(&mut self.rng);
            for mb in indices.chunks(cfg.batch_critic) {
                let b = mb.len();
                let x: Vec<f32> = mb
                    .iter()
                    .flat_map(|&k| obs_buf[k * obs_dim..(k + 1) * obs_dim].iter().copied())
                    .collect();
                let x = Tensor::<2>::from_data(TensorData::new(x, [b, obs_dim]), &self.device);
                let target: Vec<f32> = mb.iter().map(|&k| ret[k] as f32).collect();
                let target = Tensor::<2>::from_data(TensorData::new(target, [b, 1]), &self.device);
                let loss = (critic.value.forward(x) - target).square().mean();
                let loss_value = loss.clone().into_scalar::<f32>() as f64;
                if !loss_value.is_finite() {
                    return Err(RlError::NonFinite {
                        what: "value loss",
                        fit: self.fit,
                        value: loss_value,
                    });
                }
                vl_sum += loss_value;
                vbatches += 1;
                let grads = GradientsParams::from_grads(loss.backward(), &critic);
                critic = critic_opt.step(cfg.lr_critic, critic, grads);
            }
        }
        // Nothing from a poisoned update is kept.
        let new_log_std = actor.log_std_values();
        check_finite("actor log-std", self.fit, &new_log_std)?;
        for (what, net) in [
            ("actor parameter", actor.mean.to_plain()),
            ("critic parameter", critic.value.to_plain()),
        ] {
            let probe = net.forward(&vec![0.0; obs_dim], 1);
            check_finite(
                what,
                self.fit,
                &probe.iter().map(|&v| v as f64).collect::<Vec<_>>(),
            )?;
        }
        self.actor = actor;
        self.critic = critic;
        self.actor_opt = actor_opt;
        self.critic_opt = critic_opt;
        m.update_seconds = t3.elapsed().as_secs_f64();
        m.policy_loss = pl_sum / batches.max(1) as f64;
        m.approx_kl = kl_sum / batches.max(1) as f64;
        m.clip_fraction = cf_sum / batches.max(1) as f64;
        m.value_loss = vl_sum / vbatches.max(1) as f64;
        m.entropy = new_log_std
            .iter()
            .map(|l| l + 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln())
            .sum();
        m.mean_std = new_log_std.iter().map(|l| l.exp()).sum::<f64>() / act_dim as f64;
        m.steps_per_second = total as f64 / start.elapsed().as_secs_f64();
        self.fit += 1;
        Ok(m)
    }
}
