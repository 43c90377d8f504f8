//! A registered env that returns a NaN observation stops its run with an error that names the
//! env and the step, in training (PPO's roll-out) and in the prior's roll-outs, instead of a
//! panic.

#[allow(dead_code)]
#[path = "../examples/custom_task.rs"]
mod custom_task;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use env::{ActionError, BoxSpace, Env, Step};

/// The user task's env, whose observation's entry 1 turns NaN on step `POISONED_STEP` of every
/// episode.
struct Poisoned {
    inner: custom_task::Reach2d,
    t: usize,
}

const POISONED_STEP: usize = 7;

impl Env for Poisoned {
    type Info = <custom_task::Reach2d as Env>::Info;
    fn observation_space(&self) -> &BoxSpace {
        self.inner.observation_space()
    }
    fn action_space(&self) -> &BoxSpace {
        self.inner.action_space()
    }
    fn spec(&self) -> env::EnvSpec {
        self.inner.spec()
    }
    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        self.t = 0;
        self.inner.reset(seed)
    }
    fn step(&mut self, action: &[f64]) -> Result<Step<Self::Info>, ActionError> {
        let mut step = self.inner.step(action)?;
        self.t += 1;
        if self.t == POISONED_STEP {
            step.obs[1] = f64::NAN;
        }
        Ok(step)
    }
}

fn config(out: &Path, method: &str) -> train::Resolved {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/custom_task.toml");
    let sets = [
        "env.name=\"reach_2d_nan\"".to_string(),
        format!("method.kind={method:?}"),
        "run.fits=1".into(),
        format!("run.out_dir={:?}", out.display().to_string()),
    ];
    train::RunConfig::load(&path, &sets).unwrap()
}

#[test]
fn a_nan_observation_is_an_error_naming_the_env_and_the_step() {
    train::register_env("reach_2d_nan", |cfg, seed| {
        Ok(Poisoned {
            inner: custom_task::Reach2d::new(cfg, seed)?,
            t: 0,
        })
    });
    let out = std::env::temp_dir().join(format!("cep-rl-nan-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let stop = AtomicBool::new(false);
    // Training: PPO's roll-out of the composed envs (the NaN reaches the observation PPO
    // reads after step 7, its step 7 counted from 0).
    let err = train::run(&config(&out, "cep_ppo_learned"), "A", |_| {}, &stop).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, train::TrainError::EnvOutput { .. }), "{text}");
    for part in ["env `reach_2d_nan`", "step 7 of fit 0", "entry 1 is NaN"] {
        assert!(text.contains(part), "`{part}` not in: {text}");
    }
    // The prior's evaluation fits: a roll-out of a fixed policy.
    let err = train::run(&config(&out, "prior"), "B", |_| {}, &stop).unwrap_err();
    let text = err.to_string();
    for part in [
        "env `reach_2d_nan`",
        "step 7 of episode 0",
        "entry 1 is NaN",
    ] {
        assert!(text.contains(part), "`{part}` not in: {text}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
