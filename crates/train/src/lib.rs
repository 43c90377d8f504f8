//! The user's entry point: run configs with validated keys, run directories with the resolved
//! config, metrics.csv, checkpoints and a summary. The `train` binary is a thin CLI over it.

mod config;
pub mod reactive;
mod run;

pub use config::{ConfigError, RunConfig, RunSection, resolve_config_path};
pub use run::{
    CSV_COLUMNS, Summary, TIMING_COLUMNS, TrainError, evaluate, latest_checkpoint, resume, run,
    tensorboard_scalars, timestamp, write_atomic,
};
