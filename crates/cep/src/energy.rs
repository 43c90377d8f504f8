//! Energies: un-normalised log-densities over a batch of task-space actions; −∞ forbids an action.
//! Gaussians (full and diagonal covariance) are the soft experts, half-spaces and boxes the hard ones.

use nalgebra::{DMatrix, DVector};

use crate::batch::Batch;
use crate::error::{CepError, check_finite};

/// Samples processed per inner block; the block's scratch lives on the stack.
pub(crate) const BLOCK: usize = 64;

/// An expert: scores task-space actions with an un-normalised log-density. State-dependent
/// parameters (a Go-To mean, an obstacle's active constraint) are fixed when the energy is built
/// for the current state.
pub trait Energy: Send + Sync + std::fmt::Debug {
    /// Dimension of the task-space action.
    fn dim(&self) -> usize;

    /// Adds `beta * E(a_k)` to `out[k]` for every sample k; a forbidden action makes `out[k]`
    /// −∞. `beta` is > 0 (the tree skips zero weights).
    ///
    /// # Shapes
    /// `actions`: `dim() × n`, `out`: `n`.
    fn accumulate(&self, actions: Batch<'_>, beta: f64, out: &mut [f64]);

    /// The energy of a single action.
    fn energy(&self, action: &[f64]) -> f64 {
        let mut out = [0.0];
        self.accumulate(Batch::new(action, action.len(), 1), 1.0, &mut out);
        out[0]
    }
}

/// A Gaussian expert N(mean, Σ): E(a) = -½ (a - μ)ᵀ Σ⁻¹ (a - μ). The normaliser is dropped: it
/// does not depend on the action.
#[derive(Debug, Clone, PartialEq)]
pub struct Gaussian {
    mean: Vec<f64>,
    /// W = L⁻¹ with Σ = L Lᵀ, lower triangular, row-major: Mahalanobis distance = ‖W (a - μ)‖².
    whiten: Vec<f64>,
    /// W μ, so that W (a - μ) = W a - c.
    whitened_mean: Vec<f64>,
    /// W is diagonal.
    diagonal: bool,
}

impl Gaussian {
    /// A Gaussian with full covariance `cov` (`d × d`, symmetric positive definite).
    pub fn full(mean: &[f64], cov: &DMatrix<f64>) -> Result<Self, CepError> {
        let d = mean.len();
        check_finite("gaussian mean", mean)?;
        check_finite("gaussian covariance", cov.as_slice())?;
        if cov.nrows() != d || cov.ncols() != d {
            return Err(CepError::DimensionMismatch {
                what: "gaussian covariance",
                expected: d,
                got: cov.nrows().max(cov.ncols()),
            });
        }
        let symmetric = (0..d).all(|i| {
            (0..i).all(|j| (cov[(i, j)] - cov[(j, i)]).abs() <= 1e-9 * (1.0 + cov[(i, j)].abs()))
        });
        let not_pd = CepError::NotPositiveDefinite {
            what: "gaussian covariance",
        };
        if !symmetric || d == 0 {
            return Err(not_pd);
        }
        let chol = cov.clone().cholesky().ok_or(not_pd.clone())?;
        let l = chol.l();
        let w = l
            .solve_lower_triangular(&DMatrix::identity(d, d))
            .ok_or(not_pd.clone())?;
        let whiten: Vec<f64> = (0..d)
            .flat_map(|i| (0..d).map(move |j| (i, j)))
            .map(|(i, j)| w[(i, j)])
            .collect();
        if whiten.iter().any(|v| !v.is_finite()) {
            return Err(not_pd);
        }
        let whitened_mean = (&w * DVector::from_column_slice(mean)).as_slice().to_vec();
        Ok(Self {
            mean: mean.to_vec(),
            whiten,
            whitened_mean,
            diagonal: false,
        })
    }

    /// A Gaussian with diagonal covariance `variances` (each > 0).
    pub fn diagonal(mean: &[f64], variances: &[f64]) -> Result<Self, CepError> {
        let d = mean.len();
        check_finite("gaussian mean", mean)?;
        check_finite("gaussian variance", variances)?;
        if variances.len() != d {
            return Err(CepError::DimensionMismatch {
                what: "gaussian variance",
                expected: d,
                got: variances.len(),
            });
        }
        if d == 0 || variances.iter().any(|&v| v <= 0.0) {
            return Err(CepError::NotPositiveDefinite {
                what: "gaussian covariance (diagonal)",
            });
        }
        let mut whiten = vec![0.0; d * d];
        for (i, v) in variances.iter().enumerate() {
            whiten[i * d + i] = 1.0 / v.sqrt();
        }
        let whitened_mean = mean
            .iter()
            .zip(variances)
            .map(|(m, v)| m / v.sqrt())
            .collect();
        Ok(Self {
            mean: mean.to_vec(),
            whiten,
            whitened_mean,
            diagonal: true,
        })
    }

    /// An isotropic Gaussian with variance `variance` in every direction.
    pub fn isotropic(mean: &[f64], variance: f64) -> Result<Self, CepError> {
        Self::diagonal(mean, &vec![variance; mean.len()])
    }

    /// The mean μ.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The covariance Σ = (Wᵀ W)⁻¹.
    pub fn covariance(&self) -> DMatrix<f64> {
        let d = self.mean.len();
        let w = DMatrix::from_row_slice(d, d, &self.whiten);
        let precision = w.transpose() * w;
        precision
            .try_inverse()
            .expect("a whitening matrix is invertible")
    }
}

impl Energy for Gaussian {
    fn dim(&self) -> usize {
        self.mean.len()
    }

    fn accumulate(&self, actions: Batch<'_>, beta: f64, out: &mut [f64]) {
        let d = self.mean.len();
        let half_beta = 0.5 * beta;
        let n = actions.len();
        let mut start = 0;
        while start < n {
            let len = BLOCK.min(n - start);
            let mut dist = [0.0; BLOCK];
            for i in 0..d {
                let mut y = [0.0; BLOCK];
                let c = self.whitened_mean[i];
                y[..len].iter_mut().for_each(|v| *v = -c);
                let cols = if self.diagonal { i..i + 1 } else { 0..i + 1 };
                for j in cols {
                    let w = self.whiten[i * d + j];
                    let a = &actions.coord(j)[start..start + len];
                    for (v, x) in y[..len].iter_mut().zip(a) {
                        *v += w * x;
                    }
                }
                for (s, v) in dist[..len].iter_mut().zip(&y[..len]) {
                    *s += v * v;
                }
            }
            for (o, s) in out[start..start + len].iter_mut().zip(&dist[..len]) {
                *o -= half_beta * s;
            }
            start += len;
        }
    }
}

/// A hard half-space: actions with `normal · a > offset` are forbidden (−∞), the rest score 0.
#[derive(Debug, Clone, PartialEq)]
pub struct HalfSpace {
    normal: Vec<f64>,
    offset: f64,
}

impl HalfSpace {
    /// The allowed set `{ a : normal · a <= offset }`.
    pub fn new(normal: &[f64], offset: f64) -> Result<Self, CepError> {
        check_finite("half-space normal", normal)?;
        check_finite("half-space offset", &[offset])?;
        if normal.iter().all(|&v| v == 0.0) {
            return Err(CepError::OutOfRange {
                name: "half-space normal",
                value: 0.0,
                allowed: "a non-zero vector",
            });
        }
        Ok(Self {
            normal: normal.to_vec(),
            offset,
        })
    }

    /// The normal n.
    pub fn normal(&self) -> &[f64] {
        &self.normal
    }

    /// The offset c of `n · a <= c`.
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// Whether `action` is allowed.
    pub fn contains(&self, action: &[f64]) -> bool {
        dot(&self.normal, action) <= self.offset
    }
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Energy for HalfSpace {
    fn dim(&self) -> usize {
        self.normal.len()
    }

    fn accumulate(&self, actions: Batch<'_>, _beta: f64, out: &mut [f64]) {
        let n = actions.len();
        let mut start = 0;
        while start < n {
            let len = BLOCK.min(n - start);
            let mut s = [0.0; BLOCK];
            for (j, &nj) in self.normal.iter().enumerate() {
                if nj == 0.0 {
                    continue;
                }
                let a = &actions.coord(j)[start..start + len];
                for (v, x) in s[..len].iter_mut().zip(a) {
                    *v += nj * x;
                }
            }
            for (o, v) in out[start..start + len].iter_mut().zip(&s[..len]) {
                if *v > self.offset {
                    *o = f64::NEG_INFINITY;
                }
            }
            start += len;
        }
    }
}

/// A hard box: actions outside `[low, high]` in any coordinate are forbidden.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxBounds {
    low: Vec<f64>,
    high: Vec<f64>,
}

impl BoxBounds {
    /// The allowed box `low <= a <= high`, coordinate-wise.
    pub fn new(low: &[f64], high: &[f64]) -> Result<Self, CepError> {
        if low.len() != high.len() {
            return Err(CepError::DimensionMismatch {
                what: "box bounds",
                expected: low.len(),
                got: high.len(),
            });
        }
        if let Some(i) = low
            .iter()
            .zip(high)
            .position(|(l, h)| l.is_nan() || h.is_nan() || l > h)
        {
            return Err(CepError::OutOfRange {
                name: "box bounds",
                value: low[i],
                allowed: "low <= high in every coordinate",
            });
        }
        Ok(Self {
            low: low.to_vec(),
            high: high.to_vec(),
        })
    }
}

impl Energy for BoxBounds {
    fn dim(&self) -> usize {
        self.low.len()
    }

    fn accumulate(&self, actions: Batch<'_>, _beta: f64, out: &mut [f64]) {
        for (j, (lo, hi)) in self.low.iter().zip(&self.high).enumerate() {
            for (o, x) in out.iter_mut().zip(actions.coord(j)) {
                if x < lo || x > hi {
                    *o = f64::NEG_INFINITY;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_energy_is_minus_half_mahalanobis() {
        let cov = DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 1.0]);
        let g = Gaussian::full(&[1.0, -1.0], &cov).unwrap();
        let a = [0.3, 0.4];
        let diff = DVector::from_column_slice(&[a[0] - 1.0, a[1] + 1.0]);
        let expected = -0.5 * (diff.transpose() * cov.clone().try_inverse().unwrap() * &diff)[0];
        assert!((g.energy(&a) - expected).abs() < 1e-12);
        assert!((g.covariance() - cov).norm() < 1e-12);
        let diag = Gaussian::diagonal(&[1.0, 2.0], &[4.0, 0.25]).unwrap();
        assert!((diag.energy(&[3.0, 2.5]) - (-0.5 * (1.0 + 1.0))).abs() < 1e-12);
    }

    #[test]
    fn batched_energy_matches_single_samples_across_blocks() {
        let cov = DMatrix::from_row_slice(3, 3, &[1.0, 0.2, 0.1, 0.2, 2.0, 0.3, 0.1, 0.3, 0.5]);
        let g = Gaussian::full(&[0.1, 0.2, 0.3], &cov).unwrap();
        let n = 150;
        let data: Vec<f64> = (0..3 * n)
            .map(|i| ((i * 37 % 101) as f64) / 50.0 - 1.0)
            .collect();
        let batch = Batch::new(&data, 3, n);
        let mut out = vec![1.0; n];
        g.accumulate(batch, 2.0, &mut out);
        let mut a = [0.0; 3];
        for (k, o) in out.iter().enumerate() {
            batch.sample_into(k, &mut a);
            assert!((o - (1.0 + 2.0 * g.energy(&a))).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_covariances_are_rejected() {
        let not_pd = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(matches!(
            Gaussian::full(&[0.0, 0.0], &not_pd),
            Err(CepError::NotPositiveDefinite { .. })
        ));
        let asym = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]);
        assert!(matches!(
            Gaussian::full(&[0.0, 0.0], &asym),
            Err(CepError::NotPositiveDefinite { .. })
        ));
        assert!(matches!(
            Gaussian::diagonal(&[0.0], &[0.0]),
            Err(CepError::NotPositiveDefinite { .. })
        ));
        assert!(matches!(
            Gaussian::diagonal(&[f64::NAN], &[1.0]),
            Err(CepError::NonFinite { .. })
        ));
        assert!(matches!(
            Gaussian::full(&[0.0], &not_pd),
            Err(CepError::DimensionMismatch {
                expected: 1,
                got: 2,
                ..
            })
        ));
    }

    #[test]
    fn half_space_and_box_forbid_outside() {
        let h = HalfSpace::new(&[0.0, 1.0], 0.5).unwrap();
        assert_eq!(h.energy(&[10.0, 0.5]), 0.0);
        assert_eq!(h.energy(&[0.0, 0.6]), f64::NEG_INFINITY);
        assert!(HalfSpace::new(&[0.0, 0.0], 1.0).is_err());
        let b = BoxBounds::new(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
        assert_eq!(b.energy(&[1.0, -1.0]), 0.0);
        assert_eq!(b.energy(&[1.1, 0.0]), f64::NEG_INFINITY);
    }
}
