//! The learner's and the composers' errors.

use cep::CepError;
use env::VecStepError;

use crate::composer::Method;

/// Why training stopped.
#[derive(Debug, thiserror::Error)]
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
    Env(#[from] VecStepError),
    /// The env worker threads could not be started.
    #[error("starting the env threads: {0}")]
    Threads(#[source] std::io::Error),
    /// A checkpoint cannot be taken or read.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
}

/// Why a composer could not turn a_H into an env action.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ComposeError {
    /// The method composes with a prior and none was given.
    #[error("{0:?} composes with a prior, and none was given")]
    MissingPrior(Method),
    /// The prior failed (a non-finite observation or a_H, or an invalid Σ_H).
    #[error(transparent)]
    Prior(#[from] CepError),
}
