//! The user's entry point and the `train` binary's: thin subcommands ([`cli_main`]) over the
//! libraries that each do one thing, the run lifecycle (`lifecycle`: run configs, run
//! directories, metrics.csv, TensorBoard scalars, checkpoints, resume, evaluation), sweeps with
//! their Slurm path and reports (`sweep`) and the reactive benchmark (`reactive::benchmark`).
//! Their public API is re-exported here, so a user's crate writes `train::register_env`,
//! `train::run` or `train::run_sweep`.

mod cli;

pub use cli::cli_main;
pub use lifecycle::*;
pub use sweep::{
    Job, JobOutcome, Member, REPORT_FILES, STATISTICS_COLUMNS, SlurmSection, Sweep, SweepFile,
    SweepSection, is_sweep, open_sweep, plan_sweep, report, resume_sweep, run_job, run_sweep,
};
