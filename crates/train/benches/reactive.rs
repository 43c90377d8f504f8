//! Control rate of the reactive controllers on one core: `cargo bench -p train --bench reactive`.
//!
//! The decision of each controller (CEP at N = 10 000, I = 2 as configured in
//! configs/reactive_{3d,6d}.toml; APF; RMP) is timed over the states of one recorded CEP episode
//! per environment (every 50th step of start 0), so the active constraints are the ones the
//! benchmark meets. Figures: mean µs per decision (best of 3 passes over the states) and the
//! rate in Hz; the paper requires ≥ 500 Hz.

use std::path::Path;
use std::time::Instant;

use robot::episode::{run_episode, start_configuration};
use robot::kinematics::Arm;
use robot::scene::Method;
use train::reactive::bench::Bench;

fn main() {
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let arm = Arm::kuka_lwr();
    println!("| task | controller | environment | states | µs / decision | rate [Hz] |");
    println!("|---|---|---|---|---|---|");
    for file in ["reactive_3d.toml", "reactive_6d.toml"] {
        let bench = Bench::load(&configs.join(file), &[], None).expect("the shipped config loads");
        let cfg = &bench.cfg;
        let r = &cfg.reactive;
        for (e, env) in bench.environments.iter().enumerate() {
            let q0 = start_configuration(&arm, &cfg.start, env, r.link_radius, r.seed, 0)
                .expect("a start");
            // States along a CEP episode (q only: the velocity is recomputed by differences).
            let mut trace = Vec::new();
            run_episode(cfg, Method::Cep, env, e, 0, &q0, Some((&mut trace, 50)))
                .expect("the episode runs");
            let states: Vec<(Vec<f64>, Vec<f64>)> = trace
                .windows(2)
                .map(|w| {
                    let qd = w[1]
                        .iter()
                        .zip(&w[0])
                        .map(|(b, a)| (b - a) / (50.0 / r.rate_hz))
                        .collect();
                    (w[0].clone(), qd)
                })
                .collect();
            let goal = env.goal(r.task);
            for method in [Method::Cep, Method::Apf, Method::Rmp] {
                let controller = cfg.controller(method);
                let mut best = f64::INFINITY;
                for _ in 0..3 {
                    let start = Instant::now();
                    for (q, qd) in &states {
                        let a = controller
                            .action(&arm, q, qd, &goal, &env.obstacles, r.link_radius, r.seed)
                            .expect("a decision");
                        std::hint::black_box(a);
                    }
                    best = best.min(start.elapsed().as_secs_f64() / states.len() as f64);
                }
                println!(
                    "| {} | {} | {} | {} | {:.1} | {:.0} |",
                    &file[9..11],
                    method.key(),
                    env.name,
                    states.len(),
                    best * 1e6,
                    1.0 / best
                );
            }
        }
    }
}
