//! When every sample is forbidden the optimiser says so, widening its search on the way, and
//! never returns NaN.

mod common;

use cep::{
    EnergyTree, Gaussian, HalfSpace, Optimizer, OptimizerConfig, Outcome, SearchDistribution,
    TaskMap, UpdateRule,
};

#[test]
fn all_forbidden_is_infeasible_not_nan() {
    for update in [
        UpdateRule::CrossEntropy {
            elite_fraction: 0.2,
        },
        UpdateRule::RewardWeighted { temperature: 1.0 },
    ] {
        let cfg = OptimizerConfig {
            samples: 200,
            iterations: 4,
            update,
            ..OptimizerConfig::default()
        };
        let init = SearchDistribution::isotropic(&[0.0, 0.0], 0.5).unwrap();
        let out = Optimizer::new(cfg)
            .unwrap()
            .optimize(&common::contradiction(), &init, 5)
            .unwrap();
        assert_eq!(out, Outcome::Infeasible { samples: 800 });
    }
}

#[test]
fn widening_finds_a_far_feasible_region() {
    // Only x >= 3 is allowed; the search starts at 0 with std 0.1, where nothing is feasible.
    let mut tree = EnergyTree::new(1);
    tree.push(
        1.0,
        TaskMap::Identity,
        Gaussian::isotropic(&[0.0], 1.0).unwrap(),
    )
    .unwrap();
    tree.push(
        1.0,
        TaskMap::Identity,
        HalfSpace::new(&[-1.0], -3.0).unwrap(),
    )
    .unwrap();
    let cfg = OptimizerConfig {
        samples: 500,
        iterations: 12,
        ..OptimizerConfig::default()
    };
    let init = SearchDistribution::isotropic(&[0.0], 0.1).unwrap();
    let out = Optimizer::new(cfg)
        .unwrap()
        .optimize(&tree, &init, 9)
        .unwrap();
    let sol = out.solution().expect("widening reaches x >= 3");
    assert!(sol.widened >= 2, "widened {} times", sol.widened);
    assert!(
        sol.action[0] >= 3.0 && sol.action[0] < 3.2,
        "{:?}",
        sol.action
    );
    assert!(sol.energy.is_finite());
}
