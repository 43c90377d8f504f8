//! The user's entry point: run configs with validated keys, run directories with the resolved
//! config, metrics.csv, TensorBoard scalars, checkpoints and a summary; sweeps with their
//! comparison figures and table. The `train` binary is a thin CLI over it.

mod cli;
mod config;
mod error;
pub mod plot;
mod registry;
mod run;
pub mod stats;
mod sweep;

pub use cli::cli_main;
pub use config::{ConfigError, PriorConfig, RunConfig, RunSection, resolve_config_path};
pub use error::TrainError;
pub use registry::{
    KUKA_REACH, LearnerInputs, PPO, PUCK_HIT, Registration, StepInfo, TrainEnv, build_learner,
    env_names, learner_kinds, make_env, register_env, register_env_with_prior, register_learner,
    resolve_env,
};
pub use run::{
    COLLISION_COLUMNS, COLLISIONS_CSV, CSV_COLUMNS, EVAL_SEED, Policy, Summary, TENSORBOARD_TAGS,
    TIMING_COLUMNS, column, cumulative_wall, eval_policy, evaluate, latest_checkpoint,
    metrics_rows, newest_intact_checkpoint, render_episode, resume, run, timestamp, write_atomic,
};
pub use sweep::{
    Job, JobOutcome, Member, REPORT_FILES, STATISTICS_COLUMNS, SlurmSection, Sweep, SweepFile,
    SweepSection, is_sweep, open_sweep, plan_sweep, report, resume_sweep, run_job, run_sweep,
};
