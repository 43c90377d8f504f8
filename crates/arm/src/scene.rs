//! A scene: a target pose and spherical obstacles, given one by one or as a member of a scene
//! family; and the six built-in scenes of the reactive benchmark (the paper's environments,
//! `scenes/<name>.toml` in this crate), which the reaching task and the benchmark's configs name.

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

/// The benchmark's environments by file stem (`scenes/<name>.toml` in this crate), built in.
pub const SCENES: [(&str, &str); 6] = [
    ("one_obstacle", include_str!("../scenes/one_obstacle.toml")),
    (
        "three_obstacles",
        include_str!("../scenes/three_obstacles.toml"),
    ),
    ("cross", include_str!("../scenes/cross.toml")),
    ("double_cross", include_str!("../scenes/double_cross.toml")),
    ("cage_i", include_str!("../scenes/cage_i.toml")),
    ("cage_ii", include_str!("../scenes/cage_ii.toml")),
];

impl Scene {
    /// A built-in scene by name (see [`SCENES`]), or `None`.
    pub fn builtin(name: &str) -> Option<Scene> {
        SCENES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, text)| toml::from_str(text).expect("the built-in scenes parse"))
    }
}
