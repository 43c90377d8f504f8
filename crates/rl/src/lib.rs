//! PPO on burn and the action composers of the paper's comparison: plain PPO, CEP-PPO with fixed
//! or learned Σ_H, residual PPO, behavioural cloning + PPO, and the prior alone. Joins `env`
//! and `cep`; tensors appear only here.

mod bc;
mod composer;
mod evaluation;
mod gae;
mod policy;
mod ppo;
mod stats;

pub use bc::{BcConfig, behaviour_clone};
pub use composer::{Composed, ComposedInfo, LOG_SIGMA_H_RANGE, Method, compose};
pub use evaluation::{EvalMetrics, Rollouts, roll_out};
pub use gae::{Transition, gae};
pub use policy::{Actor, Critic, Mlp, PlainMlp, clipped_surrogate, entropy, log_prob};
pub use ppo::{Checkpoint, FitMetrics, Ppo, PpoConfig, RlError};
pub use stats::StepStats;
