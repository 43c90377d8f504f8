//! Runs decisions in a loop for profiling:
//! `DECISIONS=200 WHICH=reactive cargo run --release -p env --example profile_decision`.
use cep::Prior;
use cep::{
    EnergyTree, Gaussian, HalfSpace, Optimizer, OptimizerConfig, SearchDistribution, TaskMap,
};
use env::puck_hit::{PuckHitPrior, PuckHitPriorConfig};
use nalgebra::DMatrix;
fn main() {
    let count: u64 = std::env::var("DECISIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000);
    if std::env::var("WHICH").is_ok_and(|w| w == "reactive") {
        let mut tree = EnergyTree::new(7);
        for k in 0..8 {
            let j = DMatrix::from_fn(3, 7, |r, c| {
                (((r * 7 + c * 3 + k * 5) % 11) as f64 - 5.0) / 5.0
            });
            let map = TaskMap::linear(&j, Some(&[0.1, -0.1, 0.05])).unwrap();
            if k % 2 == 0 {
                tree.push(
                    1.0,
                    map,
                    Gaussian::diagonal(&[k as f64 * 0.1, -0.2, 0.3], &[0.5, 0.8, 1.2]).unwrap(),
                )
                .unwrap();
            } else {
                tree.push(0.1, map, HalfSpace::new(&[0.3, -0.5, 0.8], 2.0).unwrap())
                    .unwrap();
            }
        }
        let cfg = OptimizerConfig {
            samples: 10_000,
            iterations: 2,
            parallel: false,
            reuse_noise: true,
            ..OptimizerConfig::default()
        };
        let opt = Optimizer::new(cfg).unwrap();
        let init = SearchDistribution::isotropic(&[0.0; 7], 1.0).unwrap();
        let mut s = 0.0;
        for _ in 0..count {
            s += opt
                .optimize(&tree, &init, 0)
                .unwrap()
                .solution()
                .unwrap()
                .action[0];
        }
        println!("{s}");
        return;
    }
    let mut obs = vec![0.0; 18];
    obs[0..3].copy_from_slice(&[-0.55, 0.02, 0.035]);
    obs[3..6].copy_from_slice(&[-0.4, 0.0, 0.00245]);
    obs[15..18].copy_from_slice(&[0.6, 0.1, 0.00245]);
    let high = Gaussian::diagonal(&[0.8, 0.2, -1.0], &[0.04, 0.04, 0.04]).unwrap();
    let cfg = PuckHitPriorConfig {
        optimizer: OptimizerConfig {
            parallel: false,
            ..PuckHitPriorConfig::default().optimizer
        },
        ..PuckHitPriorConfig::default()
    };
    let prior = PuckHitPrior::new(cfg).unwrap();
    let mut s = 0.0;
    for _ in 0..count {
        s += prior.compose(&obs, &high, 0).unwrap().action[0];
    }
    println!("{s}");
}
