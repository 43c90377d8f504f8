//! PPO learns: on a one-dimensional reach task its return climbs well above the random policy's,
//! and the same seed gives the same numbers whatever the env thread count.

use env::{ActionError, BoxSpace, Env, Step};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rl::{FitMetrics, Ppo, PpoConfig};

/// A point on a line, driven by its velocity towards a target given in the observation; reward
/// -|x - target|, 40 steps, truncated.
struct Reach {
    x: f64,
    target: f64,
    t: usize,
    rng: StdRng,
    obs_space: BoxSpace,
    act_space: BoxSpace,
}

impl Reach {
    fn new(seed: u64) -> Self {
        Self {
            x: 0.0,
            target: 0.0,
            t: 0,
            rng: StdRng::seed_from_u64(seed),
            obs_space: BoxSpace::symmetric(2, f64::INFINITY),
            act_space: BoxSpace::symmetric(1, 1.0),
        }
    }
}

impl Env for Reach {
    type Info = ();
    fn observation_space(&self) -> &BoxSpace {
        &self.obs_space
    }
    fn action_space(&self) -> &BoxSpace {
        &self.act_space
    }
    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        if let Some(s) = seed {
            self.rng = StdRng::seed_from_u64(s);
        }
        self.x = self.rng.random_range(-1.0..1.0);
        self.target = self.rng.random_range(-1.0..1.0);
        self.t = 0;
        vec![self.x, self.target]
    }
    fn step(&mut self, action: &[f64]) -> Result<Step<()>, ActionError> {
        self.act_space.check(action)?;
        self.x += 0.1 * self.act_space.clip(0, action[0]);
        self.t += 1;
        Ok(Step {
            obs: vec![self.x, self.target],
            reward: -(self.x - self.target).abs(),
            terminated: false,
            truncated: self.t == 40,
            info: (),
        })
    }
}

fn config(env_threads: usize, concurrent_update: bool) -> PpoConfig {
    PpoConfig {
        steps_per_fit: 1600,
        num_envs: 4,
        env_threads,
        concurrent_update,
        actor_hidden: vec![32, 32],
        critic_hidden: vec![32, 32],
        std0: 0.5,
        lr_actor: 3e-3,
        lr_critic: 3e-3,
        batch_actor: 64,
        batch_critic: 64,
        epochs_actor: 4,
        epochs_critic: 4,
        gamma: 0.95,
        ..PpoConfig::default()
    }
}

fn train(fits: usize, env_threads: usize, seed: u64) -> Vec<FitMetrics> {
    train_with(fits, config(env_threads, true), seed)
}

fn train_with(fits: usize, cfg: PpoConfig, seed: u64) -> Vec<FitMetrics> {
    let envs = (0..4).map(Reach::new).collect();
    let mut ppo = Ppo::new(envs, cfg, seed).unwrap();
    (0..fits).map(|_| ppo.fit().unwrap()).collect()
}

#[test]
fn ppo_improves_the_return() {
    let metrics = train(25, 2, 7);
    let first = metrics[0].episodic_return;
    let last: f64 = metrics[20..].iter().map(|m| m.episodic_return).sum::<f64>() / 5.0;
    // Random actions with std 0.5 leave the mean distance near its start (≈ 0.67 over 40 steps,
    // return ≈ -25); driving straight at the target and holding there scores about -3 (measured:
    // -25 in the first fit, -2 to -4 in fits 20-24).
    assert!(first < -18.0, "first fit return {first}");
    assert!(last > -8.0, "no learning: {first} -> {last}");
    assert!(
        metrics
            .iter()
            .all(|m| m.episodes == 40 && m.approx_kl.is_finite())
    );
    assert!(metrics.last().unwrap().explained_variance > 0.5);
}

fn key(ms: &[FitMetrics]) -> Vec<u64> {
    ms.iter()
        .flat_map(|m| {
            [
                m.episodic_return,
                m.policy_loss,
                m.value_loss,
                m.approx_kl,
                m.clip_fraction,
                m.entropy,
                m.explained_variance,
            ]
        })
        .map(f64::to_bits)
        .collect()
}

#[test]
fn same_seed_same_numbers_for_any_thread_count() {
    let a = key(&train(2, 1, 3));
    assert_eq!(a, key(&train(2, 2, 3)));
    assert_ne!(a, key(&train(2, 1, 4)));
}

/// The actor's and the critic's epochs on two threads give the bits of one after the other.
#[test]
fn concurrent_update_gives_the_sequential_numbers() {
    let sequential = key(&train_with(3, config(2, false), 5));
    assert_eq!(sequential, key(&train_with(3, config(2, true), 5)));
    assert_eq!(sequential, key(&train_with(3, config(1, true), 5)));
}

#[test]
fn restoring_a_checkpoint_continues_exactly() {
    let bits = |m: &FitMetrics| {
        [
            m.episodic_return,
            m.policy_loss,
            m.value_loss,
            m.approx_kl,
            m.entropy,
            m.explained_variance,
        ]
        .map(f64::to_bits)
    };
    let uninterrupted = train(3, 2, 11);
    let envs = (0..4).map(Reach::new).collect();
    let mut first = Ppo::new(envs, config(2, true), 11).unwrap();
    first.fit().unwrap();
    first.fit().unwrap();
    let blob = first.checkpoint().unwrap().to_bytes();
    drop(first);
    let envs = (0..4).map(|i| Reach::new(100 + i)).collect();
    let mut resumed = Ppo::new(envs, config(1, true), 11).unwrap();
    resumed
        .restore(&rl::Checkpoint::from_bytes(&blob).unwrap())
        .unwrap();
    let m = resumed.fit().unwrap();
    assert_eq!(m.fit, 2);
    assert_eq!(m.env_steps, uninterrupted[2].env_steps);
    assert_eq!(bits(&m), bits(&uninterrupted[2]));

    // Each env's composer totals are its fifth part; a checkpoint written before they were kept
    // (four parts) still loads, and continues the same way here (no composer: no σ_H sums).
    let ckpt = rl::Checkpoint::from_bytes(&blob).unwrap();
    assert_eq!(ckpt.composers.len(), 4);
    let width = ckpt.composers.len() * rl::COMPOSER_COUNTERS.len() * 8;
    let body = &blob[..blob.len() - 4];
    let mut four_parts = body[..body.len() - 8 - width].to_vec();
    four_parts.extend_from_slice(&crc32fast::hash(&four_parts).to_le_bytes());
    let older = rl::Checkpoint::from_bytes(&four_parts).unwrap();
    // A fifth part that is not whole envs' totals is refused.
    let mut ragged_totals = body[..body.len() - 8 - width].to_vec();
    ragged_totals.extend_from_slice(&5u64.to_le_bytes());
    ragged_totals.extend_from_slice(&[0; 5]);
    ragged_totals.extend_from_slice(&crc32fast::hash(&ragged_totals).to_le_bytes());
    let err = rl::Checkpoint::from_bytes(&ragged_totals)
        .unwrap_err()
        .to_string();
    assert!(err.contains("composer totals"), "{err}");
    assert!(older.composers.is_empty());
    let envs = (0..4).map(|i| Reach::new(100 + i)).collect();
    let mut from_older = Ppo::new(envs, config(1, true), 11).unwrap();
    from_older.restore(&older).unwrap();
    assert_eq!(bits(&from_older.fit().unwrap()), bits(&uninterrupted[2]));

    // A truncated blob, a foreign seed and a mid-episode learner are refused.
    assert!(rl::Checkpoint::from_bytes(&blob[..blob.len() - 1]).is_err());
    assert!(rl::Checkpoint::from_bytes(b"not a checkpoint").is_err());
    // A garbled byte anywhere (here inside the actor's weights) fails the checksum, where the
    // lengths alone would let it load.
    let mut garbled = blob.clone();
    garbled[blob.len() / 2] ^= 0x10;
    let err = rl::Checkpoint::from_bytes(&garbled)
        .unwrap_err()
        .to_string();
    assert!(err.contains("checksum"), "{err}");
    let envs = (0..4).map(Reach::new).collect();
    let mut other = Ppo::new(envs, config(1, true), 12).unwrap();
    assert!(
        other
            .restore(&rl::Checkpoint::from_bytes(&blob).unwrap())
            .is_err()
    );
    let envs = (0..4).map(Reach::new).collect();
    let mut ragged = Ppo::new(
        envs,
        PpoConfig {
            steps_per_fit: 100,
            ..config(1, true)
        },
        1,
    )
    .unwrap();
    ragged.fit().unwrap();
    assert!(ragged.checkpoint().is_err());
}

/// Reach that starts returning NaN observations after `poison_after` steps.
struct Poisoned {
    inner: Reach,
    steps: usize,
    poison_after: usize,
}

impl Env for Poisoned {
    type Info = ();
    fn observation_space(&self) -> &BoxSpace {
        self.inner.observation_space()
    }
    fn action_space(&self) -> &BoxSpace {
        self.inner.action_space()
    }
    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        self.inner.reset(seed)
    }
    fn step(&mut self, action: &[f64]) -> Result<Step<()>, ActionError> {
        let mut step = self.inner.step(action)?;
        self.steps += 1;
        if self.steps > self.poison_after {
            step.obs[0] = f64::NAN;
        }
        Ok(step)
    }
}

/// Four envs that turn to NaN observations in fit 1 of [`config`]'s.
fn poisoned() -> Vec<Poisoned> {
    (0..4)
        .map(|i| Poisoned {
            inner: Reach::new(i),
            steps: 0,
            poison_after: 500,
        })
        .collect()
}

#[test]
fn a_nan_observation_stops_training_and_keeps_nothing() {
    let envs = poisoned();
    let mut ppo = Ppo::new(envs, config(1, true), 5).unwrap();
    ppo.fit().unwrap();
    let before = ppo.actor().mean.to_plain();
    let err = ppo.fit().unwrap_err();
    assert!(
        matches!(
            err,
            rl::RlError::NonFiniteObservation {
                fit: 1,
                index: 0,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("observation"), "{err}");
    assert_eq!(ppo.actor().mean.to_plain(), before);
    // The poisoned rollout left the envs mid-episode: no checkpoint can be taken from it (the
    // last good one is fit 0's).
    assert!(ppo.checkpoint().is_err());
}

/// Told the run's length (`plan`), fit k collects fit k + 1's rollout during its critic's
/// update: every number and checkpoint is that of fits one after the other, the last fit
/// collects nothing ahead, and a rollout that fails ahead fails its own fit.
#[test]
fn collecting_the_next_rollout_during_the_update_changes_no_number() {
    let fits = 3;
    for concurrent in [true, false] {
        let learner = || Ppo::new((0..4).map(Reach::new).collect(), config(2, concurrent), 9);
        let (mut plain, mut ahead) = (learner().unwrap(), learner().unwrap());
        ahead.plan(fits);
        let mut after_first = None;
        let mut sequential = Vec::new();
        for k in 0..fits {
            let (a, b) = (plain.fit().unwrap(), ahead.fit().unwrap());
            assert_eq!(
                key(std::slice::from_ref(&a)),
                key(&[b]),
                "fit {k}, concurrent {concurrent}"
            );
            assert_eq!(ahead.collected_ahead(), k + 1 < fits, "fit {k}");
            after_first.get_or_insert_with(|| ahead.checkpoint().unwrap().to_bytes());
            sequential.push(a);
        }
        // The checkpoint taken with fit 1's rollout already collected is fit 0's: a learner
        // restored from it makes fit 1 as the uninterrupted run did.
        let mut resumed = learner().unwrap();
        resumed
            .restore(&rl::Checkpoint::from_bytes(&after_first.unwrap()).unwrap())
            .unwrap();
        assert_eq!(key(&[resumed.fit().unwrap()]), key(&sequential[1..2]));
    }
    let envs = poisoned();
    let mut ppo = Ppo::new(envs, config(1, true), 5).unwrap();
    ppo.plan(fits);
    // Fit 1's rollout, collected during fit 0, meets the NaN: fit 0 is whole, fit 1 fails.
    ppo.fit().unwrap();
    assert!(ppo.collected_ahead() && ppo.checkpoint().is_ok());
    let err = ppo.fit().unwrap_err();
    assert!(
        matches!(err, rl::RlError::NonFiniteObservation { fit: 1, .. }),
        "{err}"
    );
    assert!(ppo.checkpoint().is_err());
}

/// `ppo.reward_scale` multiplies the rewards the critic and GAE see, never the logged return:
/// the first fit's rollout (taken before any update) is the same for every scale, and the critic's
/// loss scales with the square of the factor (its targets are discounted sums of the rewards;
/// the freshly initialised critic outputs ≈ 0). Caught if the scale is ignored, applied twice or
/// applied to the logged episodes.
#[test]
fn reward_scale_scales_the_critic_targets_not_the_logged_return() {
    let first_fit = |scale: f64| {
        let envs = (0..4).map(Reach::new).collect();
        let cfg = PpoConfig {
            reward_scale: scale,
            ..config(1, true)
        };
        Ppo::new(envs, cfg, 5).unwrap().fit().unwrap()
    };
    let raw = first_fit(1.0);
    for scale in [0.1, 0.01] {
        let m = first_fit(scale);
        assert_eq!(m.episodic_return.to_bits(), raw.episodic_return.to_bits());
        assert_eq!(
            m.discounted_return.to_bits(),
            raw.discounted_return.to_bits()
        );
        let ratio = m.value_loss / raw.value_loss;
        let expected = scale * scale;
        assert!(
            ratio > expected / 5.0 && ratio < expected * 5.0,
            "scale {scale}: value loss {} vs raw {} (ratio {ratio}, expected ≈ {expected})",
            m.value_loss,
            raw.value_loss
        );
    }
}
