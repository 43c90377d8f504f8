//! The user learner of crates/train/examples/custom_learner.rs (REINFORCE) runs through
//! `train`'s lifecycle as PPO does: metrics.csv, TensorBoard, checkpoints, an exact resume,
//! evaluation, and its `[learner]` keys checked like every other section.

mod common;
#[allow(dead_code)]
#[path = "../examples/custom_learner.rs"]
mod custom_learner;

use std::path::Path;
use std::sync::atomic::AtomicBool;

fn config(out: &Path, sets: &[&str]) -> Result<train::Resolved, train::ConfigError> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/custom_learner.toml");
    let mut sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    sets.extend([
        "run.fits=3".into(),
        "learner.episodes=2".into(),
        "env.episode_steps=200".into(),
        format!("run.out_dir={:?}", out.display().to_string()),
    ]);
    train::RunConfig::load(&path, &sets)
}

#[test]
fn a_registered_user_learner_trains_checkpoints_resumes_and_evaluates() {
    custom_learner::register();
    assert!(train::learner_kinds().contains(&"reinforce".to_string()));
    let out = std::env::temp_dir().join(format!("cep-rl-learner-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let cfg = config(&out, &[]).unwrap();
    assert_eq!(cfg.learner_kind(), "reinforce");
    let go = AtomicBool::new(false);
    let dir = train::run(&cfg, "A", |_| {}, &go).unwrap();
    // The run directory of any run: its learner written into config.toml, three fits of
    // metrics (what REINFORCE does not measure left NaN), TensorBoard events, checkpoints.
    let recorded = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(recorded.contains("kind = \"reinforce\"") && recorded.contains("episodes = 2"));
    let rows = common::rows(&dir);
    assert_eq!(rows.len(), 3);
    let col = |c: &str| train::column(c).unwrap();
    assert_eq!(rows[2][col("env_steps")], 3.0 * 2.0 * 200.0);
    assert!(rows.iter().all(|r| r[col("episodic_return")].is_finite()));
    assert!(rows.iter().all(|r| r[col("approx_kl")].is_nan()));
    // The prior's table avoidance holds whatever the linear policy proposes.
    assert!(rows.iter().all(|r| r[col("collisions_per_episode")] == 0.0));
    // It learns: W moved, so the fits differ.
    assert_ne!(
        rows[0][col("episodic_return")],
        rows[2][col("episodic_return")]
    );
    for fit in 1..=3 {
        assert!(dir.join(format!("checkpoints/fit_{fit:06}.ckpt")).exists());
    }
    let events = std::fs::read_dir(&dir).unwrap().filter_map(Result::ok);
    assert!(
        events
            .into_iter()
            .any(|e| e.file_name().to_string_lossy().starts_with("events.out"))
    );
    // Stopped after its first fit, then resumed: the numbers of the uninterrupted run.
    let stop = AtomicBool::new(true);
    let err = train::run(&cfg, "B", |_| {}, &stop).unwrap_err();
    let train::TrainError::Interrupted {
        dir: stopped,
        fit: 1,
    } = err
    else {
        panic!("{err}");
    };
    train::resume(&stopped, |_| {}, &go).unwrap();
    assert_eq!(common::learning_rows(&stopped), common::learning_rows(&dir));
    // `train eval` builds it from the run's config and its last checkpoint.
    let eval = train::evaluate(&dir, 2).unwrap();
    assert_eq!(eval.episodes, 2);
    assert!(eval.episodic_return.is_finite());
    // Its checkpoints carry the lifecycle's checksum, whatever the learner writes (here JSON): a
    // digit changed in the newest one, which JSON would still read, is caught, and the run
    // falls back to the checkpoint before, as if the newest were gone.
    let newest = dir.join("checkpoints/fit_000003.ckpt");
    let mut bytes = std::fs::read(&newest).unwrap();
    assert!(bytes.starts_with(b"CEPRLST1"));
    let at = (bytes.len() / 2..bytes.len())
        .find(|&i| bytes[i].is_ascii_digit())
        .unwrap();
    bytes[at] = if bytes[at] == b'9' {
        b'8'
    } else {
        bytes[at] + 1
    };
    let garbled = out.join("garbled");
    let older = out.join("older");
    for copy in [&garbled, &older] {
        std::fs::create_dir_all(copy.join("checkpoints")).unwrap();
        for f in ["config.toml", "checkpoints/fit_000002.ckpt"] {
            std::fs::copy(dir.join(f), copy.join(f)).unwrap();
        }
    }
    std::fs::write(garbled.join("checkpoints/fit_000003.ckpt"), &bytes).unwrap();
    // The policy's a_H (before the prior composes it) on one observation tells the states apart.
    let a_h = |run: &Path| {
        let (_, mut env, policy) = train::eval_policy(run).unwrap();
        policy(&env::Env::reset(&mut env, Some(0)))
    };
    assert_ne!(a_h(&older), a_h(&dir));
    assert_eq!(a_h(&garbled), a_h(&older));
    // Its keys are checked where the config is read, and so is the kind.
    let err = config(&out, &["learner.lr=\"fast\""]).unwrap_err();
    assert_eq!(err.key, "learner", "{err}");
    let err = config(&out, &["learner.episods=3"]).unwrap_err();
    assert!(err.to_string().contains("episods"), "{err}");
    let err = config(&out, &["learner.kind=\"reinforc\""]).unwrap_err();
    assert_eq!(err.key, "learner.kind", "{err}");
    assert!(err.reason.contains("ppo, reinforce"), "{err}");
    // A pretraining step it does not have is refused by name.
    let bc = config(&out, &["method={kind=\"bc_ppo\"}"]).unwrap();
    let err = train::run(&bc, "C", |_| {}, &go).unwrap_err();
    assert!(
        err.to_string().contains("learner `reinforce` has none"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_user_learner_fits_in_150_lines() {
    // README: "REINFORCE with a linear Gaussian policy in 150 lines".
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/custom_learner.rs");
    let lines = std::fs::read_to_string(path).unwrap().lines().count();
    assert!(lines <= 150, "{lines} lines");
}
