//! PPO's keys in `[learner]` beside `kind = "ppo"`, as a user's learner takes its own, and what
//! every learner is built with: the run's env count and threads, and its envs as a vector env.

mod common;

use std::sync::atomic::AtomicBool;

use train::{LearnerInputs, RunConfig};

fn tiny(extra: &str) -> String {
    format!(
        "[run]\nname = \"keys\"\nfits = 1\n[method]\nkind = \"ppo\"\n{}\n{extra}",
        common::SMALL_LEARNER
    )
}

#[test]
fn ppos_keys_in_learner_are_ppos_and_are_recorded_under_ppo() {
    let in_ppo = RunConfig::from_toml(&tiny(""), &["ppo.lr_actor=0.002".into()]).unwrap();
    let in_learner =
        RunConfig::from_toml(&tiny("[learner]\nkind = \"ppo\"\nlr_actor = 0.002\n"), &[]).unwrap();
    assert_eq!(in_learner.ppo, in_ppo.ppo);
    assert_eq!(in_learner.learner_kind(), "ppo");
    assert_eq!(in_learner.ppo.lr_actor, 0.002);
    // `--set learner.<key>` reaches PPO too.
    let set = RunConfig::from_toml(&tiny(""), &["learner.lr_actor=0.002".into()]).unwrap();
    assert_eq!(set.config(), in_ppo.config());
    let bare = RunConfig::from_toml(&tiny("[learner]\nlr_actor = 0.002\n"), &[]).unwrap();
    assert_eq!(bare.config(), in_ppo.config());
    // An override of a PPO key sets it where the file gives it, [ppo] or [learner], and wins.
    let over = |file: &str, set: &str| {
        RunConfig::from_toml(file, &[set.into()])
            .map(|c| c.ppo.std0)
            .map_err(|e| e.to_string())
    };
    let in_learner_file = tiny("[learner]\nkind = \"ppo\"\nstd0 = 2.0\n");
    let in_ppo_file = tiny("").replace("[ppo]\n", "[ppo]\nstd0 = 2.0\n");
    assert_eq!(over(&tiny(""), "learner.std0=0.5"), Ok(0.5));
    assert_eq!(over(&in_learner_file, "ppo.std0=0.5"), Ok(0.5));
    assert_eq!(over(&in_learner_file, "learner.std0=0.5"), Ok(0.5));
    assert_eq!(over(&in_ppo_file, "learner.std0=0.5"), Ok(0.5));
    assert_eq!(over(&in_ppo_file, "ppo.std0=0.5"), Ok(0.5));
    let err = RunConfig::from_toml(&tiny(""), &["learner.std00=0.5".into()]).unwrap_err();
    assert_eq!(err.key, "learner.std00", "{err}");
    // A key given in both places, or misspelt, is named.
    let err =
        RunConfig::from_toml(&tiny("[learner]\nkind = \"ppo\"\nnum_envs = 4\n"), &[]).unwrap_err();
    assert_eq!(err.key, "learner.num_envs", "{err}");
    assert!(err.reason.contains("ppo.num_envs"), "{err}");
    let err = RunConfig::from_toml(&tiny("[learner]\nlr_actor = \"fast\"\n"), &[]).unwrap_err();
    assert_eq!(err.key, "learner.lr_actor", "{err}");
    let err = RunConfig::from_toml(&tiny("[learner]\nlr_actr = 0.1\n"), &[]).unwrap_err();
    assert_eq!(err.key, "learner.lr_actr", "{err}");
    assert!(err.reason.contains("lr_actor"), "{err}");
    // The run directory's config.toml records them under [ppo], as a config written with [ppo].
    let out = std::env::temp_dir().join(format!("cep-rl-learner-keys-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut cfg = in_learner.config().clone();
    cfg.run.out_dir = out.clone();
    let dir = train::run(
        &cfg.resolve().unwrap(),
        "A",
        |_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    let recorded: toml::Table = std::fs::read_to_string(dir.join("config.toml"))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(recorded["ppo"]["lr_actor"].as_float(), Some(0.002));
    assert!(!recorded.contains_key("learner"));
    std::fs::remove_dir_all(&out).unwrap();
}

/// A learner that reports what it was built with, through its build error.
fn inspect(_: &Empty, inputs: &LearnerInputs) -> Result<Box<dyn rl::Learner>, String> {
    let venv = inputs.vec_env()?;
    Err(format!(
        "{} envs, {} threads, a vector env of {} envs",
        inputs.num_envs,
        inputs.env_threads,
        venv.num_envs()
    ))
}

#[derive(Default, serde::Serialize, serde::Deserialize)]
struct Empty {}

#[test]
fn a_learner_is_built_with_the_runs_env_count_threads_and_vector_env() {
    train::register_learner("inspect", inspect);
    let cfg = RunConfig::from_toml(
        &tiny("[learner]\nkind = \"inspect\"\n"),
        &["ppo.num_envs=4".into(), "ppo.env_threads=2".into()],
    )
    .unwrap();
    let err = cfg
        .learner(false)
        .err()
        .expect("inspect never builds")
        .to_string();
    assert!(
        err.contains("4 envs, 2 threads, a vector env of 4 envs"),
        "{err}"
    );
    let err = cfg
        .learner(true)
        .err()
        .expect("inspect never builds")
        .to_string();
    assert!(
        err.contains("1 envs, 2 threads, a vector env of 1 envs"),
        "{err}"
    );
}

/// PPO is the registry's own entry: a learner of the user's registers under a name of its own.
#[test]
#[should_panic(expected = "`ppo` is the built-in learner")]
fn a_learner_registered_as_ppo_is_refused() {
    train::register_learner("ppo", inspect);
}
