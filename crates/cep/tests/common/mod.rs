//! Helpers shared by the integration tests: random Gaussians and closed-form optima.
#![allow(dead_code)]

use cep::{EnergyTree, Gaussian, HalfSpace, OptimizerConfig, TaskMap, UpdateRule};
use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// A random symmetric positive-definite matrix with eigenvalues in [lo, hi].
pub fn spd(rng: &mut StdRng, d: usize, lo: f64, hi: f64) -> DMatrix<f64> {
    let a = DMatrix::from_fn(d, d, |_, _| rng.random_range(-1.0..1.0));
    let q = a.qr().q();
    let eig = DMatrix::from_diagonal(&DVector::from_fn(d, |_, _| rng.random_range(lo..hi)));
    let m = &q * eig * q.transpose();
    (&m + m.transpose()) * 0.5
}

pub fn random_vec(rng: &mut StdRng, d: usize, scale: f64) -> Vec<f64> {
    (0..d).map(|_| rng.random_range(-scale..scale)).collect()
}

pub fn gaussian(mean: &[f64], cov: &DMatrix<f64>) -> Gaussian {
    Gaussian::full(mean, cov).unwrap()
}

/// A precise search: many iterations, tiny floor.
pub fn precise(samples: usize, iterations: usize) -> OptimizerConfig {
    OptimizerConfig {
        samples,
        iterations,
        update: UpdateRule::CrossEntropy {
            elite_fraction: 0.1,
        },
        min_std: 1e-7,
        ..OptimizerConfig::default()
    }
}

/// A Gaussian term behind a linear map: (β, J, b, μ, Σ).
pub type Term = (f64, DMatrix<f64>, Vec<f64>, Vec<f64>, DMatrix<f64>);

/// A tree of `k` unit-weight random Gaussians in `d` dimensions and its terms for
/// [`least_squares`].
pub fn random_product(rng: &mut StdRng, d: usize, k: usize) -> (cep::EnergyTree, Vec<Term>) {
    let mut tree = cep::EnergyTree::new(d);
    let mut terms = Vec::new();
    for _ in 0..k {
        let mean = random_vec(rng, d, 1.0);
        let cov = spd(rng, d, 0.05, 2.0);
        tree.push(1.0, cep::TaskMap::Identity, gaussian(&mean, &cov))
            .unwrap();
        terms.push((1.0, DMatrix::identity(d, d), vec![0.0; d], mean, cov));
    }
    (tree, terms)
}

/// argmax of Σ_k β_k E_k(J_k a + b_k) for Gaussian E_k: (Σ β JᵀPJ)⁻¹ Σ β JᵀP(μ - b).
pub fn least_squares(terms: &[Term]) -> DVector<f64> {
    let d = terms[0].1.ncols();
    let mut h = DMatrix::zeros(d, d);
    let mut g = DVector::zeros(d);
    for (beta, j, bias, mean, cov) in terms {
        let p = cov.clone().try_inverse().unwrap();
        let r = DVector::from_column_slice(mean) - DVector::from_column_slice(bias);
        h += j.transpose() * &p * j * *beta;
        g += j.transpose() * &p * r * *beta;
    }
    h.try_inverse().unwrap() * g
}

pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// N(0, I) on 2-D actions with x <= -1 and x >= 1: nothing is allowed.
pub fn contradiction() -> EnergyTree {
    let mut tree = EnergyTree::new(2);
    tree.push(
        1.0,
        TaskMap::Identity,
        Gaussian::isotropic(&[0.0, 0.0], 1.0).unwrap(),
    )
    .unwrap();
    // x <= -1 and x >= 1: nothing is allowed.
    tree.push(
        1.0,
        TaskMap::Identity,
        HalfSpace::new(&[1.0, 0.0], -1.0).unwrap(),
    )
    .unwrap();
    tree.push(
        1.0,
        TaskMap::Identity,
        HalfSpace::new(&[-1.0, 0.0], -1.0).unwrap(),
    )
    .unwrap();
    tree
}
