//! The reactive CEP on the 7-dof KUKA LWR (paper: "CEP for Robot Motion Generation", eq.
//! reactive_cep): the joint acceleration q̈ at state (q, q̇) as the argmax of an energy tree (a
//! Go-To in task space, the obstacle and joint-limit rules or their discrete barrier, a
//! configuration-space damping expert), solved by the cep optimiser. It is this task's prior
//! ([`super::ReachPrior`], with the agent's Gaussian added) and the CEP the `reactive`
//! benchmark runs against its baselines (which implement the same [`Controller`]).

use arm::kinematics::Arm;
use cep::{
    ApproachLimit, BoxBounds, CepError, EnergyTree, Gaussian, HalfSpace, Optimizer,
    OptimizerConfig, SearchDistribution, SearchStart, TaskMap, go_to_acceleration,
};
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use arm::{GoalPose, Kinematics, Proximity, Sphere, orientation_error, proximities};

/// Why an episode of the benchmark could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotError {
    /// CEP's optimiser refused its input.
    #[error(transparent)]
    Cep(#[from] CepError),
    /// No start configuration clear of the obstacles and far enough from the target.
    #[error(
        "environment `{0}`: no start in 10 000 draws is clear of the obstacles and far enough \
         from the target; widen [start] or move the obstacles"
    )]
    NoStart(String),
}

/// The arm at one control step in its scene: what every controller, rule and barrier reads.
/// The links are capsules of `link_radius` around [`arm::LINKS`]' segments, avoiding
/// `obstacles` while the flange goes to `goal`.
#[derive(Debug, Clone, Copy)]
pub struct ReachState<'a> {
    /// The arm.
    pub arm: &'a Arm,
    /// Joint positions q, rad.
    pub q: &'a [f64],
    /// Joint velocities q̇, rad/s.
    pub qd: &'a [f64],
    /// Where the flange goes.
    pub goal: &'a GoalPose,
    /// The scene's obstacles.
    pub obstacles: &'a [Sphere],
    /// The links' capsule radius, m.
    pub link_radius: f64,
}

/// A reactive controller: the joint acceleration q̈ at a [`ReachState`]. CEP, APF and RMP
/// implement it; `seed` fixes a stochastic controller's noise (CEP's optimiser).
pub trait Controller: Sync {
    /// q̈.
    fn action(&self, s: &ReachState<'_>, seed: u64) -> Result<Vec<f64>, RobotError>;
}

/// The CEP reactive policy's constants (paper's appendix table "Component parameters").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReactiveCep {
    /// Go-To K_p, for position and orientation (paper: 20).
    pub kp: f64,
    /// Go-To K_v (paper: 30).
    pub kv: f64,
    /// Go-To variance growth α (paper: 10).
    pub alpha: f64,
    /// Go-To variance floor (ours: 1e-2; the paper's Σ = α‖x − x*‖² alone vanishes at the goal).
    pub variance_floor: f64,
    /// Obstacle rule on each link's closest point (paper: γ = 0.2, α = 4, β = 0.1).
    pub obstacle: ApproachLimit,
    /// Joint-limit rule (paper: γ = 0.3, α = 4, β = 0.1).
    pub joint_limit: ApproachLimit,
    /// Configuration-space damping expert N(−k q̇, σ² I) over q̈: it makes the argmax unique in
    /// the Go-To's null space and damps motion there, k in 1/s (ours: 2, the baselines' null-space
    /// damping) ...
    pub cspace_damping: f64,
    /// ... and σ in rad/s² (ours, tuned over 3–10: 5).
    pub regulariser_std: f64,
    /// The search starts from the product of the Gaussian experts N(μ, Σ) with Σ scaled by
    /// this factor squared (ours: 3), so a step with no active constraint finds the product's
    /// optimum exactly (sample 0 is the mean) and constraints cut a broad enough cloud.
    pub proposal_scale: f64,
    /// The optimiser (paper: N = 10 000, I = 2).
    pub optimizer: OptimizerConfig,
    /// Ours, not the paper's (default: none): the obstacle rule with an approach allowance
    /// ([`SlowApproach`]); the benchmark's row "CEP + slow approach (ours)".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slow_approach: Option<SlowApproach>,
    /// Ours, not the paper's (default: none, the paper's rules): the obstacle and joint-limit
    /// rules as a discrete-time barrier over the next control step ([`DiscreteBarrier`]); it
    /// replaces `obstacle`, `joint_limit` and `slow_approach`. In TOML a table, or `false` for
    /// the paper's rules (so that a config whose default is the barrier, the reaching task's,
    /// can say so; a resolved config writes `false` rather than leaving the key out).
    #[serde(with = "barrier_or_false")]
    pub discrete_barrier: Option<DiscreteBarrier>,
}

/// `discrete_barrier` in TOML: its table, or `false` for none.
mod barrier_or_false {
    use std::fmt;

    use serde::de::{self, MapAccess, Visitor};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use super::DiscreteBarrier;

    pub fn serialize<S: Serializer>(
        barrier: &Option<DiscreteBarrier>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        match barrier {
            Some(b) => b.serialize(s),
            None => s.serialize_bool(false),
        }
    }

    struct Form;

    impl<'de> Visitor<'de> for Form {
        type Value = Option<DiscreteBarrier>;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a discrete barrier's table, or `false` for the paper's rules")
        }

        fn visit_bool<E: de::Error>(self, on: bool) -> Result<Self::Value, E> {
            if on {
                Err(E::custom(
                    "`true` is not a barrier: give its table (empty for the defaults) or \
                     `false` for the paper's rules",
                ))
            } else {
                Ok(None)
            }
        }

        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
            DiscreteBarrier::deserialize(de::value::MapAccessDeserializer::new(map)).map(Some)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<DiscreteBarrier>, D::Error> {
        d.deserialize_any(Form)
    }
}

/// The obstacle and joint-limit rules as a discrete-time barrier (ours). The paper's
/// rule bounds n·ẍ at the current state, a continuous-time condition that neither looks at the
/// next control step nor bounds the distance travelled: a link entering γ fast enough keeps
/// closing while obeying it and crosses the obstacle (measured: `cargo run --release -p rl
/// --example reach_safety -- rule=paper`, with the prior feasible on every collision step).
/// This one bounds the state the chosen q̈ produces one control step later, under the env's
/// own integration (q̇' = q̇ + q̈ dt, q' = q + q̇' dt), for every capsule–obstacle pair (not
/// only within γ, and not only the closest) and both limits of every joint:
///
/// - each distance d (capsule surface to obstacle surface; a joint to its limit with m = 0)
///   must keep d' − m >= (1 − κ)(d − m): a step may close at most κ of what is left above the
///   margin m, so d never reaches m. d' is predicted to second order: through the closest
///   point's Jacobian (∂d/∂q = nᵀ J) and its curvature along the motion, q̇ᵀ ∇²d q̇, taken as
///   the change of the rate nᵀ J q̇ one step along q̇ (the links' paths curve at the speeds
///   reached; without it the gap fell 0.6 mm below m under an adversarial agent);
/// - |q̇'| <= `max_joint_speed` per joint: the braking the barrier needs grows with the joint
///   speeds, which nothing else bounds (an adversarial agent drove them to 10 rad/s, where no
///   q̈ in the box met a cage's constraints);
/// - |q̈| <= `max_acceleration`, the env's saturation, so the action it checks is the action the
///   env runs.
///
/// Rows that no q̈ in the box can violate are left out. Where the sampler finds no action that
/// meets them all, the fallback is exact ([`least_approaching`](Self::least_approaching)): a
/// linear programme over the same rows finds a q̈ that meets them all whenever one exists in
/// the box (the sampler missed it), and otherwise the q̈ whose tightest row is violated least,
/// so no action closes the tightest gap less. What it cannot give is an action where none
/// exists: that would need the rows to stay feasible from step to step (recursive
/// feasibility), which the barrier does not prove; the adversarial check counts how often the
/// fallback runs and what follows. `rate_hz` and `max_acceleration` must be the control loop's
/// (`KukaReach` checks them against its own).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DiscreteBarrier {
    /// Largest fraction of the gap above `margin` one step may close, κ ∈ (0, 1] (default:
    /// 0.01; ours: holding it needs a deceleration of about κ v / dt at approach speed v, 5 m/s²
    /// at 1 m/s and 500 Hz, well inside what |q̈| <= 50 gives a link).
    pub kappa: f64,
    /// The gap the barrier keeps, m (default: 0.001; ours).
    pub margin: f64,
    /// Bound on every joint speed, rad/s (default: 1.92; the KUKA LWR 4's slowest joint limit,
    /// 110°/s for A1 and A2).
    pub max_joint_speed: f64,
    /// The control rate it predicts one step of, Hz (default: 500, `KukaReach`'s and the
    /// benchmark's).
    pub rate_hz: f64,
    /// The |q̈| bound the control loop saturates at, rad/s² (default: 50, likewise).
    pub max_acceleration: f64,
}

impl Default for DiscreteBarrier {
    fn default() -> Self {
        Self {
            kappa: 0.01,
            margin: 0.001,
            max_joint_speed: 1.92,
            rate_hz: 500.0,
            max_acceleration: 50.0,
        }
    }
}

impl DiscreteBarrier {
    /// Checks each value, naming the key.
    pub fn validate(&self) -> Result<(), CepError> {
        let check = |name: &'static str, v: f64, ok: bool, allowed: &'static str| {
            if ok && v.is_finite() {
                Ok(())
            } else {
                Err(CepError::OutOfRange {
                    name,
                    value: v,
                    allowed,
                })
            }
        };
        check(
            "discrete_barrier.kappa",
            self.kappa,
            self.kappa > 0.0 && self.kappa <= 1.0,
            "a number in (0, 1]",
        )?;
        check(
            "discrete_barrier.margin",
            self.margin,
            self.margin >= 0.0,
            "a finite number >= 0",
        )?;
        check(
            "discrete_barrier.max_joint_speed",
            self.max_joint_speed,
            self.max_joint_speed > 0.0,
            "a finite number > 0",
        )?;
        check(
            "discrete_barrier.rate_hz",
            self.rate_hz,
            self.rate_hz > 0.0,
            "a finite number > 0",
        )?;
        check(
            "discrete_barrier.max_acceleration",
            self.max_acceleration,
            self.max_acceleration > 0.0,
            "a finite number > 0",
        )
    }

    /// Pushes the barrier's constraints at state (q, q̇) into `tree` (over q̈): its
    /// [`rows`](Self::rows) as half-spaces and the box |q̈| <= `max_acceleration`.
    pub fn push_rows(
        &self,
        tree: &mut EnergyTree,
        s: &ReachState<'_>,
        kin: &Kinematics,
    ) -> Result<(), CepError> {
        for (normal, c) in self.rows(s, kin)? {
            tree.push(1.0, TaskMap::Identity, HalfSpace::new(&normal, c)?)?;
        }
        let b = self.max_acceleration;
        tree.push(
            1.0,
            TaskMap::Identity,
            BoxBounds::new(&vec![-b; s.arm.dof()], &vec![b; s.arm.dof()])?,
        )?;
        Ok(())
    }

    /// The fallback, when the sampler finds no action that meets every row: the q̈ in the box
    /// that keeps the most room on its tightest row (in predicted metres or radians of gap
    /// after the step), an exact linear programme ([`cep::least_violating`]). Where some q̈ in
    /// the box meets every row, it meets them all (the sampler missed it); where none does, no
    /// action closes the tightest gap less. Only if the solver fails: the brake
    /// q̈ = −q̇ a_max / v_max (`Err` is never returned for that).
    pub fn least_approaching(
        &self,
        s: &ReachState<'_>,
        kin: &Kinematics,
    ) -> Result<Vec<f64>, CepError> {
        let ReachState { arm, qd, .. } = *s;
        let rows = self.rows(s, kin)?;
        let dt = 1.0 / self.rate_hz;
        let (normals, bounds): (Vec<Vec<f64>>, Vec<f64>) = rows.into_iter().unzip();
        // n·q̈ <= c is (c − n·q̈) dt² >= 0 of gap: t is that slack, in m or rad.
        let scales = vec![1.0 / (dt * dt); normals.len()];
        let b = self.max_acceleration;
        let (lo, hi) = (vec![-b; arm.dof()], vec![b; arm.dof()]);
        Ok(
            match cep::least_violating(&normals, &bounds, &scales, &lo, &hi) {
                Ok((a, _)) => a,
                Err(_) => self.brake(qd),
            },
        )
    }

    /// The barrier's rows n · q̈ <= c at state (q, q̇): every capsule–obstacle pair's, every
    /// joint limit's and every joint speed's that some q̈ in the box could violate.
    pub fn rows(
        &self,
        s: &ReachState<'_>,
        kin: &Kinematics,
    ) -> Result<Vec<(Vec<f64>, f64)>, CepError> {
        let ReachState {
            arm,
            q,
            qd,
            obstacles,
            link_radius,
            ..
        } = *s;
        self.validate()?;
        let mut rows = Vec::new();
        let n = arm.dof();
        // Each pair's drift d̈₀ = q̇ᵀ ∇²d q̇ (its acceleration under q̈ = 0: the links' curved
        // paths), by a difference of the rate r·q̇ one step along q̇.
        let dt = 1.0 / self.rate_hz;
        let ahead: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + b * dt).collect();
        let next = proximities(arm, &Kinematics::new(arm, &ahead), obstacles, link_radius);
        let rate_of = |p: &Proximity| -> (Vec<f64>, f64) {
            // ∂d/∂q = nᵀ J (n: away from the obstacle), the gap's rate nᵀ J q̇.
            let row: Vec<f64> = (0..n)
                .map(|c| (0..3).map(|r| p.normal[r] * p.jacobian[(r, c)]).sum())
                .collect();
            let rate = row.iter().zip(qd).map(|(a, b)| a * b).sum();
            (row, rate)
        };
        for (p, p_next) in proximities(arm, kin, obstacles, link_radius)
            .iter()
            .zip(&next)
        {
            let (row, rate) = rate_of(p);
            let drift = (rate_of(p_next).1 - rate) / dt;
            rows.extend(self.constraint(&row, p.distance, rate, drift, self.margin));
        }
        let (b, v) = (self.max_acceleration, self.max_joint_speed);
        for (i, joint) in arm.joints.iter().enumerate() {
            for dir in [1.0, -1.0] {
                let mut row = vec![0.0; n];
                row[i] = -dir;
                let distance = joint.limit - dir * q[i];
                rows.extend(self.constraint(&row, distance, -dir * qd[i], 0.0, 0.0));
                // dir · (q̇ + q̈ dt) <= v_max, where the box does not already imply it.
                let c = (v - dir * qd[i]) / dt;
                if c < b {
                    let mut normal = vec![0.0; n];
                    normal[i] = dir;
                    rows.push((normal, c));
                }
            }
        }
        Ok(rows)
    }

    /// The brake q̈ = −q̇ a_max / v_max, clipped to the box: the fallback only where the
    /// linear programme of [`least_approaching`](Self::least_approaching) fails.
    pub fn brake(&self, qd: &[f64]) -> Vec<f64> {
        let (b, v) = (self.max_acceleration, self.max_joint_speed);
        qd.iter().map(|w| (-w * b / v).clamp(-b, b)).collect()
    }

    /// The half-space n · q̈ <= c over q̈ (as (n, c)) that keeps a distance d (`distance`,
    /// closing at ḋ = `rate` = `row` · q̇, `row` its gradient in q, curving at d̈₀ = `drift` =
    /// q̇ᵀ ∇²d q̇) from closing by more than κ of its part above `margin` within one step;
    /// `None` where no q̈ in the box can violate it.
    fn constraint(
        &self,
        row: &[f64],
        distance: f64,
        rate: f64,
        drift: f64,
        margin: f64,
    ) -> Option<(Vec<f64>, f64)> {
        let dt = 1.0 / self.rate_hz;
        // Δq = q̇ dt + q̈ dt², d' = d + r·Δq + Δqᵀ ∇²d Δq / 2 ≈ d + ḋ dt + (r·q̈) dt² + d̈₀ dt² / 2;
        // d' − m >= (1 − κ)(d − m)  ⇔  −r·q̈ <= (κ (d − m) + ḋ dt) / dt² + d̈₀ / 2.
        let c = (self.kappa * (distance - margin) + rate * dt) / (dt * dt) + 0.5 * drift;
        let reach: f64 = row.iter().map(|v| v.abs()).sum::<f64>() * self.max_acceleration;
        if c >= reach || row.iter().all(|v| *v == 0.0) {
            return None;
        }
        Some((row.iter().map(|v| -v).collect(), c))
    }
}

/// The obstacle rule of "CEP + slow approach (ours)" ([`ApproachLimit::acceleration_graded`]):
/// inside γ a link may keep closing on an obstacle at up to `rate` · (d − `floor`), d its
/// axis's distance to the obstacle surface, where the paper's rule makes it retreat.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SlowApproach {
    /// Speed bound per metre of distance above the floor, 1/s (default: α / 4 = 1 with the
    /// paper's α = 4, which makes the approach critically damped; not tuned).
    pub rate: f64,
    /// Distance of the link axis the approach settles at, m (default: 0.07, the capsule
    /// radius 0.06 + 1 cm; not tuned).
    pub floor: f64,
}

impl Default for SlowApproach {
    fn default() -> Self {
        Self {
            rate: 1.0,
            floor: 0.07,
        }
    }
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
            cspace_damping: 2.0,
            regulariser_std: 5.0,
            proposal_scale: 3.0,
            optimizer: OptimizerConfig {
                samples: 10_000,
                iterations: 2,
                reuse_noise: true,
                parallel: false,
                ..OptimizerConfig::default()
            },
            slow_approach: None,
            discrete_barrier: None,
        }
    }
}

impl ReactiveCep {
    /// The energy tree over q̈ at state (q, q̇) (paper eq. reactive_cep); `kin` is at `q`.
    pub fn tree(&self, s: &ReachState<'_>, kin: &Kinematics) -> Result<EnergyTree, CepError> {
        let mut tree = self.experts(s.arm, kin, s.qd, s.goal)?;
        self.push_rules(&mut tree, s, kin)?;
        Ok(tree)
    }

    /// The tree's Gaussian experts alone: the Go-To (position, and orientation for a 6-D goal)
    /// and the configuration-space damping.
    pub fn experts(
        &self,
        arm: &Arm,
        kin: &Kinematics,
        qd: &[f64],
        goal: &GoalPose,
    ) -> Result<EnergyTree, CepError> {
        let n = arm.dof();
        let qd_v = DVector::from_column_slice(qd);
        let mut tree = EnergyTree::new(n);
        // Go-To on the flange: ẍ = J q̈ (J̇ q̇ neglected, paper eq. kinematics).
        let j_pos = kin.flange_jacobian.rows(0, 3).into_owned();
        let xd = &j_pos * &qd_v;
        let go_to = go_to_acceleration(
            kin.flange().as_slice(),
            xd.as_slice(),
            &goal.position,
            self.kp,
            self.kv,
            self.alpha,
            self.variance_floor,
        )?;
        tree.push(1.0, TaskMap::linear(&j_pos, None)?, go_to)?;
        if let Some(target) = &goal.orientation {
            // The same Go-To on SO(3): the error's rotation vector, driven to 0, at the angular
            // velocity ω = J_ω q̇.
            let j_rot = kin.flange_jacobian.rows(3, 3).into_owned();
            let w = &j_rot * &qd_v;
            let e = orientation_error(&kin.flange_rotation(), target);
            let go_to = go_to_acceleration(
                e.as_slice(),
                w.as_slice(),
                &[0.0; 3],
                self.kp,
                self.kv,
                self.alpha,
                self.variance_floor,
            )?;
            tree.push(1.0, TaskMap::linear(&j_rot, None)?, go_to)?;
        }
        let damped: Vec<f64> = qd.iter().map(|v| -self.cspace_damping * v).collect();
        tree.push(
            1.0,
            TaskMap::Identity,
            Gaussian::isotropic(&damped, self.regulariser_std.powi(2))?,
        )?;
        Ok(tree)
    }

    /// The tree's constraints: the paper's obstacle and joint-limit rules, or the discrete
    /// barrier's rows.
    fn push_rules(
        &self,
        tree: &mut EnergyTree,
        s: &ReachState<'_>,
        kin: &Kinematics,
    ) -> Result<(), CepError> {
        let ReachState {
            arm,
            q,
            qd,
            obstacles,
            link_radius,
            ..
        } = *s;
        let qd_v = DVector::from_column_slice(qd);
        let n = arm.dof();
        if let Some(barrier) = &self.discrete_barrier {
            return barrier.push_rows(tree, s, kin);
        }
        for p in proximities(arm, kin, obstacles, link_radius) {
            let v = &p.jacobian * &qd_v;
            let towards = -p.normal;
            // The paper's rule measures from robot points, which have no radius: the distance
            // is the link axis's to the obstacle surface (the capsule's gap + its radius).
            let distance = p.distance + link_radius;
            let rule = match self.slow_approach {
                None => self
                    .obstacle
                    .acceleration(towards.as_slice(), distance, v.as_slice())?,
                Some(s) => self.obstacle.acceleration_graded(
                    towards.as_slice(),
                    distance,
                    v.as_slice(),
                    s.rate,
                    s.floor,
                )?,
            };
            if let Some(h) = rule {
                tree.push(1.0, TaskMap::linear(&p.jacobian, None)?, h)?;
            }
        }
        for (i, joint) in arm.joints.iter().enumerate() {
            let sel = TaskMap::selection(&[i], n)?;
            for dir in [1.0, -1.0] {
                let distance = joint.limit - dir * q[i];
                if let Some(h) = self.joint_limit.acceleration(&[dir], distance, &[qd[i]])? {
                    tree.push(1.0, sel.clone(), h)?;
                }
            }
        }
        Ok(())
    }

    /// One decision (q̈, and whether it fell back) at state (q, q̇): the argmax of [`tree`](Self::tree)
    /// with `extra`'s experts added (e.g. the agent's N(μ_H, Σ_H) in the flange's space). When
    /// nothing is feasible it falls back: under the discrete barrier to
    /// [`DiscreteBarrier::least_approaching`], under the paper's rules to the brake
    /// q̈ = −K_v q̇.
    pub fn decide(
        &self,
        s: &ReachState<'_>,
        kin: &Kinematics,
        extra: &dyn Fn(&mut EnergyTree) -> Result<(), CepError>,
        seed: u64,
    ) -> Result<(Vec<f64>, bool), CepError> {
        let qd = s.qd;
        let mut tree = self.tree(s, kin)?;
        extra(&mut tree)?;
        // Every prior's procedure: from the product of the tree's Gaussians (covariance ×
        // `proposal_scale`²), then from the broad N(0, (σ · scale)² I).
        let start = SearchStart {
            product: tree.gaussian_proposal().map(|p| (p.mean, p.covariance)),
            std_scale: self.proposal_scale,
            broad: Some(SearchDistribution::isotropic(
                &vec![0.0; qd.len()],
                self.regulariser_std * self.proposal_scale,
            )?),
        };
        let opt = Optimizer::new(self.optimizer.clone())?;
        let a = cep::decide(&opt, &tree, start, seed, |_| match &self.discrete_barrier {
            Some(barrier) => barrier.least_approaching(s, kin),
            None => Ok(qd.iter().map(|v| -self.kv * v).collect()),
        })?;
        Ok((a.action, a.fallback))
    }
}

/// q̈ = argmax of the tree; when nothing is feasible, brake: q̈ = -K_v q̇.
impl Controller for ReactiveCep {
    fn action(&self, s: &ReachState<'_>, seed: u64) -> Result<Vec<f64>, RobotError> {
        let kin = Kinematics::new(s.arm, s.q);
        let none = |_: &mut EnergyTree| Ok(());
        let (a, _) = self.decide(s, &kin, &none, seed)?;
        Ok(a)
    }
}
