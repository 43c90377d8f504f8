//! The iiwa's torque guard against KUKA's speed limits and the arm's responsiveness: for
//! settings of `iiwa.torque_fraction`, `iiwa.torque_guard` and `iiwa.solver_pgs_iterations` around
//! the defaults, the fastest joint (as a fraction of its speed limit) under ±2 m/s random steps
//! held for 20 control steps (1/12 s; 10 000 steps from each of the seeds 3–14, the harshest
//! protocol the tests use, on three times their seeds) and under white noise, and the
//! white-noise slope of realised on commanded x-velocity at σ = 0.1 and 0.3 m/s (1400 steps
//! from the fidelity bench's start, seeds 0–4, our RNG's noise). The targets: every
//! joint ≤ 1×, and slopes ≥ 0.8 and ≥ 0.5.
//!
//! `cargo run --release -p env --example speed_limit_tradeoff`
//! (docs/results/arm2/speed_limit_tradeoff.txt)

use env::Env;
use env::puck_hit::{EnvConfig, PuckHit, iiwa};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};

/// The fastest joint seen, as a fraction of its speed limit.
fn fastest(env: &PuckHit, worst: &mut f64) {
    let (qd, limits) = (env.joint_velocities().unwrap(), iiwa::velocity_limits());
    for i in 0..iiwa::DOF {
        *worst = worst.max(qd[i].abs() / limits[i]);
    }
}

fn random_steps(cfg: &EnvConfig, seed: u64) -> f64 {
    let bound = cfg.ee_max_speed;
    let mut env = PuckHit::new(cfg.clone(), seed).unwrap();
    let mut rng = StdRng::seed_from_u64(seed + 8);
    let (mut action, mut worst) = ([0.0; 3], 0.0);
    for k in 0..10_000 {
        if k % 20 == 0 {
            action = [0; 3].map(|_| rng.random_range(-bound..bound));
        }
        if env.step(&action).unwrap().done() {
            env.reset(None);
        }
        fastest(&env, &mut worst);
    }
    worst
}

/// (slope, fastest joint) of 1400 steps of N(0, σ²) per axis from the fidelity bench's start.
fn noise(cfg: &EnvConfig, sigma: f64, seed: u64) -> (f64, f64) {
    let mut env = PuckHit::new(cfg.clone(), 0).unwrap();
    env.reset(Some(0));
    env.set_puck([0.6, 0.4], [0.0, 0.0]);
    env.set_ee([-0.6, 0.0, 0.10]);
    let mut rng = StdRng::seed_from_u64(seed);
    let (mut prev, mut worst) = (env.ee_position(), 0.0);
    let (mut commanded, mut realised) = (Vec::new(), Vec::new());
    for _ in 0..1400 {
        let a = [0; 3].map(|_| {
            let z: f64 = StandardNormal.sample(&mut rng);
            (sigma * z).clamp(-2.0, 2.0)
        });
        env.step(&a).unwrap();
        let p = env.ee_position();
        commanded.push(a[0]);
        realised.push((p[0] - prev[0]) / cfg.ctrl_dt);
        prev = p;
        fastest(&env, &mut worst);
    }
    let n = commanded.len() as f64;
    let mc = commanded.iter().sum::<f64>() / n;
    let mr = realised.iter().sum::<f64>() / n;
    let cov: f64 = commanded
        .iter()
        .zip(&realised)
        .map(|(c, r)| (c - mc) * (r - mr))
        .sum();
    let var: f64 = commanded.iter().map(|c| (c - mc).powi(2)).sum();
    (cov / var, worst)
}

fn main() {
    let defaults = EnvConfig::default();
    let (fraction, guard) = (defaults.iiwa.torque_fraction, defaults.iiwa.torque_guard);
    let pgs = defaults.iiwa.solver_pgs_iterations;
    let mut settings: Vec<(f64, f64, usize)> = vec![(fraction, guard, pgs)];
    settings.extend([0.5, 0.7, 0.8, 1.0].map(|f| (f, guard, pgs)));
    settings.extend([0.0, 0.3, 0.4, 0.6, 0.7].map(|g| (fraction, g, pgs)));
    settings.extend([4, 6].map(|n| (fraction, guard, n)));
    settings.push((0.0, guard, pgs));
    println!(
        "| torque_fraction | torque_guard | iiwa.solver_pgs_iterations | fastest joint, random steps | fastest joint, noise | slope σ = 0.1 | slope σ = 0.3 |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (i, &(fraction, guard, pgs)) in settings.iter().enumerate() {
        let mut cfg = defaults.clone();
        cfg.iiwa.torque_fraction = fraction;
        cfg.iiwa.torque_guard = guard;
        cfg.iiwa.solver_pgs_iterations = pgs;
        let steps = (3..15).map(|s| random_steps(&cfg, s)).fold(0.0, f64::max);
        let mut worst = 0.0f64;
        let mut slope = |sigma: f64| {
            let runs: Vec<(f64, f64)> = (0..5).map(|s| noise(&cfg, sigma, s)).collect();
            worst = runs.iter().map(|r| r.1).fold(worst, f64::max);
            runs.iter().map(|r| r.0).sum::<f64>() / runs.len() as f64
        };
        let (s1, s3) = (slope(0.1), slope(0.3));
        let mark = match (i, fraction) {
            (0, _) => " (default)",
            (_, 0.0) => " (off)",
            _ => "",
        };
        println!(
            "| {fraction}{mark} | {guard} | {pgs} | {steps:.3}× | {worst:.3}× | {s1:.2} | {s3:.2} |"
        );
    }
}
