//! Control rate of the reactive controllers on one core: `cargo bench -p train --bench reactive`.
//!
//! The decision of each controller (CEP at N = 10 000, I = 2 as configured in
//! configs/reactive_{3d,6d}.toml; APF; RMP) is timed over the states of one recorded CEP episode
//! per environment (every 50th step of start 0), so the active constraints are the ones the
//! benchmark meets, on both scene sets (the hard scenes of reactive_{3d,6d}.toml and the
//! calibrated ones of reactive_{3d,6d}_calibrated.toml). Figures: mean µs per decision (best of 3 passes over the states) and the
//! rate in Hz; the paper requires ≥ 500 Hz. `cep_exact` is CEP with the exact argmax of each
//! step's tree (a quadratic programme, clarabel) instead of the sampler, `cep_slow_approach` CEP
//! with the obstacle rule's approach allowance.
//!
//! Second table, the sampler's suboptimality on the same states: the cost of an action is
//! ½ (a − μ)ᵀ H (a − μ) above the optimum μ of the step's Gaussians alone (0 when no constraint
//! binds); per environment, the median and largest ratio of the sampled action's cost to the
//! exact optimum's (states where a constraint binds), and the distance between the two actions,
//! rad/s².

use std::path::Path;
use std::time::Instant;

use cep::Energy;
use reactive::benchmark::bench::Bench;
use reactive::benchmark::episode::{run_episode, start_configuration};
use reactive::benchmark::scene::ControllerKind;
use reactive::kinematics::Arm;
use reactive::{Controller, Kinematics, ReachState};

fn main() {
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let arm = Arm::kuka_lwr();
    println!("| scenes | task | controller | environment | states | µs / decision | rate [Hz] |");
    println!("|---|---|---|---|---|---|---|");
    let mut gaps = Vec::new();
    for (set, file) in [
        ("hard", "reactive_3d.toml"),
        ("hard", "reactive_6d.toml"),
        ("calibrated", "reactive_3d_calibrated.toml"),
        ("calibrated", "reactive_6d_calibrated.toml"),
    ] {
        let bench = Bench::load(&configs.join(file), &[], None).expect("the shipped config loads");
        let cfg = &bench.cfg;
        let r = &cfg.reactive;
        let task = &file[9..11];
        for (e, env) in bench.environments.iter().enumerate() {
            let q0 = start_configuration(&arm, &cfg.start, env, r.link_radius, r.seed, 0)
                .expect("a start");
            // States along a CEP episode (q only: the velocity is recomputed by differences).
            let mut trace = Vec::new();
            run_episode(
                cfg,
                ControllerKind::Cep,
                env,
                e,
                0,
                &q0,
                Some((&mut trace, 50)),
            )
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
            gaps.push((
                set,
                task,
                env.name.clone(),
                suboptimality(&bench, e, &states),
            ));
            for method in [
                ControllerKind::Cep,
                ControllerKind::CepExact,
                ControllerKind::CepSlowApproach,
                ControllerKind::Apf,
                ControllerKind::Rmp,
            ] {
                let controller = cfg.controller(method);
                let mut best = f64::INFINITY;
                for _ in 0..3 {
                    let start = Instant::now();
                    for (q, qd) in &states {
                        let a = controller
                            .action(
                                &ReachState {
                                    arm: &arm,
                                    q,
                                    qd,
                                    goal: &goal,
                                    obstacles: &env.obstacles,
                                    link_radius: r.link_radius,
                                },
                                r.seed,
                            )
                            .expect("a decision");
                        std::hint::black_box(a);
                    }
                    best = best.min(start.elapsed().as_secs_f64() / states.len() as f64);
                }
                println!(
                    "| {set} | {task} | {} | {} | {} | {:.1} | {:.0} |",
                    method.key(),
                    env.name,
                    states.len(),
                    best * 1e6,
                    1.0 / best
                );
            }
        }
    }
    println!();
    println!(
        "| scenes | task | environment | states, constraint binding | cost ratio median | cost ratio max | ‖Δq̈‖ median [rad/s²] | ‖Δq̈‖ max [rad/s²] |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (set, task, name, (binding, ratios, dists)) in gaps {
        let ((rm, rx), (dm, dx)) = (median_max(ratios), median_max(dists));
        println!("| {set} | {task} | {name} | {binding} | {rm:.2} | {rx:.2} | {dm:.3} | {dx:.3} |");
    }
}

fn median_max(mut v: Vec<f64>) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[v.len() - 1])
}

/// (states with a binding constraint, cost ratios, action distances) of the sampler against the
/// exact argmax on `states` of environment `e`.
fn suboptimality(
    bench: &Bench,
    e: usize,
    states: &[(Vec<f64>, Vec<f64>)],
) -> (usize, Vec<f64>, Vec<f64>) {
    let (cfg, env) = (&bench.cfg, &bench.environments[e]);
    let r = &cfg.reactive;
    let arm = Arm::kuka_lwr();
    let goal = env.goal(r.task);
    let exact = cfg.controller(ControllerKind::CepExact);
    let (mut binding, mut ratios, mut dists) = (0, Vec::new(), Vec::new());
    for (q, qd) in states {
        let kin = Kinematics::new(&arm, q);
        let state = ReachState {
            arm: &arm,
            q,
            qd,
            goal: &goal,
            obstacles: &env.obstacles,
            link_radius: r.link_radius,
        };
        let tree = cfg.cep.tree(&state, &kin).expect("a tree");
        let a_s = cfg.cep.action(&state, r.seed).expect("a decision");
        let a_e = exact.action(&state, r.seed).expect("a decision");
        let (es, ee) = (tree.energy(&a_s), tree.energy(&a_e));
        if !(es.is_finite() && ee.is_finite()) {
            continue; // a braking fallback
        }
        let qp = tree
            .as_qp()
            .expect("the reactive tree is a quadratic programme");
        let (Some(cs), Some(ce)) = (qp.cost(&a_s), qp.cost(&a_e)) else {
            continue;
        };
        dists.push(
            a_s.iter()
                .zip(&a_e)
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f64>()
                .sqrt(),
        );
        if ce > 1e-9 {
            binding += 1;
            ratios.push(cs / ce);
        }
    }
    (binding, ratios, dists)
}
