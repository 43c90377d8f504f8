//! What a search over actions starts from and ends with: the initial sampling distribution, the
//! best feasible action and the outcome. Both solvers, the sampler ([`crate::Optimizer`]) and the
//! exact argmax (`exact`), return an [`Outcome`]; the energy tree builds a
//! [`SearchDistribution`] from its Gaussians.

use nalgebra::DMatrix;

use crate::error::{CepError, check_finite, check_range};

/// The initial sampling distribution N(μ_0, Σ_0).
#[derive(Debug, Clone, PartialEq)]
pub struct SearchDistribution {
    /// μ_0.
    pub mean: Vec<f64>,
    /// Σ_0, symmetric positive definite.
    pub covariance: DMatrix<f64>,
}

impl SearchDistribution {
    /// N(mean, std² I).
    pub fn isotropic(mean: &[f64], std: f64) -> Result<Self, CepError> {
        check_range("initial std", std, std > 0.0, "a finite number > 0")?;
        let d = mean.len();
        Self::new(mean, DMatrix::from_diagonal_element(d, d, std * std))
    }

    /// N(mean, covariance), checked.
    pub fn new(mean: &[f64], covariance: DMatrix<f64>) -> Result<Self, CepError> {
        check_finite("initial mean", mean)?;
        if covariance.shape() != (mean.len(), mean.len()) {
            return Err(CepError::DimensionMismatch {
                what: "initial covariance",
                expected: mean.len(),
                got: covariance.nrows(),
            });
        }
        if covariance.clone().cholesky().is_none() || mean.is_empty() {
            return Err(CepError::NotPositiveDefinite {
                what: "initial covariance",
            });
        }
        Ok(Self {
            mean: mean.to_vec(),
            covariance,
        })
    }
}

/// The best feasible action found.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// argmax of the energy over every sample scored.
    pub action: Vec<f64>,
    /// Its energy (finite).
    pub energy: f64,
    /// Fraction of feasible samples in the last iteration.
    pub feasible_fraction: f64,
    /// Iterations in which no sample was feasible (the search was widened).
    pub widened: usize,
}

/// What the optimiser found.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// At least one sample had a finite energy.
    Feasible(Solution),
    /// Every sample of every iteration was forbidden; the caller chooses an explicit fallback.
    Infeasible {
        /// Samples scored in total.
        samples: usize,
    },
}

impl Outcome {
    /// The solution, if one was found.
    pub fn solution(&self) -> Option<&Solution> {
        match self {
            Self::Feasible(s) => Some(s),
            Self::Infeasible { .. } => None,
        }
    }
}
