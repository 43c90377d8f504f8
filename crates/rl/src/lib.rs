//! The [`Learner`] trait a run drives, PPO on burn as its first implementation, and the action
//! composers of the paper's comparison: plain PPO, CEP-PPO with fixed or learned Σ_H, residual
//! PPO, behavioural cloning + PPO, and the prior alone. Joins `env` and `cep`; tensors appear
//! only here.
//!
//! # Example
//!
//! CEP-PPO's composer over the arm's env: the agent's a_H = (μ_H, log σ_H) is multiplied with the
//! prior's experts, and the env steps the product's optimum:
//!
//! ```
//! use std::sync::Arc;
//!
//! use env::Env;
//! use env::puck_hit::{EnvConfig, PuckHit, PuckHitPrior, PuckHitPriorConfig};
//! use rl::{Composed, Method};
//!
//! let env = PuckHit::new(EnvConfig::default(), 0)?;
//! let prior = Arc::new(PuckHitPrior::new(PuckHitPriorConfig::default())?);
//! let mut composed = Composed::new(env, Method::CEP_PPO_LEARNED, Some(prior), 0);
//! composed.reset(Some(0));
//! // μ_H = 0 with σ_H = 1 on each axis: the prior decides almost alone.
//! let a_h = vec![0.0; composed.action_space().dim()];
//! let step = composed.step(&a_h)?;
//! assert!(step.reward.is_finite());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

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

pub use bc::{BcConfig, BcObjective, behaviour_clone};
pub use checkpoint::{Checkpoint, seal, unseal};
pub use composer::{
    COMPOSER_COUNTERS, ComposeError, Composed, ComposedInfo, ComposerTotals, LOG_SIGMA_H_RANGE,
    METHOD_KINDS, Method, Pretraining, compose, compose_with_fallback,
};
pub use config::PpoConfig;
/// The step statistics are env's (each task implements them); re-exported for learners' code.
pub use env::{CollisionRecord, StepStats};
pub use error::RlError;
pub use evaluation::{EvalMetrics, MAX_EPISODE_STEPS, Rollouts, roll_out, try_roll_out};
pub use gae::{Transition, gae};
pub use learner::{CollisionLog, Imitation, Learner, Policy};
pub use metrics::{EpisodeStatistics, FitMetrics};
pub use policy::{
    Actor, Critic, Mlp, PlainMlp, UntrainedAgent, clipped_surrogate, entropy, log_prob, tanh,
    tanh_f32,
};
pub use ppo::Ppo;
pub use update::{ActorCritic, UpdateBatch, UpdateSeeds, UpdateStats, update};
