//! The networks' tanh: a rational approximation within 1e-6 of the exact value, the same bits in
//! burn and in the plain-Rust forward, and a backward pass whose gradient is 1 - tanh².

use burn::prelude::*;

fn grid() -> Vec<f32> {
    (0..=4000).map(|k| -10.0 + k as f32 * 0.005).collect()
}

#[test]
fn values_are_within_a_millionth_and_agree_with_the_plain_forward() {
    let xs = grid();
    let device = Device::flex();
    let t = Tensor::<2>::from_data(TensorData::new(xs.clone(), [1, xs.len()]), &device);
    let ys = rl::tanh(t).into_data().try_to_vec::<f32>().unwrap();
    for (&x, &y) in xs.iter().zip(&ys) {
        assert!(
            (y as f64 - (x as f64).tanh()).abs() < 1e-6,
            "tanh({x}) = {y}"
        );
        assert!(y.abs() <= 1.0);
        assert_eq!(y.to_bits(), rl::tanh_f32(x).to_bits(), "at {x}");
    }
}

#[test]
fn the_gradient_is_one_minus_the_square() {
    let xs = grid();
    let device = Device::flex().autodiff();
    let x =
        Tensor::<2>::from_data(TensorData::new(xs.clone(), [1, xs.len()]), &device).require_grad();
    // d/dx Σ w·tanh(x) = w (1 - tanh²x), with weights that differ per element.
    let w: Vec<f32> = (0..xs.len()).map(|k| 1.0 + (k % 7) as f32).collect();
    let wt = Tensor::<2>::from_data(TensorData::new(w.clone(), [1, xs.len()]), &device);
    let y = rl::tanh(x.clone());
    let value = y.clone().inner().into_data().try_to_vec::<f32>().unwrap();
    let grads = (y * wt).sum().backward();
    let g = x
        .grad(&grads)
        .unwrap()
        .into_data()
        .try_to_vec::<f32>()
        .unwrap();
    for k in 0..xs.len() {
        let exact = w[k] as f64 * (1.0 - (xs[k] as f64).tanh().powi(2));
        assert!(
            (g[k] as f64 - exact).abs() < 4e-6 * w[k] as f64,
            "x = {}: {} vs {exact}",
            xs[k],
            g[k]
        );
        // x·s + (y - x·s) rounds back to y, or to a neighbour of it.
        let ulps = (value[k].to_bits() as i64 - rl::tanh_f32(xs[k]).to_bits() as i64).abs();
        assert!(ulps <= 1, "x = {}: {ulps} ulp", xs[k]);
    }
}
