//! Environments with Gymnasium semantics: the [`Env`] trait, its [`BoxSpace`]s, the
//! [`VecEnv`] that steps N of them on threads, and [`StepStats`], what a step reports beyond its
//! reward; and the built-in rapier environments, each in its module folder as Gymnasium keeps its
//! built-in envs beside `Env`: puck hitting ([`puck_hit`], the iiwa arm or a point end effector,
//! with its table penalty) and reaching ([`kuka_reach`]). A user's task implements the same trait
//! in its own crate. Knows no network: `rl` joins envs with `cep`'s priors.
//!
//! # Example
//!
//! One step of the paper's task, the iiwa hitting the puck, as any Gymnasium env is stepped:
//!
//! ```
//! use env::Env;
//! use env::puck_hit::{EnvConfig, PuckHit};
//!
//! let mut env = PuckHit::new(EnvConfig::default(), 0)?;
//! let obs = env.reset(Some(0));
//! assert_eq!(obs.len(), env.observation_space().dim());
//! let still = vec![0.0; env.action_space().dim()];
//! let step = env.step(&still)?;
//! assert!(step.reward.is_finite() && !step.terminated && !step.truncated);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod bodies;
mod environment;
mod error;
pub mod kuka_reach;
pub mod puck_hit;
mod space;
mod stats;
mod vec_env;

pub use bodies::{Body, Shape, z_onto};
pub use environment::{Env, EnvSpec, Step};
pub use error::{ActionError, EnvConfigError};
pub use space::BoxSpace;
pub use stats::{CollisionRecord, StepStats};
pub use vec_env::{VecEnv, VecStep, VecStepError};
