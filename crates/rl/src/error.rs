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
    /// An env returned an observation with a NaN or an infinity, during a fit: env `env` of
    /// the vector env, on step `step` of fit `fit` (nothing from that step was kept).
    #[error(
        "env {env} of the vector env returned a non-finite observation on step {step} of fit \
         {fit}: entry {index} is {value}"
    )]
    NonFiniteObservation {
        /// The env's index in the vector env.
        env: usize,
        /// Fit index.
        fit: usize,
        /// The fit's step (0 = its first).
        step: usize,
        /// The observation's entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// An env returned an observation with a NaN or an infinity in a roll-out of a fixed
    /// policy: on step `step` of episode `episode` (step 0 is the reset's observation).
    #[error(
        "the env returned a non-finite observation on step {step} of episode {episode}: entry \
         {index} is {value}"
    )]
    NonFiniteRollOut {
        /// The roll-out's episode (0 = its first).
        episode: usize,
        /// The episode's step.
        step: usize,
        /// The observation's entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A fixed policy's prior failed on a (finite) observation.
    #[error("the prior failed: {0}")]
    Prior(#[from] cep::CepError),
    /// The env refused an action.
    #[error("env step failed: {0}")]
    Env(#[from] VecStepError),
    /// A single env refused an action (a learner stepping its envs itself).
    #[error("env step failed: {0}")]
    Action(#[from] env::ActionError),
    /// The env worker threads could not be started.
    #[error("starting the env threads: {0}")]
    Threads(#[source] std::io::Error),
    /// A checkpoint cannot be taken or read.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// A policy's action was refused by the env (non-finite, or of the wrong length) on a
    /// roll-out.
    #[error("episode {episode}, step {step}: the policy's action was refused: {source}")]
    PolicyAction {
        /// Episode index.
        episode: usize,
        /// Step within the episode.
        step: usize,
        /// The env's reason.
        #[source]
        source: env::ActionError,
    },
    /// An episode of a roll-out did not end (no termination or truncation) within the steps
    /// allowed.
    #[error(
        "episode {episode} did not end within {steps} steps: the env neither terminates nor \
         truncates; give it a time limit"
    )]
    EndlessEpisode {
        /// Episode index.
        episode: usize,
        /// The steps allowed ([`crate::MAX_EPISODE_STEPS`]).
        steps: usize,
    },
}
