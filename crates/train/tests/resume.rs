//! A run interrupted after a fit and resumed from its checkpoint ends with the same metrics as an
//! uninterrupted run with that seed.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};

use train::{RunConfig, TrainError, resume, run};

fn tiny() -> String {
    [
        r#"
[run]
name = "resume"
seed = 5
fits = 3
checkpoint_every = 0
keep_checkpoints = 2

[method]
kind = "cep_ppo_fixed"
sigma_h = 0.3

"#,
        common::SMALL_LEARNER,
    ]
    .concat()
}

#[test]
fn interrupted_then_resumed_equals_uninterrupted() {
    let out = std::env::temp_dir().join(format!("cep-rl-resume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let cfg = RunConfig::from_toml(
        &tiny(),
        &[format!("run.out_dir={:?}", out.display().to_string())],
    )
    .unwrap();
    let whole = run(&cfg, "A", |_| {}, &AtomicBool::new(false)).unwrap();

    let stop = AtomicBool::new(false);
    let err = run(
        &cfg,
        "B",
        |m| {
            if m.fit == 0 {
                stop.store(true, Ordering::SeqCst)
            }
        },
        &stop,
    )
    .unwrap_err();
    let TrainError::Interrupted { dir, fit } = err else {
        panic!("{err}")
    };
    assert_eq!(fit, 1);
    assert!(dir.join("checkpoints/fit_000001.ckpt").exists());
    assert_eq!(common::learning_rows(&dir).len(), 1);
    resume(&dir, |_| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(common::learning_rows(&dir), common::learning_rows(&whole));
    // Wall time runs on across the resume: it never drops, and by the last row it covers every
    // fit's measured env, inference and update time, the interrupted part's included.
    let rows = common::rows(&dir);
    let col = |name: &str| {
        rows.iter()
            .map(|r| r[train::column(name)])
            .collect::<Vec<f64>>()
    };
    let wall = col("wall_seconds");
    assert!(
        wall.windows(2).all(|w| w[1] >= w[0]),
        "wall time dropped: {wall:?}"
    );
    let measured: f64 = ["env_seconds", "inference_seconds", "update_seconds"]
        .iter()
        .map(|c| col(c).iter().sum::<f64>())
        .sum();
    assert!(*wall.last().unwrap() >= measured, "{wall:?} < {measured}");
    for (c, v) in col("steps_per_second").iter().enumerate() {
        assert!(v.is_finite() && *v > 0.0, "steps_per_second row {c}: {v}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    // Read back exactly (serde_json's `float_roundtrip`).
    let (json, last) = (
        summary["wall_seconds"].as_f64().unwrap(),
        *wall.last().unwrap(),
    );
    assert_eq!(json, last);
    std::fs::remove_dir_all(&out).unwrap();
}
