//! A run's tables bound, in one pass, to what runs: the factory of its envs (and a probe env's
//! spaces), its prior and the factory of its learner.

use std::sync::Arc;

use cep::{CepError, ExpertsPrior, ExpertsPriorConfig, Prior};
use rl::PpoConfig;

use super::{EnvFactory, LearnerFactory, bind_learner, make_prior};
use files::strict_config::ConfigError;

/// The prior a run binds.
pub(crate) enum PriorSpec<'a> {
    /// The prior the env registers with itself, its `[prior]` keys without `kind`.
    Own(&'a toml::Table),
    /// A tree declared expert by expert.
    Declared(&'a ExpertsPriorConfig),
    /// None: the run never uses its prior (PPO on a user's env, with PuckHit's default).
    Unused,
}

/// What a run's tables bind to.
pub(crate) struct Bound {
    pub envs: EnvFactory,
    pub obs_dim: usize,
    pub action_dim: usize,
    pub prior: Option<Arc<dyn Prior>>,
    pub learner: LearnerFactory,
}

/// Why a run's tables do not bind: a key's error, or a prior's (its key is the config's to
/// find).
pub(crate) enum BindError {
    Config(ConfigError),
    Prior(CepError),
}

impl From<ConfigError> for BindError {
    fn from(e: ConfigError) -> Self {
        Self::Config(e)
    }
}

/// Binds a resolved `[env]` table with the factory its typing gave ([`bind_env`](super::bind_env)),
/// the run's prior and its `[learner]` (with `[ppo]`): the learner's config is typed once here, a
/// probe env gives the spaces, and the prior is built for the env's observation layout.
pub(crate) fn bind(
    env: &toml::Table,
    envs: EnvFactory,
    prior: PriorSpec,
    learner: &toml::Table,
    ppo: &PpoConfig,
) -> Result<Bound, BindError> {
    let learner = bind_learner(learner, ppo)?;
    let probe = envs(0).map_err(|reason| ConfigError::new("env", reason))?;
    let (obs_dim, action_dim) = (probe.observation_space().dim(), probe.action_space().dim());
    let prior: Option<Arc<dyn Prior>> = match prior {
        PriorSpec::Unused => None,
        PriorSpec::Declared(c) if c.action_dim != action_dim => {
            return Err(ConfigError::new(
                "prior.action_dim",
                format!(
                    "{} differs from the env's action dimension {action_dim}",
                    c.action_dim
                ),
            )
            .into());
        }
        PriorSpec::Declared(c) => Some(Arc::new(
            ExpertsPrior::new(c.clone(), obs_dim).map_err(BindError::Prior)?,
        )),
        PriorSpec::Own(t) => {
            Some(make_prior(env, t).map_err(|reason| ConfigError::new("prior", reason))?)
        }
    };
    if let Some(reads) = prior.as_ref().and_then(|p| p.obs_dim())
        && reads != obs_dim
    {
        let name = env.get("name").and_then(|n| n.as_str()).unwrap_or_default();
        return Err(ConfigError::new(
            "prior",
            format!("the prior reads observations of {reads} entries; env `{name}` has {obs_dim}"),
        )
        .into());
    }
    Ok(Bound {
        envs,
        obs_dim,
        action_dim,
        prior,
        learner,
    })
}
