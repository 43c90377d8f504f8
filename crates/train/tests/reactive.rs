//! The reactive benchmark: one CEP episode past an obstacle at 500 Hz, and the benchmark's
//! configs, errors and outputs (the controllers' own tests are the robot crate's).

use std::path::Path;

use robot::bench::{Bench, run_bench};
use robot::episode::{run_episode, start_configuration};
use robot::kinematics::Arm;
use robot::scene::{Method, Task};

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
    let ep = run_episode(&bench.cfg, Method::Cep, env, 0, 2, &q0, None).unwrap();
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
            .join(format!("{}.png", robot::bench::slug(&env.name)));
        let info = png::Decoder::new(std::fs::File::open(&png).unwrap())
            .read_info()
            .unwrap()
            .info()
            .clone();
        assert_eq!((info.width, info.height), robot::bench::PICTURE_SIZE);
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
