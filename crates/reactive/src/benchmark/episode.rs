//! The benchmark's protocol and one episode of it (paper: "Reactive Motion Generation").
//!
//! Protocol (also in docs/reactive.md):
//! - Starts: `reactive.starts` configurations per environment, joint k drawn uniformly in
//!   `start.home[k] ± start.spread[k]` (clamped 0.3 rad inside the limits) from an RNG seeded by
//!   (`reactive.seed`, start index); a draw is redrawn while any capsule is within
//!   `start.min_clearance` of an obstacle or the flange within `start.min_target_distance` of
//!   the target. Every method sees the same starts.
//! - Simulation: q̈ from the controller, saturated at ±`reactive.max_acceleration` for every
//!   method, integrated by semi-implicit Euler at `reactive.rate_hz` for `reactive.duration_s`;
//!   a joint reaching its hard stop is clamped there and its velocity zeroed.
//! - Collision: any link capsule intersects an obstacle at any step. Success: no collision and,
//!   at the last step, the flange within `reactive.position_tolerance` of the target position
//!   (and, for the 6-D task, within `reactive.orientation_tolerance` of its orientation).
//! - Failure cause (every failed episode, [`Failure`](crate::benchmark::scene::Failure)): from the last
//!   [`WINDOW_S`] of the episode, its final link–obstacle gap and flange speed.

use std::path::PathBuf;
use std::time::Instant;

use rand::SeedableRng;
use rand::rngs::StdRng;
use serde::{Deserialize, Serialize};

pub use arm::start::{StartRegion, sample_start};

use crate::benchmark::scene::{ControllerKind, EpisodeOutcome, FinalMotion, Scene, Task, WINDOW_S};
use crate::{
    Apf, Controller, Kinematics, ReachState, ReactiveCep, Rmp, RobotError, clearance_of,
    goal_errors,
};
use arm::kinematics::Arm;

/// `[reactive]`: the protocol.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReactiveSection {
    /// Name of the run directory (default: the config file's stem).
    pub name: String,
    /// `position` (3-D) or `pose` (6-D) (default: position).
    pub task: Task,
    /// Start configurations per environment (default: 100, the paper's).
    pub starts: usize,
    /// Seed of the start configurations (default: 0).
    pub seed: u64,
    /// Control rate, Hz, at least 500 (default: 500, the paper's minimum).
    pub rate_hz: f64,
    /// Episode length, s (default: 10).
    pub duration_s: f64,
    /// Success radius around the target position, m (default: 0.05).
    pub position_tolerance: f64,
    /// Success angle around the target orientation (pose task), rad (default: 0.1).
    pub orientation_tolerance: f64,
    /// Joint accelerations are saturated at ± this for every method, rad/s² (default: 50).
    pub max_acceleration: f64,
    /// Radius of the link capsules, m (default: 0.06).
    pub link_radius: f64,
    /// Methods, in table order (default: rmp, apf, cep, the paper's order).
    pub methods: Vec<ControllerKind>,
    /// The environments in table order: a built-in scene by name (`arm::scene::SCENES`:
    /// one_obstacle, three_obstacles, cross, double_cross, cage_i, cage_ii) or a scene file (a
    /// path ending in .toml, relative to this config's folder).
    pub environments: Vec<String>,
    /// Parent folder of the run directory (default: "runs").
    pub out_dir: PathBuf,
}

impl Default for ReactiveSection {
    fn default() -> Self {
        Self {
            name: String::new(),
            task: Task::Position,
            starts: 100,
            seed: 0,
            rate_hz: 500.0,
            duration_s: 10.0,
            position_tolerance: 0.05,
            orientation_tolerance: 0.1,
            max_acceleration: 50.0,
            link_radius: 0.06,
            methods: vec![
                ControllerKind::Rmp,
                ControllerKind::Apf,
                ControllerKind::Cep,
            ],
            environments: Vec::new(),
            out_dir: PathBuf::from("runs"),
        }
    }
}

/// A whole benchmark config (reactive_3d.toml, reactive_6d.toml).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BenchConfig {
    /// `[reactive]`.
    pub reactive: ReactiveSection,
    /// `[start]`.
    pub start: StartRegion,
    /// `[cep]`.
    pub cep: ReactiveCep,
    /// `[apf]`.
    pub apf: Apf,
    /// `[rmp]`.
    pub rmp: Rmp,
    /// `[slow_approach]`: the obstacle rule of `cep_slow_approach` (ours).
    pub slow_approach: crate::SlowApproach,
}

impl BenchConfig {
    /// The configured controller of `method` (`cep_exact`: `[cep]` with the exact solver;
    /// `cep_slow_approach`: `[cep]` with the obstacle rule of `[slow_approach]`;
    /// `cep_barrier`: `[cep]` with the discrete barrier at the benchmark's rate and
    /// saturation).
    pub fn controller(&self, method: ControllerKind) -> Box<dyn Controller> {
        match method {
            ControllerKind::Cep => Box::new(self.cep.clone()),
            ControllerKind::CepExact => {
                let mut cep = self.cep.clone();
                cep.optimizer.solver = cep::Solver::Exact;
                Box::new(cep)
            }
            ControllerKind::CepSlowApproach => {
                let mut cep = self.cep.clone();
                cep.slow_approach = Some(self.slow_approach);
                Box::new(cep)
            }
            ControllerKind::CepBarrier => {
                let mut cep = self.cep.clone();
                cep.discrete_barrier = Some(crate::DiscreteBarrier {
                    rate_hz: self.reactive.rate_hz,
                    max_acceleration: self.reactive.max_acceleration,
                    ..crate::DiscreteBarrier::default()
                });
                Box::new(cep)
            }
            ControllerKind::Apf => Box::new(self.apf.clone()),
            ControllerKind::Rmp => Box::new(self.rmp.clone()),
        }
    }
}

/// Start configuration `k` of an environment (see the module docs).
pub fn start_configuration(
    arm: &Arm,
    region: &StartRegion,
    env: &Scene,
    link_radius: f64,
    seed: u64,
    k: usize,
) -> Result<Vec<f64>, RobotError> {
    let mut rng = StdRng::seed_from_u64(seed ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    sample_start(
        arm,
        region,
        env.target,
        &env.obstacles,
        link_radius,
        &mut rng,
    )
    .ok_or_else(|| RobotError::NoStart(env.name.clone()))
}

/// Runs one episode; `trace` receives q every `trace_every` steps (and the last).
pub fn run_episode(
    cfg: &BenchConfig,
    method: ControllerKind,
    env: &Scene,
    env_index: usize,
    start: usize,
    q0: &[f64],
    mut trace: Option<(&mut Vec<Vec<f64>>, usize)>,
) -> Result<EpisodeOutcome, RobotError> {
    let arm = Arm::kuka_lwr();
    let r = &cfg.reactive;
    let controller = cfg.controller(method);
    let goal = env.goal(r.task);
    let dt = 1.0 / r.rate_hz;
    let steps = (r.duration_s * r.rate_hz).round() as usize;
    let (mut q, mut qd) = (q0.to_vec(), vec![0.0; arm.dof()]);
    let mut collided = false;
    let mut min_clearance = f64::INFINITY;
    let mut final_clearance = f64::INFINITY;
    let mut decide = 0.0;
    // The last WINDOW_S of the episode: the goal errors at its start and the flange's path.
    let window_start = steps.saturating_sub((WINDOW_S * r.rate_hz).round() as usize);
    let mut window_errors = (0.0, 0.0);
    let mut path = 0.0;
    let mut last_flange = None;
    for step in 0..steps {
        if step == window_start {
            let kin = Kinematics::new(&arm, &q);
            window_errors = goal_errors(&kin, &goal);
            last_flange = Some(kin.flange());
        }
        if let Some((t, every)) = trace.as_mut()
            && step % *every == 0
        {
            t.push(q.clone());
        }
        let t0 = Instant::now();
        let qdd = controller.action(
            &ReachState {
                arm: &arm,
                q: &q,
                qd: &qd,
                goal: &goal,
                obstacles: &env.obstacles,
                link_radius: r.link_radius,
            },
            r.seed,
        )?;
        decide += t0.elapsed().as_secs_f64();
        for i in 0..arm.dof() {
            let a = if qdd[i].is_finite() { qdd[i] } else { 0.0 };
            qd[i] += a.clamp(-r.max_acceleration, r.max_acceleration) * dt;
            q[i] += qd[i] * dt;
            let limit = arm.joints[i].limit;
            if q[i].abs() > limit {
                q[i] = q[i].clamp(-limit, limit);
                qd[i] = 0.0;
            }
        }
        let frames = arm.forward(&q);
        let c = clearance_of(&frames, &env.obstacles, r.link_radius);
        min_clearance = min_clearance.min(c);
        final_clearance = c;
        collided |= c < 0.0;
        if let Some(prev) = last_flange {
            let x = frames[arm.dof()].translation.vector;
            path += (x - prev).norm();
            last_flange = Some(x);
        }
    }
    if let Some((t, _)) = trace {
        t.push(q.clone());
    }
    let kin = Kinematics::new(&arm, &q);
    let (position_error, orientation_error) = goal_errors(&kin, &goal);
    let position_reached = position_error <= r.position_tolerance;
    let reached = position_reached
        && (r.task == Task::Position || orientation_error <= r.orientation_tolerance);
    let speed = (kin.flange_jacobian.rows(0, 3) * nalgebra::DVector::from_column_slice(&qd)).norm();
    let motion = FinalMotion {
        clearance: final_clearance,
        speed,
        closed: window_errors.0 - position_error,
        turned: window_errors.1 - orientation_error,
        path,
    };
    let cause = (!reached || collided).then(|| {
        motion.cause(
            collided,
            position_reached,
            cfg.cep.obstacle.gamma,
            r.link_radius,
        )
    });
    Ok(EpisodeOutcome {
        method,
        environment: env_index,
        start,
        success: reached && !collided,
        collided,
        position_error,
        orientation_error,
        min_clearance,
        motion,
        cause,
        decision_seconds: decide / steps.max(1) as f64,
    })
}
