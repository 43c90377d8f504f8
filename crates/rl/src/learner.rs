//! The seam between a learning algorithm and the run that drives it: [`Learner`]. A run
//! (`train::run`) builds one over the composed envs, calls [`Learner::fit`] fit after fit,
//! writes [`Learner::state`] as its checkpoints, resumes with [`Learner::restore_state`] and
//! evaluates [`Learner::policy`]. [`Ppo`](crate::Ppo) is the first implementation; a user's
//! (`crates/train/examples/custom_learner.rs`) registers with `train::register_learner`.

use env::CollisionRecord;

use crate::{BcConfig, FitMetrics, RlError};

/// A deterministic policy from agent observations to agent actions a_H (an evaluation's).
pub type Policy = Box<dyn Fn(&[f64]) -> Vec<f64>>;

/// A learning algorithm over a fixed set of envs, fit by fit.
///
/// Everything random is drawn from the seed it was built with, so that fit k of a run resumed
/// from the state after fit k − 1 gives the numbers of the uninterrupted run.
pub trait Learner {
    /// One fit: collect a roll-out of the envs with the current policy, then update the policy
    /// from it. Returns the fit's metrics (its own quantities, NaN where it has none).
    fn fit(&mut self) -> Result<FitMetrics, RlError>;

    /// The number of fits the run will make, told before the first (a learner may use it to
    /// work ahead, as PPO collects fit k + 1's rollout during fit k's critic update, or for a
    /// schedule). The default ignores it.
    fn plan(&mut self, fits: usize) {
        let _ = fits;
    }

    /// The learner's whole state after its last fit, as bytes that [`Learner::restore_state`]
    /// reads back (and refuses when they are damaged). An error where no exact state can be
    /// taken now (PPO: the envs mid-episode); the run goes on without that checkpoint.
    fn state(&self) -> Result<Vec<u8>, RlError>;

    /// Continues from `state` (of a learner built with the same config and seed) and returns
    /// the fits it had done.
    fn restore_state(&mut self, state: &[u8]) -> Result<usize, RlError>;

    /// The deterministic policy of the current state (PPO: a_H = μ_θ(s)).
    fn policy(&self) -> Policy;

    /// Behavioural cloning as a pretraining step (BC + PPO), where the learner has one; `None`
    /// where it does not, and a run that asks for it stops with an error naming the learner.
    fn imitation(&mut self) -> Option<&mut dyn Imitation> {
        None
    }

    /// The collision log of `run.log_collisions`, where the learner keeps one; `None` where it
    /// does not, and a run that asks for it stops with an error naming the learner.
    fn collision_log(&mut self) -> Option<&mut dyn CollisionLog> {
        None
    }
}

/// Fitting a learner's policy to demonstrated actions before it learns (BC + PPO).
pub trait Imitation {
    /// Fits the policy to `actions` at `obs` (row-major) and returns each epoch's loss: with
    /// `variances`, `actions` are the prior's means and `variances` its per-dimension variances
    /// at each state, fitted by KL(π_q ‖ π_θ) (mean and σ); without, the actions alone.
    fn imitate(
        &mut self,
        obs: &[f64],
        actions: &[f64],
        variances: Option<&[f64]>,
        cfg: &BcConfig,
        seed: u64,
    ) -> Result<Vec<f64>, RlError>;
}

/// The training steps that collided, kept by a learner that logs them.
pub trait CollisionLog {
    /// Starts keeping every training step's [`CollisionRecord`].
    fn start(&mut self);
    /// The records since the last call, each with its env's index.
    fn take(&mut self) -> Vec<(usize, CollisionRecord)>;
}
