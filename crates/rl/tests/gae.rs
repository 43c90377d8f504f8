//! GAE against a naive reference: A_t = Σ_l (γλ)^l δ_{t+l} summed explicitly up to the end of
//! t's episode, over random data with terminations, truncations and several episodes per batch.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rl::{Transition, gae};

fn naive(tr: &[Transition], gamma: f64, lambda: f64) -> Vec<f64> {
    let delta = |t: usize| {
        let boot = if tr[t].terminated {
            0.0
        } else {
            gamma * tr[t].next_value
        };
        tr[t].reward + boot - tr[t].value
    };
    (0..tr.len())
        .map(|t| {
            let mut sum = 0.0;
            let mut k = t;
            loop {
                sum += (gamma * lambda).powi((k - t) as i32) * delta(k);
                if tr[k].episode_end || k + 1 == tr.len() {
                    break sum;
                }
                k += 1;
            }
        })
        .collect()
}

#[test]
fn gae_matches_the_naive_sum() {
    let mut rng = StdRng::seed_from_u64(3);
    let (mut terminations, mut truncations) = (0, 0);
    for _ in 0..50 {
        let n = rng.random_range(1..80);
        let tr: Vec<Transition> = (0..n)
            .map(|_| {
                let end = rng.random_range(0.0..1.0) < 0.1;
                let terminated = end && rng.random_range(0.0..1.0) < 0.5;
                terminations += usize::from(terminated);
                truncations += usize::from(end && !terminated);
                Transition {
                    reward: rng.random_range(-5.0..1.0),
                    value: rng.random_range(-3.0..3.0),
                    next_value: rng.random_range(-3.0..3.0),
                    terminated,
                    episode_end: end,
                }
            })
            .collect();
        for (gamma, lambda) in [(0.997, 0.95), (0.9, 1.0), (0.99, 0.0)] {
            let (adv, ret) = gae(&tr, gamma, lambda);
            let expected = naive(&tr, gamma, lambda);
            for t in 0..n {
                assert!(
                    (adv[t] - expected[t]).abs() < 1e-9,
                    "t = {t}: {} vs {}",
                    adv[t],
                    expected[t]
                );
                assert!((ret[t] - (adv[t] + tr[t].value)).abs() < 1e-12);
            }
        }
    }
    assert!(terminations > 10 && truncations > 10);
}

#[test]
fn truncation_bootstraps_and_termination_does_not() {
    let step = |terminated, end| Transition {
        reward: 1.0,
        value: 0.0,
        next_value: 10.0,
        terminated,
        episode_end: end,
    };
    let (adv, _) = gae(&[step(false, true)], 0.5, 0.9);
    assert_eq!(adv, vec![1.0 + 0.5 * 10.0]);
    let (adv, _) = gae(&[step(true, true)], 0.5, 0.9);
    assert_eq!(adv, vec![1.0]);
    // An episode boundary stops the advantage from leaking into the previous episode.
    let (adv, _) = gae(&[step(false, true), step(true, true)], 0.5, 0.9);
    assert_eq!(adv, vec![6.0, 1.0]);
}
