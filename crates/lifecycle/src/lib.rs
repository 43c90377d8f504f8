//! A run's lifecycle as a library: a run config with validated keys ([`RunConfig`]), resolved
//! against the env and learner registries ([`register_env`], [`register_learner`]), the run
//! directory with the resolved config, metrics.csv, TensorBoard scalars, checkpoints and a
//! summary ([`run`], [`resume`]), and the evaluation of a run's checkpoint ([`evaluate`]). Sweeps
//! (the `sweep` crate) and the `train` binary sit on top of it; `train` re-exports this API.
//!
//! # Example
//!
//! A run config resolved into what it runs, before anything is written:
//!
//! ```
//! use env::Env;
//!
//! let run = lifecycle::RunConfig::from_toml("[env]\nrobot = \"point\"\n", &[])?;
//! // Env 0 behind CEP-PPO's composer (seed run.seed + 0), and the learner's policy over it.
//! let env = run.composed_env(0)?;
//! assert_eq!(env.observation_space().dim(), run.obs_dim());
//! let policy = run.learner(true)?.policy();
//! assert_eq!(policy(&vec![0.0; run.obs_dim()]).len(), env.action_space().dim());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod config;
mod error;
pub mod plot;
mod registry;
mod resolve;
mod run;
pub mod stats;
#[cfg(feature = "viewer")]
pub mod viewer;

pub use config::{ConfigError, PriorConfig, RunConfig, RunSection, resolve_config_path};
pub use error::{EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERRUPTED, TrainError};
pub use registry::{
    EnvFactory, KUKA_REACH, LearnerFactory, LearnerInputs, PPO, PUCK_HIT, Registration, StepInfo,
    TrainEnv, bind_env, env_names, learner_kinds, register_env, register_env_with_prior,
    register_learner, resolve_env,
};
pub use resolve::Resolved;

/// The rerun SDK's version behind the `viewer` feature (the workspace's pin): the viewer of the
/// same version, `pip install rerun-sdk==0.36.3`, opens the recordings.
pub const RERUN_VERSION: &str = "0.36.3";
/// What a fit reports (the `on_fit` callback's argument of [`run`] and [`resume`]).
pub use rl::FitMetrics;
pub use run::{
    COLLISION_COLUMNS, COLLISIONS_CSV, CSV_COLUMNS, EVAL_SEED, EVALUATION_JSON, MetricsTable,
    Policy, Summary, TENSORBOARD_TAGS, TIMING_COLUMNS, column, cumulative_wall, eval_policy,
    evaluate, extend, latest_checkpoint, metrics_column, metrics_rows, newest_intact_checkpoint,
    read_evaluation, record_evaluation, render_episode, resume, run, timestamp, write_atomic,
    write_summary,
};
