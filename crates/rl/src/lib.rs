//! The [`Learner`] trait a run drives, PPO on burn as its first implementation, and the action
//! composers of the paper's comparison: plain PPO, CEP-PPO with fixed or learned Σ_H, residual
//! PPO, behavioural cloning + PPO, and the prior alone. Joins `env` and `cep`; tensors appear
//! only here.

mod bc;
mod checkpoint;
mod composer;
mod config;
mod error;
mod evaluation;
mod gae;
mod learner;
mod metrics;
mod policy;
mod ppo;
mod rollout;
mod update;

pub use bc::{BcConfig, behaviour_clone};
pub use checkpoint::Checkpoint;
pub use composer::{
    COMPOSER_COUNTERS, ComposeError, Composed, ComposedInfo, ComposerTotals, LOG_SIGMA_H_RANGE,
    METHOD_KINDS, Method, Pretraining, compose, compose_with_fallback,
};
pub use config::PpoConfig;
/// The step statistics are env's (each task implements them); re-exported for learners' code.
pub use env::{CollisionRecord, StepStats};
pub use error::RlError;
pub use evaluation::{EvalMetrics, Rollouts, roll_out, try_roll_out};
pub use gae::{Transition, gae};
pub use learner::{CollisionLog, Imitation, Learner, Policy};
pub use metrics::FitMetrics;
pub use policy::{
    Actor, Critic, Mlp, PlainMlp, UntrainedAgent, clipped_surrogate, entropy, log_prob, tanh,
    tanh_f32,
};
pub use ppo::Ppo;
pub use update::{ActorCritic, UpdateBatch, UpdateSeeds, UpdateStats, update};
