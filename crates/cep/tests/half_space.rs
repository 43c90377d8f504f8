//! A Gaussian plus a hard half-space: the answer is always feasible and lands on the analytic
//! constrained optimum, μ projected onto the half-space in the Mahalanobis metric of Σ.

mod common;

use cep::{EnergyTree, HalfSpace, Optimizer, Outcome, SearchDistribution, TaskMap};
use common::*;
use nalgebra::DVector;

/// Tolerance on the action (means in [-1, 1], unit normals, offsets in [-0.8, 0.8]): 2e-3; the
/// worst of these 1000 cases measured 5e-4 with the default smoothing.
const TOL: f64 = 2e-3;

#[test]
fn constrained_optimum_is_the_mahalanobis_projection() {
    let mut r = rng(21);
    let opt = Optimizer::new(precise(1000, 25)).unwrap();
    let mut active = 0;
    for case in 0..1000u64 {
        let d = 3;
        let mean = random_vec(&mut r, d, 1.0);
        let cov = spd(&mut r, d, 0.05, 1.0);
        let normal = random_vec(&mut r, d, 1.0);
        let norm = normal.iter().map(|v| v * v).sum::<f64>().sqrt();
        let normal: Vec<f64> = normal.iter().map(|v| v / norm).collect();
        let offset = random_vec(&mut r, 1, 0.8)[0];
        let h = HalfSpace::new(&normal, offset).unwrap();
        let mut tree = EnergyTree::new(d);
        tree.push(1.0, TaskMap::Identity, gaussian(&mean, &cov))
            .unwrap();
        tree.push(1.0, TaskMap::Identity, h.clone()).unwrap();

        let (mu, n) = (
            DVector::from_column_slice(&mean),
            DVector::from_column_slice(&normal),
        );
        let excess = n.dot(&mu) - offset;
        let expected = if excess <= 0.0 {
            mu.clone()
        } else {
            active += 1;
            let sn = &cov * &n;
            &mu - sn * (excess / n.dot(&(&cov * &n)))
        };
        let init = SearchDistribution::isotropic(&vec![0.0; d], 1.0).unwrap();
        let Outcome::Feasible(sol) = opt.optimize(&tree, &init, case).unwrap() else {
            panic!("case {case}: a half-space always leaves room");
        };
        assert!(
            h.contains(&sol.action),
            "case {case}: infeasible answer {:?}",
            sol.action
        );
        assert!(sol.action.iter().all(|v| v.is_finite()));
        let err = max_abs_diff(&sol.action, expected.as_slice());
        assert!(
            err < TOL,
            "case {case} (active: {}): error {err}",
            excess > 0.0
        );
    }
    assert!(active > 300, "too few active constraints to test: {active}");
}
