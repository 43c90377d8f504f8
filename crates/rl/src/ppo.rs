//! PPO (Schulman et al. 2017) on burn, read top to bottom: collect a rollout of `steps_per_fit`
//! env steps over N parallel envs → advantages by GAE → actor and critic updates.
//! Bootstraps with V(s') on truncation, not on termination (Stable-Baselines3, not CleanRL).

use std::time::Instant;

use burn::optim::AdamConfig;
use burn::prelude::*;
use env::{Env, VecEnv};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

use crate::checkpoint::Checkpoint;
use crate::composer::ComposerTotals;
use crate::config::PpoConfig;
use crate::error::RlError;
use crate::metrics::{EpisodeStatistics, FitMetrics};
use crate::policy::{Actor, Critic};
use crate::rollout::{Rollout, advantages};
use crate::update::{ActorCritic, UpdateSeeds, update_then};
use env::{CollisionRecord, StepStats};

/// The seed of stream `stream` of fit `fit` (SplitMix64 finaliser over the mixed inputs).
fn stream_seed(seed: u64, fit: usize, stream: u64) -> u64 {
    let mut z = seed
        ^ (fit as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A PPO learner over `VecEnv<E>`.
pub struct Ppo<E: Env + Send + 'static> {
    cfg: PpoConfig,
    envs: Envs<E>,
    learner: ActorCritic,
    seed: u64,
    device: Device,
    fit: usize,
    env_steps: usize,
    /// The fits the run will make ([`crate::Learner::plan`]): fit k < `planned` − 1 collects
    /// fit k + 1's rollout while its critic's update finishes.
    planned: usize,
    /// Fit k + 1's rollout, collected during fit k's critic update.
    next: Option<Prefetched>,
}

/// What the rollout side of PPO keeps between fits: the envs, their observations and episode
/// statistics so far.
struct Envs<E: Env + Send + 'static> {
    venv: VecEnv<E>,
    obs: Vec<f64>,
    episodes: EpisodeStatistics,
    /// Each env's composer totals at the end of the last rollout.
    composer_seen: Vec<ComposerTotals>,
    /// The collision steps since the last [`Ppo::take_collisions`], with their env's index,
    /// when logging them ([`Ppo::log_collisions`]).
    collisions: Option<Vec<(usize, CollisionRecord)>>,
}

/// A rollout collected ahead of its fit, with the metrics and collision steps it recorded, how
/// long it took, and whether the envs were at an episode boundary before it (what a checkpoint
/// of the fit before it is taken at).
struct Prefetched {
    rollout: Result<Rollout, RlError>,
    metrics: FitMetrics,
    collisions: Vec<(usize, CollisionRecord)>,
    seconds: f64,
    boundary_before: bool,
    /// Each env's composer totals before it: what a checkpoint of the fit before it keeps.
    composers_before: Vec<ComposerTotals>,
}

/// Each env's a_H (rows of `log_std.len()`) followed by the policy's log σ: the action of an env
/// whose composer uses the policy's own Σ_H ([`PpoConfig::std_in_action`]).
fn with_log_std(actions: &[f64], log_std: &[f64]) -> Vec<f64> {
    actions
        .chunks(log_std.len())
        .flat_map(|a| a.iter().chain(log_std).copied())
        .collect()
}

fn mean_of(xs: impl ExactSizeIterator<Item = f64>) -> f64 {
    let n = xs.len() as f64;
    xs.sum::<f64>() / n
}

fn to_f32(xs: &[f64]) -> Vec<f32> {
    xs.iter().map(|&x| x as f32).collect()
}

/// The vector env's observations `obs` (`obs_dim` per env) at step `step` of fit `fit` are
/// finite, or the error names the env, the step and the entry.
fn check_observations(fit: usize, step: usize, obs_dim: usize, obs: &[f64]) -> Result<(), RlError> {
    match obs.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(RlError::NonFiniteObservation {
            env: i / obs_dim,
            fit,
            step,
            index: i % obs_dim,
            value: obs[i],
        }),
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
        let env_dim = envs[0].action_space().dim();
        // With σ handed to the env, the env takes a_H and log σ: the actor samples the first half.
        let act_dim = if cfg.std_in_action {
            if !env_dim.is_multiple_of(2) {
                return Err(RlError::Config {
                    key: "std_in_action",
                    reason: format!(
                        "the env's action dimension {env_dim} is not a_H's and log σ's"
                    ),
                });
            }
            env_dim / 2
        } else {
            env_dim
        };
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
        let venv = VecEnv::new(envs, cfg.env_threads).map_err(RlError::Threads)?;
        let episodes = EpisodeStatistics::new(cfg.num_envs, cfg.gamma);
        let cfg_envs = cfg.num_envs;
        Ok(Self {
            learner: ActorCritic {
                actor,
                critic,
                actor_opt: adam(),
                critic_opt: adam(),
            },
            cfg,
            envs: Envs {
                venv,
                // The first fit resets the envs (each once) before its first step.
                obs: Vec::new(),
                episodes,
                composer_seen: vec![ComposerTotals::default(); cfg_envs],
                collisions: None,
            },
            seed,
            device,
            fit: 0,
            env_steps: 0,
            planned: 0,
            next: None,
        })
    }

    /// Keeps every training step's [`CollisionRecord`] (where the env reports one) for
    /// [`Ppo::take_collisions`]; nothing is kept otherwise.
    pub fn log_collisions(&mut self) {
        self.envs.collisions.get_or_insert_with(Vec::new);
    }

    /// The collision steps kept since the last call, in step order, each with its env's index.
    pub fn take_collisions(&mut self) -> Vec<(usize, CollisionRecord)> {
        self.envs
            .collisions
            .as_mut()
            .map(std::mem::take)
            .unwrap_or_default()
    }

    /// The config.
    pub fn config(&self) -> &PpoConfig {
        &self.cfg
    }

    /// The actor.
    pub fn actor(&self) -> &Actor {
        &self.learner.actor
    }

    /// Behavioural cloning before PPO (`bc_ppo`): fits the actor to `actions` at `obs`
    /// (row-major, e.g. from [`roll_out`](crate::roll_out) of the prior), by KL where the prior's
    /// `variances` are given ([`crate::behaviour_clone`]), and returns the loss of each epoch.
    pub fn clone_policy(
        &mut self,
        obs: &[f64],
        actions: &[f64],
        variances: Option<&[f64]>,
        cfg: &crate::bc::BcConfig,
        seed: u64,
    ) -> Result<Vec<f64>, RlError> {
        // A rollout collected with the actor before cloning is not this actor's.
        self.next = None;
        let obs_dim = self.envs.venv.obs_dim();
        let (actor, losses) = crate::bc::behaviour_clone(
            self.learner.actor.clone(),
            obs,
            actions,
            variances,
            obs_dim,
            cfg,
            seed,
            &self.device,
        )?;
        self.learner.actor = actor;
        Ok(losses)
    }

    /// The burn device the networks live on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Every env is at the start of an episode (true between fits when `steps_per_fit` is a
    /// multiple of `num_envs` × the episode length, as the paper's 42 000 = 30 × 1400).
    pub fn at_episode_boundary(&self) -> bool {
        match &self.next {
            Some(next) => next.boundary_before,
            None => self.envs.at_episode_boundary(),
        }
    }

    /// Makes fit k < `fits` − 1 collect fit k + 1's rollout while fit k's critic update
    /// finishes (the rollout reads only the actor, whose update is done by then). The numbers
    /// are those of fits one after the other: the same actor, envs and random streams.
    pub fn plan(&mut self, fits: usize) {
        self.planned = fits;
    }

    /// Whether the next fit's rollout is already collected (during the last fit's update).
    pub fn collected_ahead(&self) -> bool {
        self.next.is_some()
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
        let composers = match &self.next {
            Some(next) => next.composers_before.clone(),
            None => self.envs.composer_seen.clone(),
        };
        Checkpoint::take(
            &self.learner,
            self.seed,
            self.fit,
            self.env_steps,
            composers,
        )
    }

    /// Continues from `ckpt`, taken from a learner with the same config and seed.
    pub fn restore(&mut self, ckpt: &Checkpoint) -> Result<(), RlError> {
        if ckpt.seed != self.seed {
            return Err(RlError::Checkpoint(format!(
                "checkpoint seed {} differs from this run's {}",
                ckpt.seed, self.seed
            )));
        }
        self.learner = ckpt.load_into(&self.learner)?;
        self.next = None;
        self.fit = ckpt.fit;
        self.env_steps = ckpt.env_steps;
        // The composers continue their totals from the checkpoint's, so that each fit's σ_H
        // and timings, differences of two totals, round as in the uninterrupted run. (A
        // checkpoint of another env count, as one env evaluates a run's, leaves them.)
        if ckpt.composers.len() == self.envs.composer_seen.len() {
            for (i, totals) in ckpt.composers.iter().enumerate() {
                let counters = totals.counters();
                self.envs
                    .venv
                    .with_env_mut(i, |env| env.restore_counters(&counters));
            }
            self.envs.composer_seen = ckpt.composers.clone();
        }
        Ok(())
    }

    /// One PPO iteration: `collect` a rollout → its `advantages` → `update` actor and critic.
    /// With the run's length told ([`Ppo::plan`]), the next fit's rollout is collected as soon as
    /// the actor's update is done, while the critic's finishes, and this fit returns after both.
    ///
    /// Fit k draws its action noise from a stream seeded by (seed, k) and the actor's and the
    /// critic's minibatch orders from two more, and, when every env is at an episode boundary,
    /// resets env i with a seed from (seed, k, i).
    pub fn fit(&mut self) -> Result<FitMetrics, RlError> {
        let start = Instant::now();
        let (rollout, mut m, collected_before) = match self.next.take() {
            Some(next) => {
                if let Some(log) = &mut self.envs.collisions {
                    log.extend(next.collisions);
                }
                (next.rollout?, next.metrics, next.seconds)
            }
            None => {
                let mut m = FitMetrics {
                    fit: self.fit,
                    ..FitMetrics::default()
                };
                let rollout = self.envs.collect(
                    &self.learner.actor,
                    &self.cfg,
                    self.seed,
                    self.fit,
                    &mut m,
                )?;
                (rollout, m, 0.0)
            }
        };
        let rows = rollout.log_probs.len();
        let t0 = Instant::now();
        let critic = self.learner.critic.valid();
        let (batch, explained_variance) = advantages(
            rollout,
            &critic.value,
            self.cfg.gamma,
            self.cfg.lambda,
            &Device::flex(),
        );
        m.inference_seconds += t0.elapsed().as_secs_f64();
        m.explained_variance = explained_variance;
        if let Some(&value) = batch.advantages.iter().find(|v| !v.is_finite()) {
            return Err(RlError::NonFinite {
                what: "advantage",
                fit: self.fit,
                value: value as f64,
            });
        }
        let t1 = Instant::now();
        let seeds = UpdateSeeds {
            actor: stream_seed(self.seed, self.fit, 2),
            critic: stream_seed(self.seed, self.fit, 3),
        };
        // Fit k + 1's rollout, if there is one, runs once the actor's update is done, while the
        // critic's finishes.
        let (envs, cfg, seed, next_fit) = (&mut self.envs, &self.cfg, self.seed, self.fit + 1);
        let ahead = next_fit < self.planned;
        let (stats, next) = update_then(
            &mut self.learner,
            &batch,
            cfg,
            seeds,
            cfg.concurrent_update,
            self.fit,
            |actor| ahead.then(|| envs.prefetch(actor, cfg, seed, next_fit)),
        );
        // A rollout collected with an actor the failed update did not keep is not kept either
        // (the envs are then one rollout ahead: drop or restore the learner after an error).
        let stats = stats?;
        self.next = next.flatten();
        let collected_ahead = self.next.as_ref().map_or(0.0, |n| n.seconds);
        m.update_seconds = t1.elapsed().as_secs_f64() - collected_ahead;
        m.policy_loss = stats.policy_loss;
        m.approx_kl = stats.approx_kl;
        m.clip_fraction = stats.clip_fraction;
        m.value_loss = stats.value_loss;
        let log_std = self.learner.actor.log_std_values();
        m.entropy = log_std
            .iter()
            .map(|l| l + 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln())
            .sum();
        m.mean_std = log_std.iter().map(|l| l.exp()).sum::<f64>() / log_std.len() as f64;
        self.env_steps += rows;
        m.env_steps = self.env_steps;
        m.steps_per_second =
            rows as f64 / (collected_before + start.elapsed().as_secs_f64() - collected_ahead);
        self.fit += 1;
        Ok(m)
    }
}

impl<E: Env + Send + 'static> Envs<E>
where
    E::Info: StepStats,
{
    fn at_episode_boundary(&self) -> bool {
        self.episodes.at_episode_boundary()
    }

    /// Fit `fit`'s rollout ahead of its fit, with what it records kept apart.
    fn prefetch(&mut self, actor: &Actor, cfg: &PpoConfig, seed: u64, fit: usize) -> Prefetched {
        let start = Instant::now();
        let boundary_before = self.at_episode_boundary();
        let composers_before = self.composer_seen.clone();
        let kept = self.collisions.as_ref().map_or(0, Vec::len);
        let mut metrics = FitMetrics {
            fit,
            ..FitMetrics::default()
        };
        let rollout = self.collect(actor, cfg, seed, fit, &mut metrics);
        let collisions = self
            .collisions
            .as_mut()
            .map_or_else(Vec::new, |log| log.split_off(kept));
        Prefetched {
            rollout,
            metrics,
            collisions,
            seconds: start.elapsed().as_secs_f64(),
            boundary_before,
            composers_before,
        }
    }

    /// Steps the envs for `steps_per_fit / num_envs` steps with actions a_H ~ π_θ(· | s), the
    /// actor's mean computed in one batched forward per step; fills the episode statistics and
    /// timings of `m`.
    fn collect(
        &mut self,
        actor: &Actor,
        cfg: &PpoConfig,
        seed: u64,
        fit: usize,
        m: &mut FitMetrics,
    ) -> Result<Rollout, RlError> {
        let mut rng = StdRng::seed_from_u64(stream_seed(seed, fit, 0));
        if self.at_episode_boundary() {
            self.obs = self.venv.reset(stream_seed(seed, fit, 1));
        }
        let (n, steps) = (cfg.num_envs, cfg.steps_per_fit / cfg.num_envs);
        let obs_dim = self.venv.obs_dim();
        let inner = Device::flex();
        let mean = actor.valid().mean;
        let log_std = actor.log_std_values();
        let act_dim = log_std.len();
        let std: Vec<f64> = log_std.iter().map(|l| l.exp()).collect();
        let log_norm: f64 = log_std
            .iter()
            .map(|l| -l - 0.5 * (2.0 * std::f64::consts::PI).ln())
            .sum();
        let mut r = Rollout::with_capacity(n, steps, obs_dim, act_dim);
        let policy_sigma = cfg.std_in_action.then(|| mean_of(std.iter().copied()));
        let mut composers: Vec<Option<ComposerTotals>> = vec![None; n];
        for t in 0..steps {
            check_observations(fit, t, obs_dim, &self.obs)?;
            let t0 = Instant::now();
            let x = to_f32(&self.obs);
            let input = Tensor::<2>::from_data(TensorData::new(x.clone(), [n, obs_dim]), &inner);
            let mu = mean
                .forward(input)
                .into_data()
                .try_to_vec::<f32>()
                .expect("f32");
            m.inference_seconds += t0.elapsed().as_secs_f64();
            let mut actions = Vec::with_capacity(n * act_dim);
            for i in 0..n {
                let mut sq = 0.0;
                for j in 0..act_dim {
                    let eps: f64 = StandardNormal.sample(&mut rng);
                    actions.push(mu[i * act_dim + j] as f64 + std[j] * eps);
                    sq += eps * eps;
                }
                r.log_probs.push((log_norm - 0.5 * sq) as f32);
            }
            let t1 = Instant::now();
            let step = if cfg.std_in_action {
                self.venv.step(&with_log_std(&actions, &log_std))?
            } else {
                self.venv.step(&actions)?
            };
            m.env_seconds += t1.elapsed().as_secs_f64();
            for (i, info) in step.infos.iter().enumerate() {
                composers[i] = ComposerTotals::from_counters(&info.counters());
                if let (Some(log), Some(record)) = (&mut self.collisions, info.collision_record()) {
                    log.push((i, record));
                }
                let ended = step.terminated[i] || step.truncated[i];
                r.rewards.push(step.rewards[i] * cfg.reward_scale);
                r.terminated.push(step.terminated[i]);
                r.ended.push(ended);
                if let (false, Some(f)) = (step.terminated[i], &step.final_obs[i]) {
                    r.finals.push((t * n + i, to_f32(f)));
                }
                self.episodes.record(i, step.rewards[i], info, ended);
                if let Some(s0) = cfg.sigma_head0 {
                    let head = &mu[i * act_dim + act_dim / 2..(i + 1) * act_dim];
                    let (lo, hi) = crate::composer::LOG_SIGMA_H_RANGE;
                    let sigma = head
                        .iter()
                        .map(|&l| (f64::from(l) + s0.ln()).clamp(lo, hi).exp());
                    self.episodes
                        .record_scalar("policy_sigma_h", mean_of(sigma));
                } else if let Some(sigma) = policy_sigma {
                    self.episodes.record_scalar("policy_sigma_h", sigma);
                }
            }
            r.obs.extend(x);
            r.actions.extend(actions.iter().map(|&a| a as f32));
            self.obs = step.obs;
        }
        r.last_obs = to_f32(&self.obs);
        self.episodes.end_fit(m);
        let fit_totals = self.composers_since_last_fit(&composers);
        m.composer_cpu_seconds = fit_totals.compose_seconds;
        m.physics_cpu_seconds = fit_totals.physics_seconds;
        m.prior_fallbacks = fit_totals.fallbacks as f64;
        m.mean_sigma_h = if fit_totals.sigma_h_steps > 0 {
            fit_totals.sigma_h_sum / fit_totals.sigma_h_steps as f64
        } else {
            f64::NAN
        };
        Ok(r)
    }

    /// The composers keep their own totals: this fit's share is their change since the last fit
    /// (`now` holds each env's totals after its last step, `None` without a composer).
    fn composers_since_last_fit(&mut self, now: &[Option<ComposerTotals>]) -> ComposerTotals {
        let mut fit = ComposerTotals::default();
        for (seen, now) in self.composer_seen.iter_mut().zip(now) {
            if let Some(now) = now {
                fit = fit.plus(&now.since(seen));
                *seen = *now;
            }
        }
        fit
    }
}

impl<E: Env + Send + 'static> crate::Learner for Ppo<E>
where
    E::Info: StepStats,
{
    fn fit(&mut self) -> Result<FitMetrics, RlError> {
        Ppo::fit(self)
    }

    fn plan(&mut self, fits: usize) {
        Ppo::plan(self, fits);
    }

    fn state(&self) -> Result<Vec<u8>, RlError> {
        Ok(self.checkpoint()?.to_bytes())
    }

    fn restore_state(&mut self, state: &[u8]) -> Result<usize, RlError> {
        self.restore(&Checkpoint::from_bytes(state)?)?;
        Ok(self.fit)
    }

    fn policy(&self) -> crate::Policy {
        let mean = self.learner.actor.mean.to_plain();
        let log_std = self
            .cfg
            .std_in_action
            .then(|| self.learner.actor.log_std_values());
        Box::new(move |obs: &[f64]| {
            let x: Vec<f32> = obs.iter().map(|&v| v as f32).collect();
            let mu: Vec<f64> = mean.forward(&x, 1).iter().map(|&v| f64::from(v)).collect();
            match &log_std {
                Some(l) => with_log_std(&mu, l),
                None => mu,
            }
        })
    }

    fn imitation(&mut self) -> Option<&mut dyn crate::Imitation> {
        Some(self)
    }

    fn collision_log(&mut self) -> Option<&mut dyn crate::CollisionLog> {
        Some(self)
    }
}

impl<E: Env + Send + 'static> crate::Imitation for Ppo<E>
where
    E::Info: StepStats,
{
    fn imitate(
        &mut self,
        obs: &[f64],
        actions: &[f64],
        variances: Option<&[f64]>,
        cfg: &crate::BcConfig,
        seed: u64,
    ) -> Result<Vec<f64>, RlError> {
        self.clone_policy(obs, actions, variances, cfg, seed)
    }
}

impl<E: Env + Send + 'static> crate::CollisionLog for Ppo<E>
where
    E::Info: StepStats,
{
    fn start(&mut self) {
        self.log_collisions();
    }

    fn take(&mut self) -> Vec<(usize, CollisionRecord)> {
        self.take_collisions()
    }
}
