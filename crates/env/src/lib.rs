//! Environments with Gymnasium semantics: the [`Env`] trait, its [`BoxSpace`]s, the
//! [`VecEnv`] that steps N of them on threads, and [`StepStats`], what a step reports beyond its
//! reward; and the built-in rapier environments, each in its module folder as Gymnasium keeps its
//! built-in envs beside `Env`: puck hitting ([`puck_hit`], the iiwa arm or a point end effector,
//! with its table penalty) and reaching ([`kuka_reach`]). A user's task implements the same trait
//! in its own crate. Knows no network: `rl` joins envs with `cep`'s priors.

mod environment;
mod error;
pub mod kuka_reach;
pub mod puck_hit;
mod space;
mod stats;
mod vec_env;

pub use environment::{Env, Step};
pub use error::{ActionError, EnvConfigError};
pub use space::BoxSpace;
pub use stats::{CollisionRecord, StepStats};
pub use vec_env::{VecEnv, VecStep, VecStepError};
