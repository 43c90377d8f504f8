//! Why an env refused a step.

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
    /// The episode ended (terminated or truncated) and `reset` has not been called since.
    #[error("the episode is over; call reset before stepping again")]
    NeedsReset,
}
