//! Environments with Gymnasium semantics: the [`Env`] trait, its [`BoxSpace`]s, the
//! [`VecEnv`] that steps N of them on threads, and [`StepStats`], what a step reports beyond its
//! reward. Knows no task, network or energy: each task (`tasks/puck_hit`, `tasks/kuka_reach`, a
//! user's crate) implements these, and `rl` joins them with `cep`.

mod environment;
mod error;
mod space;
mod stats;
mod vec_env;

pub use environment::{Env, Step};
pub use error::{ActionError, EnvConfigError};
pub use space::BoxSpace;
pub use stats::{CollisionRecord, StepStats};
pub use vec_env::{VecEnv, VecStep, VecStepError};
