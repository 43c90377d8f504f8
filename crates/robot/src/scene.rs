//! The benchmark's data: the task, the controllers, a scene (target and obstacles) and one
//! episode's outcome.

use nalgebra::Rotation3;
use serde::{Deserialize, Serialize};

use crate::family::Family;
use crate::{GoalPose, Sphere};

/// A scene or config value that cannot be used: its key and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key}: {reason}")]
pub struct Invalid {
    /// Dotted path of the key.
    pub key: String,
    /// What is wrong and what would be accepted.
    pub reason: String,
}

impl Invalid {
    fn new(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            reason: reason.into(),
        }
    }
}

/// Position-only (3-D) or full pose (6-D) Go-To.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Task {
    /// The flange's position (the paper's "3D GoTo").
    Position,
    /// Position and orientation (the paper's "6D GoTo").
    Pose,
}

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

/// One environment file: a target pose and obstacles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Name in tables ("1 Obstacle").
    pub name: String,
    /// Target flange position, m (base frame).
    pub target: [f64; 3],
    /// Target flange orientation for the pose task: roll, pitch, yaw about the base x, y, z
    /// axes, rad.
    pub target_rpy: [f64; 3],
    /// The spheres.
    #[serde(rename = "obstacle", default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<Sphere>,
    /// A member of a scene family ([`Family`]) that generates the spheres instead (see
    /// [`Scene::resolve`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub family: Option<Family>,
}

impl Scene {
    /// The goal for `task`.
    pub fn goal(&self, task: Task) -> GoalPose {
        let [r, p, y] = self.target_rpy;
        GoalPose {
            position: self.target,
            orientation: (task == Task::Pose).then(|| Rotation3::from_euler_angles(r, p, y)),
        }
    }

    /// A scene read from a scene file's text, its family (if any) turned into spheres, and
    /// validated; errors name the field under `key`.
    pub fn parse(text: &str, key: &str) -> Result<Self, Invalid> {
        let scene: Scene = toml::from_str(text).map_err(|e| Invalid::new(key, e.message()))?;
        let scene = scene.resolve(key)?;
        scene.validate(key)?;
        Ok(scene)
    }

    /// The scene with its family's spheres in `obstacles` (unchanged without a family); a
    /// scene giving both `[family]` and `[[obstacle]]` entries, or a family parameter out of
    /// range, is an error.
    pub fn resolve(mut self, key: &str) -> Result<Self, Invalid> {
        if let Some(family) = &self.family {
            if !self.obstacles.is_empty() {
                return Err(Invalid::new(
                    format!("{key}.family"),
                    "give either [family] or [[obstacle]] entries, not both",
                ));
            }
            family
                .validate()
                .map_err(|(k, why)| Invalid::new(format!("{key}.family.{k}"), why))?;
            self.obstacles = family.obstacles(self.target);
        }
        Ok(self)
    }

    /// Checks coordinates and radii, naming the field under `key`.
    pub fn validate(&self, key: &str) -> Result<(), Invalid> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(&self.target) || !finite(&self.target_rpy) {
            return Err(Invalid::new(
                format!("{key}.target"),
                "target and target_rpy must be finite",
            ));
        }
        let reach = nalgebra::Vector3::from(self.target) - nalgebra::Vector3::new(0.0, 0.0, 0.3105);
        if reach.norm() > 0.85 {
            return Err(Invalid::new(
                format!("{key}.target"),
                format!(
                    "{:?} is {:.3} m from the shoulder; the LWR reaches 0.868 m, keep it within 0.85",
                    self.target,
                    reach.norm()
                ),
            ));
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            if !(finite(&o.center) && o.radius.is_finite() && o.radius > 0.0) {
                return Err(Invalid::new(
                    format!("{key}.obstacle[{i}]"),
                    "center must be finite and radius > 0",
                ));
            }
        }
        Ok(())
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
