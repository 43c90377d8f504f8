//! The KUKA reaching task through `train`: `env.name = "kuka_reach"` with the prior it registers
//! (`[prior] kind = "env"`, the reactive benchmark's CEP), CEP-PPO's Gaussian over the flange's
//! acceleration, and the success rate in metrics.csv.

mod common;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use train::{RunConfig, column, run};

fn tiny(file: &str, out: &Path, extra: &[&str]) -> train::Resolved {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../configs")
        .join(file);
    let mut sets: Vec<String> = [
        "run.fits=2",
        "run.checkpoint_every=0",
        "env.episode_steps=200",
        "ppo.steps_per_fit=800",
        "ppo.num_envs=4",
        "ppo.actor_hidden=[16]",
        "ppo.critic_hidden=[16]",
        "ppo.batch_actor=64",
        "ppo.batch_critic=64",
        "prior.optimizer.samples=200",
    ]
    .iter()
    .chain(extra)
    .map(|s| s.to_string())
    .collect();
    sets.push(format!("run.out_dir={:?}", out.display().to_string()));
    RunConfig::load(&path, &sets).unwrap()
}

#[test]
fn cep_ppo_on_the_arm_explores_through_the_benchmarks_cep() {
    let out = std::env::temp_dir().join(format!("cep-rl-reach-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let stop = AtomicBool::new(false);
    let cfg = tiny("reach_cep_ppo.toml", &out, &[]);
    assert_eq!(cfg.env_name(), "kuka_reach");
    let dir = run(&cfg, "A", |_| {}, &stop).unwrap();
    let rows = common::rows(&dir);
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert_eq!(r[column("episodes").unwrap()], 4.0);
        assert_eq!(
            r[column("collisions_per_episode").unwrap()],
            0.0,
            "through the prior's rules"
        );
        // 200 steps (0.4 s) never reach the target.
        assert_eq!(r[column("success_rate").unwrap()], 0.0);
        assert!(r[column("mean_sigma_h").unwrap()].is_finite());
        assert!(r[column("prior_fallbacks").unwrap()] >= 0.0);
        assert!(r[column("final_distance").unwrap()] > 0.0);
    }
    // The same seed, the same numbers; another scene, other numbers.
    let again = run(&cfg, "B", |_| {}, &stop).unwrap();
    assert_eq!(common::learning_rows(&again), common::learning_rows(&dir));
    let cross = run(
        &tiny("reach_cep_ppo.toml", &out, &["env.scene=cross"]),
        "C",
        |_| {},
        &stop,
    )
    .unwrap();
    assert_ne!(common::learning_rows(&cross), common::learning_rows(&dir));
    // The prior alone reaches the target in 8 s from every start (40 of 40 episodes measured
    // in 3 Obstacles), never falling back: the success rate must say so.
    let d = run(
        &tiny(
            "reach_prior.toml",
            &out,
            &[
                "env.episode_steps=4000",
                "ppo.steps_per_fit=16000",
                "prior.optimizer.samples=1000",
            ],
        ),
        "S",
        |_| {},
        &stop,
    )
    .unwrap();
    for r in common::rows(&d) {
        assert_eq!(r[column("success_rate").unwrap()], 1.0);
        assert_eq!(r[column("prior_fallbacks").unwrap()], 0.0);
        assert!(r[column("final_distance").unwrap()] <= 0.05);
    }
    // The prior alone, PPO and residual PPO run through the same entry point.
    for file in [
        "reach_prior.toml",
        "reach_ppo.toml",
        "reach_residual_ppo.toml",
    ] {
        let d = run(&tiny(file, &out, &[]), "D", |_| {}, &stop).unwrap();
        assert_eq!(common::rows(&d).len(), 2, "{file}");
    }
    // PuckHit's own prior (kind = "env") is its coded prior; the reaching task's old [env.cep]
    // keys name their new place; a bad scene names its key.
    let own = RunConfig::from_toml("[prior]\nkind = \"env\"\n", &[]).unwrap();
    let (train::PriorConfig::Env(own), Some(coded)) =
        (&own.prior, RunConfig::default().puck_hit_prior())
    else {
        panic!("{:?}", own.prior);
    };
    assert_eq!(*own, toml::Table::try_from(&coded).unwrap());
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/reach_cep_ppo.toml");
    for (set, key) in [
        ("env.cep.optimizer.samples=200", "env.cep"),
        (
            "env.cep_bounds_acceleration=true",
            "env.cep_bounds_acceleration",
        ),
    ] {
        let err = RunConfig::load(&path, &[set.into()]).unwrap_err();
        assert_eq!(err.key, key, "{err}");
        assert!(err.reason.contains("[prior]"), "{err}");
    }
    let err = RunConfig::load(&path, &["env.scene=cage_iii".into()]).unwrap_err();
    assert_eq!(err.key, "env.scene");
    std::fs::remove_dir_all(&out).unwrap();
}

/// `run.log_collisions` writes collisions.csv: one row per training collision step, as many as
/// metrics.csv counts, each naming a pair whose gap after the step is negative, with empty
/// fallback cells for PPO (no prior); a resume keeps the rows of the fits before it.
#[test]
fn the_collision_log_has_a_row_per_counted_collision() {
    let out = std::env::temp_dir().join(format!("cep-rl-reach-log-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let stop = AtomicBool::new(false);
    let cfg = tiny(
        "reach_ppo.toml",
        &out,
        &[
            "run.log_collisions=true",
            "run.fits=3",
            "run.checkpoint_every=1",
            "env.scene=\"cross\"",
            "env.episode_steps=1000",
            "ppo.steps_per_fit=4000",
            "ppo.std0=40.0",
        ],
    );
    let dir = run(&cfg, "A", |_| {}, &stop).unwrap();
    let counted = |dir: &Path| -> Vec<usize> {
        common::rows(dir)
            .iter()
            .map(|r| {
                (r[column("collisions_per_episode").unwrap()] * r[column("episodes").unwrap()])
                    .round() as usize
            })
            .collect()
    };
    let log = |dir: &Path| std::fs::read_to_string(dir.join(train::COLLISIONS_CSV)).unwrap();
    let text = log(&dir);
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(train::COLLISION_COLUMNS.join(",").as_str())
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let per_fit = counted(&dir);
    assert!(
        per_fit.iter().sum::<usize>() > 10,
        "{per_fit:?}: wild PPO collides"
    );
    for (fit, &n) in per_fit.iter().enumerate() {
        let of_fit = rows.iter().filter(|r| r[0] == fit.to_string()).count();
        assert_eq!(of_fit, n, "fit {fit}: logged rows against metrics.csv");
    }
    for r in &rows {
        let gap_after: f64 = r[7].parse().unwrap();
        assert!(gap_after < 0.0, "{r:?}");
        assert_eq!((r[9], r[10]), ("", ""), "PPO has no prior to fall back");
    }
    // Resumed from fit 2's checkpoint, the log is the uninterrupted run's.
    std::fs::remove_file(dir.join("checkpoints/fit_000003.ckpt")).unwrap();
    train::resume(&dir, |_| {}, &stop).unwrap();
    assert_eq!(log(&dir), text, "the resumed log");
    std::fs::remove_dir_all(&out).unwrap();
}
