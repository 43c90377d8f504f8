//! Typed errors for bad input to energies, maps and the optimiser.

/// Why an energy, a map or the optimiser refused its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CepError {
    /// A covariance (or precision) matrix is not symmetric positive definite.
    #[error("{what} is not symmetric positive definite")]
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
    },
    /// A state, goal, mean or matrix entry is NaN or infinite.
    #[error("{what}[{index}] is {value}; expected a finite number")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Index of the first offending entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Sizes that must agree do not.
    #[error("{what}: expected dimension {expected}, got {got}")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// The size required.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// A parameter lies outside its allowed range.
    #[error("{name} = {value} is out of range: {allowed}")]
    OutOfRange {
        /// The parameter (config key).
        name: &'static str,
        /// Its value.
        value: f64,
        /// What would be accepted.
        allowed: &'static str,
    },
    /// An index into an observation or action is out of range.
    #[error("{what}: index {index} is out of range for {len} entries")]
    Index {
        /// Which list of indices.
        what: &'static str,
        /// The offending index.
        index: usize,
        /// The number of entries indexed.
        len: usize,
    },
    /// No Gaussian expert of a declared prior covers this action entry, so the search has no
    /// start there.
    #[error(
        "no Gaussian expert (go_to or gaussian, beta > 0) is defined on action entry {action}: \
         the search starts from their product, which must cover every entry"
    )]
    Uncovered {
        /// The action entry.
        action: usize,
    },
    /// The exact solver was given an energy that is not a quadratic programme.
    #[error(
        "the exact solver needs a tree of Gaussians, half-spaces and boxes behind linear maps; it \
         has {what} (use optimizer.solver = \"sampling\")"
    )]
    NotQuadratic {
        /// What it has instead.
        what: &'static str,
    },
    /// The exact solver stopped without a solution or a proof of infeasibility.
    #[error("the exact solver stopped: {status}")]
    Solver {
        /// Its status.
        status: String,
    },
    /// A `[[prior.expert]]` kind that is neither built in nor registered.
    #[error("`{kind}` is not an expert kind; accepted: {accepted}")]
    UnknownExpert {
        /// The kind asked for.
        kind: String,
        /// The kinds there are.
        accepted: String,
    },
    /// A registered expert's keys do not type as its kind's.
    #[error("expert kind `{kind}`: {reason}")]
    ExpertKeys {
        /// The registered kind.
        kind: String,
        /// What is wrong with its keys.
        reason: String,
    },
    /// An error of one expert of a declared prior.
    #[error("expert[{index}]: {source}")]
    Expert {
        /// The expert's position in the list.
        index: usize,
        /// What is wrong with it.
        source: Box<CepError>,
    },
}

/// Checks that every entry of `values` is finite.
pub fn check_finite(what: &'static str, values: &[f64]) -> Result<(), CepError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(CepError::NonFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// Checks `value` against `[lo, hi]` (either end may be open, see `allowed`): a
/// [`CepError::OutOfRange`] naming `name` otherwise (NaN and ±∞ never pass).
pub fn check_range(
    name: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), CepError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(CepError::OutOfRange {
            name,
            value,
            allowed,
        })
    }
}
