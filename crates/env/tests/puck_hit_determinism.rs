//! Same seed, same bits: episodes, seeded resets, and the vectorised runner at 1 and 2 threads.

use env::puck_hit::{EnvConfig, PuckHit};
use env::{Env, VecEnv};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

fn bits(xs: &[f64]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits()).collect()
}

/// Every observation and reward of one episode with seeded random actions, as bits.
fn episode(env: &mut PuckHit, seed: u64) -> Vec<u64> {
    let mut rng = StdRng::seed_from_u64(seed ^ 0xabcd);
    let mut out = bits(&env.reset(Some(seed)));
    loop {
        let action: [f64; 3] = [0; 3].map(|_| rng.random_range(-2.0..2.0));
        let step = env.step(&action).unwrap();
        out.extend(bits(&step.obs));
        out.push(step.reward.to_bits());
        if step.done() {
            return out;
        }
    }
}

fn short_cfg() -> EnvConfig {
    EnvConfig {
        episode_steps: 300,
        ..EnvConfig::default()
    }
}

#[test]
fn same_seed_gives_identical_episodes() {
    let mut a = PuckHit::new(short_cfg(), 11).unwrap();
    let mut b = PuckHit::new(short_cfg(), 99).unwrap();
    let first = episode(&mut a, 11);
    // A different history before the seeded reset must not matter.
    episode(&mut b, 3);
    assert_eq!(first, episode(&mut b, 11));
    assert_eq!(first, episode(&mut a, 11));
    assert_ne!(first, episode(&mut a, 12));
}

#[test]
fn seeded_reset_is_reproducible_and_unseeded_resets_differ() {
    let mut env = PuckHit::new(short_cfg(), 0).unwrap();
    let a = env.reset(Some(42));
    let next = env.reset(None);
    let b = env.reset(Some(42));
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&next));
    assert_eq!(bits(&next), bits(&env.reset(None)));
}

fn run_vec(threads: usize) -> Vec<u64> {
    let envs: Vec<PuckHit> = (0..5)
        .map(|i| PuckHit::new(short_cfg(), i).unwrap())
        .collect();
    let mut venv = VecEnv::new(envs, threads).unwrap();
    let mut out = bits(&venv.reset(7));
    let mut rng = StdRng::seed_from_u64(5);
    let mut finished = 0;
    // 700 steps: every env crosses two auto-resets.
    for _ in 0..700 {
        let actions: Vec<f64> = (0..15).map(|_| rng.random_range(-2.0..2.0)).collect();
        let step = venv.step(&actions).unwrap();
        out.extend(bits(&step.obs));
        out.extend(bits(&step.rewards));
        for (i, final_obs) in step.final_obs.iter().enumerate() {
            assert_eq!(final_obs.is_some(), step.truncated[i]);
            if let Some(obs) = final_obs {
                finished += 1;
                out.extend(bits(obs));
            }
        }
    }
    assert_eq!(finished, 10);
    out
}

#[test]
fn vectorised_runner_is_thread_count_independent() {
    let one = run_vec(1);
    assert_eq!(one, run_vec(2));
    assert_eq!(one, run_vec(3));
}

#[test]
fn vectorised_runner_matches_envs_stepped_alone() {
    let envs: Vec<PuckHit> = (0..3)
        .map(|i| PuckHit::new(short_cfg(), i).unwrap())
        .collect();
    let mut venv = VecEnv::new(envs, 2).unwrap();
    let obs = venv.reset(20);
    let mut alone: Vec<PuckHit> = (0..3)
        .map(|i| PuckHit::new(short_cfg(), 100 + i).unwrap())
        .collect();
    for (i, env) in alone.iter_mut().enumerate() {
        assert_eq!(
            bits(&env.reset(Some(20 + i as u64))),
            bits(&obs[18 * i..18 * (i + 1)])
        );
    }
    let actions = [0.3, -0.2, 0.1, 1.0, 0.0, -1.0, -0.5, 0.5, 0.0];
    for _ in 0..299 {
        let step = venv.step(&actions).unwrap();
        for (i, env) in alone.iter_mut().enumerate() {
            let s = env.step(&actions[3 * i..3 * i + 3]).unwrap();
            assert_eq!(bits(&s.obs), bits(&step.obs[18 * i..18 * (i + 1)]));
        }
    }
    // The 300th step truncates: the runner resets from each env's RNG and keeps the final obs.
    let step = venv.step(&actions).unwrap();
    for (i, env) in alone.iter_mut().enumerate() {
        let s = env.step(&actions[3 * i..3 * i + 3]).unwrap();
        assert!(s.truncated && step.truncated[i]);
        assert_eq!(bits(&s.obs), bits(step.final_obs[i].as_ref().unwrap()));
        assert_eq!(
            bits(&env.reset(None)),
            bits(&step.obs[18 * i..18 * (i + 1)])
        );
    }
}

#[test]
fn vectorised_runner_rejects_a_bad_action_without_stepping() {
    let envs: Vec<PuckHit> = (0..2)
        .map(|i| PuckHit::new(short_cfg(), i).unwrap())
        .collect();
    let mut venv = VecEnv::new(envs, 2).unwrap();
    venv.reset(0);
    let steps = |venv: &VecEnv<PuckHit>| -> Vec<usize> {
        (0..2)
            .map(|i| venv.with_env(i, |e| e.elapsed_steps()))
            .collect()
    };
    venv.step(&[0.1; 6]).unwrap();
    let before = steps(&venv);
    assert_eq!(before, [1, 1]);
    let err = venv.step(&[0.0, 0.0, 0.0, 0.0, f64::NAN, 0.0]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "env 1: action[1] is NaN; every entry must be finite"
    );
    assert!(venv.step(&[0.0; 5]).is_err());
    assert_eq!(before, steps(&venv));
}
