//! The learner's errors.

use env::VecStepError;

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
