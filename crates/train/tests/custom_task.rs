//! The user task of crates/train/examples/custom_task.rs trains through `train` like the
//! built-in one: its env registered by name, its prior declared in its config.

mod common;
#[allow(dead_code)]
#[path = "../examples/custom_task.rs"]
mod custom_task;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use train::{RunConfig, run};

fn config(out: &Path, sets: &[&str]) -> Result<train::Resolved, train::ConfigError> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/custom_task.toml");
    let mut sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    sets.extend([
        "run.fits=2".into(),
        format!("run.out_dir={:?}", out.display().to_string()),
    ]);
    RunConfig::load(&path, &sets)
}

#[test]
fn a_registered_user_env_trains_through_train() {
    custom_task::register();
    assert!(train::env_names().contains(&"reach_2d".to_string()));
    let out = std::env::temp_dir().join(format!("cep-rl-custom-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let cfg = config(&out, &[]).unwrap();
    assert_eq!(cfg.env_name(), "reach_2d");
    let stop = AtomicBool::new(false);
    let dir = run(&cfg, "A", |_| {}, &stop).unwrap();
    // The run directory of any run: the resolved config (the env's defaults written out),
    // two fits of metrics, TensorBoard events, a checkpoint and a summary.
    let recorded = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(recorded.contains("name = \"reach_2d\"") && recorded.contains("max_speed = 1.0"));
    let rows = common::rows(&dir);
    assert_eq!(rows.len(), 2);
    let col = |name| train::column(name).unwrap();
    assert_eq!(rows[1][col("env_steps")], 4000.0);
    assert_eq!(rows[1][col("episodes")], 20.0);
    // The declared wall constraint holds through all of CEP-PPO's exploration.
    assert!(rows.iter().all(|r| r[col("collisions_per_episode")] == 0.0));
    assert!(rows.iter().all(|r| r[col("final_distance")].is_finite()));
    assert!(dir.join("checkpoints/fit_000002.ckpt").exists());
    assert!(dir.join("summary.json").exists());
    let events = std::fs::read_dir(&dir).unwrap().filter_map(Result::ok);
    assert!(
        events
            .into_iter()
            .any(|e| e.file_name().to_string_lossy().starts_with("events.out"))
    );
    // Resumable and reproducible like the built-in task: the same seed, the same numbers.
    let again = run(&cfg, "B", |_| {}, &stop).unwrap();
    assert_eq!(common::learning_rows(&again), common::learning_rows(&dir));
    // The wall is the prior's doing: the prior alone never crosses it, and with its
    // approach limit switched off (β = 0) the Go-To drives through it to the goals beyond.
    let prior = config(&out, &["method.kind=prior"]).unwrap();
    let prior_dir = run(&prior, "C", |_| {}, &stop).unwrap();
    assert!(
        common::rows(&prior_dir)
            .iter()
            .all(|r| r[col("collisions_per_episode")] == 0.0)
    );
    let mut off = prior.config().clone();
    if let train::PriorConfig::Experts(p) = &mut off.prior
        && let cep::ExpertConfig::ApproachLimit(wall) = &mut p.expert[1]
    {
        wall.beta = 0.0;
    }
    let through = run(&off.resolve().unwrap(), "D", |_| {}, &stop).unwrap();
    assert!(common::rows(&through)[0][col("collisions_per_episode")] > 1.0);
    // The task's per-episode metric (the episode's closest approach to the wall, declared in
    // custom_task.rs alone) is a metrics.csv column of every run: at or below the wall (≥ 0)
    // where no step crossed it, beyond it (< 0) where the Go-To drove through.
    let gap = |dir: &Path| {
        let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
        let c = train::metrics_column(&text, "closest_wall_gap").expect("the episode metric");
        train::metrics_rows(&text)
            .iter()
            .map(|r| r[c])
            .collect::<Vec<_>>()
    };
    for dir in [&dir, &prior_dir] {
        let gaps = gap(dir);
        assert_eq!(gaps.len(), 2);
        assert!(gaps.iter().all(|g| (0.0..0.8).contains(g)), "{gaps:?}");
    }
    assert!(gap(&through)[0] < 0.0);
    // The env's keys are checked like the built-in env's, and so is its name.
    let err = config(&out, &["env.max_sped=2"]).unwrap_err();
    assert_eq!(err.key, "env.max_sped");
    assert!(err.reason.contains("env.max_speed"), "{err}");
    let err = config(&out, &["env.max_speed=-1"]).unwrap_err();
    assert_eq!(err.key, "env");
    assert!(err.reason.contains("max_speed > 0"), "{err}");
    let err = config(&out, &["env.name=reach_3d"]).unwrap_err();
    assert_eq!(err.key, "env.name");
    assert!(
        err.reason.contains("puck_hit") && err.reason.contains("reach_2d"),
        "{err}"
    );
    // The coded prior is PuckHit's: another env's prior is declared, whether the kind is
    // switched by `--set` or written in the file.
    let err = config(&out, &["prior.kind=puck_hit"]).unwrap_err();
    assert_eq!(err.key, "prior.kind", "{err}");
    // A prior whose observation layout is not the env's is refused where the run is built: the
    // same env registered with PuckHit's coded prior (18 entries) as its own (4).
    #[derive(Default, serde::Serialize, serde::Deserialize)]
    struct NoKeys {}
    train::register_env_with_prior(
        "reach_2d_puck_prior",
        custom_task::Reach2d::new,
        |_, _: &NoKeys| {
            env::puck_hit::prior(&env::puck_hit::PuckHitPriorConfig::default())
                .map_err(|e| e.to_string())
        },
    );
    let err = config(
        &out,
        &["env.name=reach_2d_puck_prior", "prior={kind=\"env\"}"],
    )
    .unwrap_err();
    assert_eq!(err.key, "prior", "{err}");
    assert!(
        err.reason.contains("18 entries") && err.reason.contains("has 4"),
        "{err}"
    );
    // An env registered without a prior of its own refuses kind = "env".
    let err = config(&out, &["prior.kind=env"]).unwrap_err();
    assert_eq!(err.key, "prior.kind", "{err}");
    assert!(err.reason.contains("registers no prior"), "{err}");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/custom_task.toml");
    let mut doc: toml::Table = std::fs::read_to_string(path).unwrap().parse().unwrap();
    doc.insert("prior".into(), toml::toml! { kind = "puck_hit" }.into());
    let file = out.with_extension("puck_hit_prior.toml");
    std::fs::write(&file, toml::to_string(&doc).unwrap()).unwrap();
    let err = RunConfig::load(&file, &[]).unwrap_err();
    std::fs::remove_file(&file).unwrap();
    assert_eq!(err.key, "prior.kind", "{err}");
    assert!(err.reason.contains("kind = \"experts\""), "{err}");
    std::fs::remove_dir_all(&out).unwrap();
}
