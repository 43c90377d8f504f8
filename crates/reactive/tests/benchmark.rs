//! The reactive benchmark: one CEP episode past an obstacle at 500 Hz, and the benchmark's
//! configs, errors and outputs (the controllers' own tests are the robot crate's).

use std::path::Path;

use reactive::benchmark::bench::{Bench, run_bench};
use reactive::benchmark::episode::{run_episode, start_configuration};
use reactive::benchmark::scene::{ControllerKind, Task};
use reactive::kinematics::Arm;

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
    let ep = run_episode(&bench.cfg, ControllerKind::Cep, env, 0, 2, &q0, None).unwrap();
    assert!(!ep.collided && ep.min_clearance > 0.0, "{ep:?}");
    assert!(ep.success, "{ep:?}");
    assert!(ep.orientation_error < r.orientation_tolerance, "{ep:?}");
    assert_eq!(bench.cfg.reactive.task, Task::Pose);
}

#[test]
fn bad_benchmark_configs_name_the_key() {
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let text = std::fs::read_to_string(configs.join("reactive_3d.toml")).unwrap();
    let cases: [(&str, &str); 9] = [
        ("reactive.rate_hz=100.0", "reactive.rate_hz"),
        ("reactive.starts=0", "reactive.starts"),
        (
            "reactive.task=\"joint\"",
            "reactive.task: unknown variant `joint`",
        ),
        ("reactive.starts=-5", "reactive.starts: invalid value"),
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
    let methods = bench.cfg.reactive.methods.len();
    assert_eq!(methods, 5);
    assert_eq!(episodes.lines().count(), 1 + methods * 6 * 2);
    let results = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    assert_eq!(results.lines().count(), 1 + methods * 6);
    let failures = std::fs::read_to_string(dir.join("failures.csv")).unwrap();
    assert_eq!(failures.lines().count(), 1 + methods * 6);
    let md = std::fs::read_to_string(dir.join("results.md")).unwrap();
    for row in [
        "| Riemannian Motion Policies |",
        "| Artificial Potential Fields |",
        "| Composable Energy Policies |",
        "| CEP, exact argmax (ours) |",
        "| CEP + slow approach (ours) |",
        "## Failures by cause",
        "| Method | Environment | failed |",
        "| Method | Environment | mean final position error [m] |",
    ] {
        assert!(md.contains(row), "{md}");
    }
    assert!(md.contains("Cage II Success"));
    for env in &bench.environments {
        let png = dir.join("pictures").join(format!(
            "{}.png",
            reactive::benchmark::bench::slug(&env.name)
        ));
        let info = png::Decoder::new(std::fs::File::open(&png).unwrap())
            .read_info()
            .unwrap()
            .info()
            .clone();
        assert_eq!(
            (info.width, info.height),
            reactive::benchmark::bench::PICTURE_SIZE
        );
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

/// A small calibration: every candidate's baseline rates, the closest chosen, the chosen scene
/// files reading back as those members, the same numbers twice; bad configs name their key and
/// write nothing.
#[test]
fn a_tiny_calibration_chooses_the_closest_member_and_writes_its_scenes() {
    use reactive::benchmark::calibrate::Calibration;
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let out = std::env::temp_dir().join(format!("cep-rl-calibration-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    let text = format!(
        "[calibration]\nbenchmark = {:?}\nstarts = 2\nseed = 3\npaper_rmp = [50.0, 0.0]\n\
         paper_apf = [50.0, 0.0]\nout_dir = {:?}\n\
         [[calibration.environment]]\nname = \"One\"\ntarget = [0.45, 0.45, 0.45]\n\
         target_rpy = [0.0, 0.0, 0.0]\nkind = \"one_sphere\"\n\
         grid = {{ radius = [0.05, 0.15], offset = [0.0] }}\n\
         [[calibration.environment]]\nname = \"Cage\"\ntarget = [0.45, 0.45, 0.45]\n\
         target_rpy = [0.0, 0.0, 0.0]\nkind = \"cage_ii\"\n\
         grid = {{ size = [0.4, 0.64], radius = [0.05] }}\n",
        configs.join("reactive_3d.toml"),
        out.join("runs"),
    );
    let path = out.join("cal.toml");
    std::fs::write(&path, &text).unwrap();
    let cal = Calibration::load(&path, &[], None).unwrap();
    assert_eq!(
        cal.candidates.iter().map(Vec::len).collect::<Vec<_>>(),
        [2, 2]
    );
    let results = cal.run(&|| {}).unwrap();
    let chosen = cal.choose(&results).unwrap();
    for (e, &i) in chosen.iter().enumerate() {
        let best = results
            .iter()
            .filter(|x| x.environment == e)
            .map(|x| x.distance)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(results[i].distance, best);
        assert_eq!(results[i].environment, e);
    }
    let dir = cal.run_into("T", &|| {}).unwrap();
    let csv = std::fs::read_to_string(dir.join("candidates.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4);
    assert_eq!(csv.lines().filter(|l| l.ends_with(",1")).count(), 2);
    for (e, &i) in chosen.iter().enumerate() {
        let name = &cal.cfg.calibration.environment[e].name;
        let file = dir
            .join("scenes")
            .join(format!("{}.toml", reactive::benchmark::bench::slug(name)));
        let scene =
            reactive::benchmark::scene::Scene::parse(&std::fs::read_to_string(file).unwrap(), "s")
                .unwrap();
        assert_eq!(scene.family, results[i].scene.family);
        assert_eq!(scene.obstacles, results[i].scene.obstacles);
    }
    let again = cal.run_into("U", &|| {}).unwrap();
    assert_eq!(
        std::fs::read_to_string(again.join("candidates.csv")).unwrap(),
        csv
    );

    let cases = [
        (
            "radius = [0.05, 0.15]",
            "radiuss = [0.05, 0.15]",
            "calibration.environment[0].grid",
        ),
        (
            "offset = [0.0]",
            "offset = []",
            "calibration.environment[0].grid",
        ),
        (
            "offset = [0.0]",
            "offset = [0.7]",
            "calibration.environment[0].family.offset",
        ),
        (
            "paper_rmp = [50.0, 0.0]",
            "paper_rmp = [50.0]",
            "calibration.paper_rmp",
        ),
        ("starts = 2", "starts = 0", "calibration.starts"),
        ("starts = 2", "startz = 2", "calibration.starts"),
    ];
    for (from, to, key) in cases {
        let bad = out.join("bad.toml");
        std::fs::write(&bad, text.replace(from, to)).unwrap();
        let err = Calibration::load(&bad, &[], None).unwrap_err();
        assert!(err.to_string().contains(key), "{to}: {err}");
    }
    // Two runs, nothing else written.
    assert_eq!(std::fs::read_dir(out.join("runs")).unwrap().count(), 2);
    std::fs::remove_dir_all(&out).unwrap();
}

/// The calibrated benchmarks start from the hard ones' configs: the same protocol and gains,
/// their own scenes and methods; a missing base names the key.
#[test]
fn calibrated_benchmarks_inherit_their_base() {
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    for task in ["3d", "6d"] {
        let hard = Bench::load(&configs.join(format!("reactive_{task}.toml")), &[], None).unwrap();
        let cal = Bench::load(
            &configs.join(format!("reactive_{task}_calibrated.toml")),
            &[],
            None,
        )
        .unwrap();
        assert_eq!(cal.cfg.cep, hard.cfg.cep);
        assert_eq!(cal.cfg.apf, hard.cfg.apf);
        assert_eq!(cal.cfg.rmp, hard.cfg.rmp);
        assert_eq!(cal.cfg.start, hard.cfg.start);
        assert_eq!(cal.cfg.reactive.task, hard.cfg.reactive.task);
        assert_eq!(cal.cfg.reactive.seed, 0);
        assert_eq!(cal.cfg.reactive.name, format!("reactive_{task}_calibrated"));
        assert_eq!(cal.cfg.reactive.methods, hard.cfg.reactive.methods);
        let names = |b: &Bench| {
            b.environments
                .iter()
                .map(|e| e.name.clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(names(&cal), names(&hard));
        assert_ne!(cal.environments, hard.environments);
    }
    let err = Bench::from_toml(
        "base = \"none.toml\"\n[reactive]\n",
        "x",
        &configs,
        &[],
        None,
    )
    .unwrap_err();
    assert!(err.to_string().contains("none.toml"), "{err}");
}
