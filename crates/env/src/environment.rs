//! The `Env` trait with Gymnasium's meaning: seeded `reset`, `step` returning
//! `terminated` (the MDP ended) apart from `truncated` (the time limit).

use crate::bodies::Body;
use crate::error::ActionError;
use crate::space::BoxSpace;

/// What one call to [`Env::step`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Step<I> {
    /// Observation after the step.
    pub obs: Vec<f64>,
    /// Reward of the transition.
    pub reward: f64,
    /// The MDP reached a terminal state: do not bootstrap from `obs`.
    pub terminated: bool,
    /// The episode was cut by the time limit: `obs` is a regular state to bootstrap from.
    pub truncated: bool,
    /// Environment-specific diagnostics (named reward terms, flags).
    pub info: I,
}

impl<I> Step<I> {
    /// The episode is over (terminated or truncated) and the env needs a `reset`.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A reinforcement-learning environment with continuous observations and actions.
///
/// Semantics follow Gymnasium: `reset(Some(seed))` re-seeds the env's own RNG and draws a start
/// state, `reset(None)` draws the next start state from the RNG as it stands; `step` advances one
/// control period. Every random draw comes from the env's RNG, so a seed fixes an episode.
///
/// A complete environment fits in a few dozen lines:
///
/// ```
/// use env::{ActionError, BoxSpace, Env, Step};
/// use rand::{RngExt, SeedableRng, rngs::StdRng};
///
/// /// A point on a line that must be driven to the origin; 50 steps per episode.
/// struct Line { x: f64, t: usize, rng: StdRng, obs_space: BoxSpace, act_space: BoxSpace }
///
/// impl Line {
///     fn new(seed: u64) -> Self {
///         let mut env = Line {
///             x: 0.0, t: 0, rng: StdRng::seed_from_u64(seed),
///             obs_space: BoxSpace::symmetric(1, f64::INFINITY),
///             act_space: BoxSpace::symmetric(1, 1.0),
///         };
///         env.reset(Some(seed));
///         env
///     }
/// }
///
/// impl Env for Line {
///     type Info = ();
///     fn observation_space(&self) -> &BoxSpace { &self.obs_space }
///     fn action_space(&self) -> &BoxSpace { &self.act_space }
///     fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
///         if let Some(seed) = seed { self.rng = StdRng::seed_from_u64(seed); }
///         self.x = self.rng.random_range(-1.0..1.0);
///         self.t = 0;
///         vec![self.x]
///     }
///     fn step(&mut self, action: &[f64]) -> Result<Step<()>, ActionError> {
///         self.act_space.check(action)?;
///         if self.t >= 50 { return Err(ActionError::NeedsReset); }
///         self.x += 0.1 * self.act_space.clip(0, action[0]);
///         self.t += 1;
///         Ok(Step {
///             obs: vec![self.x],
///             reward: -self.x * self.x,
///             terminated: self.x.abs() < 1e-3,
///             truncated: self.t == 50,
///             info: (),
///         })
///     }
/// }
///
/// let mut env = Line::new(7);
/// let mut obs = env.reset(Some(7));
/// let mut ret = 0.0;
/// loop {
///     let step = env.step(&[-obs[0].signum()]).unwrap();
///     ret += step.reward;
///     obs = step.obs.clone();
///     if step.done() { break; }
/// }
/// assert!(obs[0].abs() < 0.1 && ret < 0.0);
/// assert!(env.step(&[f64::NAN]).is_err());
/// ```
pub trait Env {
    /// Diagnostics returned with each step.
    type Info: Clone + std::fmt::Debug + Send;

    /// Dimensions and bounds of observations.
    fn observation_space(&self) -> &BoxSpace;

    /// Dimensions and bounds of actions.
    fn action_space(&self) -> &BoxSpace;

    /// Starts a new episode and returns its first observation. `Some(seed)` re-seeds the env's RNG.
    fn reset(&mut self, seed: Option<u64>) -> Vec<f64>;

    /// Advances one control period. A malformed action (wrong length, NaN or inf) or a step after
    /// the episode ended returns an [`ActionError`] and leaves the state untouched.
    fn step(&mut self, action: &[f64]) -> Result<Step<Self::Info>, ActionError>;

    /// The env's bodies as they stand, for a viewer: each a primitive shape at a world pose
    /// (none by default; the built-in tasks list their robot, table or obstacles and puck).
    fn bodies(&self) -> Vec<Body> {
        Vec::new()
    }

    /// What the env says of its time: its control period and its time limit (nothing by
    /// default). Evaluation, the viewers and the Python envs read them here.
    fn spec(&self) -> EnvSpec {
        EnvSpec::default()
    }

    /// Sets the env's running totals ([`crate::StepStats::counters`]: a wrapper's own counts
    /// and sums since it was built) to `counters`, as a checkpoint recorded them, so that a
    /// resumed run continues them as the uninterrupted run would (its per-fit differences to
    /// the bit). Names it does not keep are ignored; an env without totals ignores it all
    /// (the default).
    fn restore_counters(&mut self, counters: &[(&'static str, f64)]) {
        let _ = counters;
    }
}

/// An env's time, as Gymnasium's `EnvSpec` and MuJoCo's `dt` give it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnvSpec {
    /// Seconds of simulated time a step advances (Gymnasium's `env.unwrapped.dt`); `None`
    /// when the env's steps are not timed.
    pub control_period: Option<f64>,
    /// Steps after which the env truncates an episode (`max_episode_steps`); `None` for an env
    /// whose episodes end only by termination.
    pub max_episode_steps: Option<usize>,
}

impl EnvSpec {
    /// Steps per second of simulated time, the frame rate of a recording that shows each step
    /// (Gymnasium's `metadata["render_fps"]`).
    pub fn render_fps(&self) -> Option<f64> {
        self.control_period.map(|dt| 1.0 / dt)
    }
}

/// A boxed env is an env (`Box<dyn Env<Info = I> + Send>` holds any of them).
impl<E: Env + ?Sized> Env for Box<E> {
    type Info = E::Info;

    fn observation_space(&self) -> &BoxSpace {
        (**self).observation_space()
    }

    fn action_space(&self) -> &BoxSpace {
        (**self).action_space()
    }

    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        (**self).reset(seed)
    }

    fn step(&mut self, action: &[f64]) -> Result<Step<Self::Info>, ActionError> {
        (**self).step(action)
    }

    fn bodies(&self) -> Vec<Body> {
        (**self).bodies()
    }

    fn spec(&self) -> EnvSpec {
        (**self).spec()
    }

    fn restore_counters(&mut self, counters: &[(&'static str, f64)]) {
        (**self).restore_counters(counters);
    }
}
