//! The statistics Agarwal et al. recommend for multi-seed RL comparisons ("Deep RL at the Edge of
//! the Statistical Precipice", NeurIPS 2021; the `rliable` library): the interquartile mean,
//! percentile confidence intervals from a stratified bootstrap, performance profiles and the
//! probability of improvement. With one task, as in a sweep here, the stratified bootstrap
//! resamples a member's runs with replacement.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// Bootstrap resamples of every interval in a report (rliable's default is 2 000 for the
/// aggregate estimates; more makes the percentile ends steadier).
pub const RESAMPLES: usize = 5_000;

/// The arithmetic mean (NaN for no values).
pub fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// The interquartile mean: the mean of the values left after cutting ⌊n/4⌋ from each end of the
/// sorted sample (rliable's `scipy.stats.trim_mean(x, 0.25)`): IQM(1..8) = mean(3, 4, 5, 6) =
/// 4.5; with fewer than 4 values nothing is cut and it is the mean.
pub fn iqm(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let cut = v.len() / 4;
    mean(&v[cut..v.len() - cut])
}

/// P(X > Y) for one draw from each sample: the fraction of pairs (x, y) with x > y, ties counting
/// one half (the Mann–Whitney U statistic over m·n, rliable's probability of improvement for one
/// task).
pub fn probability_of_improvement(x: &[f64], y: &[f64]) -> f64 {
    let mut wins = 0.0;
    for a in x {
        for b in y {
            wins += if a > b {
                1.0
            } else if a == b {
                0.5
            } else {
                0.0
            };
        }
    }
    wins / (x.len() * y.len()) as f64
}

/// An estimate with its 95 % percentile bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// The statistic on the sample itself.
    pub estimate: f64,
    /// 2.5th percentile of the bootstrap distribution.
    pub low: f64,
    /// 97.5th percentile.
    pub high: f64,
}

impl Interval {
    /// `estimate [low, high]` with `digits` decimals.
    pub fn show(&self, digits: usize) -> String {
        format!(
            "{:.digits$} [{:.digits$}, {:.digits$}]",
            self.estimate, self.low, self.high
        )
    }
}

/// The q-quantile (0..=1) of sorted values, linearly interpolated (numpy's default).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos - pos.floor());
    if i + 1 < sorted.len() {
        sorted[i] + frac * (sorted[i + 1] - sorted[i])
    } else {
        sorted[i]
    }
}

fn percentile_interval(estimate: f64, mut boot: Vec<f64>) -> Interval {
    boot.sort_by(f64::total_cmp);
    Interval {
        estimate,
        low: quantile(&boot, 0.025),
        high: quantile(&boot, 0.975),
    }
}

fn resample(rng: &mut StdRng, xs: &[f64], out: &mut Vec<f64>) {
    out.clear();
    out.extend((0..xs.len()).map(|_| xs[rng.random_range(0..xs.len())]));
}

/// `statistic` of `xs` with a 95 % percentile interval from `resamples` bootstrap resamples of
/// `xs` (with replacement, same size), drawn from an RNG seeded with `seed`.
///
/// # Panics
/// If `xs` is empty or `resamples` is 0 (programmer errors).
pub fn bootstrap(
    xs: &[f64],
    statistic: fn(&[f64]) -> f64,
    resamples: usize,
    seed: u64,
) -> Interval {
    assert!(!xs.is_empty() && resamples > 0, "a sample and resamples");
    let mut rng = StdRng::seed_from_u64(seed);
    let mut buf = Vec::with_capacity(xs.len());
    let boot = (0..resamples)
        .map(|_| {
            resample(&mut rng, xs, &mut buf);
            statistic(&buf)
        })
        .collect();
    percentile_interval(statistic(xs), boot)
}

/// [`probability_of_improvement`] of `x` over `y` with a 95 % percentile interval, each
/// resample drawing both samples anew (independently, with replacement).
///
/// # Panics
/// If either sample is empty or `resamples` is 0 (programmer errors).
pub fn bootstrap_improvement(x: &[f64], y: &[f64], resamples: usize, seed: u64) -> Interval {
    assert!(
        !x.is_empty() && !y.is_empty() && resamples > 0,
        "two samples and resamples"
    );
    let mut rng = StdRng::seed_from_u64(seed);
    let (mut bx, mut by) = (Vec::new(), Vec::new());
    let boot = (0..resamples)
        .map(|_| {
            resample(&mut rng, x, &mut bx);
            resample(&mut rng, y, &mut by);
            probability_of_improvement(&bx, &by)
        })
        .collect();
    percentile_interval(probability_of_improvement(x, y), boot)
}

/// A performance profile: at each threshold τ, the fraction of `scores` above τ.
pub fn performance_profile(scores: &[f64], thresholds: &[f64]) -> Vec<f64> {
    thresholds
        .iter()
        .map(|t| scores.iter().filter(|&&s| s > *t).count() as f64 / scores.len() as f64)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_like_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 4.0);
        assert_eq!(quantile(&v, 0.5), 2.5);
        assert!((quantile(&v, 0.025) - 1.075).abs() < 1e-12);
    }

    #[test]
    fn profiles_count_the_runs_above_each_threshold() {
        let p = performance_profile(&[1.0, 2.0, 3.0, 4.0], &[0.0, 1.0, 2.5, 4.0]);
        assert_eq!(p, [1.0, 0.75, 0.5, 0.0]);
    }
}
