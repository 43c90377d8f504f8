//! The actor (a Gaussian with a state-independent learnable log-std) and the critic, as burn
//! modules, orthogonally initialised from the run's RNG; their tanh; and a plain-Rust copy of
//! their forward pass for evaluation and parameter checks (the rollout runs burn's batched
//! forward, faster at 30 rows: docs/benchmarks.md).
//!
//! # Shapes
//! Observations are `[batch, obs_dim]`, actions `[batch, act_dim]`, values `[batch, 1]`.

use burn::module::Param;
use burn::nn::Linear;
use burn::prelude::*;
use nalgebra::DMatrix;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

/// tanh's odd rational approximation x·P(x²)/Q(x²) on [-7.905, 7.905] (±1 in f32 outside), with
/// P of degree 6 and Q of degree 3 in x²: Eigen's `generic_fast_tanh_float`, a few ulp from the
/// exact value. Odd coefficients of P from x¹ to x¹³, then Q's from x⁰ to x⁶.
const TANH_CLAMP: f32 = 7.905_311;
const TANH_P: [f32; 7] = [
    4.893_524_6e-3,
    6.372_619_3e-4,
    1.485_722_4e-5,
    5.122_297e-8,
    -8.604_672e-11,
    2.000_188e-13,
    -2.760_768_5e-16,
];
const TANH_Q: [f32; 4] = [4.893_525e-3, 2.268_434_6e-3, 1.185_347_1e-4, 1.198_258_4e-6];

/// The rational tanh of one value, in the same operation order as [`tanh`] on tensors (so the
/// two agree to the bit).
#[inline(always)]
pub fn tanh_f32(x: f32) -> f32 {
    let x = x.clamp(-TANH_CLAMP, TANH_CLAMP);
    let x2 = x * x;
    let mut p = TANH_P[6];
    for c in TANH_P[..6].iter().rev() {
        p = p * x2 + c;
    }
    let mut q = TANH_Q[3];
    for c in TANH_Q[..3].iter().rev() {
        q = q * x2 + c;
    }
    x * p / q
}

/// The rational tanh of a tensor and, when `slope`, its derivative 1 - y², in one pass over the
/// values (burn's own `tanh` calls libm once per element, and its autodiff recomputes it in the
/// backward pass: 70 % of an update; a composition of burn's arithmetic ops takes 28 passes).
fn rational_tanh(x: Tensor<2>, slope: bool) -> (Tensor<2>, Option<Tensor<2>>) {
    let (shape, device) = (x.dims(), x.device());
    let mut values = x
        .into_data()
        .try_into_vec::<f32>()
        .expect("f32 activations");
    // pulp compiles the loops for the widest SIMD this CPU has (AVX-512 here), chosen at run time.
    let mut slopes = slope.then(|| vec![0.0f32; values.len()]);
    pulp::Arch::new().dispatch(Tanh {
        values: &mut values,
        slopes: slopes.as_deref_mut(),
    });
    let tensor = |v: Vec<f32>| Tensor::<2>::from_data(TensorData::new(v, shape), &device);
    (tensor(values), slopes.map(tensor))
}

/// [`rational_tanh`]'s loop as pulp's SIMD operation (a closure is not inlined into pulp's
/// `target_feature` functions, so it would run at the baseline instruction set).
struct Tanh<'a> {
    values: &'a mut [f32],
    slopes: Option<&'a mut [f32]>,
}

impl pulp::WithSimd for Tanh<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        match self.slopes {
            Some(slopes) => {
                for (v, s) in self.values.iter_mut().zip(slopes.iter_mut()) {
                    *v = tanh_f32(*v);
                    *s = 1.0 - *v * *v;
                }
            }
            None => self.values.iter_mut().for_each(|v| *v = tanh_f32(*v)),
        }
    }
}

/// The activation: the rational tanh, with the derivative 1 - y² taken from the output. On an
/// autodiff tensor the value is computed without autodiff and joined to the graph as
/// x·s + (y - x·s) with s = 1 - y² constant: the value is y (to within an ulp of the rounding),
/// the gradient s.
pub fn tanh(x: Tensor<2>) -> Tensor<2> {
    if !x.is_autodiff() {
        return rational_tanh(x, false).0;
    }
    let (y, slope) = rational_tanh(x.clone().inner(), true);
    let linear = x * slope.expect("slope requested").autodiff();
    let offset = y - linear.clone().inner();
    linear + offset.autodiff()
}

/// A tanh multilayer perceptron.
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

/// An orthogonal `rows × cols` matrix scaled by `gain` (Saxe et al. 2014, as CleanRL's
/// `layer_init`): the Q factor of a Gaussian matrix, sign-corrected.
fn orthogonal(rows: usize, cols: usize, gain: f64, rng: &mut StdRng) -> Vec<f32> {
    let (tall, short) = (rows.max(cols), rows.min(cols));
    let a = DMatrix::<f64>::from_fn(tall, short, |_, _| StandardNormal.sample(rng));
    let qr = a.qr();
    let (mut q, r) = (qr.q(), qr.r());
    for j in 0..short {
        if r[(j, j)] < 0.0 {
            q.column_mut(j).neg_mut();
        }
    }
    let q = if rows >= cols { q } else { q.transpose() };
    (0..rows * cols)
        .map(|ij| (gain * q[(ij / cols, ij % cols)]) as f32)
        .collect()
}

impl Mlp {
    /// Layers `sizes[0] → sizes[1] → … → sizes[last]`, hidden weights orthogonal with gain √2, the
    /// output layer with `out_gain`, biases zero.
    pub fn new(sizes: &[usize], out_gain: f64, rng: &mut StdRng, device: &Device) -> Self {
        let last = sizes.len() - 2;
        let layers = sizes
            .windows(2)
            .enumerate()
            .map(|(k, w)| {
                let gain = if k == last {
                    out_gain
                } else {
                    std::f64::consts::SQRT_2
                };
                // burn's Linear stores W as [d_input, d_output]: y = x W + b.
                let weight = orthogonal(w[0], w[1], gain, rng);
                Linear {
                    weight: Param::from_data(TensorData::new(weight, [w[0], w[1]]), device),
                    bias: Some(Param::from_data(
                        TensorData::new(vec![0.0f32; w[1]], [w[1]]),
                        device,
                    )),
                }
            })
            .collect();
        Self { layers }
    }

    /// y = W_L tanh(… tanh(W_1 x + b_1) …) + b_L.
    pub fn forward(&self, mut x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len() - 1;
        for (k, layer) in self.layers.iter().enumerate() {
            x = layer.forward(x);
            if k < last {
                x = tanh(x);
            }
        }
        x
    }

    /// The weights as plain vectors, for [`PlainMlp`].
    pub fn to_plain(&self) -> PlainMlp {
        let layers = self
            .layers
            .iter()
            .map(|l| {
                let [d_in, d_out] = l.weight.val().dims();
                let w = l
                    .weight
                    .val()
                    .into_data()
                    .try_to_vec::<f32>()
                    .expect("f32 weights");
                let b = match &l.bias {
                    Some(b) => b.val().into_data().try_to_vec::<f32>().expect("f32 biases"),
                    None => vec![0.0; d_out],
                };
                (d_in, d_out, w, b)
            })
            .collect();
        PlainMlp { layers }
    }
}

/// The forward pass of an [`Mlp`] in plain Rust, without burn's tensors (the deterministic policy
/// of `train eval` and the viewer, the finiteness probe after an update); the same bits as burn's
/// forward up to gemm's summation order.
#[derive(Debug, Clone, PartialEq)]
pub struct PlainMlp {
    /// (d_in, d_out, W row-major [d_in, d_out], b).
    layers: Vec<(usize, usize, Vec<f32>, Vec<f32>)>,
}

impl PlainMlp {
    /// Input width.
    pub fn input_dim(&self) -> usize {
        self.layers.first().map_or(0, |l| l.0)
    }

    /// Output width.
    pub fn output_dim(&self) -> usize {
        self.layers.last().map_or(0, |l| l.1)
    }

    /// Forward pass of `batch` rows of `x` (row-major `[batch, d_in]`), in f32 like burn.
    ///
    /// Each output is its bias plus x_i · w_io added in the order of i, whatever the batch: a
    /// tile of 4 rows (a batch's last rows: 1) × 16 outputs is accumulated in registers over i,
    /// and pulp compiles the loops for the widest SIMD this CPU has (one lane per output);
    /// neither changes an output's bits.
    pub fn forward(&self, x: &[f32], batch: usize) -> Vec<f32> {
        pulp::Arch::new().dispatch(Forward {
            net: self,
            x,
            batch,
        })
    }

    #[inline(always)]
    fn forward_tiled(&self, x: &[f32], batch: usize) -> Vec<f32> {
        let mut cur = x.to_vec();
        let last = self.layers.len() - 1;
        for (k, (d_in, d_out, w, b)) in self.layers.iter().enumerate() {
            let (d_in, d_out) = (*d_in, *d_out);
            let mut next = vec![0.0f32; batch * d_out];
            // Rows four at a time, then one at a time (an evaluation's single observation).
            let full = batch / TILE_ROWS * TILE_ROWS;
            let blocks = (0..full)
                .step_by(TILE_ROWS)
                .map(|r0| (r0, TILE_ROWS))
                .chain((full..batch).map(|r0| (r0, 1)));
            for (r0, rows) in blocks {
                let mut o0 = 0;
                while o0 + TILE_OUTS <= d_out {
                    let at = (r0, o0);
                    if rows == TILE_ROWS {
                        tile::<TILE_ROWS>(&cur, w, b, &mut next, at, (d_in, d_out));
                    } else {
                        tile::<1>(&cur, w, b, &mut next, at, (d_in, d_out));
                    }
                    o0 += TILE_OUTS;
                }
                // The outputs past the last full tile (the 3 of an actor's mean, the critic's 1).
                for r in r0..r0 + rows {
                    for o in o0..d_out {
                        let mut v = b[o];
                        for i in 0..d_in {
                            v += cur[r * d_in + i] * w[i * d_out + o];
                        }
                        next[r * d_out + o] = v;
                    }
                }
            }
            if k < last {
                next.iter_mut().for_each(|v| *v = tanh_f32(*v));
            }
            cur = next;
        }
        cur
    }
}

/// [`PlainMlp::forward`] as pulp's SIMD operation: its loops are compiled once per instruction
/// set inside pulp's `target_feature` functions (a closure is not inlined there).
struct Forward<'a> {
    net: &'a PlainMlp,
    x: &'a [f32],
    batch: usize,
}

impl pulp::WithSimd for Forward<'_> {
    type Output = Vec<f32>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Vec<f32> {
        self.net.forward_tiled(self.x, self.batch)
    }
}

/// Rows of a register tile of [`PlainMlp::forward`] (a batch's last rows go one at a time).
const TILE_ROWS: usize = 4;
/// Outputs of a register tile: one AVX-512 vector, two AVX2 ones.
const TILE_OUTS: usize = 16;

/// Outputs `o0 .. o0 + TILE_OUTS` of rows `r0 .. r0 + R` of one layer: each starts at its bias
/// and adds x_i · w_io in the order of i, the tile held in registers.
#[inline(always)]
fn tile<const R: usize>(
    x: &[f32],
    w: &[f32],
    b: &[f32],
    out: &mut [f32],
    (r0, o0): (usize, usize),
    (d_in, d_out): (usize, usize),
) {
    let bias: &[f32; TILE_OUTS] = b[o0..o0 + TILE_OUTS].try_into().expect("a full tile");
    let mut acc = [*bias; R];
    let starts: [usize; R] = std::array::from_fn(|r| (r0 + r) * d_in);
    for i in 0..d_in {
        let w_i: &[f32; TILE_OUTS] = w[i * d_out + o0..i * d_out + o0 + TILE_OUTS]
            .try_into()
            .expect("a full tile");
        for (a, start) in acc.iter_mut().zip(starts) {
            let xi = x[start + i];
            for (v, wij) in a.iter_mut().zip(w_i) {
                *v += xi * wij;
            }
        }
    }
    for (r, a) in acc.iter().enumerate() {
        out[(r0 + r) * d_out + o0..(r0 + r) * d_out + o0 + TILE_OUTS].copy_from_slice(a);
    }
}

/// The actor π_θ(a | s) = N(μ_θ(s), diag(exp(log_std))²).
#[derive(Module, Debug)]
pub struct Actor {
    /// μ_θ.
    pub mean: Mlp,
    /// log σ, state-independent.
    pub log_std: Param<Tensor<1>>,
}

impl Actor {
    /// Layers `obs_dim → hidden… → act_dim`, output gain `out_gain` (CleanRL: 0.01), σ = `std0`.
    pub fn new(
        obs_dim: usize,
        hidden: &[usize],
        act_dim: usize,
        std0: f64,
        out_gain: f64,
        rng: &mut StdRng,
        device: &Device,
    ) -> Self {
        let mut sizes = vec![obs_dim];
        sizes.extend_from_slice(hidden);
        sizes.push(act_dim);
        let log_std = vec![std0.ln() as f32; act_dim];
        Self {
            mean: Mlp::new(&sizes, out_gain, rng, device),
            log_std: Param::from_data(TensorData::new(log_std, [act_dim]), device),
        }
    }
}

impl Actor {
    /// log σ as f64, one entry per action dimension.
    pub fn log_std_values(&self) -> Vec<f64> {
        let data = self.log_std.val().into_data();
        data.try_to_vec::<f32>()
            .expect("f32 log-std")
            .iter()
            .map(|&v| v as f64)
            .collect()
    }
}

/// The critic V_φ(s).
#[derive(Module, Debug)]
pub struct Critic {
    /// V_φ.
    pub value: Mlp,
}

impl Critic {
    /// Layers `obs_dim → hidden… → 1`, output gain 1 (CleanRL).
    pub fn new(obs_dim: usize, hidden: &[usize], rng: &mut StdRng, device: &Device) -> Self {
        let mut sizes = vec![obs_dim];
        sizes.extend_from_slice(hidden);
        sizes.push(1);
        Self {
            value: Mlp::new(&sizes, 1.0, rng, device),
        }
    }
}

/// Σ_i log N(a_i | μ_i, σ_i²) per row.
///
/// # Shapes
/// `mean`, `actions`: `[batch, d]`; `log_std`: `[d]`; returns `[batch]`.
pub fn log_prob(mean: Tensor<2>, log_std: Tensor<1>, actions: Tensor<2>) -> Tensor<1> {
    let [batch, d] = mean.dims();
    let log_std = log_std.unsqueeze::<2>().expand([batch, d]);
    let z = (actions - mean) / log_std.clone().exp();
    let per_dim = z.square().mul_scalar(-0.5) - log_std - 0.5 * (2.0 * std::f64::consts::PI).ln();
    per_dim.sum_dim(1).reshape([batch])
}

/// Entropy of N(μ, diag σ²): Σ_i (log σ_i + ½ log(2πe)).
///
/// # Shapes
/// `log_std`: `[d]`; returns `[1]`.
pub fn entropy(log_std: Tensor<1>) -> Tensor<1> {
    let d = log_std.dims()[0];
    log_std
        .sum()
        .add_scalar(0.5 * d as f64 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln())
}

/// PPO's clipped surrogate loss (Schulman et al. 2017, eq. 7), negated for minimisation:
/// -mean(min(ρ A, clip(ρ, 1 - ε, 1 + ε) A)), ρ = exp(log π_new - log π_old).
///
/// # Shapes
/// All inputs `[batch]`; returns `[1]`.
pub fn clipped_surrogate(
    new_log_prob: Tensor<1>,
    old_log_prob: Tensor<1>,
    advantages: Tensor<1>,
    clip: f64,
) -> Tensor<1> {
    let ratio = (new_log_prob - old_log_prob).exp();
    let unclipped = ratio.clone() * advantages.clone();
    let clipped = ratio.clamp(1.0 - clip, 1.0 + clip) * advantages;
    unclipped.min_pair(clipped).mean().neg()
}

/// An agent before any learning, as a run's first fit explores: the actor initialised as a run
/// initialises it (orthogonal, `ppo.actor_out_gain`, from `rng`) and a_H drawn from
/// N(μ_θ(s), std0² I). For measuring what exploration does before training changes it.
#[derive(Debug, Clone)]
pub struct UntrainedAgent {
    mean: PlainMlp,
    std0: f64,
}

impl UntrainedAgent {
    /// An agent for observations of `obs_dim` and actions a_H of `act_dim`.
    pub fn new(obs_dim: usize, act_dim: usize, ppo: &crate::PpoConfig, rng: &mut StdRng) -> Self {
        let actor = Actor::new(
            obs_dim,
            &ppo.actor_hidden,
            act_dim,
            ppo.std0,
            ppo.actor_out_gain,
            rng,
            &Device::flex(),
        );
        Self {
            mean: actor.mean.to_plain(),
            std0: ppo.std0,
        }
    }

    /// a_H ~ N(μ_θ(obs), std0² I), the noise from `rng`.
    pub fn sample(&self, obs: &[f64], rng: &mut StdRng) -> Vec<f64> {
        let x: Vec<f32> = obs.iter().map(|&v| v as f32).collect();
        self.mean
            .forward(&x, 1)
            .iter()
            .map(|&m| {
                let e: f64 = StandardNormal.sample(rng);
                m as f64 + self.std0 * e
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The forward pass one row and one output at a time: bias, then x_i · w_io in the order of
    /// i, then the activation.
    fn reference(net: &PlainMlp, x: &[f32], batch: usize) -> Vec<f32> {
        let mut cur = x.to_vec();
        let last = net.layers.len() - 1;
        for (k, (d_in, d_out, w, b)) in net.layers.iter().enumerate() {
            let mut next = Vec::with_capacity(batch * d_out);
            for r in 0..batch {
                for o in 0..*d_out {
                    let mut v = b[o];
                    for i in 0..*d_in {
                        v += cur[r * d_in + i] * w[i * d_out + o];
                    }
                    next.push(if k < last { tanh_f32(v) } else { v });
                }
            }
            cur = next;
        }
        cur
    }

    #[test]
    fn the_blocked_forward_gives_each_rows_bits_whatever_the_batch() {
        let mut rng = StdRng::seed_from_u64(3);
        let mut uniform =
            |n: usize| -> Vec<f32> { (0..n).map(|_| rng.random_range(-1.0..1.0)).collect() };
        let layers = [(18, 256), (256, 256), (256, 3)]
            .into_iter()
            .map(|(d_in, d_out)| (d_in, d_out, uniform(d_in * d_out), uniform(d_out)))
            .collect();
        let net = PlainMlp { layers };
        // 13 rows: three full tiles of rows and a partial one; 256 and 3 outputs: full tiles of
        // outputs and a tail.
        let x = uniform(13 * 18);
        let batched = net.forward(&x, 13);
        assert_eq!(batched, reference(&net, &x, 13));
        for (r, row) in x.chunks_exact(18).enumerate() {
            assert_eq!(net.forward(row, 1), batched[r * 3..(r + 1) * 3]);
        }
    }
}
