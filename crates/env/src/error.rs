//! Why an env refused a step, and why an env config cannot be simulated.

/// Why an env refused a step. The env's state is unchanged when this is returned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ActionError {
    /// The action has the wrong number of entries.
    #[error("action has {got} entries, the action space has {expected}")]
    WrongLength {
        /// Dimension of the action space.
        expected: usize,
        /// Length of the action given.
        got: usize,
    },
    /// An entry is NaN or infinite.
    #[error("action[{index}] is {value}; every entry must be finite")]
    NonFinite {
        /// Index of the first offending entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A wrapper that turns the agent's action into the env's (an action composer) failed.
    #[error("the action composer failed: {0}")]
    Composer(String),
    /// The episode ended (terminated or truncated) and `reset` has not been called since, or
    /// the env has not been reset yet (a composer, which leaves the first reset to its user).
    #[error("the episode is over or has not begun; call reset before stepping")]
    NeedsReset,
}

/// A config value that cannot be simulated. `key` is the dotted key inside the `[env]` section.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid env config `{key}`: {reason}")]
pub struct EnvConfigError {
    /// Dotted path of the offending key, e.g. `puck_start.x`.
    pub key: String,
    /// What is wrong and what would be accepted.
    pub reason: String,
}

impl EnvConfigError {
    /// The error of `key` (a dotted path inside `[env]`), and why.
    pub fn new(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            reason: reason.into(),
        }
    }
}
