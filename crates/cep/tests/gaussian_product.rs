//! The optimiser against the appendix's closed form: a product of K Gaussians with weights β has
//! its maximum at the precision-weighted mean (Σ β_k Σ_k⁻¹)⁻¹ Σ β_k Σ_k⁻¹ μ_k.

mod common;

use cep::{EnergyTree, Optimizer, SearchDistribution, TaskMap, UpdateRule, gaussian_product};
use common::*;
use nalgebra::DMatrix;
use rand::RngExt;

/// Tolerance: 1e-4 in action units (means drawn in [-1, 1], covariances with eigenvalues in
/// [0.05, 2]); CEM with 40 iterations of 1000 samples converges far below it.
const TOL: f64 = 1e-4;

#[test]
fn product_of_random_gaussians_matches_the_closed_form() {
    let mut r = rng(7);
    for d in [3, 7] {
        for k in 2..=5 {
            for case in 0..3 {
                let mut tree = EnergyTree::new(d);
                let mut terms = Vec::new();
                let mut experts = Vec::new();
                for _ in 0..k {
                    let beta = r.random_range(0.2..3.0);
                    let mean = random_vec(&mut r, d, 1.0);
                    let cov = spd(&mut r, d, 0.05, 2.0);
                    tree.push(beta, TaskMap::Identity, gaussian(&mean, &cov))
                        .unwrap();
                    terms.push((
                        beta,
                        DMatrix::identity(d, d),
                        vec![0.0; d],
                        mean.clone(),
                        cov.clone(),
                    ));
                    experts.push((beta, gaussian(&mean, &cov)));
                }
                let expected = least_squares(&terms);
                let refs: Vec<_> = experts.iter().map(|(b, g)| (*b, g)).collect();
                let (product_mean, _) = gaussian_product(&refs);
                assert!(max_abs_diff(&product_mean, expected.as_slice()) < 1e-10);

                let opt = Optimizer::new(precise(1000, 40)).unwrap();
                let init = SearchDistribution::isotropic(&vec![0.0; d], 1.0).unwrap();
                let got = opt.optimize(&tree, &init, 100 + case).unwrap();
                let got = got.solution().expect("unconstrained problems are feasible");
                let err = max_abs_diff(&got.action, expected.as_slice());
                assert!(err < TOL, "d = {d}, K = {k}, case {case}: error {err}");
                assert!(got.energy.is_finite());
            }
        }
    }
}

#[test]
fn reusing_the_noise_across_iterations_still_converges() {
    let mut r = rng(10);
    for d in [3, 7] {
        let (tree, terms) = random_product(&mut r, d, 3);
        let cfg = cep::OptimizerConfig {
            reuse_noise: true,
            ..precise(1000, 40)
        };
        let init = SearchDistribution::isotropic(&vec![0.0; d], 1.0).unwrap();
        let got = Optimizer::new(cfg)
            .unwrap()
            .optimize(&tree, &init, 4)
            .unwrap();
        let err = max_abs_diff(
            &got.solution().unwrap().action,
            least_squares(&terms).as_slice(),
        );
        assert!(err < TOL, "d = {d}: error {err}");
    }
}

#[test]
fn reward_weighted_update_also_converges() {
    let mut r = rng(8);
    let d = 3;
    let (tree, terms) = random_product(&mut r, d, 3);
    let cfg = cep::OptimizerConfig {
        update: UpdateRule::RewardWeighted { temperature: 0.1 },
        ..precise(1000, 40)
    };
    let init = SearchDistribution::isotropic(&[0.0; 3], 1.0).unwrap();
    let got = Optimizer::new(cfg)
        .unwrap()
        .optimize(&tree, &init, 3)
        .unwrap();
    let err = max_abs_diff(
        &got.solution().unwrap().action,
        least_squares(&terms).as_slice(),
    );
    assert!(err < 2e-3, "error {err}");
}

#[test]
fn doubling_one_beta_moves_the_optimum_as_predicted() {
    let mut r = rng(9);
    let d = 3;
    let build = |betas: &[f64], means: &[Vec<f64>], covs: &[DMatrix<f64>]| {
        let mut tree = EnergyTree::new(d);
        let mut terms = Vec::new();
        for i in 0..betas.len() {
            tree.push(betas[i], TaskMap::Identity, gaussian(&means[i], &covs[i]))
                .unwrap();
            terms.push((
                betas[i],
                DMatrix::identity(d, d),
                vec![0.0; d],
                means[i].clone(),
                covs[i].clone(),
            ));
        }
        (tree, least_squares(&terms))
    };
    for case in 0..5 {
        let means: Vec<Vec<f64>> = (0..3).map(|_| random_vec(&mut r, d, 1.0)).collect();
        let covs: Vec<DMatrix<f64>> = (0..3).map(|_| spd(&mut r, d, 0.1, 1.0)).collect();
        let betas = vec![1.0, 0.5, 2.0];
        let mut doubled = betas.clone();
        doubled[case % 3] *= 2.0;
        let (tree, before) = build(&betas, &means, &covs);
        let (tree2, after) = build(&doubled, &means, &covs);
        let predicted_shift = &after - &before;
        assert!(
            predicted_shift.norm() > 1e-2,
            "case {case}: the shift is too small to test"
        );
        let opt = Optimizer::new(precise(1000, 40)).unwrap();
        let init = SearchDistribution::isotropic(&[0.0; 3], 1.0).unwrap();
        let a = opt
            .optimize(&tree, &init, 1)
            .unwrap()
            .solution()
            .unwrap()
            .action
            .clone();
        let b = opt
            .optimize(&tree2, &init, 1)
            .unwrap()
            .solution()
            .unwrap()
            .action
            .clone();
        let shift: Vec<f64> = b.iter().zip(&a).map(|(x, y)| x - y).collect();
        let err = max_abs_diff(&shift, predicted_shift.as_slice());
        assert!(
            err < 2.0 * TOL,
            "case {case}: shift {shift:?}, predicted {predicted_shift:?}"
        );
    }
}
