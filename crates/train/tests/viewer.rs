//! Recordings for the rerun viewer. With the `viewer` feature
//! (`cargo test --release -p train --features viewer --test viewer`): `train eval --rerun`,
//! `run.record_every` and `train reactive --rerun` write files that rerun's own decoder reads
//! back, holding every entity of the scene and the episode's own values. Without it: each of
//! these says how to get the feature, exits 2 and writes nothing.

// Tests are exempt from the workspace's 120-line rule (clippy.toml).
#![allow(clippy::too_many_lines)]

#[cfg(feature = "viewer")]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn train() -> Command {
    Command::new(env!("CARGO_BIN_EXE_train"))
}

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cep-rl-viewer-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

/// The SDK the workspace builds (Cargo.toml's caret requirement, Cargo.lock's resolved
/// version) is the one README tells users to install the viewer of.
#[test]
fn the_pinned_sdk_is_the_viewer_readme_installs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    let lock = std::fs::read_to_string(root.join("Cargo.lock")).unwrap();
    for krate in ["rerun", "re_log_encoding"] {
        let requirement = format!("{krate} = {{ version = \"{}\"", train::RERUN_VERSION);
        assert!(
            manifest.contains(&requirement),
            "Cargo.toml does not ask for {requirement}"
        );
        let locked = format!(
            "name = \"{krate}\"\nversion = \"{}\"\n",
            train::RERUN_VERSION
        );
        assert!(
            lock.contains(&locked),
            "Cargo.lock does not resolve {krate} {}",
            train::RERUN_VERSION
        );
    }
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let pip = format!("pip install rerun-sdk=={}", train::RERUN_VERSION);
    assert!(readme.contains(&pip), "README does not say `{pip}`");
}

#[cfg(not(feature = "viewer"))]
mod without_the_feature {
    use super::*;

    fn refused(args: &[&str], flag: &str) {
        let out = train().args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(flag), "{args:?}: {err}");
        assert!(err.contains("--features viewer"), "{args:?}: {err}");
    }

    #[test]
    fn each_recording_flag_says_how_to_get_the_viewer_and_writes_nothing() {
        let dir = scratch("refused");
        let out = dir.join("out");
        let rrd = dir.join("episode.rrd");
        refused(
            &[
                "eval",
                dir.to_str().unwrap(),
                "--rerun",
                rrd.to_str().unwrap(),
            ],
            "--rerun",
        );
        assert!(!rrd.exists());
        let bench = configs().join("reactive_3d.toml");
        let recordings = dir.join("recordings");
        refused(
            &[
                "reactive",
                "--config",
                bench.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--rerun",
                recordings.to_str().unwrap(),
            ],
            "--rerun",
        );
        let cep_ppo = configs().join("cep_ppo.toml");
        refused(
            &[
                "run",
                "--config",
                cep_ppo.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--set",
                "run.record_every=2",
            ],
            "run.record_every",
        );
        assert!(!out.exists(), "a refused command wrote {}", out.display());
        assert!(!recordings.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[cfg(feature = "viewer")]
mod with_the_feature {
    use std::sync::atomic::AtomicBool;

    use super::*;
    use env::puck_hit::obs_index::{EE_POS, PUCK_POS};
    use train::viewer::ReadBack;

    /// A tiny CEP-PPO (learned Σ_H) run on the iiwa, written to `dir`, with `extra` keys.
    fn tiny_arm(dir: &Path, extra: &[&str]) -> train::Resolved {
        let mut sets = vec![
            "run.name=\"arm\"".to_string(),
            "run.fits=2".into(),
            "run.checkpoint_every=1".into(),
            format!("run.out_dir={:?}", dir.display().to_string()),
            "env.episode_steps=40".into(),
            "ppo.steps_per_fit=80".into(),
        ];
        sets.extend(extra.iter().map(|s| (*s).to_string()));
        let text = [
            "[method]\nkind = \"cep_ppo_learned\"\n",
            common::SMALL_LEARNER,
        ]
        .concat();
        train::RunConfig::from_toml(&text, &sets).unwrap()
    }

    /// Every entity a PuckHit recording of the iiwa under learned Σ_H holds: each of the env's
    /// bodies (posed, and its shape), and the signals.
    fn puck_hit_entities() -> Vec<String> {
        let env = env::puck_hit::PuckHit::new(Default::default(), 0).unwrap();
        let mut e: Vec<String> = [
            "world/table/target_region",
            "world/puck_velocity",
            "signals/reward/total",
            "signals/reward/distance",
            "signals/reward/table",
            "signals/safety/mallet_height",
            "signals/safety/fallback",
            "signals/puck_target_distance",
        ]
        .map(String::from)
        .to_vec();
        for b in env::Env::bodies(&env) {
            e.push(format!("world/{}", b.name));
            e.push(format!("world/{}/shape", b.name));
        }
        assert!(
            e.iter()
                .filter(|n| n.starts_with("world/arm/link_"))
                .count()
                >= 14
        );
        for axis in ["x", "y", "z"] {
            for what in ["action/a", "action/a_star", "agent/mu_h", "agent/sigma_h"] {
                e.push(format!("signals/{what}/{axis}"));
            }
        }
        for i in 1..=7 {
            e.push(format!("signals/joint_speed/a{i}"));
        }
        e
    }

    #[test]
    fn an_evaluation_recording_holds_the_scene_and_the_evaluations_own_values() {
        let dir = scratch("eval");
        let cfg = tiny_arm(&dir, &[]);
        let run = train::run(&cfg, "T", |_| {}, &AtomicBool::new(false)).unwrap();
        let rrd = dir.join("eval.rrd");
        let out = train()
            .args(["eval", run.to_str().unwrap(), "--episodes", "2", "--rerun"])
            .arg(&rrd)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{err}");
        assert!(
            err.contains("recording:") && err.contains("rerun-sdk==0.36.3"),
            "{err}"
        );
        assert!(!rrd.with_extension("rrd.part").exists());
        let back = ReadBack::open(&rrd).unwrap();
        let entities = back.entities();
        for e in puck_hit_entities() {
            assert!(entities.contains(&e), "{e} missing from {entities:?}");
        }

        // The episodes are evaluate's: the same mean return, and, step by step, the mallet and
        // the puck where the evaluation's own observations put them.
        let recorded = train::viewer::record_eval(&run, 2, &dir.join("again.rrd")).unwrap();
        let mean = recorded.episodes.iter().map(|e| e.1).sum::<f64>() / 2.0;
        let eval = train::evaluate(&run, 2).unwrap();
        assert!(
            (mean - eval.episodic_return).abs() < 1e-9,
            "{mean} vs {eval:?}"
        );
        assert_eq!(recorded.steps, 2 * 40);
        let (_, mut env, policy) = train::eval_policy(&run).unwrap();
        let r = rl::try_roll_out(&mut env, |o| Ok(policy(o)), 2, train::EVAL_SEED).unwrap();
        let dim = env::Env::observation_space(&env).dim();
        // The roll-out's observations: each episode's first, then after each step but the last.
        let obs: Vec<&[f64]> = r.obs.chunks_exact(dim).collect();
        assert_eq!(obs.len(), 80);
        let mallet = back.translations("world/mallet");
        let puck = back.translations("world/puck");
        // Recording steps: 0 (episode 0's start), 1..=40, then 41 (episode 1's start)..=81.
        assert_eq!(mallet.len(), 82);
        let starts = [0usize, 41];
        for (k, o) in obs.iter().enumerate() {
            let (episode, t) = (k / 40, k % 40);
            let row = starts[episode] + t;
            for (got, at) in [(mallet[row].1, EE_POS), (puck[row].1, PUCK_POS)] {
                for i in 0..3 {
                    assert!(
                        (f64::from(got[i]) - o[at + i]).abs() < 1e-5,
                        "step {k}: {got:?} against obs {:?}",
                        &o[at..at + 3]
                    );
                }
            }
        }
        // Each episode's target, where its observation puts it.
        let targets = back.translations("world/target");
        assert_eq!(targets.len(), 2);
        for (e, (_, t)) in targets.iter().enumerate() {
            let o = obs[40 * e];
            let at = env::puck_hit::obs_index::TARGET;
            for i in 0..2 {
                assert!((f64::from(t[i]) - o[at + i]).abs() < 1e-5, "{t:?}");
            }
        }
        // The reward series sums to each episode's return.
        let rewards = back.scalars("signals/reward/total");
        assert_eq!(rewards.len(), 80);
        let first: f64 = rewards[..40].iter().map(|r| r.1).sum();
        assert!((first - recorded.episodes[0].1).abs() < 1e-9);
        // The links are posed as the arm is: the striker rod's centre (link 7's cylinder) is
        // half its 0.12 m from the mallet, at every step.
        let (j, _) = env::puck_hit::iiwa::link_shapes()
            .iter()
            .enumerate()
            .find(|(_, s)| s.link == 7 && !s.capsule)
            .expect("the striker rod");
        let rod = back.translations(&format!("world/arm/link_7/collision_{j}"));
        assert_eq!(rod.len(), mallet.len());
        for ((_, r), (_, m)) in rod.iter().zip(&mallet) {
            let d: f64 = (0..3).map(|i| f64::from(r[i] - m[i]).powi(2)).sum();
            assert!(
                (d.sqrt() - 0.06).abs() < 1e-3,
                "rod centre to mallet: {} m",
                d.sqrt()
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_mallet_pressed_on_the_table_leaves_contact_marks_where_it_touched() {
        let dir = scratch("contacts");
        let run = tiny_arm(&dir, &["method.kind=\"ppo\"", "env.episode_steps=240"]);
        let down = |_: &[f64]| vec![0.0, 0.0, -1.0];
        let out = dir.join("down.rrd");
        train::viewer::record_policy(&run, &down, 1, train::EVAL_SEED, &out, "down").unwrap();
        let back = ReadBack::open(&out).unwrap();
        let table = back.scalars("signals/reward/table");
        let penalised = table.iter().filter(|(_, r)| *r != 0.0).count();
        assert!(penalised > 0, "the mallet never touched the table");
        let marks = back.points("world/contacts");
        let last = &marks.last().expect("contact marks").1;
        assert!(
            last.len() >= penalised,
            "{} marks, {penalised} contacts",
            last.len()
        );
        let mallet = back.translations("world/mallet");
        for p in last {
            assert_eq!(p[2], 0.0, "a mark off the table: {p:?}");
            // Under the mallet at some step of the episode.
            let under = mallet
                .iter()
                .any(|(_, m)| (m[0] - p[0]).abs() < 1e-6 && (m[1] - p[1]).abs() < 1e-6);
            assert!(under, "{p:?} is under no mallet position");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn record_every_records_the_policy_and_leaves_the_training_bits_alone() {
        let dir = scratch("every");
        let plain = train::run(
            &tiny_arm(&dir.join("plain"), &[]),
            "T",
            |_| {},
            &AtomicBool::new(false),
        )
        .unwrap();
        let recorded = train::run(
            &tiny_arm(&dir.join("recorded"), &["run.record_every=1"]),
            "T",
            |_| {},
            &AtomicBool::new(false),
        )
        .unwrap();
        assert_eq!(
            common::learning_rows(&plain),
            common::learning_rows(&recorded),
            "recording changed the training"
        );
        for fit in [1, 2] {
            let file = recorded.join(format!("recordings/fit_{fit:06}.rrd"));
            let back = ReadBack::open(&file).unwrap();
            let entities = back.entities();
            for e in puck_hit_entities() {
                assert!(entities.contains(&e), "{}: {e} missing", file.display());
            }
            assert_eq!(back.scalars("signals/reward/total").len(), 40);
        }
        // The last recording is the final checkpoint's evaluation episode.
        let last = ReadBack::open(&recorded.join("recordings/fit_000002.rrd")).unwrap();
        let ret: f64 = last
            .scalars("signals/reward/total")
            .iter()
            .map(|r| r.1)
            .sum();
        let eval = train::evaluate(&recorded, 1).unwrap();
        assert!(
            (ret - eval.episodic_return).abs() < 1e-9,
            "{ret} vs {eval:?}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_reaching_run_records_from_its_bodies_with_record_every_and_eval() {
        let dir = scratch("reach");
        let sets: Vec<String> = [
            "run.fits=1",
            "run.record_every=1",
            "env.episode_steps=60",
            "ppo.steps_per_fit=120",
            "ppo.num_envs=2",
            "ppo.actor_hidden=[16]",
            "ppo.critic_hidden=[16]",
            "prior.optimizer.samples=100",
        ]
        .iter()
        .map(|s| (*s).to_string())
        .chain([format!("run.out_dir={:?}", dir.display().to_string())])
        .collect();
        let cfg = train::RunConfig::load(&configs().join("reach_cep_ppo.toml"), &sets).unwrap();
        let run = train::run(&cfg, "T", |_| {}, &AtomicBool::new(false)).unwrap();
        let during = ReadBack::open(&run.join("recordings/fit_000001.rrd")).unwrap();
        let eval = train::viewer::record_eval(&run, 1, &dir.join("eval.rrd")).unwrap();
        let after = ReadBack::open(&eval.path).unwrap();
        // The run's one checkpoint is the policy after fit 1: the same episode both times.
        assert_eq!(
            during.scalars("signals/reward/total"),
            after.scalars("signals/reward/total")
        );
        let evaluated = train::evaluate(&run, 1).unwrap();
        assert!((eval.episodes[0].1 - evaluated.episodic_return).abs() < 1e-9);
        let entities = after.entities();
        for e in [
            "world/arm/link_0",
            "world/arm/link_0/shape",
            "world/arm/link_3/shape",
            "world/target",
            "world/target/shape",
            "signals/reward/total",
            "signals/safety/distance",
            "signals/safety/collision",
            "signals/action/a/6",
        ] {
            assert!(entities.contains(e), "{e} missing from {entities:?}");
        }
        assert!(entities.iter().any(|e| e.starts_with("world/obstacle_")));
        // The distance series is the env's own: its last value the evaluation's final distance.
        let distance = after.scalars("signals/safety/distance");
        assert_eq!(distance.len(), 60);
        assert!((distance[59].1 - evaluated.final_distance).abs() < 1e-12);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_benchmark_recording_replays_the_scored_episode() {
        use reactive::benchmark::bench::Bench;
        let dir = scratch("reactive");
        let sets = [
            "reactive.starts=1".to_string(),
            "reactive.duration_s=0.2".to_string(),
            "reactive.methods=[\"apf\", \"cep\"]".to_string(),
            "reactive.environments=[\"three_obstacles\"]".to_string(),
            "cep.optimizer.samples=200".to_string(),
        ];
        let bench = Bench::load(&configs().join("reactive_3d.toml"), &sets, Some(&dir)).unwrap();
        let recorded = train::viewer::record_bench(&bench, &dir.join("rrd")).unwrap();
        assert_eq!(recorded.len(), 2);
        let steps = (0.2f64 * bench.cfg.reactive.rate_hz).round() as usize;
        for ep in &recorded {
            let name = ep.path.file_name().unwrap().to_string_lossy().into_owned();
            let scene = reactive::benchmark::bench::slug(&bench.environments[0].name);
            assert!(name.ends_with(&format!("__{scene}.rrd")), "{name}");
            let back = ReadBack::open(&ep.path).unwrap();
            let entities = back.entities();
            for e in [
                "world/arm/links",
                "world/obstacles",
                "world/goal",
                "world/flange_path",
                "signals/clearance/nearest",
                "signals/goal/position_error",
                "signals/goal/orientation_error",
                "signals/joint_speed/a1",
                "signals/joint_speed/a7",
            ] {
                assert!(
                    entities.contains(e),
                    "{name}: {e} missing from {entities:?}"
                );
            }
            // The scored outcome, from the recording: the final error and the smallest
            // clearance after a step.
            let error = back.scalars("signals/goal/position_error");
            assert_eq!(error.len(), steps + 1);
            assert_eq!(error[steps].1, ep.outcome.position_error, "{name}");
            let clearance = back.scalars("signals/clearance/nearest");
            let min = clearance[1..]
                .iter()
                .map(|c| c.1)
                .fold(f64::INFINITY, f64::min);
            assert_eq!(min, ep.outcome.min_clearance, "{name}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
