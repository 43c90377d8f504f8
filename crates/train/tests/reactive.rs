//! Reactive motion generation: the geometry (capsule clearance, closest-point Jacobians, the
//! SO(3) error), one CEP episode past an obstacle at 500 Hz, the baselines reaching a free
//! target, and the benchmark's configs, errors and outputs.

use std::path::Path;

use env::kinematics::Arm;
use nalgebra::{Rotation3, Vector3};
use train::reactive::bench::{Bench, run_bench, run_episode, start_configuration};
use train::reactive::scene::{Controller, Task};
use train::reactive::{
    Apf, Goal, Kinematics, ReactiveCep, Rmp, Sphere, clearance, in_collision, orientation_error,
    proximities,
};

const LINK: f64 = 0.06;

#[test]
fn closest_point_jacobians_match_finite_differences_and_clearance_is_exact() {
    let arm = Arm::kuka_lwr();
    let q = vec![0.3, -0.7, 0.2, 1.3, -0.4, -0.6, 0.5];
    let obstacles = [
        Sphere {
            center: [0.4, 0.1, 0.5],
            radius: 0.08,
        },
        Sphere {
            center: [0.1, -0.3, 0.8],
            radius: 0.05,
        },
    ];
    let kin = Kinematics::new(&arm, &q);
    let prox = proximities(&arm, &kin, &obstacles, LINK);
    assert_eq!(prox.len(), 3 * obstacles.len());
    // The closest gap is the clearance (the base column is far from both obstacles).
    let min = prox
        .iter()
        .map(|p| p.distance)
        .fold(f64::INFINITY, f64::min);
    assert!((min - clearance(&arm, &q, &obstacles, LINK)).abs() < 1e-12);
    // d(gap)/dq = nᵀ J: the normal times the closest point's Jacobian, by central differences.
    for (k, p) in prox.iter().enumerate() {
        let grad = p.normal.transpose() * &p.jacobian;
        for i in 0..7 {
            let h = 1e-6;
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[i] += h;
            qm[i] -= h;
            let gap = |q: &[f64]| {
                proximities(&arm, &Kinematics::new(&arm, q), &obstacles, LINK)[k].distance
            };
            let fd = (gap(&qp) - gap(&qm)) / (2.0 * h);
            assert!(
                (fd - grad[i]).abs() < 1e-5,
                "pair {k} joint {i}: {fd} vs {}",
                grad[i]
            );
        }
    }
    // A sphere on the forearm's axis collides; moved 0.2 m away it does not.
    let frames = arm.forward(&q);
    let mid = (frames[4].translation.vector + frames[5].translation.vector) / 2.0;
    let on = [Sphere {
        center: mid.into(),
        radius: 0.01,
    }];
    assert!(in_collision(&arm, &q, &on, LINK));
    // 0.2 m off the forearm's axis, along its frame's x (perpendicular to the axis).
    let off = [Sphere {
        center: (mid + frames[4].rotation * Vector3::x() * 0.2).into(),
        radius: 0.01,
    }];
    assert!(clearance(&arm, &q, &off, LINK) > 0.1);
}

#[test]
fn orientation_error_is_the_rotation_vector_between_the_frames() {
    let target = Rotation3::from_euler_angles(0.3, -0.2, 1.0);
    assert!(orientation_error(&target, &target).norm() < 1e-12);
    let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.25);
    let e = orientation_error(&(turn * target), &target);
    assert!((e - Vector3::z() * 0.25).norm() < 1e-12, "{e}");
}

fn free_goal() -> Goal {
    Goal {
        position: [0.45, 0.3, 0.5],
        orientation: None,
    }
}

/// Integrates a controller for `steps` at 500 Hz; returns the final configuration.
fn drive(mut step: impl FnMut(&[f64], &[f64]) -> Vec<f64>, q0: &[f64], steps: usize) -> Vec<f64> {
    let arm = Arm::kuka_lwr();
    let (mut q, mut qd) = (q0.to_vec(), vec![0.0; 7]);
    for _ in 0..steps {
        let qdd = step(&q, &qd);
        for i in 0..7 {
            qd[i] += qdd[i].clamp(-50.0, 50.0) / 500.0;
            q[i] += qd[i] / 500.0;
            let l = arm.joints[i].limit;
            if q[i].abs() > l {
                q[i] = q[i].clamp(-l, l);
                qd[i] = 0.0;
            }
        }
    }
    q
}

#[test]
fn every_controller_reaches_a_free_target() {
    let arm = Arm::kuka_lwr();
    let q0 = [-0.8, -0.6, 0.0, 1.4, 0.0, -0.6, 0.0];
    let goal = free_goal();
    let error =
        |q: &[f64]| (Kinematics::new(&arm, q).flange() - Vector3::from(goal.position)).norm();
    let start = error(&q0);
    let apf = Apf::default();
    let rmp = Rmp::default();
    let cep = ReactiveCep::default();
    let q = drive(|q, qd| apf.action(&arm, q, qd, &goal, &[], LINK), &q0, 4000);
    assert!(error(&q) < 0.02, "APF: {start} -> {}", error(&q));
    let q = drive(|q, qd| rmp.action(&arm, q, qd, &goal, &[], LINK), &q0, 4000);
    assert!(error(&q) < 0.02, "RMP: {start} -> {}", error(&q));
    let q = drive(
        |q, qd| cep.action(&arm, q, qd, &goal, &[], LINK, 0).unwrap(),
        &q0,
        4000,
    );
    assert!(error(&q) < 0.02, "CEP: {start} -> {}", error(&q));
}

#[test]
fn cep_passes_one_obstacle_without_touching_it_and_reaches_a_pose() {
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let bench = Bench::load(&configs.join("reactive_6d.toml"), &[], None).unwrap();
    let env = &bench.environments[0];
    assert_eq!(env.name, "1 Obstacle");
    let arm = Arm::kuka_lwr();
    let r = &bench.cfg.reactive;
    // Start 2 of the benchmark, past the sphere to the target pose.
    let q0 = start_configuration(&arm, &bench.cfg.start, env, r.link_radius, r.seed, 2).unwrap();
    let ep = run_episode(&bench.cfg, Controller::Cep, env, 0, 2, &q0, None).unwrap();
    assert!(!ep.collided && ep.min_clearance > 0.0, "{ep:?}");
    assert!(ep.success, "{ep:?}");
    assert!(ep.orientation_error < r.orientation_tolerance, "{ep:?}");
    assert_eq!(bench.cfg.reactive.task, Task::Pose);
}

#[test]
fn bad_benchmark_configs_name_the_key() {
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let text = std::fs::read_to_string(configs.join("reactive_3d.toml")).unwrap();
    let cases: [(&str, &str); 8] = [
        ("reactive.rate_hz=100.0", "reactive.rate_hz"),
        ("reactive.starts=0", "reactive.starts"),
        ("reactive.task=\"joint\"", "config"),
        ("reactive.methods=[]", "reactive.methods"),
        ("reactive.methds=[]", "reactive.methods"),
        ("start.home=[0.0]", "start.home"),
        (
            "reactive.environments=[\"reactive/none.toml\"]",
            "reactive.environments[0]",
        ),
        ("cep.optimizer.samples=0", "cep.optimizer"),
    ];
    for (set, key) in cases {
        let err = Bench::from_toml(&text, "r", &configs, &[set.to_string()], None).unwrap_err();
        assert!(err.to_string().contains(key), "{set}: {err}");
    }
}

#[test]
fn a_tiny_benchmark_writes_tables_episodes_and_pictures() {
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let out = std::env::temp_dir().join(format!("cep-rl-reactive-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let sets = [
        "reactive.starts=2".to_string(),
        "reactive.duration_s=0.2".to_string(),
        "cep.optimizer.samples=500".to_string(),
    ];
    let bench = Bench::load(&configs.join("reactive_3d.toml"), &sets, Some(&out)).unwrap();
    assert_eq!(bench.environments.len(), 6);
    let dir = run_bench(&bench, "T", &|_| {}).unwrap();
    let episodes = std::fs::read_to_string(dir.join("episodes.csv")).unwrap();
    assert_eq!(episodes.lines().count(), 1 + 3 * 6 * 2);
    let results = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    assert_eq!(results.lines().count(), 1 + 3 * 6);
    let md = std::fs::read_to_string(dir.join("results.md")).unwrap();
    for row in [
        "| Riemannian Motion Policies |",
        "| Artificial Potential Fields |",
        "| Composable Energy Policies |",
    ] {
        assert!(md.contains(row), "{md}");
    }
    assert!(md.contains("Cage II Success"));
    for env in &bench.environments {
        let png = dir
            .join("pictures")
            .join(format!("{}.png", train::reactive::bench::slug(&env.name)));
        let info = png::Decoder::new(std::fs::File::open(&png).unwrap())
            .read_info()
            .unwrap()
            .info()
            .clone();
        assert_eq!((info.width, info.height), train::reactive::PICTURE_SIZE);
    }
    // The same config again gives the same episodes (timings aside).
    let again = run_bench(&bench, "U", &|_| {}).unwrap();
    let strip = |t: String| {
        t.lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(
        strip(std::fs::read_to_string(again.join("episodes.csv")).unwrap()),
        strip(episodes)
    );
    std::fs::remove_dir_all(&out).unwrap();
}
