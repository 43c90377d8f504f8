//! PPO's clipped loss and the diagonal Gaussian log-prob on a hand-made batch, against values
//! computed by hand.

use burn::prelude::*;
use rl::{clipped_surrogate, entropy, log_prob};

fn t1(xs: &[f32], device: &Device) -> Tensor<1> {
    Tensor::from_data(TensorData::new(xs.to_vec(), [xs.len()]), device)
}

fn t2(xs: &[f32], rows: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(
        TensorData::new(xs.to_vec(), [rows, xs.len() / rows]),
        device,
    )
}

fn close(a: f32, b: f64) -> bool {
    (a as f64 - b).abs() < 1e-5 * (1.0 + b.abs())
}

#[test]
fn diagonal_gaussian_log_prob_and_entropy() {
    let device = Device::flex();
    let half_log_2pi = 0.5 * (2.0 * std::f64::consts::PI).ln();
    // Row 0: a = (1, 0), μ = (0, 0), σ = (1, 2): -½·1 - 0 - c + (-½·0 - ln 2 - c).
    // Row 1: a = (0.5, -1), μ = (1, 1), σ = (1, 2): -½·0.25 - c + (-½·1 - ln 2 - c).
    let mean = t2(&[0.0, 0.0, 1.0, 1.0], 2, &device);
    let actions = t2(&[1.0, 0.0, 0.5, -1.0], 2, &device);
    let log_std = t1(&[0.0, 2.0f32.ln()], &device);
    let lp = log_prob(mean, log_std.clone(), actions)
        .into_data()
        .try_to_vec::<f32>()
        .unwrap();
    let ln2 = 2.0f64.ln();
    assert!(close(lp[0], -0.5 - 2.0 * half_log_2pi - ln2), "{lp:?}");
    assert!(
        close(lp[1], -0.125 - 0.5 - 2.0 * half_log_2pi - ln2),
        "{lp:?}"
    );
    let h = entropy(log_std).into_scalar::<f32>();
    let per_dim = 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln();
    assert!(close(h, ln2 + 2.0 * per_dim), "{h}");
}

#[test]
fn clipped_surrogate_matches_hand_computation() {
    let device = Device::flex();
    // Ratios e^{0.5} = 1.6487, e^{-0.5} = 0.6065, e^{0.1} = 1.1052, e^{-0.1} = 0.9048 with
    // advantages +1, +2, -1, -3 and ε = 0.2:
    //   min(1.6487·1, 1.2·1)       = 1.2
    //   min(0.6065·2, 0.8·2)       = 1.2131
    //   min(1.1052·-1, 1.1052·-1)  = -1.1052   (inside the clip range)
    //   min(0.9048·-3, 0.9048·-3)  = -2.7145
    // loss = -mean = -(1.2 + 1.2131 - 1.1052 - 2.7145) / 4
    let new = t1(&[0.5, -0.5, 0.1, -0.1], &device);
    let old = t1(&[0.0, 0.0, 0.0, 0.0], &device);
    let adv = t1(&[1.0, 2.0, -1.0, -3.0], &device);
    let loss = clipped_surrogate(new, old, adv, 0.2).into_scalar::<f32>();
    let e = |x: f64| x.exp();
    let expected = -(1.2 + 2.0 * e(-0.5) - e(0.1) - 3.0 * e(-0.1)) / 4.0;
    assert!(close(loss, expected), "{loss} vs {expected}");
    // Negative advantage with a ratio below 1 - ε takes the clipped (pessimistic) value.
    let loss = clipped_surrogate(
        t1(&[-1.0], &device),
        t1(&[0.0], &device),
        t1(&[-1.0], &device),
        0.2,
    )
    .into_scalar::<f32>();
    assert!(close(loss, 0.8), "{loss}");
}
