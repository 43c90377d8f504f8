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

    /// The bounds `(low, high)` of a hard box ([`BoxBounds`]), for the exact solver; `None` for
    /// every other energy.
    fn box_bounds(&self) -> Option<(&[f64], &[f64])> {
        None
    }

    /// This energy as a tree ([`EnergyTree`](crate::EnergyTree)), for the exact solver.
    fn as_tree(&self) -> Option<&crate::EnergyTree> {
        None
    }

    /// `beta * E(J a + b)` as an energy of the parent action a, when it has a closed form: a
    /// Gaussian pulls back to a quadratic, a half-space to a half-space. An [`EnergyTree`]
    /// folds such children into its own space instead of mapping every sample. Energies without
    /// a closed-form pull-back return `None` and are evaluated behind their map.
    ///
    /// [`EnergyTree`]: crate::EnergyTree
    fn pull_back(&self, jacobian: &DMatrix<f64>, bias: &[f64], beta: f64) -> Option<PulledBack> {
        let _ = (jacobian, bias, beta);
        None
    }
}

/// An energy expressed in a parent space by [`Energy::pull_back`].
#[derive(Debug, Clone, PartialEq)]
pub enum PulledBack {
    /// A soft quadratic energy.
    Quadratic(Quadratic),
    /// A hard half-space.
    HalfSpace(HalfSpace),
}

/// A concave quadratic energy E(a) = -½ aᵀ H a + gᵀ a + c (H symmetric positive semi-definite):
/// the sum of Gaussians pulled back through linear maps. Their sum is again one.
#[derive(Debug, Clone, PartialEq)]
pub struct Quadratic {
    /// H, row-major `d × d`.
    h: Vec<f64>,
    g: Vec<f64>,
    c: f64,
}

impl Quadratic {
    /// The zero energy over `d`-dimensional actions.
    pub fn zero(d: usize) -> Self {
        Self {
            h: vec![0.0; d * d],
            g: vec![0.0; d],
            c: 0.0,
        }
    }

    /// Adds `other` (same dimension).
    pub fn add(&mut self, other: &Quadratic) {
        self.h.iter_mut().zip(&other.h).for_each(|(a, b)| *a += b);
        self.g.iter_mut().zip(&other.g).for_each(|(a, b)| *a += b);
        self.c += other.c;
    }

    /// H (row-major `d × d`) and g of E(a) = -½ aᵀ H a + gᵀ a + c.
    pub(crate) fn parts(&self) -> (&[f64], &[f64]) {
        (&self.h, &self.g)
    }

    /// The Gaussian whose log-density is this quadratic up to a constant: N(H⁻¹ g, H⁻¹), its
    /// mean the quadratic's maximiser. `None` unless H is positive definite.
    pub(crate) fn as_gaussian(&self) -> Option<(Vec<f64>, DMatrix<f64>)> {
        let d = self.g.len();
        let h = DMatrix::from_row_slice(d, d, &self.h);
        let chol = h.cholesky()?;
        let mean = chol.solve(&DVector::from_column_slice(&self.g));
        let cov = chol.inverse();
        // Symmetrise the rounding away so the covariance's own Cholesky succeeds.
        let cov = (&cov + cov.transpose()) * 0.5;
        mean.iter()
            .all(|v| v.is_finite())
            .then(|| (mean.as_slice().to_vec(), cov))
    }

    /// β · Gaussian(J a + b) = -½ β (J a + b - μ)ᵀ P (J a + b - μ), P = Σ⁻¹.
    fn from_gaussian(g: &Gaussian, j: &DMatrix<f64>, bias: &[f64], beta: f64) -> Self {
        let m = g.mean.len();
        let w = DMatrix::from_row_slice(m, m, &g.whiten);
        let p = w.transpose() * &w * beta;
        if j.is_square() && j.ncols() == m && j.is_identity(0.0) && bias.iter().all(|b| *b == 0.0) {
            // Behind the identity (the RL prior's experts): H = P, g = P μ, no products with J.
            let mu = DVector::from_column_slice(&g.mean);
            let grad = &p * &mu;
            return Self {
                h: p.transpose().as_slice().to_vec(),
                g: grad.as_slice().to_vec(),
                c: -0.5 * mu.dot(&grad),
            };
        }
        let r = DVector::from_iterator(m, g.mean.iter().zip(bias).map(|(mu, b)| mu - b));
        let pj = &p * j;
        let h = j.transpose() * &pj;
        let grad = pj.transpose() * &r;
        let d = j.ncols();
        Self {
            h: (0..d * d).map(|ij| h[(ij / d, ij % d)]).collect(),
            g: grad.as_slice().to_vec(),
            c: -0.5 * r.dot(&(&p * &r)),
        }
    }
}

impl Energy for Quadratic {
    fn dim(&self) -> usize {
        self.g.len()
    }

    fn accumulate(&self, actions: Batch<'_>, beta: f64, out: &mut [f64]) {
        // E = c + Σ_i a_i (g_i - ½ H_ii a_i - Σ_{j>i} H_ij a_j): d(d+1)/2 + d products per sample.
        let d = self.g.len();
        let n = actions.len();
        if d == 3 {
            // The RL decision's size, unrolled so that the loop over samples vectorises.
            let (h, g, c) = (&self.h, &self.g, self.c);
            let (a0, a1, a2) = (actions.coord(0), actions.coord(1), actions.coord(2));
            for (((o, &x), &y), &z) in out[..n].iter_mut().zip(a0).zip(a1).zip(a2) {
                let e = c
                    + x * (g[0] - 0.5 * h[0] * x - h[1] * y - h[2] * z)
                    + y * (g[1] - 0.5 * h[4] * y - h[5] * z)
                    + z * (g[2] - 0.5 * h[8] * z);
                *o += beta * e;
            }
            return;
        }
        let mut start = 0;
        while start < n {
            let len = BLOCK.min(n - start);
            let mut e = [0.0; BLOCK];
            e[..len].fill(self.c);
            for i in 0..d {
                let ai = &actions.coord(i)[start..start + len];
                let mut t = [0.0; BLOCK];
                let half = -0.5 * self.h[i * d + i];
                for (tk, a) in t[..len].iter_mut().zip(ai) {
                    *tk = self.g[i] + half * a;
                }
                for j in i + 1..d {
                    let hij = self.h[i * d + j];
                    if hij == 0.0 {
                        continue;
                    }
                    for (tk, a) in t[..len]
                        .iter_mut()
                        .zip(&actions.coord(j)[start..start + len])
                    {
                        *tk -= hij * a;
                    }
                }
                for ((ek, tk), a) in e[..len].iter_mut().zip(&t[..len]).zip(ai) {
                    *ek += a * tk;
                }
            }
            for (o, ek) in out[start..start + len].iter_mut().zip(&e[..len]) {
                *o += beta * ek;
            }
            start += len;
        }
    }

    fn pull_back(&self, j: &DMatrix<f64>, bias: &[f64], beta: f64) -> Option<PulledBack> {
        // E(J a + b) with E(x) = -½ xᵀHx + gᵀx + c.
        let m = self.g.len();
        let h = DMatrix::from_row_slice(m, m, &self.h) * beta;
        let g = DVector::from_column_slice(&self.g) * beta;
        let b = DVector::from_column_slice(bias);
        let hj = &h * j;
        let new_h = j.transpose() * &hj;
        let new_g = j.transpose() * (&g - &h * &b);
        let d = j.ncols();
        Some(PulledBack::Quadratic(Self {
            h: (0..d * d).map(|ij| new_h[(ij / d, ij % d)]).collect(),
            g: new_g.as_slice().to_vec(),
            c: beta * self.c + g.dot(&b) - 0.5 * b.dot(&(&h * &b)),
        }))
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
        if self.diagonal {
            // -½β Σ_j (w_j a_j - c_j)², one contiguous pass per coordinate.
            for j in 0..d {
                let (w, c) = (self.whiten[j * d + j], self.whitened_mean[j]);
                for (o, a) in out.iter_mut().zip(actions.coord(j)) {
                    let y = w * a - c;
                    *o -= half_beta * y * y;
                }
            }
            return;
        }
        let n = actions.len();
        let mut start = 0;
        while start < n {
            let len = BLOCK.min(n - start);
            let mut dist = [0.0; BLOCK];
            for i in 0..d {
                let mut y = [0.0; BLOCK];
                y[..len].fill(-self.whitened_mean[i]);
                for j in 0..=i {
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

    fn pull_back(&self, j: &DMatrix<f64>, bias: &[f64], beta: f64) -> Option<PulledBack> {
        Some(PulledBack::Quadratic(Quadratic::from_gaussian(
            self, j, bias, beta,
        )))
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
                *o = if *v > self.offset {
                    f64::NEG_INFINITY
                } else {
                    *o
                };
            }
            start += len;
        }
    }

    fn pull_back(&self, j: &DMatrix<f64>, bias: &[f64], _beta: f64) -> Option<PulledBack> {
        // n·(J a + b) <= c  ⇔  (Jᵀn)·a <= c - n·b. When Jᵀn = 0 the constraint does not depend
        // on a: it stays behind its map.
        let normal = j.transpose() * DVector::from_column_slice(&self.normal);
        let offset = self.offset - dot(&self.normal, bias);
        HalfSpace::new(normal.as_slice(), offset)
            .ok()
            .map(PulledBack::HalfSpace)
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

    fn box_bounds(&self) -> Option<(&[f64], &[f64])> {
        Some((&self.low, &self.high))
    }

    fn accumulate(&self, actions: Batch<'_>, _beta: f64, out: &mut [f64]) {
        if self.low.len() == 3 {
            // The RL decision's size: one pass over the samples.
            let (a0, a1, a2) = (actions.coord(0), actions.coord(1), actions.coord(2));
            let (lo, hi) = (&self.low, &self.high);
            for (((o, &x), &y), &z) in out.iter_mut().zip(a0).zip(a1).zip(a2) {
                let outside = (x < lo[0])
                    | (x > hi[0])
                    | (y < lo[1])
                    | (y > hi[1])
                    | (z < lo[2])
                    | (z > hi[2]);
                *o = if outside { f64::NEG_INFINITY } else { *o };
            }
            return;
        }
        for (j, (lo, hi)) in self.low.iter().zip(&self.high).enumerate() {
            for (o, x) in out.iter_mut().zip(actions.coord(j)) {
                let outside = (x < lo) | (x > hi);
                *o = if outside { f64::NEG_INFINITY } else { *o };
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
