//! Start configurations: a region of joint space, and draws from it that clear the obstacles and
//! keep away from the target.

use rand::RngExt;
use rand::rngs::StdRng;
use serde::{Deserialize, Serialize};

use crate::kinematics::Arm;
use crate::{Kinematics, Sphere, clearance};

/// `[start]`: the region the start configurations are drawn from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StartRegion {
    /// Centre configuration, rad (default: the arm folded back on the robot's right).
    pub home: Vec<f64>,
    /// Half-width of the uniform draw per joint, rad (default: 0.4 each).
    pub spread: Vec<f64>,
    /// Least capsule–obstacle gap at the start, m (default: 0.05).
    pub min_clearance: f64,
    /// Least flange–target distance at the start, m (default: 0.4).
    pub min_target_distance: f64,
}

impl Default for StartRegion {
    fn default() -> Self {
        Self {
            home: vec![-0.8, 0.6, 0.0, -1.4, 0.0, 0.6, 0.0],
            spread: vec![0.4; 7],
            min_clearance: 0.05,
            min_target_distance: 0.4,
        }
    }
}

/// A configuration drawn from `region` (see the module docs) whose capsules clear `obstacles`
/// by `region.min_clearance` and whose flange is `region.min_target_distance` from `target`;
/// `None` after 10 000 draws.
pub fn sample_start(
    arm: &Arm,
    region: &StartRegion,
    target: [f64; 3],
    obstacles: &[Sphere],
    link_radius: f64,
    rng: &mut StdRng,
) -> Option<Vec<f64>> {
    for _ in 0..10_000 {
        let q: Vec<f64> = (0..arm.dof())
            .map(|i| {
                let lim = arm.joints[i].limit - 0.3;
                let v = region.home[i] + region.spread[i] * rng.random_range(-1.0..=1.0);
                v.clamp(-lim, lim)
            })
            .collect();
        let kin = Kinematics::new(arm, &q);
        let far =
            (kin.flange() - nalgebra::Vector3::from(target)).norm() >= region.min_target_distance;
        if far && clearance(arm, &q, obstacles, link_radius) >= region.min_clearance {
            return Some(q);
        }
    }
    None
}
