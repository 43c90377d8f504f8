//! The untouched-puck reference of an episode (`PuckHitInfo::untouched_reward`, summed by the
//! learner into `untouched_return`): the distance term of the puck at rest where the episode
//! started, on both robots and with a distance weight other than 1.

use env::puck_hit::obs_index::{PUCK_POS, TARGET};
use env::puck_hit::{EnvConfig, PuckHit, Robot};
use env::{Env, StepStats};

fn configs() -> Vec<EnvConfig> {
    let point = EnvConfig {
        robot: Robot::Point,
        distance_weight: 2.5,
        ..EnvConfig::default()
    };
    vec![point, EnvConfig::default()]
}

/// An episode of `actions(t)`: (return, untouched return, the untouched reward of its first
/// step, the distance term of its first observation).
fn episode(env: &mut PuckHit, seed: u64, actions: impl Fn(usize) -> [f64; 3]) -> [f64; 4] {
    let obs = env.reset(Some(seed));
    let w = 1.0 * env.config().distance_weight;
    let d2: f64 = (0..3)
        .map(|i| (obs[PUCK_POS + i] - obs[TARGET + i]).powi(2))
        .sum();
    let (mut ret, mut untouched, mut first) = (0.0, 0.0, None);
    for t in 0.. {
        let step = env.step(&actions(t)).unwrap();
        ret += step.reward;
        let u = step
            .info
            .untouched_reward()
            .expect("PuckHit has the reference");
        first.get_or_insert(u);
        untouched += u;
        if step.truncated || step.terminated {
            break;
        }
    }
    [ret, untouched, first.unwrap(), -w * d2]
}

#[test]
fn a_resting_striker_earns_the_untouched_return() {
    for cfg in configs() {
        let mut env = PuckHit::new(cfg.clone(), 0).unwrap();
        for seed in 0..3 {
            let [ret, untouched, first, from_obs] = episode(&mut env, seed, |_| [0.0; 3]);
            // The reference is the start's distance term, exactly as the observation gives it.
            assert_eq!(first, from_obs, "{:?} seed {seed}", cfg.robot);
            let every_step = first * cfg.episode_steps as f64;
            assert!((untouched - every_step).abs() < 1e-12 * every_step.abs());
            // The puck rests (it drifts by micrometres), the striker holds above the table.
            let rel = (ret - untouched).abs() / untouched.abs();
            assert!(
                rel < 1e-4,
                "{:?} seed {seed}: return {ret} against untouched {untouched}",
                cfg.robot
            );
        }
    }
}

#[test]
fn a_moving_puck_departs_from_the_untouched_return_which_stays_at_the_start() {
    let cfg = configs().remove(0);
    let mut env = PuckHit::new(cfg.clone(), 0).unwrap();
    let [_, untouched_at_rest, ..] = episode(&mut env, 7, |_| [0.0; 3]);
    env.reset(Some(7));
    // Sent towards the target from where it starts: the return rises above the reference, which
    // stays the start's (set_puck re-bases it to where the puck is put, here the same place).
    let (p, target) = (env.puck_position(), env.target());
    let dir = [target[0] - p[0], target[1] - p[1]];
    let norm = dir[0].hypot(dir[1]);
    env.set_puck([p[0], p[1]], [0.8 * dir[0] / norm, 0.8 * dir[1] / norm]);
    let (mut ret, mut untouched) = (0.0, 0.0);
    loop {
        let step = env.step(&[0.0; 3]).unwrap();
        ret += step.reward;
        untouched += step.info.untouched_reward().unwrap();
        if step.truncated {
            break;
        }
    }
    assert_eq!(untouched, untouched_at_rest);
    assert!(
        ret > untouched + 0.1 * untouched.abs(),
        "a puck sent towards the target: return {ret}, untouched {untouched}"
    );
}
