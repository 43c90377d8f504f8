//! Decision times of the CEP optimiser. `cargo bench -p cep`
//!
//! 1. The RL decision: 3-D action, Go-To + table avoidance + high-level Gaussian (+ the speed
//!    box), I = 3, over N = 100 … 10 000.
//! 2. The paper's reactive setting: 7-D action, 8 linear task maps (3×7), 8 energies (4
//!    Gaussians, 4 half-spaces), N = 10 000, I = 2.
//!
//! 3. The exact argmax (`solver = "exact"`, clarabel) against the sampler at the RL prior's
//!    settings (N = 1000, I = 3): decision time, and over 1000 random RL states (end effector
//!    near the table, a random high-level Gaussian) what the sampler leaves above the
//!    optimum (the cost ½ (a − μ)ᵀ H (a − μ) above the unconstrained optimum μ, as a ratio to the
//!    exact action's) and the distance between the two actions; the exact reactive tree's time.
//!
//! Each runs sequentially on one thread (`parallel = false`) and on a 2-thread rayon pool.
//! "same seed" passes one seed to every decision, so the reused noise is drawn once per thread;
//! "new seed" draws it for every decision.

use cep::Prior;
use std::time::Instant;

use cep::{
    Energy, EnergyTree, Gaussian, HalfSpace, Optimizer, OptimizerConfig, SearchDistribution,
    Solver, TaskMap,
};
use env::puck_hit::{PuckHitPrior, PuckHitPriorConfig};
use nalgebra::DMatrix;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// Seconds per call: the fastest of 5 rounds of `budget_s / 5` each (this VM's speed drifts).
fn time_per_call(mut f: impl FnMut(u64), budget_s: f64) -> f64 {
    f(0); // warm-up
    let mut seed = 1;
    (0..5)
        .map(|_| {
            let start = Instant::now();
            let mut calls = 0u64;
            while start.elapsed().as_secs_f64() < budget_s / 5.0 {
                f(seed);
                seed += 1;
                calls += 1;
            }
            start.elapsed().as_secs_f64() / calls as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn on_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn rl_decision() {
    // End effector 5 mm above the table, the high-level Gaussian pulling down: the table
    // constraint is active and decides the answer.
    let mut obs = vec![0.0; 18];
    obs[0..3].copy_from_slice(&[-0.55, 0.02, 0.035]);
    obs[3..6].copy_from_slice(&[-0.4, 0.0, 0.00245]);
    obs[15..18].copy_from_slice(&[0.6, 0.1, 0.00245]);
    let high = Gaussian::diagonal(&[0.8, 0.2, -1.0], &[0.04, 0.04, 0.04]).unwrap();
    println!("RL decision (3-D, Go-To + table + high-level Gaussian + box), I = 3, noise reused:");
    println!(
        "{:>7} {:>22} {:>21} {:>22}",
        "N", "same seed, 1 thr (µs)", "new seed, 1 thr (µs)", "same seed, 2 thr (µs)"
    );
    for n in [100, 300, 1000, 3000, 10_000] {
        let mut row = Vec::new();
        for (threads, parallel, same_seed) in [(1, false, true), (1, false, false), (2, true, true)]
        {
            let cfg = PuckHitPriorConfig {
                optimizer: OptimizerConfig {
                    samples: n,
                    iterations: 3,
                    parallel,
                    ..PuckHitPriorConfig::default().optimizer
                },
                ..PuckHitPriorConfig::default()
            };
            let prior = PuckHitPrior::new(cfg).unwrap();
            let t = on_threads(threads, || {
                time_per_call(
                    |seed| {
                        let seed = if same_seed { 0 } else { seed };
                        std::hint::black_box(prior.compose(&obs, &high, seed).unwrap());
                    },
                    1.0,
                )
            });
            row.push(t * 1e6);
        }
        println!("{n:>7} {:>22.1} {:>21.1} {:>22.1}", row[0], row[1], row[2]);
    }
}

fn reactive_tree() -> EnergyTree {
    let d = 7;
    let mut tree = EnergyTree::new(d);
    for k in 0..8 {
        let j = DMatrix::from_fn(3, d, |r, c| {
            (((r * 7 + c * 3 + k * 5) % 11) as f64 - 5.0) / 5.0
        });
        let map = TaskMap::linear(&j, Some(&[0.1, -0.1, 0.05])).unwrap();
        if k % 2 == 0 {
            let mean = [k as f64 * 0.1, -0.2, 0.3];
            tree.push(
                1.0,
                map,
                Gaussian::diagonal(&mean, &[0.5, 0.8, 1.2]).unwrap(),
            )
            .unwrap();
        } else {
            tree.push(0.1, map, HalfSpace::new(&[0.3, -0.5, 0.8], 2.0).unwrap())
                .unwrap();
        }
    }
    tree
}

fn reactive_decision() {
    let tree = reactive_tree();
    assert_eq!(tree.dim(), 7);
    println!(
        "Reactive decision (7-D, 8 linear maps 3×7, 4 Gaussians + 4 half-spaces), N = 10 000, I = 2:"
    );
    for (label, reuse_noise, same_seed) in [
        ("fresh noise each iteration, new seed", false, false),
        ("noise reused, new seed per decision ", true, false),
        ("noise reused, same seed            ", true, true),
    ] {
        for (threads, parallel) in [(1, false), (2, true)] {
            let cfg = OptimizerConfig {
                samples: 10_000,
                iterations: 2,
                parallel,
                reuse_noise,
                ..OptimizerConfig::default()
            };
            let opt = Optimizer::new(cfg).unwrap();
            let init = SearchDistribution::isotropic(&[0.0; 7], 1.0).unwrap();
            let t = on_threads(threads, || {
                time_per_call(
                    |seed| {
                        let seed = if same_seed { 0 } else { seed };
                        std::hint::black_box(opt.optimize(&tree, &init, seed).unwrap());
                    },
                    2.0,
                )
            });
            println!(
                "  {label}, {threads} thread(s): {:.3} ms ({:.0} Hz)",
                t * 1e3,
                1.0 / t
            );
        }
    }
}

/// Median and maximum of `v`.
fn median_max(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[v.len() - 1])
}

fn exact_vs_sampling() {
    let sampled = PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap();
    let mut cfg = PuckHitPriorConfig::default();
    cfg.optimizer.solver = Solver::Exact;
    let exact = PuckHitPrior::new(cfg).unwrap();
    let mut obs = vec![0.0; 18];
    obs[0..3].copy_from_slice(&[-0.55, 0.02, 0.035]);
    obs[3..6].copy_from_slice(&[-0.4, 0.0, 0.00245]);
    obs[15..18].copy_from_slice(&[0.6, 0.1, 0.00245]);
    let high = Gaussian::diagonal(&[0.8, 0.2, -1.0], &[0.04, 0.04, 0.04]).unwrap();
    let t_s = time_per_call(|_| drop(sampled.compose(&obs, &high, 0).unwrap()), 1.0);
    let t_e = time_per_call(|_| drop(exact.compose(&obs, &high, 0).unwrap()), 1.0);
    println!("Exact argmax against the sampler (1 thread):");
    println!(
        "  RL decision: sampler N = 1000, I = 3: {:.1} µs; exact: {:.1} µs",
        t_s * 1e6,
        t_e * 1e6
    );
    let mut rng = StdRng::seed_from_u64(5);
    let (mut dist, mut ratio, mut fallbacks, mut binding) = (Vec::new(), Vec::new(), 0, 0);
    for _ in 0..1000 {
        let mut o = vec![0.0; 18];
        o[0] = rng.random_range(-0.9..0.0);
        o[1] = rng.random_range(-0.4..0.4);
        o[2] = rng.random_range(0.031..0.1);
        o[3] = rng.random_range(-0.6..0.2);
        o[4] = rng.random_range(-0.3..0.3);
        o[15] = 0.6;
        let mean: Vec<f64> = (0..3).map(|_| rng.random_range(-2.0..2.0)).collect();
        let h = Gaussian::isotropic(&mean, rng.random_range(0.001..1.0)).unwrap();
        let qp = sampled.tree(&o, Some(&h)).unwrap().as_qp().unwrap();
        let a = sampled.compose(&o, &h, 0).unwrap();
        let b = exact.compose(&o, &h, 0).unwrap().action;
        if a.fallback {
            fallbacks += 1;
            continue;
        }
        let (ca, cb) = (qp.cost(&a.action).unwrap(), qp.cost(&b).unwrap());
        dist.push(
            a.action
                .iter()
                .zip(&b)
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f64>()
                .sqrt(),
        );
        if cb > 1e-9 {
            binding += 1;
            ratio.push(ca / cb);
        }
    }
    let ((dm, dx), (rm, rx)) = (median_max(dist), median_max(ratio));
    println!(
        "  over 1000 RL states ({fallbacks} where the sampler found nothing feasible, left out; a \
         constraint binds in {binding}): |a_sampled - a_exact| median {dm:.2e}, max {dx:.2e} m/s; \
         cost ratio where a constraint binds median {rm:.3}, max {rx:.3}"
    );
    let tree = reactive_tree();
    let init = SearchDistribution::isotropic(&[0.0; 7], 1.0).unwrap();
    let exact = Optimizer::new(OptimizerConfig {
        solver: Solver::Exact,
        ..OptimizerConfig::default()
    })
    .unwrap();
    let t = time_per_call(|_| drop(exact.optimize(&tree, &init, 0).unwrap()), 1.0);
    println!(
        "  reactive tree (7-D): exact {:.1} µs ({:.0} Hz)",
        t * 1e6,
        1.0 / t
    );
}

fn main() {
    rl_decision();
    reactive_decision();
    exact_vs_sampling();
}
