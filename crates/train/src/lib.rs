//! The user's entry point and the `train` binary's: thin subcommands ([`cli_main`]) over the
//! libraries that each do one thing, the run lifecycle (`lifecycle`: run configs, run
//! directories, metrics.csv, TensorBoard scalars, checkpoints, resume, evaluation), sweeps with
//! their Slurm path and reports (`sweep`) and the reactive benchmark (`reactive::benchmark`).
//! Their public API is re-exported here, so a user's crate writes `train::register_env`,
//! `train::run` or `train::run_sweep`.
//!
//! # Example
//!
//! One fit of CEP-PPO on the point model, into a run directory, from Rust (the CLI's
//! `cargo run -p train -- --config cep_ppo.toml` does the same from a file):
//!
//! ```
//! use std::sync::atomic::AtomicBool;
//!
//! let out = std::env::temp_dir().join(format!("cep-rl-doc-{}", std::process::id()));
//! let sets = [
//!     "run.fits=1".to_string(),
//!     "env.robot=\"point\"".into(),
//!     "env.episode_steps=100".into(),
//!     "ppo.num_envs=2".into(),
//!     "ppo.steps_per_fit=200".into(), // one episode per env: a checkpoint is exact
//!     format!("run.out_dir={:?}", out.display().to_string()),
//! ];
//! let cfg = train::RunConfig::from_toml("", &sets)?;
//! let stop = AtomicBool::new(false);
//! let progress = |m: &train::FitMetrics| println!("fit {}: return {:.1}", m.fit, m.episodic_return);
//! let dir = train::run(&cfg, "doc", progress, &stop)?;
//! for file in ["config.toml", "metrics.csv", "summary.json", "checkpoints/fit_000001.ckpt"] {
//!     assert!(dir.join(file).exists(), "{file}");
//! }
//! std::fs::remove_dir_all(&out)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod cli;
#[cfg(feature = "viewer")]
pub mod viewer;

pub use cli::cli_main;
pub use lifecycle::*;
pub use sweep::{
    Better, ColumnScore, Job, JobOutcome, Member, REPORT_FILES, STATISTICS_COLUMNS, SlurmSection,
    Sweep, SweepFile, SweepSection, is_sweep, open_sweep, plan_sweep, report, resume_sweep,
    run_job, run_sweep,
};

/// README.md's Rust example, compiled and run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeExamples;
