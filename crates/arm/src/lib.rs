//! The 7-dof KUKA arms on the ground floor: what the reaching env, the reactive-motion
//! controllers and the benchmark share, with nothing that simulates, plots or benchmarks.
//!
//! - [`kinematics`]: the arms (the LWR 4+ of the reactive benchmark and the reaching task, the
//!   LBR iiwa 14 of PuckHit's tracking law), forward kinematics, Jacobians.
//! - The collision model, here: four capsules around the segments between DH frame origins (base
//!   column 0–1, upper arm 2–3, forearm 4–5, hand 6–7; the other consecutive origins coincide),
//!   against spherical obstacles ([`Sphere`]). [`proximities`] gives each movable capsule's point
//!   closest to each obstacle with its Jacobian (exact for a point fixed on that link), for the
//!   controllers; [`gaps_of`], [`clearance`] and [`in_collision`] are the checks, on the same
//!   capsules, so that what a controller avoids is what is checked.
//! - [`scene`]: targets and obstacles, the built-in scenes; [`family`]: the scene families;
//!   [`start`]: start regions and draws from them.
//!
//! # Example
//!
//! The LWR's flange at q = 0, and the collision checks against a ball:
//!
//! ```
//! use arm::{Sphere, clearance, in_collision, kinematics::Arm};
//!
//! let arm = Arm::kuka_lwr();
//! let q = vec![0.0; arm.dof()];
//! let frames = arm.forward(&q);
//! let flange = frames[arm.dof()].translation.vector;
//! // Upright at zero: the flange straight above the base.
//! assert!(flange.x.abs() < 1e-9 && flange.y.abs() < 1e-9 && flange.z > 1.0);
//! let ball = Sphere { center: [0.5, 0.0, 0.5], radius: 0.1 };
//! assert!(!in_collision(&arm, &q, &[ball], 0.05));
//! assert!(clearance(&arm, &q, &[ball], 0.05) > 0.3);
//! ```

pub mod family;
pub mod kinematics;
pub mod scene;
pub mod start;

use nalgebra::{DMatrix, Isometry3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::kinematics::Arm;

/// A spherical obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sphere {
    /// Centre (m, base frame).
    pub center: [f64; 3],
    /// Radius (m).
    pub radius: f64,
}

/// What the flange must reach: a position, and for the 6-D task an orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalPose {
    /// Target flange position (m, base frame).
    pub position: [f64; 3],
    /// Target flange orientation (6-D task), `None` for the 3-D task.
    pub orientation: Option<Rotation3<f64>>,
}

/// The capsules of the collision model: pairs of DH frame origins (see the module docs).
pub const LINKS: [(usize, usize); 4] = [(0, 1), (2, 3), (4, 5), (6, 7)];

/// The arm at one configuration: every frame and the flange Jacobian, computed once per step.
#[derive(Debug, Clone)]
pub struct Kinematics {
    /// `Arm::forward` frames (0 = base, 7 = flange).
    pub frames: Vec<Isometry3<f64>>,
    /// 6 × 7 geometric Jacobian of the flange.
    pub flange_jacobian: DMatrix<f64>,
}

impl Kinematics {
    /// Forward kinematics and the flange Jacobian at `q`.
    pub fn new(arm: &Arm, q: &[f64]) -> Self {
        let frames = arm.forward(q);
        let n = arm.dof();
        let flange_jacobian = arm.point_jacobian(&frames, n, &frames[n].translation.vector);
        Self {
            frames,
            flange_jacobian,
        }
    }

    /// Flange position.
    pub fn flange(&self) -> Vector3<f64> {
        self.frames[self.frames.len() - 1].translation.vector
    }

    /// Flange orientation.
    pub fn flange_rotation(&self) -> Rotation3<f64> {
        self.frames[self.frames.len() - 1]
            .rotation
            .to_rotation_matrix()
    }
}

/// The point of one link capsule's axis closest to one obstacle.
#[derive(Debug, Clone)]
pub struct Proximity {
    /// Gap between the capsule surface and the obstacle surface (m; < 0 = collision).
    pub distance: f64,
    /// Unit vector from the obstacle centre towards the closest point (the direction that
    /// increases the gap).
    pub normal: Vector3<f64>,
    /// 3 × 7 linear Jacobian of the closest point.
    pub jacobian: DMatrix<f64>,
}

/// Closest point of segment a–b to c, as the segment parameter in [0, 1].
fn closest_on_segment(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 < 1e-12 {
        return 0.0;
    }
    ((c - a).dot(&ab) / len2).clamp(0.0, 1.0)
}

/// The gap between every movable link capsule and every obstacle, with the closest point's
/// Jacobian (the fixed base column is left out: no joint moves it).
pub fn proximities(
    arm: &Arm,
    kin: &Kinematics,
    obstacles: &[Sphere],
    link_radius: f64,
) -> Vec<Proximity> {
    let mut out = Vec::with_capacity(obstacles.len() * (LINKS.len() - 1));
    for &(a, b) in &LINKS[1..] {
        let (pa, pb) = (
            kin.frames[a].translation.vector,
            kin.frames[b].translation.vector,
        );
        for o in obstacles {
            let c = Vector3::from(o.center);
            let s = closest_on_segment(&pa, &pb, &c);
            let p = pa + (pb - pa) * s;
            let away = p - c;
            let norm = away.norm().max(1e-9);
            let j = arm.point_jacobian(&kin.frames, b, &p);
            out.push(Proximity {
                distance: norm - o.radius - link_radius,
                normal: away / norm,
                jacobian: j.rows(0, 3).into_owned(),
            });
        }
    }
    out
}

/// The smallest gap between any link capsule (the base column included) and any obstacle
/// (m; negative = intersecting). +∞ without obstacles.
pub fn clearance(arm: &Arm, q: &[f64], obstacles: &[Sphere], link_radius: f64) -> f64 {
    clearance_of(&arm.forward(q), obstacles, link_radius)
}

/// [`clearance`] from the arm's frames (`Arm::forward`), already computed.
pub fn clearance_of(frames: &[Isometry3<f64>], obstacles: &[Sphere], link_radius: f64) -> f64 {
    gaps_of(frames, obstacles, link_radius)
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

/// The gap between every link capsule ([`LINKS`], the base column first) and every obstacle,
/// capsule by capsule: entry `k` is capsule `k / obstacles.len()` against obstacle
/// `k % obstacles.len()` (m; negative = intersecting).
pub fn gaps_of(frames: &[Isometry3<f64>], obstacles: &[Sphere], link_radius: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(LINKS.len() * obstacles.len());
    for &(a, b) in &LINKS {
        let (pa, pb) = (frames[a].translation.vector, frames[b].translation.vector);
        for o in obstacles {
            let c = Vector3::from(o.center);
            let p = pa + (pb - pa) * closest_on_segment(&pa, &pb, &c);
            out.push((p - c).norm() - o.radius - link_radius);
        }
    }
    out
}

/// Whether any link capsule intersects an obstacle.
pub fn in_collision(arm: &Arm, q: &[f64], obstacles: &[Sphere], link_radius: f64) -> bool {
    clearance(arm, q, obstacles, link_radius) < 0.0
}

/// Orientation error on SO(3): the rotation vector of R R*ᵀ (base frame), zero at the target;
/// its time derivative is the flange's angular velocity to first order.
pub fn orientation_error(current: &Rotation3<f64>, target: &Rotation3<f64>) -> Vector3<f64> {
    (current * target.transpose()).scaled_axis()
}

/// The flange's position error and, for a 6-D goal, its orientation error (norms in m, rad).
pub fn goal_errors(kin: &Kinematics, goal: &GoalPose) -> (f64, f64) {
    let pos = (kin.flange() - Vector3::from(goal.position)).norm();
    let ori = goal.orientation.map_or(0.0, |r| {
        orientation_error(&kin.flange_rotation(), &r).norm()
    });
    (pos, ori)
}
