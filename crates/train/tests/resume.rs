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

# The learned Σ_H: each fit's mean_sigma_h is a difference of the composers' running sums,
# which a resumed run's composers continue from its checkpoint.
[method]
kind = "cep_ppo_learned"

"#,
        common::SMALL_LEARNER,
    ]
    .concat()
}

/// The tiny run's config writing under a fresh temporary folder named `tag`.
fn tiny_in(tag: &str) -> (std::path::PathBuf, train::Resolved) {
    let out = std::env::temp_dir().join(format!("cep-rl-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let cfg = RunConfig::from_toml(
        &tiny(),
        &[format!("run.out_dir={:?}", out.display().to_string())],
    )
    .unwrap();
    (out, cfg)
}

/// Runs `cfg` under `stamp`, interrupted after its first fit: the run's directory and the fits
/// it had done.
fn interrupted_after_one_fit(cfg: &train::Resolved, stamp: &str) -> (std::path::PathBuf, usize) {
    let stop = AtomicBool::new(false);
    let err = run(
        cfg,
        stamp,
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
    (dir, fit)
}

#[test]
fn interrupted_then_resumed_equals_uninterrupted() {
    let (out, cfg) = tiny_in("resume");
    let whole = run(&cfg, "A", |_| {}, &AtomicBool::new(false)).unwrap();
    let (dir, fit) = interrupted_after_one_fit(&cfg, "B");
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
            .map(|r| r[train::column(name).unwrap()])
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

/// A run interrupted under an earlier version, whose metrics.csv holds a prefix of today's
/// columns (before `max_joint_speed_ratio` and `max_joint_angle_ratio`), resumes in its own
/// columns: the file stays one table that the report reads. A header that is not such a prefix
/// is refused, naming the file, and the file is left as it was.
#[test]
fn a_run_resumed_from_an_older_metrics_csv_keeps_its_columns() {
    let (out, cfg) = tiny_in("resume-old");
    let (dir, _) = interrupted_after_one_fit(&cfg, "C");
    let csv = dir.join("metrics.csv");
    let older = train::column("max_joint_speed_ratio").unwrap();
    let cut = |text: &str| -> String {
        text.lines()
            .map(|l| l.split(',').take(older).collect::<Vec<_>>().join(",") + "\n")
            .collect()
    };
    let full = std::fs::read_to_string(&csv).unwrap();
    let bad = full.replacen("fit,", "fits,", 1);
    std::fs::write(&csv, &bad).unwrap();
    let refused = resume(&dir, |_| {}, &AtomicBool::new(false)).unwrap_err();
    assert!(refused.to_string().contains("metrics.csv"), "{refused}");
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), bad);
    std::fs::write(&csv, cut(&full)).unwrap();
    resume(&dir, |_| {}, &AtomicBool::new(false)).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), train::CSV_COLUMNS[..older].join(","));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 3);
    for row in rows {
        assert_eq!(row.split(',').count(), older, "{row}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

/// A finished run extended with more fits (`train --resume DIR --fits N`) continues from its
/// last checkpoint and ends with the metrics of a run configured with N fits from the start;
/// fewer fits than it has are refused and nothing is written.
#[test]
fn a_finished_run_extended_equals_one_configured_that_long() {
    let (out, cfg) = tiny_in("extend");
    let whole = run(&cfg, "A", |_| {}, &AtomicBool::new(false)).unwrap();
    let mut short = cfg.clone();
    short.run.fits = 2;
    let dir = run(
        &short.resolve().unwrap(),
        "B",
        |_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    let before = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    let err = train::extend(&dir, 1).unwrap_err();
    assert!(err.to_string().contains("--fits"), "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("config.toml")).unwrap(),
        before
    );
    train::extend(&dir, 3).unwrap();
    resume(&dir, |_| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(common::learning_rows(&dir), common::learning_rows(&whole));
    let written = RunConfig::load(&dir.join("config.toml"), &[]).unwrap();
    assert_eq!(written.run.fits, 3);
    std::fs::remove_dir_all(&out).unwrap();
}
