//! Same seed, same bits — on 1 thread, 2 threads, or sequentially.

use cep::{
    EnergyTree, Gaussian, HalfSpace, Optimizer, OptimizerConfig, SearchDistribution, TaskMap,
};

fn problem() -> EnergyTree {
    let mut tree = EnergyTree::new(3);
    tree.push(
        1.0,
        TaskMap::Identity,
        Gaussian::diagonal(&[0.3, -0.2, 0.5], &[0.2, 0.5, 1.0]).unwrap(),
    )
    .unwrap();
    tree.push(
        2.0,
        TaskMap::Identity,
        Gaussian::isotropic(&[-0.1, 0.4, 0.0], 0.3).unwrap(),
    )
    .unwrap();
    tree.push(
        1.0,
        TaskMap::Identity,
        HalfSpace::new(&[0.0, 0.0, 1.0], 0.1).unwrap(),
    )
    .unwrap();
    tree
}

fn run(threads: usize, parallel: bool, seed: u64) -> Vec<u64> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let cfg = OptimizerConfig {
            samples: 3000,
            iterations: 4,
            chunk_size: 128,
            parallel,
            ..OptimizerConfig::default()
        };
        let init = SearchDistribution::isotropic(&[0.0; 3], 1.0).unwrap();
        let out = Optimizer::new(cfg)
            .unwrap()
            .optimize(&problem(), &init, seed)
            .unwrap();
        let s = out.solution().unwrap();
        let mut bits: Vec<u64> = s.action.iter().map(|v| v.to_bits()).collect();
        bits.push(s.energy.to_bits());
        bits.push(s.feasible_fraction.to_bits());
        bits
    })
}

#[test]
fn thread_count_does_not_change_the_bits() {
    let one = run(1, true, 42);
    assert_eq!(one, run(2, true, 42));
    assert_eq!(one, run(2, false, 42));
    assert_eq!(one, run(1, true, 42));
    assert_ne!(one, run(1, true, 43));
}
