//! The benchmark's data: the task, the controllers, a scene (target and obstacles) and one
//! episode's outcome.

use serde::{Deserialize, Serialize};

pub use arm::scene::{Invalid, SCENES, Scene, Task};

/// A method of the comparison (each a [`Controller`](crate::Controller)); named apart from
/// `rl::Method`, the RL methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// Riemannian motion policies.
    Rmp,
    /// Artificial potential fields.
    Apf,
    /// Composable energy policies.
    Cep,
    /// Composable energy policies with the exact argmax of each step's tree (a quadratic
    /// programme) instead of the sampling optimiser; ours, not the paper's.
    CepExact,
    /// Composable energy policies whose obstacle rule lets a link approach slowly inside γ
    /// ([`SlowApproach`](crate::SlowApproach)); ours, not the paper's.
    CepSlowApproach,
    /// Composable energy policies whose obstacle and joint-limit rules are the discrete
    /// barrier over the next control step ([`DiscreteBarrier`](crate::DiscreteBarrier), the
    /// reaching task's default); ours, not the paper's.
    CepBarrier,
}

impl ControllerKind {
    /// The config and CSV key (`rmp`, `apf`, `cep`, `cep_exact`, `cep_slow_approach`,
    /// `cep_barrier`).
    pub fn key(&self) -> &'static str {
        match self {
            Self::Rmp => "rmp",
            Self::Apf => "apf",
            Self::Cep => "cep",
            Self::CepExact => "cep_exact",
            Self::CepSlowApproach => "cep_slow_approach",
            Self::CepBarrier => "cep_barrier",
        }
    }

    /// The name in tables.
    pub fn title(&self) -> &'static str {
        match self {
            Self::Rmp => "Riemannian Motion Policies",
            Self::Apf => "Artificial Potential Fields",
            Self::Cep => "Composable Energy Policies",
            Self::CepExact => "CEP, exact argmax (ours)",
            Self::CepSlowApproach => "CEP + slow approach (ours)",
            Self::CepBarrier => "CEP + discrete barrier (ours)",
        }
    }
}

/// One episode's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeOutcome {
    /// The method.
    pub method: ControllerKind,
    /// Environment index.
    pub environment: usize,
    /// Start index.
    pub start: usize,
    /// Reached the tolerance at the end without a collision.
    pub success: bool,
    /// Any capsule intersected an obstacle at some step.
    pub collided: bool,
    /// Final flange position error, m.
    pub position_error: f64,
    /// Final orientation error, rad (0 for the position task).
    pub orientation_error: f64,
    /// Smallest capsule–obstacle gap over the episode, m.
    pub min_clearance: f64,
    /// How the episode ended.
    pub motion: FinalMotion,
    /// Why it failed; `None` for a success.
    pub cause: Option<Failure>,
    /// Mean wall time of one controller decision, s.
    pub decision_seconds: f64,
}

/// Length of the episode's end over which a failure's cause is judged, s.
pub const WINDOW_S: f64 = 2.0;
/// Below this final flange speed the arm has stopped, m/s.
pub const STALL_SPEED: f64 = 0.01;
/// Over [`WINDOW_S`] the flange's position error fell at least this much: still closing, m ...
pub const CLOSING_DISTANCE: f64 = 0.01;
/// ... or (pose task) its orientation error this much, rad.
pub const CLOSING_ANGLE: f64 = 0.02;
/// Over [`WINDOW_S`] the flange travelled at least this far: it moves, m.
pub const MOVING_PATH: f64 = 0.02;

/// How an episode ended: the last step's gap and speed, and what changed over the last
/// [`WINDOW_S`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FinalMotion {
    /// Smallest capsule–obstacle gap at the last step, m.
    pub clearance: f64,
    /// Flange speed at the last step, m/s.
    pub speed: f64,
    /// Decrease of the flange's position error over the window, m (> 0: closing).
    pub closed: f64,
    /// Decrease of its orientation error over the window, rad (0 for the position task).
    pub turned: f64,
    /// Path length of the flange over the window, m.
    pub path: f64,
}

/// Why an episode failed, in the order the causes are tested.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// A link capsule intersected an obstacle.
    Collided,
    /// The position is within tolerance, the orientation is not (pose task).
    Orientation,
    /// Stopped (flange slower than [`STALL_SPEED`]) with a link within the obstacle rule's γ
    /// of an obstacle.
    Stall,
    /// Neither: still closing on the target over the last [`WINDOW_S`] (by
    /// [`CLOSING_DISTANCE`] or [`CLOSING_ANGLE`]).
    Closing,
    /// Not closing, but moving ([`MOVING_PATH`] or more over the window): oscillating or
    /// circling.
    Oscillating,
    /// Not closing and not moving, with every link beyond γ (a local minimum away from the
    /// obstacles, e.g. at a joint limit).
    Stopped,
}

impl Failure {
    /// Every cause, in table order.
    pub const ALL: [Failure; 6] = [
        Failure::Collided,
        Failure::Orientation,
        Failure::Stall,
        Failure::Closing,
        Failure::Oscillating,
        Failure::Stopped,
    ];

    /// The CSV key.
    pub fn key(&self) -> &'static str {
        match self {
            Self::Collided => "collided",
            Self::Orientation => "orientation",
            Self::Stall => "stall",
            Self::Closing => "closing",
            Self::Oscillating => "oscillating",
            Self::Stopped => "stopped",
        }
    }
}

impl FinalMotion {
    /// The cause of a failed episode; `gamma` is the obstacle rule's activation distance, which
    /// CEP measures from the link axis: the capsule gap + `link_radius`.
    pub fn cause(
        &self,
        collided: bool,
        position_reached: bool,
        gamma: f64,
        link_radius: f64,
    ) -> Failure {
        if collided {
            Failure::Collided
        } else if position_reached {
            Failure::Orientation
        } else if self.speed < STALL_SPEED && self.clearance + link_radius <= gamma {
            Failure::Stall
        } else if self.closed >= CLOSING_DISTANCE || self.turned >= CLOSING_ANGLE {
            Failure::Closing
        } else if self.path >= MOVING_PATH {
            Failure::Oscillating
        } else {
            Failure::Stopped
        }
    }
}
