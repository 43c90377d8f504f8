//! A tiny config trains end to end in seconds and leaves every artefact: the resolved config,
//! metrics.csv with the documented columns and one row per fit, a checkpoint, summary.json.

mod common;

use std::path::PathBuf;

use std::sync::atomic::AtomicBool;

use train::{CSV_COLUMNS, RunConfig, run};

fn tiny() -> String {
    [
        r#"
[run]
name = "tiny"
seed = 3
fits = 2
checkpoint_every = 1
keep_checkpoints = 1

[method]
kind = "cep_ppo_learned"

"#,
        common::SMALL_LEARNER,
    ]
    .concat()
}

fn out_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cep-rl-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn tiny_run_leaves_every_artefact() {
    let out = out_dir("e2e");
    let cfg = RunConfig::from_toml(
        &tiny(),
        &[format!("run.out_dir={:?}", out.display().to_string())],
    )
    .unwrap();
    let mut seen = 0;
    let dir = run(
        &cfg,
        "20260101T000000Z",
        |_| seen += 1,
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(seen, 2);
    assert_eq!(dir, out.join("tiny__seed3__20260101T000000Z"));
    let resolved = RunConfig::load(&dir.join("config.toml"), &[]).unwrap();
    assert_eq!(resolved, cfg);
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), CSV_COLUMNS.join(","));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 2);
    assert!(rows.iter().all(|r| r.len() == CSV_COLUMNS.len()));
    assert_eq!(rows[1][1], 400.0, "env_steps after two fits");
    // CEP-PPO's hard constraint: no table collision in any training episode.
    assert!(rows.iter().all(|r| r[5] == 0.0), "collisions {rows:?}");
    let ckpts: Vec<_> = std::fs::read_dir(dir.join("checkpoints"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(ckpts, vec![std::ffi::OsString::from("fit_000002.ckpt")]);
    let ckpt = std::fs::read(dir.join("checkpoints/fit_000002.ckpt")).unwrap();
    assert_eq!(rl::Checkpoint::from_bytes(&ckpt).unwrap().fit, 2);
    let events: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with("events.out.tfevents"))
        .collect();
    assert_eq!(events.len(), 1, "one TensorBoard event file: {events:?}");
    let size = std::fs::metadata(dir.join(&events[0])).unwrap().len();
    assert!(
        size > 500,
        "the event file holds the scalars ({size} bytes)"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["fits"], 2);
    assert_eq!(summary["env_steps"], 400);
    // The checkpoint evaluates: CEP-PPO's deterministic policy keeps off the table too.
    let eval = train::evaluate(&dir, 2).unwrap();
    assert_eq!(eval.episodes, 2);
    assert_eq!(eval.collisions_per_episode, 0.0);
    assert!(eval.episodic_return.is_finite() && eval.final_distance.is_finite());
    // The same stamp again clashes instead of overwriting.
    assert!(matches!(
        run(&cfg, "20260101T000000Z", |_| {}, &AtomicBool::new(false)),
        Err(train::TrainError::Clash(_))
    ));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bad_configs_leave_no_run_directory() {
    let out = out_dir("bad");
    let err = RunConfig::from_toml(
        &tiny(),
        &[
            format!("run.out_dir={:?}", out.display().to_string()),
            "ppo.lr_actor=-1".into(),
        ],
    )
    .unwrap_err();
    assert_eq!(err.key, "ppo.lr_actor");
    assert!(!out.exists());
}
