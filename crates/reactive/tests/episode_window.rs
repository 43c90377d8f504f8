//! The episode loop's final-motion window, recomputed by hand from a trace of every step: the
//! flange's path and the error it closed over the last `WINDOW_S`, its final speed and the final
//! clearance (until now only `FinalMotion::cause` was tested, on hand-made inputs).

use std::path::Path;

use nalgebra::{DVector, Vector3};
use reactive::benchmark::bench::Bench;
use reactive::benchmark::episode::{run_episode, start_configuration};
use reactive::benchmark::scene::{ControllerKind, WINDOW_S};
use reactive::kinematics::Arm;
use reactive::{Kinematics, clearance};

#[test]
fn final_motion_is_the_last_window_of_the_trace() {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let mut bench = Bench::load(&root.join("configs/reactive_3d.toml"), &[], None).unwrap();
    bench.cfg.reactive.duration_s = 4.0;
    let (cfg, arm) = (&bench.cfg, Arm::kuka_lwr());
    let r = &cfg.reactive;
    let dt = 1.0 / r.rate_hz;
    for (e, scene) in bench.environments.iter().enumerate().take(3) {
        for method in [ControllerKind::Rmp, ControllerKind::Apf] {
            let q0 =
                start_configuration(&arm, &cfg.start, scene, r.link_radius, r.seed, 0).unwrap();
            let mut trace = Vec::new();
            let ep = run_episode(cfg, method, scene, e, 0, &q0, Some((&mut trace, 1))).unwrap();
            let steps = (r.duration_s * r.rate_hz).round() as usize;
            // q before every step, then the last.
            assert_eq!(trace.len(), steps + 1);
            let flange = |q: &[f64]| Kinematics::new(&arm, q).flange();
            let target = Vector3::from(scene.target);
            let w = steps - (WINDOW_S * r.rate_hz).round() as usize;
            let path: f64 = (w..steps)
                .map(|t| (flange(&trace[t + 1]) - flange(&trace[t])).norm())
                .sum();
            let closed =
                (flange(&trace[w]) - target).norm() - (flange(&trace[steps]) - target).norm();
            // Semi-implicit Euler: q_T = q_{T−1} + q̇_T dt (no joint at its stop here).
            let last = &trace[steps];
            let qd: Vec<f64> = (0..7)
                .map(|i| (last[i] - trace[steps - 1][i]) / dt)
                .collect();
            let kin = Kinematics::new(&arm, last);
            let speed = (kin.flange_jacobian.rows(0, 3) * DVector::from_column_slice(&qd)).norm();
            let m = &ep.motion;
            let label = format!("{:?} in {}", method, scene.name);
            assert!(
                (m.path - path).abs() < 1e-12,
                "{label}: {} vs {path}",
                m.path
            );
            assert!(
                (m.closed - closed).abs() < 1e-12,
                "{label}: {} vs {closed}",
                m.closed
            );
            assert!(
                (m.speed - speed).abs() < 1e-6 * (1.0 + speed),
                "{label}: {} vs {speed}",
                m.speed
            );
            assert_eq!(
                m.clearance,
                clearance(&arm, last, &scene.obstacles, r.link_radius)
            );
            assert_eq!(m.turned, 0.0);
            // The window is the last 2 s, not the episode: the whole path is longer.
            let whole: f64 = (0..steps)
                .map(|t| (flange(&trace[t + 1]) - flange(&trace[t])).norm())
                .sum();
            assert!(whole > path + 1e-3, "{label}: {whole} vs {path}");
        }
    }
}
