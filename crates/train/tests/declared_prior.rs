//! The PuckHit prior declared in configs/cep_ppo_experts.toml trains exactly as the coded prior
//! of configs/cep_ppo.toml: the same composed actions, so the same learning columns bit for bit.
//! A bad expert entry names its key path.

mod common;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use train::{RunConfig, run};

fn configs() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs"))
}

/// The config file shrunk to seconds (the tiny learner's sizes) under `out`.
fn tiny(file: &str, out: &Path) -> train::Resolved {
    let sets = [
        "run.fits=2",
        "run.checkpoint_every=0",
        "env.episode_steps=100",
        "ppo.steps_per_fit=200",
        "ppo.num_envs=2",
        "ppo.actor_hidden=[16]",
        "ppo.critic_hidden=[16]",
        "ppo.batch_actor=64",
        "ppo.batch_critic=64",
        "prior.optimizer.samples=64",
        "prior.optimizer.iterations=2",
    ];
    let mut sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    sets.push(format!("run.out_dir={:?}", out.display().to_string()));
    RunConfig::load(&configs().join(file), &sets).unwrap()
}

#[test]
fn the_declared_puck_hit_prior_trains_bit_for_bit_as_the_coded_one() {
    let out = std::env::temp_dir().join(format!("cep-rl-declared-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let coded = tiny("cep_ppo.toml", &out);
    let declared = tiny("cep_ppo_experts.toml", &out);
    assert!(matches!(coded.prior, train::PriorConfig::PuckHit(_)));
    assert!(matches!(declared.prior, train::PriorConfig::Experts(_)));
    // Everything but the prior's form is the same.
    assert_eq!(
        RunConfig {
            prior: coded.prior.clone(),
            ..declared.clone()
        },
        *coded.config()
    );
    let stop = AtomicBool::new(false);
    let a = run(&coded, "A", |_| {}, &stop).unwrap();
    let b = run(&declared, "B", |_| {}, &stop).unwrap();
    let (ra, rb) = (common::learning_rows(&a), common::learning_rows(&b));
    assert_eq!(ra.len(), 2);
    assert_eq!(ra, rb);
    // The declared prior is what ran, recorded in the run directory's config.
    let recorded = std::fs::read_to_string(b.join("config.toml")).unwrap();
    assert!(recorded.contains("kind = \"puck_strike\""), "{recorded}");
    // A different margin is a different prior: the runs part.
    let mut wider = declared.clone();
    if let train::PriorConfig::Experts(p) = &mut wider.prior
        && let cep::ExpertConfig::ApproachLimit(t) = &mut p.expert[1]
    {
        t.margin = 0.2;
    }
    let c = run(&wider.resolve().unwrap(), "C", |_| {}, &stop).unwrap();
    assert_ne!(common::learning_rows(&c), ra);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bad_expert_entries_name_their_key() {
    let text = std::fs::read_to_string(configs().join("cep_ppo_experts.toml")).unwrap();
    let err = |t: &str| RunConfig::from_toml(t, &[]).unwrap_err();
    let e = err(&text.replace("variance_floor = 0.01", "variance_flor = 0.01"));
    assert_eq!(e.key, "prior.expert[0]");
    assert!(e.reason.contains("variance_floor"), "{e}");
    let e = err(&text.replace("kind = \"box\"", "kind = \"boxx\""));
    assert_eq!(e.key, "prior.expert[2].kind");
    assert!(
        e.reason.contains("`box`") && e.reason.contains("`half_space`"),
        "{e}"
    );
    let e = err(&text.replace("gamma = 0.05", "gamma = -0.05"));
    assert_eq!(e.key, "prior.expert[1].gamma");
    let e = err(&text.replace("target = [15, 16, 17]", "target = [15, 16, 18]"));
    assert_eq!(e.key, "prior.expert[0]");
    assert!(
        e.reason.contains("index 18") && e.reason.contains("18 entries"),
        "{e}"
    );
    let e = err(&text.replace("action_dim = 3", "action_dim = 2"));
    assert_eq!(e.key, "prior.action_dim");
    let e = err(&text.replace("init_std_scale = 1.0", "init_std_scal = 1.0"));
    assert_eq!(e.key, "prior.init_std_scal");
    assert!(e.reason.contains("prior.init_std_scale"), "{e}");
    let e = err(&text.replace("kind = \"experts\"", "kind = \"expert\""));
    assert_eq!(e.key, "prior.kind");
    // A bad value inside the prior is an error at its full key, naming what is accepted.
    let e = err("[prior.optimizer]\nsolver = \"exat\"\n");
    assert_eq!(e.key, "prior.optimizer.solver");
    assert!(e.reason.contains("`sampling` or `exact`"), "{e}");
    // The coded prior's keys are checked as before.
    let e = err("[prior]\ngian = 1.0\n");
    assert_eq!(e.key, "prior.gian");
    assert!(e.reason.contains("prior.gain"), "{e}");
}
