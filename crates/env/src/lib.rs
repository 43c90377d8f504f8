//! Environments with Gymnasium semantics: the paper's puck-hitting task on rapier3d, and the
//! KUKA reaching task of the reactive benchmark for RL (`KukaReach`).
//! Knows nothing of networks or energies: `rl` joins this crate with `cep`.

mod config;
mod environment;
mod error;
pub mod iiwa;
/// The arms' kinematics (the robot crate's, which the iiwa's tracking law shares).
pub use robot::kinematics;
mod puck_hit;
mod reach;
mod space;
mod vec_env;

pub use config::{EnvConfig, EnvConfigError, IiwaConfig, Region, Robot, TableRule, Volume};
pub use environment::{Env, Step};
pub use error::ActionError;
pub use puck_hit::{ACT_DIM, OBS_DIM, PuckHit, PuckHitInfo, obs_index};
pub use reach::{KukaReach, ReachConfig, ReachInfo};
pub use space::BoxSpace;
pub use vec_env::{VecEnv, VecStep, VecStepError};
