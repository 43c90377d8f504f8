//! Rolling out a fixed policy: the prior alone (the reference line of every plot), the states
//! behavioural cloning learns from, and the evaluation of a trained actor.

use env::Env;
use serde::Serialize;

use env::StepStats;

use crate::RlError;

/// What a set of evaluation episodes measured.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct EvalMetrics {
    /// Episodes run.
    pub episodes: usize,
    /// Mean undiscounted return.
    pub episodic_return: f64,
    /// Mean untouched return of the episodes' own starts
    /// ([`StepStats::untouched_reward`] summed over each); NaN when the env has none.
    pub untouched_return: f64,
    /// Mean collisions per episode.
    pub collisions_per_episode: f64,
    /// Mean final task distance; NaN when the env has none.
    pub final_distance: f64,
    /// Fraction of episodes that succeeded; NaN when the env does not say.
    pub success_rate: f64,
    /// The largest joint speed over its speed limit on any step
    /// ([`StepStats::joint_limit_ratios`]); NaN when the env has no joint limits.
    pub max_joint_speed_ratio: f64,
    /// The largest joint angle over its position limit on any step; NaN when the env has none.
    pub max_joint_angle_ratio: f64,
    /// Each named scalar's mean over the steps ([`StepStats::scalars`]), in the order first
    /// reported, then each named episode metric's mean over the episodes
    /// ([`StepStats::episode_scalars`]).
    pub scalars: Vec<(&'static str, f64)>,
}

/// Every (observation, action) a policy visits, and the metrics of its episodes.
pub struct Rollouts {
    /// Observations, row-major `[steps, obs_dim]`.
    pub obs: Vec<f64>,
    /// The policy's actions, row-major `[steps, act_dim]`.
    pub actions: Vec<f64>,
    /// Episode statistics.
    pub metrics: EvalMetrics,
}

/// Runs `episodes` full episodes of `policy` on `env`, episode k reset with `seed + k`.
///
/// # Panics
/// If the env returns a non-finite observation, the policy fails, or the policy returns an
/// action the env refuses ([`try_roll_out`] returns the first two as errors).
pub fn roll_out<E: Env>(
    env: &mut E,
    mut policy: impl FnMut(&[f64]) -> Vec<f64>,
    episodes: usize,
    seed: u64,
) -> Rollouts
where
    E::Info: StepStats,
{
    try_roll_out(env, |obs| Ok(policy(obs)), episodes, seed)
        .unwrap_or_else(|e| panic!("roll-out: {e}"))
}

/// [`roll_out`] with a policy that may fail: every observation is checked before the policy
/// sees it, and the first non-finite one ([`RlError::NonFiniteRollOut`], naming the episode,
/// the step and the entry) or the policy's error ends the roll-out.
///
/// # Panics
/// If the policy returns an action the env refuses (a programmer error in the policy).
pub fn try_roll_out<E: Env>(
    env: &mut E,
    mut policy: impl FnMut(&[f64]) -> Result<Vec<f64>, RlError>,
    episodes: usize,
    seed: u64,
) -> Result<Rollouts, RlError>
where
    E::Info: StepStats,
{
    let (mut obs_buf, mut act_buf) = (Vec::new(), Vec::new());
    let (mut ret, mut collisions, mut dist, mut dist_n) = (0.0, 0usize, 0.0, 0usize);
    let (mut successes, mut judged) = (0usize, 0usize);
    let mut untouched = Some(0.0);
    let mut joint_limits: Option<[f64; 2]> = None;
    let mut scalars: Vec<(&'static str, f64, usize)> = Vec::new();
    let mut episode_scalars: Vec<(&'static str, f64, usize)> = Vec::new();
    for k in 0..episodes {
        let mut obs = env.reset(Some(seed.wrapping_add(k as u64)));
        for t in 0.. {
            if t == MAX_EPISODE_STEPS {
                return Err(RlError::EndlessEpisode {
                    episode: k,
                    steps: MAX_EPISODE_STEPS,
                });
            }
            check_observation(k, t, &obs)?;
            let action = policy(&obs)?;
            let step = env.step(&action).map_err(|source| RlError::PolicyAction {
                episode: k,
                step: t,
                source,
            })?;
            obs_buf.extend_from_slice(&obs);
            act_buf.extend_from_slice(&action);
            ret += step.reward;
            untouched = untouched
                .zip(step.info.untouched_reward())
                .map(|(sum, r)| sum + r);
            collisions += usize::from(step.info.collision());
            crate::metrics::keep_largest(&mut joint_limits, step.info.joint_limit_ratios());
            crate::metrics::add_named(&mut scalars, &step.info.scalars());
            if step.done() {
                crate::metrics::add_named(&mut episode_scalars, &step.info.episode_scalars());
                if let Some(d) = step.info.distance() {
                    dist += d;
                    dist_n += 1;
                }
                if let Some(s) = step.info.success() {
                    successes += usize::from(s);
                    judged += 1;
                }
                break;
            }
            obs = step.obs;
        }
    }
    let n = episodes.max(1) as f64;
    Ok(Rollouts {
        obs: obs_buf,
        actions: act_buf,
        metrics: EvalMetrics {
            episodes,
            episodic_return: ret / n,
            untouched_return: untouched.map_or(f64::NAN, |u| u / n),
            collisions_per_episode: collisions as f64 / n,
            final_distance: if dist_n > 0 {
                dist / dist_n as f64
            } else {
                f64::NAN
            },
            success_rate: if judged > 0 {
                successes as f64 / judged as f64
            } else {
                f64::NAN
            },
            max_joint_speed_ratio: joint_limits.map_or(f64::NAN, |r| r[0]),
            max_joint_angle_ratio: joint_limits.map_or(f64::NAN, |r| r[1]),
            scalars: scalars
                .iter()
                .chain(&episode_scalars)
                .map(|&(n, s, k)| (n, s / k as f64))
                .collect(),
        },
    })
}

/// The most steps a roll-out's episode may take before it is an error: an env that never
/// terminates or truncates would otherwise loop forever (ten million; PuckHit's episodes are
/// 1400).
pub const MAX_EPISODE_STEPS: usize = 10_000_000;

/// Observation `obs` of step `step` of episode `episode` is finite.
fn check_observation(episode: usize, step: usize, obs: &[f64]) -> Result<(), RlError> {
    match obs.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(RlError::NonFiniteRollOut {
            episode,
            step,
            index,
            value: obs[index],
        }),
        None => Ok(()),
    }
}
