//! The benchmark's data: the task, the controllers, a scene (target and obstacles) and one
//! episode's outcome.

use nalgebra::Rotation3;
use serde::{Deserialize, Serialize};

use crate::{Goal, Sphere};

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

/// A method of the comparison (each a [`Controller`](crate::Controller)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Riemannian motion policies.
    Rmp,
    /// Artificial potential fields.
    Apf,
    /// Composable energy policies.
    Cep,
    /// Composable energy policies with the exact argmax of each step's tree (a quadratic
    /// programme) instead of the sampling optimiser; ours, not the paper's.
    CepExact,
}

impl Method {
    /// The config and CSV key (`rmp`, `apf`, `cep`).
    pub fn key(&self) -> &'static str {
        match self {
            Self::Rmp => "rmp",
            Self::Apf => "apf",
            Self::Cep => "cep",
            Self::CepExact => "cep_exact",
        }
    }

    /// The name in tables.
    pub fn title(&self) -> &'static str {
        match self {
            Self::Rmp => "Riemannian Motion Policies",
            Self::Apf => "Artificial Potential Fields",
            Self::Cep => "Composable Energy Policies",
            Self::CepExact => "CEP, exact argmax (ours)",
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
    #[serde(rename = "obstacle", default)]
    pub obstacles: Vec<Sphere>,
}

impl Scene {
    /// The goal for `task`.
    pub fn goal(&self, task: Task) -> Goal {
        let [r, p, y] = self.target_rpy;
        Goal {
            position: self.target,
            orientation: (task == Task::Pose).then(|| Rotation3::from_euler_angles(r, p, y)),
        }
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
    pub method: Method,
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
    /// Mean wall time of one controller decision, s.
    pub decision_seconds: f64,
}
