//! The exact argmax (`solver = "exact"`): a hand-solved programme, never below the sampling
//! optimiser on random Gaussian + half-space + box problems, infeasibility and trees it cannot
//! solve reported as such, and the RL prior decided exactly.

mod common;

use cep::{
    BoxBounds, CepError, Energy, EnergyTree, Gaussian, HalfSpace, Optimizer, OptimizerConfig,
    Outcome, SearchDistribution, Solver, TaskMap,
};
use nalgebra::DMatrix;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

fn exact() -> Optimizer {
    Optimizer::new(OptimizerConfig {
        solver: Solver::Exact,
        ..OptimizerConfig::default()
    })
    .unwrap()
}

fn start(d: usize) -> SearchDistribution {
    SearchDistribution::isotropic(&vec![0.0; d], 1.0).unwrap()
}

#[test]
fn a_hand_solved_programme() {
    // max N(a | (1, 1), I) s.t. a_0 + a_1 <= 1 and a_0 in [-0.2, 0.3]: a = (0.3, 0.7).
    let mut tree = EnergyTree::new(2);
    tree.push(
        1.0,
        TaskMap::Identity,
        Gaussian::isotropic(&[1.0, 1.0], 1.0).unwrap(),
    )
    .unwrap();
    tree.push(
        1.0,
        TaskMap::Identity,
        HalfSpace::new(&[1.0, 1.0], 1.0).unwrap(),
    )
    .unwrap();
    tree.push(
        1.0,
        TaskMap::selection(&[0], 2).unwrap(),
        BoxBounds::new(&[-0.2], &[0.3]).unwrap(),
    )
    .unwrap();
    let Outcome::Feasible(s) = exact().optimize(&tree, &start(2), 0).unwrap() else {
        panic!("feasible")
    };
    assert!(
        (s.action[0] - 0.3).abs() < 1e-6 && (s.action[1] - 0.7).abs() < 1e-6,
        "{:?}",
        s.action
    );
    assert!(s.energy.is_finite() && (s.energy - tree.energy(&s.action)).abs() < 1e-12);
}

#[test]
fn never_below_the_sampling_optimiser() {
    let mut rng = StdRng::seed_from_u64(3);
    let sampling = Optimizer::new(OptimizerConfig {
        samples: 4000,
        iterations: 20,
        ..OptimizerConfig::default()
    })
    .unwrap();
    let mut gaps = Vec::new();
    for k in 0..100 {
        let d = rng.random_range(2..=7);
        let m = rng.random_range(1..=3);
        let mut tree = EnergyTree::new(d);
        // A Gaussian behind a random m × d map, a broad one on the whole action, two
        // half-spaces through random points, a box.
        let j = DMatrix::from_fn(m, d, |_, _| rng.random_range(-1.0..1.0));
        let mean: Vec<f64> = (0..m).map(|_| rng.random_range(-2.0..2.0)).collect();
        tree.push(
            1.0,
            TaskMap::linear(&j, None).unwrap(),
            Gaussian::isotropic(&mean, 0.1).unwrap(),
        )
        .unwrap();
        tree.push(
            1.0,
            TaskMap::Identity,
            Gaussian::isotropic(&vec![0.0; d], 4.0).unwrap(),
        )
        .unwrap();
        for _ in 0..2 {
            let n: Vec<f64> = (0..d).map(|_| rng.random_range(-1.0..1.0)).collect();
            tree.push(
                1.0,
                TaskMap::Identity,
                HalfSpace::new(&n, rng.random_range(0.0..0.5)).unwrap(),
            )
            .unwrap();
        }
        tree.push(
            1.0,
            TaskMap::Identity,
            BoxBounds::new(&vec![-1.5; d], &vec![1.5; d]).unwrap(),
        )
        .unwrap();
        let Outcome::Feasible(e) = exact().optimize(&tree, &start(d), 0).unwrap() else {
            panic!("0 is feasible in problem {k}")
        };
        let s = sampling.optimize(&tree, &start(d), k).unwrap();
        let s = s.solution().expect("0 is feasible");
        assert!(
            e.energy >= s.energy - 1e-7,
            "problem {k}: exact {} < sampled {}",
            e.energy,
            s.energy
        );
        gaps.push(e.energy - s.energy);
    }
    // Not trivially equal: the sampler falls short somewhere.
    assert!(gaps.iter().any(|g| *g > 1e-6), "{gaps:?}");
}

#[test]
fn infeasible_and_unsolvable_trees_are_reported() {
    let tree = common::contradiction();
    assert!(matches!(
        exact().optimize(&tree, &start(2), 0).unwrap(),
        Outcome::Infeasible { .. }
    ));
    // A nested tree is not flattened.
    let mut outer = EnergyTree::new(2);
    outer.push(1.0, TaskMap::Identity, tree).unwrap();
    assert!(matches!(
        exact().optimize(&outer, &start(2), 0),
        Err(CepError::NotQuadratic { .. })
    ));
    // No Gaussian: the energy is flat, every allowed action is a maximum; one of them.
    let mut free = EnergyTree::new(1);
    free.push(1.0, TaskMap::Identity, HalfSpace::new(&[1.0], 1.0).unwrap())
        .unwrap();
    let Outcome::Feasible(s) = exact().optimize(&free, &start(1), 0).unwrap() else {
        panic!("a half-line is feasible")
    };
    assert!(s.action[0] <= 1.0 && s.energy == 0.0, "{s:?}");
}
