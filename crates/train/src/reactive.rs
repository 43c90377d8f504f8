//! Reactive motion generation on the 7-dof KUKA LWR (paper: "CEP for Robot Motion Generation",
//! eq. reactive_cep): the action is the joint acceleration q̈, chosen by the CEP optimiser from a
//! Go-To energy in end-effector space, obstacle avoidance on every link frame and joint-limit
//! avoidance in configuration space, each behind its Jacobian.

use cep::{
    ApproachLimit, CepError, EnergyTree, Gaussian, Optimizer, OptimizerConfig, Outcome,
    SearchDistribution, TaskMap, go_to_acceleration,
};
use env::kinematics::Arm;
use nalgebra::DMatrix;

/// A spherical obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre (m).
    pub center: [f64; 3],
    /// Radius (m).
    pub radius: f64,
}

/// The CEP reactive policy's constants (paper's appendix table "Component parameters").
#[derive(Debug, Clone, PartialEq)]
pub struct ReactiveCep {
    /// Go-To K_p (paper: 20).
    pub kp: f64,
    /// Go-To K_v (paper: 30).
    pub kv: f64,
    /// Go-To variance growth α (paper: 10).
    pub alpha: f64,
    /// Go-To variance floor (ours: 1e-2, the paper's Σ = α‖x − x*‖² alone vanishes at the goal).
    pub variance_floor: f64,
    /// Obstacle rule (paper: γ = 0.2, α = 4, β = 0.1).
    pub obstacle: ApproachLimit,
    /// Joint-limit rule (paper: γ = 0.3, α = 4, β = 0.1).
    pub joint_limit: ApproachLimit,
    /// Radius of the sphere around each link frame for collision distances (ours: 0.06 m).
    pub link_radius: f64,
    /// Std of the weak N(0, σ² I) over q̈ that makes the argmax unique in the Go-To's null space
    /// (ours: 20 rad/s²).
    pub regulariser_std: f64,
    /// The optimiser (paper: N = 10 000, I = 2).
    pub optimizer: OptimizerConfig,
}

impl Default for ReactiveCep {
    fn default() -> Self {
        Self {
            kp: 20.0,
            kv: 30.0,
            alpha: 10.0,
            variance_floor: 1e-2,
            obstacle: ApproachLimit {
                gamma: 0.2,
                alpha: 4.0,
                beta: 0.1,
            },
            joint_limit: ApproachLimit {
                gamma: 0.3,
                alpha: 4.0,
                beta: 0.1,
            },
            link_radius: 0.06,
            regulariser_std: 20.0,
            optimizer: OptimizerConfig {
                samples: 10_000,
                iterations: 2,
                reuse_noise: true,
                parallel: false,
                ..OptimizerConfig::default()
            },
        }
    }
}

fn rows(j: &DMatrix<f64>, from: usize) -> DMatrix<f64> {
    j.rows(from, 3).into_owned()
}

impl ReactiveCep {
    /// The energy tree over q̈ at state (q, q̇) for a target position and obstacles.
    pub fn tree(
        &self,
        arm: &Arm,
        q: &[f64],
        qd: &[f64],
        target: &[f64; 3],
        obstacles: &[Sphere],
    ) -> Result<EnergyTree, CepError> {
        let n = arm.dof();
        let frames = arm.forward(q);
        let qd_v = nalgebra::DVector::from_column_slice(qd);
        let mut tree = EnergyTree::new(n);
        // Go-To on the flange position: ẍ = J q̈ (J̇ q̇ neglected, paper eq. kinematics).
        let j_ee = rows(&arm.jacobian(q, n), 0);
        let x = frames[n].translation.vector;
        let xd = &j_ee * &qd_v;
        let go_to = go_to_acceleration(
            x.as_slice(),
            xd.as_slice(),
            target,
            self.kp,
            self.kv,
            self.alpha,
            self.variance_floor,
        )?;
        tree.push(1.0, TaskMap::linear(&j_ee, None)?, go_to)?;
        tree.push(
            1.0,
            TaskMap::Identity,
            Gaussian::isotropic(&vec![0.0; n], self.regulariser_std.powi(2))?,
        )?;
        // Obstacle avoidance on every link frame from the elbow outwards.
        for (frame, pose) in frames.iter().enumerate().skip(2) {
            let j = rows(&arm.jacobian(q, frame), 0);
            let p = pose.translation.vector;
            let v = &j * &qd_v;
            for o in obstacles {
                let to_obstacle = nalgebra::Vector3::from(o.center) - p;
                let distance = to_obstacle.norm() - o.radius - self.link_radius;
                if let Some(h) =
                    self.obstacle
                        .acceleration(to_obstacle.as_slice(), distance, v.as_slice())?
                {
                    tree.push(1.0, TaskMap::linear(&j, None)?, h)?;
                }
            }
        }
        // Joint limits, both ends of every joint.
        for (i, joint) in arm.joints.iter().enumerate() {
            let sel = TaskMap::selection(&[i], n)?;
            for dir in [1.0, -1.0] {
                let distance = joint.limit - dir * q[i];
                if let Some(h) = self.joint_limit.acceleration(&[dir], distance, &[qd[i]])? {
                    tree.push(1.0, sel.clone(), h)?;
                }
            }
        }
        Ok(tree)
    }

    /// q̈ = argmax of the tree; when nothing is feasible, brake: q̈ = -K_v q̇.
    pub fn action(
        &self,
        arm: &Arm,
        q: &[f64],
        qd: &[f64],
        target: &[f64; 3],
        obstacles: &[Sphere],
        seed: u64,
    ) -> Result<Vec<f64>, CepError> {
        let tree = self.tree(arm, q, qd, target, obstacles)?;
        let opt = Optimizer::new(self.optimizer.clone())?;
        let init = SearchDistribution::isotropic(&vec![0.0; arm.dof()], self.regulariser_std)?;
        Ok(match opt.optimize(&tree, &init, seed)? {
            Outcome::Feasible(s) => s.action,
            Outcome::Infeasible { .. } => qd.iter().map(|v| -self.kv * v).collect(),
        })
    }
}

/// Whether any link sphere (frames 2..=dof) intersects an obstacle.
pub fn in_collision(arm: &Arm, q: &[f64], obstacles: &[Sphere], link_radius: f64) -> bool {
    let frames = arm.forward(q);
    frames[2..].iter().any(|f| {
        obstacles.iter().any(|o| {
            (nalgebra::Vector3::from(o.center) - f.translation.vector).norm()
                < o.radius + link_radius
        })
    })
}
