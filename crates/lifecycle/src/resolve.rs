//! A run's config resolved once into what runs: the factory of its envs, its prior and the
//! factory of its learner, each typed from its table here and nowhere else. The run lifecycle,
//! the evaluation of a checkpoint and the Python composers use a [`Resolved`], not the tables.

use std::path::Path;
use std::sync::Arc;

use cep::{CepError, Prior};
use rl::{Composed, Learner, Method};

use crate::config::{ConfigError, PriorConfig, RunConfig, check_run_name, read_config};
use crate::error::TrainError;
use crate::registry::{self, BindError, Bound, EnvFactory, LearnerInputs, PriorSpec, TrainEnv};

/// What a [`RunConfig`] runs: its envs, its prior and its learner, built from the config once.
pub struct Resolved {
    config: RunConfig,
    /// Its prior is `None` only where the config's is never used: PPO on a user's env, which
    /// keeps the default `[prior]` of PuckHit.
    bound: Bound,
}

impl RunConfig {
    /// Parses `text` (a file's contents) with `overrides` (`KEY=VALUE`) applied and resolves it
    /// into what it runs, in one pass: its `[env]` is typed once, a probe env gives the spaces,
    /// its prior and its learner's factory are built.
    pub fn from_toml(text: &str, overrides: &[String]) -> Result<Resolved, ConfigError> {
        let (cfg, envs) = Self::parse(text, overrides)?;
        cfg.resolve_with(envs)
    }

    /// Reads and resolves a config file ([`from_toml`](Self::from_toml)); [`read`](Self::read)
    /// reads one without building anything.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Resolved, ConfigError> {
        Self::from_toml(&read_config(path)?, overrides)
    }

    /// Checks every value (naming the key and the accepted range) and binds the config to what
    /// it runs: the env factory (with a probe env for the spaces), the prior and the learner.
    pub fn resolve(&self) -> Result<Resolved, ConfigError> {
        let (_, envs) = registry::bind_env(self.env.clone())?;
        self.clone().resolve_with(envs)
    }

    /// [`resolve`](Self::resolve) with the factory of its envs already bound from its `[env]`.
    pub(crate) fn resolve_with(self, envs: EnvFactory) -> Result<Resolved, ConfigError> {
        self.check_values()?;
        // The coded PuckHit prior of a run that does not use it (PPO on a user's env) is not
        // built.
        let prior = match &self.prior {
            PriorConfig::PuckHit(_)
                if self.method == Method::Ppo && self.env_name() != registry::PUCK_HIT =>
            {
                PriorSpec::Unused
            }
            PriorConfig::PuckHit(t) | PriorConfig::Env(t) => PriorSpec::Own(t),
            PriorConfig::Experts(c) => PriorSpec::Declared(c),
        };
        let bound = registry::bind(&self.env, envs, prior, &self.learner, &self.ppo).map_err(
            |e| match e {
                BindError::Config(e) => e,
                BindError::Prior(e) => prior_error(e),
            },
        )?;
        Ok(Resolved {
            config: self,
            bound,
        })
    }

    /// Checks every value, naming the key and the accepted range ([`resolve`](Self::resolve)
    /// with what it builds dropped).
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.resolve().map(drop)
    }

    /// The values a config can get wrong without building anything.
    pub(crate) fn check_values(&self) -> Result<(), ConfigError> {
        self.ppo.validate().map_err(|e| match e {
            rl::RlError::Config { key, reason } => ConfigError::new(format!("ppo.{key}"), reason),
            other => ConfigError::new("ppo", other.to_string()),
        })?;
        if let Method::CepPpoFixed { sigma_h } = self.method
            && !(sigma_h.is_finite() && sigma_h > 0.0)
        {
            return Err(ConfigError::new(
                "method.sigma_h",
                format!("{sigma_h} must be a finite number > 0"),
            ));
        }
        if let Method::CepPpoLearned { sigma_h0 } = self.method
            && !(sigma_h0.is_finite() && sigma_h0 > 0.0)
        {
            return Err(ConfigError::new(
                "method.sigma_h0",
                format!("{sigma_h0} must be a finite number > 0 (the learned σ_H's start, m/s)"),
            ));
        }
        if self.run.fits == 0 {
            return Err(ConfigError::new("run.fits", "must be at least 1"));
        }
        if self.run.keep_checkpoints == 0 {
            return Err(ConfigError::new(
                "run.keep_checkpoints",
                "must be at least 1",
            ));
        }
        check_run_name("run.name", &self.run.name)?;
        if self.run.record_every > 0 && !cfg!(feature = "viewer") {
            return Err(ConfigError::new(
                "run.record_every",
                "recordings need the viewer: build train with `--features viewer` \
                 (cargo run --release -p train --features viewer -- ...), or set 0",
            ));
        }
        if self.bc.epochs == 0
            || self.bc.batch == 0
            || self.bc.episodes == 0
            || self.bc.samples == 0
            || !(self.bc.lr.is_finite() && self.bc.lr > 0.0)
        {
            return Err(ConfigError::new(
                "bc",
                "episodes, epochs, batch and samples must be >= 1 and lr > 0",
            ));
        }
        Ok(())
    }
}

impl std::fmt::Debug for Resolved {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Resolved")
            .field("config", &self.config)
            .field("obs_dim", &self.bound.obs_dim)
            .field("action_dim", &self.bound.action_dim)
            .finish_non_exhaustive()
    }
}

impl std::ops::Deref for Resolved {
    type Target = RunConfig;

    /// The config it was resolved from, as [`config`](Self::config).
    fn deref(&self) -> &RunConfig {
        &self.config
    }
}

impl Resolved {
    /// The config it was resolved from.
    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    /// One env of the run, seeded with `seed`.
    pub fn make_env(&self, seed: u64) -> Result<TrainEnv, TrainError> {
        (self.bound.envs)(seed).map_err(TrainError::Build)
    }

    /// The factory of the run's envs.
    pub fn env_factory(&self) -> &EnvFactory {
        &self.bound.envs
    }

    /// The length of the env's observations.
    pub fn obs_dim(&self) -> usize {
        self.bound.obs_dim
    }

    /// The length of the env's actions.
    pub fn action_dim(&self) -> usize {
        self.bound.action_dim
    }

    /// The run's prior; an error for a run whose config leaves it unused (PPO on a user's env).
    pub fn prior(&self) -> Result<Arc<dyn Prior>, TrainError> {
        self.bound.prior.clone().ok_or_else(|| {
            TrainError::Build(format!(
                "this run's [prior] is PuckHit's, and env `{}` is not PuckHit; declare its prior \
                 with kind = \"experts\"",
                self.config.env_name()
            ))
        })
    }

    /// Env `i` of the run (seed `run.seed + i`) behind its composer, with the run's prior where
    /// the method composes with one.
    pub fn composed_env(&self, i: u64) -> Result<Composed<TrainEnv>, String> {
        let seed = self.config.run.seed;
        let env = (self.bound.envs)(seed.wrapping_add(i))?;
        let method = self.config.method;
        let prior = if method.uses_prior() {
            Some(self.prior().map_err(|e| e.to_string())?)
        } else {
            None
        };
        Ok(Composed::new(env, method, prior, seed))
    }

    /// The run's learner over its composed envs, to train or, with `evaluation`, to evaluate a
    /// checkpoint (one env).
    pub fn learner(&self, evaluation: bool) -> Result<Box<dyn Learner>, TrainError> {
        let make_env = |i: u64| self.composed_env(i);
        let inputs = LearnerInputs {
            make_env: &make_env,
            seed: self.config.run.seed,
            evaluation,
            num_envs: if evaluation {
                1
            } else {
                self.config.ppo.num_envs
            },
            env_threads: self.config.ppo.env_threads,
            method: self.config.method,
        };
        (self.bound.learner)(&inputs)
    }
}

/// A prior's error under its key: `prior.<key>` for the prior's own parameters,
/// `prior.expert[i].<key>` for a declared expert's.
fn prior_error(e: CepError) -> ConfigError {
    match e {
        CepError::OutOfRange {
            name,
            value,
            allowed,
        } => ConfigError::new(
            path_of("prior", name),
            format!("{value} is out of range: {allowed}"),
        ),
        CepError::Expert { index, source } => match *source {
            CepError::OutOfRange {
                name,
                value,
                allowed,
            } => ConfigError::new(
                format!("prior.expert[{index}].{name}"),
                format!("{value} is out of range: {allowed}"),
            ),
            other => ConfigError::new(format!("prior.expert[{index}]"), other.to_string()),
        },
        other @ CepError::Uncovered { .. } => ConfigError::new("prior.expert", other.to_string()),
        other => ConfigError::new("prior", other.to_string()),
    }
}

/// The dotted path under `section` whose last segment is `name`, for range errors reported by
/// a crate that only knows the field's name.
fn path_of(section: &str, name: &str) -> String {
    let template =
        toml::Value::try_from(RunConfig::default()).expect("the default config serialises");
    template
        .get(section)
        .and_then(|s| registry::path_in(s, name, section))
        .unwrap_or_else(|| format!("{section}.{name}"))
}
