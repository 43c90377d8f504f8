//! The stochastic-search optimiser of the paper's Algorithm 1: sample N actions from N(μ_i, Σ_i),
//! score them with the energy, refit (μ, Σ) by cross-entropy elites or reward-weighted maximum
//! likelihood, keep the best sample seen, for I iterations.
//!
//! Samples are drawn and scored in fixed-size chunks, each from its own RNG stream derived from
//! (seed, iteration, chunk); chunks run in parallel on rayon when enabled, and every reduction
//! runs in sample order afterwards, so the result has the same bits for any thread count.

use nalgebra::DMatrix;
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::batch::Batch;
use crate::energy::Energy;
use crate::error::{CepError, check_range};
use crate::search::{Outcome, SearchDistribution, Solution};

/// How (μ, Σ) are refitted from a scored iteration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "snake_case", deny_unknown_fields)]
pub enum UpdateRule {
    /// Cross-entropy method: mean and covariance of the best `elite_fraction · N` feasible samples.
    CrossEntropy {
        /// Fraction of samples kept as elites, in (0, 1] (default: 0.1; the cross-entropy method's
        /// usual choice).
        elite_fraction: f64,
    },
    /// Reward-weighted maximum likelihood: weights exp((e - e_max) / (temperature · s)) over the
    /// feasible samples, with s the standard deviation of their energies (PI²-style
    /// normalisation: the update does not depend on the energies' scale, and the search keeps
    /// shrinking as it converges).
    RewardWeighted {
        /// Temperature relative to the energies' spread, > 0 (0.2 is a typical value).
        temperature: f64,
    },
}

/// Which optimiser decides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// The paper's stochastic search (Algorithm 1), the default.
    #[default]
    Sampling,
    /// The exact argmax of a tree of Gaussians, half-spaces and boxes (a convex quadratic
    /// programme, clarabel); an error for any other tree. The sampling keys are unused.
    Exact,
}

/// Optimiser settings (`[optimizer]` in a run config).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OptimizerConfig {
    /// Samples per iteration, N (default: 1000; ours, the RL decision).
    pub samples: usize,
    /// Iterations, I (default: 3; ours, the RL decision).
    pub iterations: usize,
    /// Update rule (default: cross-entropy with elite fraction 0.1).
    pub update: UpdateRule,
    /// Weight of the refitted estimate against the previous one, in (0, 1]: μ ← s μ̂ + (1 - s) μ,
    /// Σ ← s Σ̂ + (1 - s) Σ (the smoothed cross-entropy method of Rubinstein & Kroese; 1 = no
    /// smoothing). Smoothing keeps the covariance from collapsing across a hard constraint before
    /// the mean has slid along it (default: 0.7; ours: over 1000 random Gaussian + half-space
    /// problems, 25 iterations of 1000 samples, no smoothing left 1 % of them stuck 0.07 from the
    /// optimum, 0.7 brought the worst error to 5e-4).
    pub smoothing: f64,
    /// Covariance floor: Σ ← Σ + min_std² I after every refit, so the search never collapses
    /// (default: 1e-3; ours, in action units).
    pub min_std: f64,
    /// When no sample of an iteration is feasible, the search standard deviation is multiplied by
    /// this factor, > 1 (default: 2.0; ours).
    pub widen_factor: f64,
    /// Samples per chunk, the unit of parallel work and of RNG streams; changing it changes the
    /// samples (default: 256; ours).
    pub chunk_size: usize,
    /// Score chunks in parallel on rayon's pool (default: true). The bits do not depend on it.
    pub parallel: bool,
    /// Draw the standard-normal noise z once and reuse it in every iteration (common random
    /// numbers): iteration i still samples μ_i + L_i z ~ N(μ_i, Σ_i), but the draws are
    /// correlated across iterations. The noise depends only on (seed, N, dimension, chunk size)
    /// and is kept between calls on the same thread, so a caller that passes the same seed to
    /// every decision pays for it once and gets an action that is a deterministic function of
    /// the energy. Drawing normals dominates a small decision (default: false).
    pub reuse_noise: bool,
    /// `sampling` (the paper's Algorithm 1) or `exact` (the quadratic programme's argmax, for
    /// trees of Gaussians and linear constraints) (default: sampling).
    pub solver: Solver,
}

impl Default for OptimizerConfig {
    fn default() -> Self {
        Self {
            samples: 1000,
            iterations: 3,
            update: UpdateRule::CrossEntropy {
                elite_fraction: 0.1,
            },
            smoothing: 0.7,
            min_std: 1e-3,
            widen_factor: 2.0,
            chunk_size: 256,
            parallel: true,
            reuse_noise: false,
            solver: Solver::Sampling,
        }
    }
}

impl OptimizerConfig {
    /// Checks every field, naming the offending key.
    pub fn validate(&self) -> Result<(), CepError> {
        check_range(
            "samples",
            self.samples as f64,
            self.samples > 0,
            "at least 1",
        )?;
        check_range(
            "iterations",
            self.iterations as f64,
            self.iterations > 0,
            "at least 1",
        )?;
        match self.update {
            UpdateRule::CrossEntropy { elite_fraction } => check_range(
                "elite_fraction",
                elite_fraction,
                elite_fraction > 0.0 && elite_fraction <= 1.0,
                "(0, 1]",
            )?,
            UpdateRule::RewardWeighted { temperature } => check_range(
                "temperature",
                temperature,
                temperature > 0.0,
                "a finite number > 0",
            )?,
        }
        check_range(
            "smoothing",
            self.smoothing,
            self.smoothing > 0.0 && self.smoothing <= 1.0,
            "(0, 1]: 0 would never move the search",
        )?;
        check_range(
            "min_std",
            self.min_std,
            self.min_std > 0.0,
            "a finite number > 0",
        )?;
        check_range(
            "widen_factor",
            self.widen_factor,
            self.widen_factor > 1.0,
            "a finite number > 1",
        )?;
        check_range(
            "chunk_size",
            self.chunk_size as f64,
            self.chunk_size > 0,
            "at least 1",
        )?;
        Ok(())
    }
}

/// The optimiser of Algorithm 1 with a validated config.
#[derive(Debug, Clone)]
pub struct Optimizer {
    cfg: OptimizerConfig,
}

/// An RNG stream per (seed, iteration, chunk), independent of how chunks map to threads.
fn chunk_rng(seed: u64, iteration: usize, chunk: usize) -> Xoshiro256PlusPlus {
    let mut z =
        seed ^ ((iteration as u64) << 40) ^ (chunk as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    // SplitMix64 finaliser: nearby inputs give unrelated seeds.
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    Xoshiro256PlusPlus::seed_from_u64(z ^ (z >> 31))
}

/// Fills `noise` with standard normals.
fn draw_noise(rng: &mut Xoshiro256PlusPlus, noise: &mut [f64]) {
    for z in noise.iter_mut() {
        *z = StandardNormal.sample(rng);
    }
}

/// Writes samples of N(μ, L Lᵀ) into `buf` (coordinate-major, `len` samples) and scores them
/// into `out`. The standard normals come from `noise` (same layout) or, when it is empty, are
/// already in `buf`; then, from the last row up, row i becomes μ_i + Σ_{j<=i} L_ij z_j in place
/// (row i only reads rows j <= i, still untouched). Every loop runs over contiguous samples.
fn transform_and_score(
    energy: &dyn Energy,
    mean: &[f64],
    chol: &[f64],
    noise: &[f64],
    buf: &mut [f64],
    out: &mut [f64],
) {
    let d = mean.len();
    let len = out.len();
    for i in (0..d).rev() {
        let (head, tail) = buf.split_at_mut(i * len);
        let row = &mut tail[..len];
        let z_rows: &[f64] = if noise.is_empty() { head } else { noise };
        let lii = chol[i * d + i];
        if noise.is_empty() {
            row.iter_mut().for_each(|v| *v = mean[i] + lii * *v);
        } else {
            for (v, z) in row.iter_mut().zip(&noise[i * len..(i + 1) * len]) {
                *v = mean[i] + lii * z;
            }
        }
        for j in 0..i {
            let lij = chol[i * d + j];
            if lij == 0.0 {
                continue;
            }
            for (v, z) in row.iter_mut().zip(&z_rows[j * len..(j + 1) * len]) {
                *v += lij * z;
            }
        }
    }
    out.fill(0.0);
    energy.accumulate(Batch::new(buf, d, len), 1.0, out);
}

impl Optimizer {
    /// An optimiser with a validated config.
    pub fn new(cfg: OptimizerConfig) -> Result<Self, CepError> {
        cfg.validate()?;
        Ok(Self { cfg })
    }

    /// Its config.
    pub fn config(&self) -> &OptimizerConfig {
        &self.cfg
    }

    /// Maximises `energy` starting from `init`; `seed` fixes every sample. Algorithm 1 of the
    /// paper: sample and score, keep the best, select, refit.
    ///
    /// Sample 0 of each iteration is the current mean μ_i itself, so a converged search also
    /// scores its centre, and the mean of the last refit is scored after the last iteration.
    pub fn optimize(
        &self,
        energy: &dyn Energy,
        init: &SearchDistribution,
        seed: u64,
    ) -> Result<Outcome, CepError> {
        let d = init.mean.len();
        if d != energy.dim() {
            return Err(CepError::DimensionMismatch {
                what: "search distribution",
                expected: energy.dim(),
                got: d,
            });
        }
        if self.cfg.solver == Solver::Exact {
            return crate::exact::solve(energy);
        }
        let cfg = &self.cfg;
        let mut search = Search::begin(cfg, seed, d);
        let (mut mean, mut cov) = (init.mean.clone(), init.covariance.clone());
        let (mut best, mut feasible_fraction, mut widened) = (None::<(f64, Vec<f64>)>, 0.0, 0);
        for iteration in 0..cfg.iterations {
            search.sample_and_score(energy, &mean, &cov, iteration)?;
            let (feasible, e_best) = search.feasible_and_best()?;
            feasible_fraction = feasible as f64 / cfg.samples as f64;
            if feasible == 0 {
                // Every sample forbidden: widen the search and draw again.
                cov *= cfg.widen_factor * cfg.widen_factor;
                widened += 1;
                continue;
            }
            if best.as_ref().is_none_or(|(e, _)| e_best > *e) {
                best = Some((e_best, search.first_with(e_best)));
            }
            search.select(feasible, e_best);
            let (new_mean, new_cov) = search.refit();
            let s = cfg.smoothing;
            for (m, new) in mean.iter_mut().zip(&new_mean) {
                *m = s * new + (1.0 - s) * *m;
            }
            cov = new_cov * s + cov * (1.0 - s);
        }
        // The last refit's mean is a candidate too: it averages the elites' sampling noise away.
        if let Some((e_best, action)) = &mut best {
            let e = energy.energy(&mean);
            if e > *e_best {
                *e_best = e;
                action.copy_from_slice(&mean);
            }
        }
        search.finish();
        Ok(match best {
            Some((energy, action)) => Outcome::Feasible(Solution {
                action,
                energy,
                feasible_fraction,
                widened,
            }),
            None => Outcome::Infeasible {
                samples: cfg.samples * cfg.iterations,
            },
        })
    }
}

/// One call of [`Optimizer::optimize`]: its sizes and the thread's workspace, taken at the
/// start and put back by [`Search::finish`] (a search that fails leaves a fresh one behind).
struct Search<'c> {
    cfg: &'c OptimizerConfig,
    ws: Workspace,
    seed: u64,
    /// Samples, dimension, samples per chunk.
    n: usize,
    d: usize,
    chunk: usize,
    /// The noise buffer holds this search's noise already (reused from an earlier call).
    noise_cached: bool,
}

impl<'c> Search<'c> {
    /// Takes the thread's workspace and sizes it (no zero-fill: every entry is written before
    /// it is read).
    fn begin(cfg: &'c OptimizerConfig, seed: u64, d: usize) -> Self {
        let (n, chunk) = (cfg.samples, cfg.chunk_size.min(cfg.samples));
        let mut ws = WORKSPACE.with(|w| w.take());
        let resize = |v: &mut Vec<f64>, len: usize| {
            if v.len() < len {
                v.resize(len, 0.0);
            }
            v.truncate(len);
        };
        resize(&mut ws.samples, n * d);
        let noise_cached =
            cfg.reuse_noise && ws.noise_key == Some((seed, n, d, chunk)) && ws.noise.len() == n * d;
        if cfg.reuse_noise && !noise_cached {
            resize(&mut ws.noise, n * d);
        }
        resize(&mut ws.energies, n);
        Self {
            cfg,
            ws,
            seed,
            n,
            d,
            chunk,
            noise_cached,
        }
    }

    /// Writes N samples of N(mean, cov) into the workspace (coordinate-major per chunk), sample
    /// 0 the mean itself, and scores them; chunk by chunk, in parallel where configured, each
    /// chunk's noise from its own RNG stream.
    fn sample_and_score(
        &mut self,
        energy: &dyn Energy,
        mean: &[f64],
        cov: &DMatrix<f64>,
        iteration: usize,
    ) -> Result<(), CepError> {
        let (cfg, seed, d, chunk) = (self.cfg, self.seed, self.d, self.chunk);
        let l = cov
            .clone()
            .cholesky()
            .ok_or(CepError::NotPositiveDefinite {
                what: "search covariance",
            })?
            .l();
        let l: Vec<f64> = (0..d * d).map(|ij| l[(ij / d, ij % d)]).collect();
        let draw = cfg.reuse_noise && iteration == 0 && !self.noise_cached;
        let work = |(c, ((buf, out), noise)): (usize, ChunkSlices<'_>)| {
            if draw {
                draw_noise(&mut chunk_rng(seed, 0, c), noise);
            } else if !cfg.reuse_noise {
                draw_noise(&mut chunk_rng(seed, iteration, c), buf);
            }
            transform_and_score(energy, mean, &l, noise, buf, out);
            if c == 0 {
                // Sample 0 is the mean: overwrite and rescore it alone.
                let len = out.len();
                for i in 0..d {
                    buf[i * len] = mean[i];
                }
                out[0] = energy.energy(mean);
            }
        };
        // Without reuse there is no noise buffer: give every chunk an empty slice.
        let noise_chunk = if cfg.reuse_noise {
            chunk * d
        } else {
            usize::MAX
        };
        let Workspace {
            samples,
            noise,
            energies,
            ..
        } = &mut self.ws;
        let chunks = samples.len().div_ceil(chunk * d);
        let noise_parts: Vec<&mut [f64]> = split_or_empty(noise, noise_chunk, chunks);
        if cfg.parallel {
            samples
                .par_chunks_mut(chunk * d)
                .zip(energies.par_chunks_mut(chunk))
                .zip(noise_parts)
                .enumerate()
                .for_each(work);
        } else {
            samples
                .chunks_mut(chunk * d)
                .zip(energies.chunks_mut(chunk))
                .zip(noise_parts)
                .enumerate()
                .for_each(work);
        }
        Ok(())
    }

    /// The samples that are feasible (energy above −∞) and the best energy, in one pass; a NaN
    /// or +∞ energy is an error naming the first such sample.
    fn feasible_and_best(&self) -> Result<(usize, f64), CepError> {
        let energies = &self.ws.energies;
        let (mut bad, mut feasible, mut e_best) = (false, 0usize, f64::NEG_INFINITY);
        for &e in energies.iter() {
            // `!(e < ∞)` holds exactly for NaN and +∞: one compare, and with the plain
            // compare below (not f64::max's NaN handling) the loop stays branch-free.
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            {
                bad |= !(e < f64::INFINITY);
            }
            feasible += usize::from(e > f64::NEG_INFINITY);
            e_best = if e > e_best { e } else { e_best };
        }
        if bad {
            let k = energies
                .iter()
                .position(|e| e.is_nan() || *e == f64::INFINITY)
                .unwrap_or(0);
            return Err(CepError::NonFinite {
                what: "energy of a sample",
                index: k,
                value: energies[k],
            });
        }
        Ok((feasible, e_best))
    }

    /// Coordinate `i` of sample `k` (samples are coordinate-major within each chunk).
    fn coordinate(&self, k: usize, i: usize) -> f64 {
        let (c, r) = (k / self.chunk, k % self.chunk);
        let len = self.chunk.min(self.n - c * self.chunk);
        self.ws.samples[c * self.chunk * self.d + i * len + r]
    }

    /// The first sample with energy `e`.
    fn first_with(&self, e: f64) -> Vec<f64> {
        let k = self.ws.energies.iter().position(|&x| x == e).unwrap_or(0);
        (0..self.d).map(|i| self.coordinate(k, i)).collect()
    }

    /// Gathers the samples the refit uses, sample-major in sample order, with their weights
    /// normalised to sum to 1: the elites with weight 1 (cross-entropy) or every feasible
    /// sample weighted by its energy (reward-weighted).
    fn select(&mut self, feasible: usize, e_best: f64) {
        self.ws.selected.clear();
        self.ws.kept.clear();
        match self.cfg.update {
            UpdateRule::CrossEntropy { elite_fraction } => {
                let m = ((elite_fraction * self.n as f64).ceil() as usize).clamp(1, feasible);
                self.elites(m);
            }
            UpdateRule::RewardWeighted { temperature } => {
                self.weighted(temperature, feasible, e_best);
            }
        }
        let total: f64 = self.ws.kept.iter().sum();
        self.ws.kept.iter_mut().for_each(|w| *w /= total);
    }

    /// The `m` samples of the largest energies (ties in sample order), with weight 1.
    ///
    /// The m-th largest energy is the threshold; elites are those above it, then ties in
    /// order. −∞ sorts lowest and m <= feasible, so the threshold is finite. Selection runs on
    /// order-preserving integer keys (cheaper than float compares), and first a pivot from a
    /// fixed subsample of 64 keys cuts the candidates to about 2m: when at least m keys reach
    /// the pivot, the m largest are all among them, so the elites are exactly those of a
    /// selection over all n.
    fn elites(&mut self, m: usize) {
        let (n, d, chunk) = (self.n, self.d, self.chunk);
        let Workspace {
            samples,
            energies,
            scratch,
            candidates,
            selected,
            kept,
            ..
        } = &mut self.ws;
        let stride = (n / 64).max(1);
        scratch.clear();
        scratch.extend(energies.iter().step_by(stride).map(|&e| sort_key(e)));
        let s = scratch.len();
        let rank = (2 * m * s).div_ceil(n).clamp(1, s);
        let (_, &mut pivot, _) = scratch.select_nth_unstable(s - rank);
        let pivot = from_sort_key(pivot);
        candidates.clear();
        for (k, &e) in energies.iter().enumerate() {
            if e >= pivot {
                candidates.push(k);
            }
        }
        if candidates.len() < m {
            candidates.clear();
            candidates.extend(0..n);
        }
        scratch.clear();
        scratch.extend(candidates.iter().map(|&k| sort_key(energies[k])));
        let c = scratch.len();
        let (_, &mut threshold, _) = scratch.select_nth_unstable(c - m);
        let threshold = from_sort_key(threshold);
        let above = candidates
            .iter()
            .filter(|&&k| energies[k] > threshold)
            .count();
        let mut ties = m - above;
        // Gathered sample-major in sample order (candidates are in index order).
        for &k in candidates.iter() {
            let e = energies[k];
            let elite = e > threshold || (e == threshold && ties > 0);
            if elite {
                if e == threshold {
                    ties -= 1;
                }
                kept.push(1.0);
                let (c, r) = (k / chunk, k % chunk);
                let len = chunk.min(n - c * chunk);
                selected.extend((0..d).map(|i| samples[c * chunk * d + i * len + r]));
            }
        }
    }

    /// Every feasible sample, weighted by exp((e − e_best) / (temperature · std of the
    /// feasible energies)), so the best keeps weight 1 (all 1 when the energies are equal).
    fn weighted(&mut self, temperature: f64, feasible: usize, e_best: f64) {
        let (d, chunk) = (self.d, self.chunk);
        let Workspace {
            samples,
            energies,
            selected,
            kept,
            ..
        } = &mut self.ws;
        let finite = || energies.iter().copied().filter(|e| *e > f64::NEG_INFINITY);
        let e_mean = finite().sum::<f64>() / feasible as f64;
        let var = finite().map(|e| (e - e_mean).powi(2)).sum::<f64>() / feasible as f64;
        let scale = temperature * var.sqrt();
        let weight = |e: f64| match e {
            f64::NEG_INFINITY => 0.0,
            _ if scale > 0.0 => ((e - e_best) / scale).exp(),
            _ => 1.0,
        };
        for (c, block) in samples.chunks(chunk * d).enumerate() {
            let len = block.len() / d;
            for (r, &e) in energies[c * chunk..c * chunk + len].iter().enumerate() {
                let w = weight(e);
                if w > 0.0 {
                    kept.push(w);
                    selected.extend((0..d).map(|i| block[i * len + r]));
                }
            }
        }
    }

    /// The weighted mean and covariance (+ min_std² I) of the selected samples.
    fn refit(&self) -> (Vec<f64>, DMatrix<f64>) {
        weighted_moments(&self.ws.selected, &self.ws.kept, self.d, self.cfg.min_std)
    }

    /// Puts the workspace back for the thread's next search, its noise marked as this
    /// search's.
    fn finish(mut self) {
        if self.cfg.reuse_noise {
            self.ws.noise_key = Some((self.seed, self.n, self.d, self.chunk));
        }
        WORKSPACE.with(|w| w.set(self.ws));
    }
}

/// A chunk's samples, energies and noise.
type ChunkSlices<'a> = ((&'a mut [f64], &'a mut [f64]), &'a mut [f64]);

/// Scratch buffers of `optimize`, kept per thread between calls.
#[derive(Default)]
struct Workspace {
    samples: Vec<f64>,
    noise: Vec<f64>,
    /// (seed, N, dimension, chunk size) of the noise in `noise`.
    noise_key: Option<(u64, usize, usize, usize)>,
    energies: Vec<f64>,
    scratch: Vec<u64>,
    candidates: Vec<usize>,
    selected: Vec<f64>,
    kept: Vec<f64>,
}

thread_local! {
    static WORKSPACE: std::cell::Cell<Workspace> = std::cell::Cell::new(Workspace::default());
}

/// An integer whose order is the float's total order (for non-NaN floats, the usual order).
fn sort_key(e: f64) -> u64 {
    let bits = e.to_bits();
    if bits >> 63 == 1 {
        !bits
    } else {
        bits | (1 << 63)
    }
}

/// The inverse of [`sort_key`].
fn from_sort_key(key: u64) -> f64 {
    f64::from_bits(if key >> 63 == 1 {
        key & !(1 << 63)
    } else {
        !key
    })
}

/// `buf` cut into `chunks` pieces of `size`, or `chunks` empty slices when `buf` is empty.
fn split_or_empty(buf: &mut [f64], size: usize, chunks: usize) -> Vec<&mut [f64]> {
    if buf.is_empty() {
        (0..chunks).map(|_| <&mut [f64]>::default()).collect()
    } else {
        buf.chunks_mut(size).collect()
    }
}

/// Weighted mean and covariance (+ floor² I) of samples stored sample-major in `selected`.
fn weighted_moments(
    selected: &[f64],
    weights: &[f64],
    d: usize,
    floor: f64,
) -> (Vec<f64>, DMatrix<f64>) {
    let mut mean = vec![0.0; d];
    for (a, w) in selected.chunks_exact(d).zip(weights) {
        for (m, x) in mean.iter_mut().zip(a) {
            *m += w * x;
        }
    }
    let mut cov = DMatrix::from_diagonal_element(d, d, floor * floor);
    let mut acc = vec![0.0; d * d];
    let mut diff = vec![0.0; d];
    for (a, w) in selected.chunks_exact(d).zip(weights) {
        for ((df, x), m) in diff.iter_mut().zip(a).zip(&mean) {
            *df = x - m;
        }
        for i in 0..d {
            let wi = w * diff[i];
            for j in 0..=i {
                acc[i * d + j] += wi * diff[j];
            }
        }
    }
    for i in 0..d {
        for j in 0..=i {
            cov[(i, j)] += acc[i * d + j];
            cov[(j, i)] = cov[(i, j)];
        }
    }
    (mean, cov)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_configs_name_their_key() {
        let d = OptimizerConfig::default;
        let name = |cfg: OptimizerConfig| match cfg.validate() {
            Err(CepError::OutOfRange { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(name(OptimizerConfig { samples: 0, ..d() }), "samples");
        assert_eq!(
            name(OptimizerConfig {
                iterations: 0,
                ..d()
            }),
            "iterations"
        );
        assert_eq!(
            name(OptimizerConfig {
                update: UpdateRule::CrossEntropy {
                    elite_fraction: 0.0
                },
                ..d()
            }),
            "elite_fraction"
        );
        assert_eq!(
            name(OptimizerConfig {
                update: UpdateRule::CrossEntropy {
                    elite_fraction: 1.5
                },
                ..d()
            }),
            "elite_fraction"
        );
        assert_eq!(
            name(OptimizerConfig {
                update: UpdateRule::RewardWeighted { temperature: -1.0 },
                ..d()
            }),
            "temperature"
        );
        assert_eq!(
            name(OptimizerConfig {
                min_std: 0.0,
                ..d()
            }),
            "min_std"
        );
        assert_eq!(
            name(OptimizerConfig {
                widen_factor: 1.0,
                ..d()
            }),
            "widen_factor"
        );
        assert!(Optimizer::new(OptimizerConfig { samples: 0, ..d() }).is_err());
    }

    #[test]
    fn config_reads_from_toml() {
        let cfg: OptimizerConfig =
            toml_like("samples = 50\n[update]\nrule = \"reward_weighted\"\ntemperature = 0.5\n");
        assert_eq!(cfg.samples, 50);
        assert_eq!(cfg.update, UpdateRule::RewardWeighted { temperature: 0.5 });
    }

    fn toml_like(s: &str) -> OptimizerConfig {
        toml::from_str(s).unwrap()
    }
}
