//! Why a run, a sweep, a report or a benchmark stopped.

use std::path::{Path, PathBuf};

use crate::config::ConfigError;

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The run directory exists already, and so do its numbered alternatives (runs never
    /// overwrite).
    #[error(
        "run directory {0} and its numbered alternatives exist already; runs never overwrite each other"
    )]
    Clash(PathBuf),
    /// Reading or writing an output failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// The learner stopped.
    #[error(transparent)]
    Rl(#[from] rl::RlError),
    /// The run's env returned what a learner cannot take (a non-finite observation): the env's
    /// name, and where.
    #[error("env `{env}`: {source}")]
    EnvOutput {
        /// `env.name`.
        env: String,
        /// The learner's account: the env's index, the fit or episode, the step, the entry.
        source: rl::RlError,
    },
    /// A run's or a sweep's config file was rejected.
    #[error("{path}: {source}")]
    Config {
        /// The file.
        path: PathBuf,
        /// The offending key and what is accepted.
        source: ConfigError,
    },
    /// A config given in code, not read from a file, was rejected.
    #[error("the run's config: {0}")]
    Invalid(#[from] ConfigError),
    /// The env could not be built from its config.
    #[error(transparent)]
    Env(#[from] env::EnvConfigError),
    /// A reaching episode's CEP could not decide, or no start was clear of its obstacles.
    #[error(transparent)]
    Robot(#[from] env::kuka_reach::RobotError),
    /// The prior could not be built, or it failed on a state.
    #[error(transparent)]
    Prior(#[from] cep::CepError),
    /// A file or directory is not what the command needs (no checkpoint, not a sweep
    /// directory, a metrics.csv of another version, no start clear of the obstacles…).
    #[error("{0}")]
    Build(String),
    /// A rerun recording could not be written or read back (the `viewer` feature).
    #[error("recording {path}: {source}")]
    Recording {
        /// The .rrd file.
        path: PathBuf,
        /// rerun's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A figure could not be drawn or written.
    #[error("plot {path}: {source}")]
    Plot {
        /// The figure.
        path: PathBuf,
        /// plotters' error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A sweep stopped on request: its running members checkpointed, some never started.
    #[error(
        "sweep interrupted: {} run(s) to resume, {not_started} not started",
        unfinished.len()
    )]
    SweepInterrupted {
        /// The sweep directory.
        dir: PathBuf,
        /// Run directories that stopped with a checkpoint (resume each with `--resume`).
        unfinished: Vec<PathBuf>,
        /// Runs that never started.
        not_started: usize,
    },
    /// Stopped on request (Ctrl-C) after a fit, with a checkpoint.
    #[error("interrupted after fit {fit}")]
    Interrupted {
        /// The run directory to resume.
        dir: PathBuf,
        /// Fits done.
        fit: usize,
    },
}

impl TrainError {
    /// The exit status `train` ends with on this error: 130 for a stop on request (the state
    /// checkpointed, to be resumed), 2 for input that is not what the command needs (a config,
    /// a directory or a file; nothing ran), 1 for a run that failed.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Interrupted { .. } | Self::SweepInterrupted { .. } => EXIT_INTERRUPTED,
            Self::Config { .. } | Self::Invalid(_) | Self::Build(_) => EXIT_BAD_INPUT,
            _ => EXIT_FAILED,
        }
    }
}

/// `train`'s exit status for a run that failed.
pub const EXIT_FAILED: u8 = 1;
/// `train`'s exit status for input that is not what the command needs.
pub const EXIT_BAD_INPUT: u8 = 2;
/// `train`'s exit status for a stop on request (Ctrl-C, SIGTERM), with a checkpoint.
pub const EXIT_INTERRUPTED: u8 = 130;

pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> TrainError + '_ {
    move |source| TrainError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl From<files::figure::PlotError> for TrainError {
    fn from(e: files::figure::PlotError) -> Self {
        Self::Plot {
            path: e.path,
            source: e.source,
        }
    }
}

impl From<files::atomic::FileError> for TrainError {
    fn from(e: files::atomic::FileError) -> Self {
        Self::Io {
            path: e.path,
            source: e.source,
        }
    }
}
