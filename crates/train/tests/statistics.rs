//! The report's statistics against cases computed by hand, and the bootstrap's coverage on a
//! distribution whose mean is known.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use train::stats::{
    bootstrap, bootstrap_improvement, iqm, mean, performance_profile, probability_of_improvement,
};

#[test]
fn iqm_trims_a_quarter_from_each_end() {
    let one_to_eight: Vec<f64> = (1..=8).map(f64::from).collect();
    assert_eq!(iqm(&one_to_eight), 4.5); // mean of 3, 4, 5, 6
    // Order does not matter, and an outlier in a trimmed quarter does not move it.
    assert_eq!(iqm(&[8.0, 1.0, 6.0, 3.0, 5.0, 2.0, 7.0, 4.0]), 4.5);
    assert_eq!(iqm(&[-1e9, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 1e9]), 4.5);
    // n = 5 cuts one each side: mean of 2, 3, 4.
    assert_eq!(iqm(&[1.0, 2.0, 3.0, 4.0, 100.0]), 3.0);
    // Fewer than 4 values: nothing to cut.
    assert_eq!(iqm(&[1.0, 2.0, 6.0]), 3.0);
    assert_eq!(mean(&[1.0, 2.0, 6.0]), 3.0);
}

#[test]
fn probability_of_improvement_counts_pairs_with_half_ties() {
    assert_eq!(
        probability_of_improvement(&[5.0, 6.0, 7.0], &[1.0, 2.0]),
        1.0
    );
    assert_eq!(
        probability_of_improvement(&[1.0, 2.0], &[5.0, 6.0, 7.0]),
        0.0
    );
    let same = [1.0, 2.0, 3.0];
    assert_eq!(probability_of_improvement(&same, &same), 0.5);
    // (3 > 1, 3 > 2, 3 = 3 → 2.5) + (4 beats all three → 3) over 6 pairs.
    assert_eq!(
        probability_of_improvement(&[3.0, 4.0], &[1.0, 2.0, 3.0]),
        5.5 / 6.0
    );
}

#[test]
fn bootstrap_intervals_of_degenerate_samples_are_points() {
    let ci = bootstrap(&[2.0; 5], mean, 2000, 1);
    assert_eq!((ci.estimate, ci.low, ci.high), (2.0, 2.0, 2.0));
    let p = bootstrap_improvement(&[5.0, 6.0, 7.0], &[1.0, 2.0], 2000, 2);
    assert_eq!((p.estimate, p.low, p.high), (1.0, 1.0, 1.0));
    // Seeded: the same seed gives the same interval, another seed another.
    let xs = [1.0, 4.0, 2.0, 8.0, 5.0, 7.0];
    assert_eq!(bootstrap(&xs, mean, 2000, 3), bootstrap(&xs, mean, 2000, 3));
    assert_ne!(bootstrap(&xs, mean, 2000, 3), bootstrap(&xs, mean, 2000, 4));
    let ci = bootstrap(&xs, mean, 2000, 3);
    assert!(ci.low < ci.estimate && ci.estimate < ci.high, "{ci:?}");
    // The bootstrap distribution of the mean has the std of the sample's (population) std over
    // √n, here 2.5 / √6: the 95 % percentile interval spans about 2 · 1.96 of it around 4.5.
    let sd = 2.5 / 6f64.sqrt();
    let width = ci.high - ci.low;
    assert!((width / (2.0 * 1.96 * sd) - 1.0).abs() < 0.15, "{ci:?}");
    assert!((0.5 * (ci.high + ci.low) - 4.5).abs() < 0.3, "{ci:?}");
}

#[test]
fn the_percentile_interval_of_the_mean_covers_the_true_mean_about_95_percent_of_the_time() {
    // Samples of 30 from U(0, 1), whose mean is 0.5; 400 experiments.
    let mut rng = StdRng::seed_from_u64(2021);
    let trials = 400;
    let mut covered = 0;
    for t in 0..trials {
        let xs: Vec<f64> = (0..30).map(|_| rng.random_range(0.0..1.0)).collect();
        let ci = bootstrap(&xs, mean, 2000, t);
        covered += usize::from(ci.low <= 0.5 && 0.5 <= ci.high);
    }
    let rate = covered as f64 / trials as f64;
    // Binomial(400, 0.95) has a std of 1.1 %; the percentile interval runs slightly narrow at
    // n = 30.
    assert!((0.90..=0.985).contains(&rate), "coverage {rate}");
}

#[test]
fn profiles_fall_from_one_to_zero() {
    let p = performance_profile(&[1.0, 2.0, 3.0], &[0.0, 1.5, 2.5, 3.0]);
    assert_eq!(p, [1.0, 2.0 / 3.0, 1.0 / 3.0, 0.0]);
}
