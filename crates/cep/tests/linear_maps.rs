//! Gaussians defined in task spaces and pulled back through random linear maps a ↦ J a + b: the
//! optimiser matches the closed-form weighted least-squares optimum.

mod common;

use cep::{EnergyTree, Optimizer, SearchDistribution, TaskMap};
use common::*;
use nalgebra::DMatrix;
use rand::RngExt;

#[test]
fn pulled_back_gaussians_match_least_squares() {
    let mut r = rng(11);
    for d in [3, 7] {
        for case in 0..6 {
            let mut tree = EnergyTree::new(d);
            let mut terms = Vec::new();
            // Enough task-space rows in total that the problem is well posed.
            let mut rows = 0;
            while rows < d + 2 {
                let m = r.random_range(1..=3);
                rows += m;
                let j = DMatrix::from_fn(m, d, |_, _| r.random_range(-1.0..1.0));
                let bias = random_vec(&mut r, m, 0.5);
                let mean = random_vec(&mut r, m, 1.0);
                let cov = spd(&mut r, m, 0.2, 2.0);
                let beta = r.random_range(0.5..2.0);
                tree.push(
                    beta,
                    TaskMap::linear(&j, Some(&bias)).unwrap(),
                    gaussian(&mean, &cov),
                )
                .unwrap();
                terms.push((beta, j, bias, mean, cov));
            }
            let expected = least_squares(&terms);
            let opt = Optimizer::new(precise(1000, 60)).unwrap();
            let init = SearchDistribution::isotropic(&vec![0.0; d], 1.0).unwrap();
            let got = opt.optimize(&tree, &init, case).unwrap();
            let got = got.solution().unwrap();
            // Error measured in the problem's own metric: the optimum is as good as the closed
            // form up to a negligible energy gap.
            let expected_energy = tree_energy(&tree, expected.as_slice());
            assert!(
                expected_energy - got.energy < 1e-6,
                "d = {d}, case {case}: energy {} vs optimum {expected_energy}",
                got.energy
            );
            let err = max_abs_diff(&got.action, expected.as_slice());
            assert!(err < 2e-3, "d = {d}, case {case}: error {err}");
        }
    }
}

fn tree_energy(tree: &EnergyTree, a: &[f64]) -> f64 {
    use cep::Energy;
    tree.energy(a)
}
