//! The paper's two baselines, both deterministic sums of per-task accelerations.
//!
//! - [`Apf`], artificial potential fields (Khatib 1985): the operational-space Go-To
//!   acceleration, each obstacle's FIRAS repulsion on the closest link point and the joint-limit
//!   repulsions, each mapped to q̈ through its own (damped) Jacobian pseudo-inverse and summed;
//!   joint damping in the Go-To's null space.
//! - [`Rmp`], Riemannian motion policies (Ratliff et al. 2018; RMPflow, Cheng et al. 2018):
//!   every task gives an (acceleration, metric) pair in its own space; the pairs are pulled back
//!   and resolved as q̈ = (Σ Jᵀ M J)⁻¹ Σ Jᵀ M a (curvature terms J̇ q̇ neglected, as for CEP).
//!
//! Both use the CEP Go-To's gains (K_p = 20, K_v = 30) and its influence distances (γ = 0.2 m
//! for obstacles, 0.3 rad for joint limits); the remaining gains are ours, and the ones marked
//! "tuned" were chosen on 4 starts per environment with the same effort as CEP's (three variants
//! each; docs/reactive.md).

use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::{
    Controller, GoalPose, Kinematics, ReachState, RobotError, orientation_error, proximities,
};

/// The Go-To's task: Jacobian rows and desired acceleration (position, then orientation).
fn go_to_task(
    kin: &Kinematics,
    qd: &DVector<f64>,
    goal: &GoalPose,
    kp: f64,
    kv: f64,
) -> Vec<(DMatrix<f64>, DVector<f64>)> {
    let j_pos = kin.flange_jacobian.rows(0, 3).into_owned();
    let v = &j_pos * qd;
    let e = kin.flange() - Vector3::from(goal.position);
    let a = DVector::from_iterator(3, (0..3).map(|i| -kp * e[i] - kv * v[i]));
    let mut tasks = vec![(j_pos, a)];
    if let Some(target) = &goal.orientation {
        let j_rot = kin.flange_jacobian.rows(3, 3).into_owned();
        let w = &j_rot * qd;
        let e = orientation_error(&kin.flange_rotation(), target);
        let a = DVector::from_iterator(3, (0..3).map(|i| -kp * e[i] - kv * w[i]));
        tasks.push((j_rot, a));
    }
    tasks
}

/// Damped least-squares pseudo-inverse Jᵀ (J Jᵀ + λ² I)⁻¹ (well defined at singularities).
fn damped_pinv(j: &DMatrix<f64>, lambda: f64) -> DMatrix<f64> {
    let m = j.nrows();
    let jjt = j * j.transpose() + DMatrix::identity(m, m) * (lambda * lambda);
    let inv = jjt
        .cholesky()
        .expect("J Jᵀ + λ² I is positive definite")
        .inverse();
    j.transpose() * inv
}

/// Artificial potential fields (Khatib 1985) at acceleration level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Apf {
    /// Go-To K_p (CEP's: 20).
    pub kp: f64,
    /// Go-To K_v (CEP's: 30).
    pub kv: f64,
    /// FIRAS obstacle gain η: repulsion η (1/ρ − 1/ρ₀) / ρ² along the obstacle normal, m³/s²
    /// (tuned over 0.005–0.05: 0.01).
    pub eta: f64,
    /// Obstacle influence distance ρ₀ (CEP's γ: 0.2 m).
    pub rho0: f64,
    /// Extra acceleration k · (approach speed) away from an obstacle within ρ₀, 1/s (tuned over
    /// 4–10: 4, CEP's α).
    pub approach_damping: f64,
    /// Joint-limit gain η_q, rad³/s² (ours: 0.02).
    pub joint_eta: f64,
    /// Joint-limit influence distance (CEP's γ: 0.3 rad).
    pub joint_rho0: f64,
    /// Joint damping in the Go-To's null space, 1/s (tuned over 2–5: 2).
    pub null_damping: f64,
    /// Damping λ of the pseudo-inverses (ours: 0.05).
    pub lambda: f64,
}

impl Default for Apf {
    fn default() -> Self {
        Self {
            kp: 20.0,
            kv: 30.0,
            eta: 0.01,
            rho0: 0.2,
            approach_damping: 4.0,
            joint_eta: 0.02,
            joint_rho0: 0.3,
            null_damping: 2.0,
            lambda: 0.05,
        }
    }
}

impl Controller for Apf {
    fn action(&self, s: &ReachState<'_>, _seed: u64) -> Result<Vec<f64>, RobotError> {
        let ReachState {
            arm,
            q,
            qd,
            goal,
            obstacles,
            link_radius,
        } = *s;
        let n = arm.dof();
        let kin = Kinematics::new(arm, q);
        let qd_v = DVector::from_column_slice(qd);
        let tasks = go_to_task(&kin, &qd_v, goal, self.kp, self.kv);
        let rows: usize = tasks.iter().map(|t| t.0.nrows()).sum();
        let mut j = DMatrix::zeros(rows, n);
        let mut a = DVector::zeros(rows);
        let mut r = 0;
        for (jt, at) in &tasks {
            j.rows_mut(r, jt.nrows()).copy_from(jt);
            a.rows_mut(r, jt.nrows()).copy_from(at);
            r += jt.nrows();
        }
        let pinv = damped_pinv(&j, self.lambda);
        let null = DMatrix::identity(n, n) - &pinv * &j;
        let mut qdd = &pinv * a + null * (&qd_v * -self.null_damping);
        for p in proximities(arm, &kin, obstacles, link_radius) {
            if p.distance >= self.rho0 {
                continue;
            }
            let rho = p.distance.max(1e-3);
            let jn = p.normal.transpose() * &p.jacobian; // 1 × 7
            let rate = (&jn * &qd_v)[0];
            let push = self.eta * (1.0 / rho - 1.0 / self.rho0) / (rho * rho)
                + self.approach_damping * (-rate).max(0.0);
            let norm2 = (&jn * jn.transpose())[0] + self.lambda * self.lambda;
            qdd += jn.transpose() * (push / norm2);
        }
        for (i, joint) in arm.joints.iter().enumerate() {
            for dir in [1.0, -1.0] {
                // Distance to the limit in direction `dir`, repulsion towards -dir.
                let rho = joint.limit - dir * q[i];
                if rho < self.joint_rho0 {
                    let rho = rho.max(1e-3);
                    qdd[i] -=
                        dir * self.joint_eta * (1.0 / rho - 1.0 / self.joint_rho0) / (rho * rho);
                }
            }
        }
        Ok(qdd.as_slice().to_vec())
    }
}

/// Riemannian motion policies (Ratliff et al. 2018, RMPflow's leaf policies of Cheng et al.
/// 2018) resolved at the root.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Rmp {
    /// Go-To K_p (CEP's: 20).
    pub kp: f64,
    /// Go-To K_v (CEP's: 30).
    pub kv: f64,
    /// Go-To metric far from the target (ours: 1).
    pub goal_metric_far: f64,
    /// Go-To metric at the target; the metric moves from far to near as exp(−‖e‖²/(2ℓ²))
    /// (RMPflow's target RMP; tuned over 3–10: 10).
    pub goal_metric_near: f64,
    /// ℓ of that blend (ours: 0.1 m).
    pub goal_metric_length: f64,
    /// Obstacle repulsion k_r e^(−ρ/ℓ_r), m/s² (tuned over 8–20: 8).
    pub obstacle_gain: f64,
    /// ℓ_r (ours: 0.05 m).
    pub obstacle_length: f64,
    /// Obstacle damping k_d · (approach speed), 1/s (ours: 4, CEP's α).
    pub obstacle_damping: f64,
    /// Obstacle metric scale m_o; the metric is m_o (ρ₀/ρ − 1)² · u(ρ̇) within ρ₀, u → 1 when
    /// approaching and → 0.1 when leaving (tuned over 5–20: 5).
    pub obstacle_metric: f64,
    /// Obstacle influence distance ρ₀ (CEP's γ: 0.2 m).
    pub rho0: f64,
    /// Joint-limit repulsion gain (ours: 8 rad/s²).
    pub joint_gain: f64,
    /// Its length scale (ours: 0.05 rad).
    pub joint_length: f64,
    /// Joint-limit damping (ours: 4 /s).
    pub joint_damping: f64,
    /// Joint-limit metric scale (ours: 5).
    pub joint_metric: f64,
    /// Joint-limit influence distance (CEP's γ: 0.3 rad).
    pub joint_rho0: f64,
    /// Configuration-space damping RMP: a = −k q̇ (ours: 2 /s) ...
    pub cspace_damping: f64,
    /// ... with metric m_c I (ours: 0.01), which also keeps the resolve well posed.
    pub cspace_metric: f64,
}

impl Default for Rmp {
    fn default() -> Self {
        Self {
            kp: 20.0,
            kv: 30.0,
            goal_metric_far: 1.0,
            goal_metric_near: 10.0,
            goal_metric_length: 0.1,
            obstacle_gain: 8.0,
            obstacle_length: 0.05,
            obstacle_damping: 4.0,
            obstacle_metric: 5.0,
            rho0: 0.2,
            joint_gain: 8.0,
            joint_length: 0.05,
            joint_damping: 4.0,
            joint_metric: 5.0,
            joint_rho0: 0.3,
            cspace_damping: 2.0,
            cspace_metric: 0.01,
        }
    }
}

impl Rmp {
    /// The 1-D barrier RMP of a gap ρ closing at rate ρ̇: (acceleration of ρ, metric).
    fn barrier(
        rho: f64,
        rate: f64,
        (gain, length, damping, metric, rho0): (f64, f64, f64, f64, f64),
    ) -> (f64, f64) {
        let rho_c = rho.max(1e-3);
        let a = gain * (-rho_c / length).exp() + damping * (-rate).max(0.0);
        // u(ρ̇): 1 approaching, 0.1 leaving, smooth in between (RMPflow's velocity gate).
        let u = 0.1 + 0.9 / (1.0 + (rate / 0.05).exp());
        let w = (rho0 / rho_c - 1.0).max(0.0).powi(2);
        (a, metric * w * u)
    }
}

impl Controller for Rmp {
    fn action(&self, s: &ReachState<'_>, _seed: u64) -> Result<Vec<f64>, RobotError> {
        let ReachState {
            arm,
            q,
            qd,
            goal,
            obstacles,
            link_radius,
        } = *s;
        let n = arm.dof();
        let kin = Kinematics::new(arm, q);
        let qd_v = DVector::from_column_slice(qd);
        let mut big_a = DMatrix::identity(n, n) * self.cspace_metric;
        let mut b = &qd_v * (-self.cspace_damping * self.cspace_metric);
        let e = (kin.flange() - Vector3::from(goal.position)).norm();
        let blend = (-e * e / (2.0 * self.goal_metric_length.powi(2))).exp();
        let w = self.goal_metric_far + (self.goal_metric_near - self.goal_metric_far) * blend;
        for (j, a) in go_to_task(&kin, &qd_v, goal, self.kp, self.kv) {
            big_a += j.transpose() * &j * w;
            b += j.transpose() * a * w;
        }
        let obstacle = (
            self.obstacle_gain,
            self.obstacle_length,
            self.obstacle_damping,
            self.obstacle_metric,
            self.rho0,
        );
        for p in proximities(arm, &kin, obstacles, link_radius) {
            if p.distance >= self.rho0 {
                continue;
            }
            let jn = p.normal.transpose() * &p.jacobian;
            let rate = (&jn * &qd_v)[0];
            let (a, m) = Self::barrier(p.distance, rate, obstacle);
            big_a += jn.transpose() * &jn * m;
            b += jn.transpose() * (m * a);
        }
        let joint = (
            self.joint_gain,
            self.joint_length,
            self.joint_damping,
            self.joint_metric,
            self.joint_rho0,
        );
        for (i, limit) in arm.joints.iter().map(|j| j.limit).enumerate() {
            for dir in [1.0, -1.0] {
                // Gap to the limit in direction `dir`; it grows when q_i moves towards -dir.
                let rho = limit - dir * q[i];
                if rho < self.joint_rho0 {
                    let (a, m) = Self::barrier(rho, -dir * qd[i], joint);
                    big_a[(i, i)] += m;
                    b[i] += m * (-dir * a);
                }
            }
        }
        let qdd = big_a
            .cholesky()
            .expect("the c-space metric keeps Σ Jᵀ M J positive definite")
            .solve(&b);
        Ok(qdd.as_slice().to_vec())
    }
}
