//! KukaReach: the 7-dof KUKA LWR of the reactive benchmark reaching a target drawn per episode
//! through one of the benchmark's obstacle scenes, acting in joint accelerations at the
//! benchmark's 500 Hz — the paper's two experiments joined, for RL.
//!
//! Dynamics as the benchmark's episodes (`reactive::benchmark::episode`): q̈ clipped to ±`max_acceleration`,
//! semi-implicit Euler at `rate_hz`, a joint at its hard stop clamped with its velocity zeroed.
//! Observation ([`obs`](crate::kuka_reach::obs)): q, q̇, the flange position x, the target x*, x − x*.
//! Reward per step: −‖x − x*‖ (m), and −`collision_penalty` on a step where a link capsule
//! intersects an obstacle (a collision step, counted in metrics.csv like PuckHit's table
//! contacts). The default horizon is 1000 steps (2 s): long enough for the prior alone to cover
//! most of the way (its Go-To's slow pole is 0.7 /s), short enough that a fit of 20 episodes takes
//! seconds.

use crate::{ActionError, BoxSpace, Env, EnvConfigError, Step};
use arm::kinematics::Arm;
use arm::scene::{SCENES, Scene};
use arm::start::{StartRegion, sample_start};
use arm::{Kinematics, gaps_of};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::kuka_reach::obs;

/// `[env]` of `name = "kuka_reach"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReachConfig {
    /// The obstacle scene, one of the benchmark's by file stem (`configs/reactive/<scene>.toml`:
    /// one_obstacle, three_obstacles, cross, double_cross, cage_i, cage_ii) (default:
    /// three_obstacles).
    pub scene: String,
    /// Each episode's target is the scene's plus a uniform offset of ± this per axis, m (default:
    /// 0.05; ours).
    pub target_spread: f64,
    /// Where starts are drawn (default: the benchmark's region, configs/reactive_3d.toml).
    pub start: StartRegion,
    /// Control rate, Hz (default: 500, the benchmark's).
    pub rate_hz: f64,
    /// Steps per episode (default: 2500, 5 s at 500 Hz; ours, see the module docs: the CEP
    /// alone succeeds in 20–80 % of episodes in every reach config; a fit of 20 episodes is
    /// 50 000 decisions, 2.5 times the 2 s horizon's).
    pub episode_steps: usize,
    /// |q̈| bound per joint, rad/s² (default: 50, the benchmark's).
    pub max_acceleration: f64,
    /// Radius of the link capsules, m (default: 0.06, the benchmark's).
    pub link_radius: f64,
    /// Reward on a collision step, subtracted (default: 10; ours).
    pub collision_penalty: f64,
    /// An episode succeeds when it ends with the flange this close to the target and never
    /// collided, m (default: 0.05, the benchmark's).
    pub success_tolerance: f64,
}

impl Default for ReachConfig {
    fn default() -> Self {
        Self {
            scene: "three_obstacles".into(),
            target_spread: 0.05,
            start: StartRegion {
                home: vec![-0.8, -0.6, 0.0, 1.4, 0.0, -0.6, 0.0],
                ..StartRegion::default()
            },
            rate_hz: 500.0,
            episode_steps: 2500,
            max_acceleration: 50.0,
            link_radius: 0.06,
            collision_penalty: 10.0,
            success_tolerance: 0.05,
        }
    }
}

impl ReachConfig {
    /// The scene it names.
    pub fn scene(&self) -> Result<Scene, EnvConfigError> {
        Scene::builtin(&self.scene).ok_or_else(|| {
            EnvConfigError::new(
                "scene",
                format!(
                    "`{}` is not a scene; accepted: {}",
                    self.scene,
                    SCENES.map(|(n, _)| n).join(", ")
                ),
            )
        })
    }

    /// Checks every value, naming the key.
    pub fn validate(&self) -> Result<(), EnvConfigError> {
        let scene = self.scene()?;
        for (key, v) in [
            ("rate_hz", self.rate_hz),
            ("max_acceleration", self.max_acceleration),
            ("link_radius", self.link_radius),
            ("success_tolerance", self.success_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(EnvConfigError::new(key, format!("{v} must be > 0")));
            }
        }
        for (key, v) in [
            ("target_spread", self.target_spread),
            ("collision_penalty", self.collision_penalty),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(EnvConfigError::new(key, format!("{v} must be >= 0")));
            }
        }
        if self.episode_steps == 0 {
            return Err(EnvConfigError::new("episode_steps", "must be at least 1"));
        }
        let arm = Arm::kuka_lwr();
        let s = &self.start;
        if s.home.len() != arm.dof() || s.spread.len() != arm.dof() {
            return Err(EnvConfigError::new(
                "start",
                "home and spread need one value per joint (7)",
            ));
        }
        let mut rng = StdRng::seed_from_u64(0);
        if sample_start(
            &arm,
            s,
            scene.target,
            &scene.obstacles,
            self.link_radius,
            &mut rng,
        )
        .is_none()
        {
            return Err(EnvConfigError::new(
                "start",
                "no start in 10 000 draws clears the obstacles and the target distance",
            ));
        }
        Ok(())
    }
}

/// A collision step's deepest capsule–obstacle pair, with its gap over the last three steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachContact {
    /// The episode's step (1 = the first step after the reset).
    pub step: usize,
    /// The link capsule, as in `arm::LINKS` (0 = the fixed base column).
    pub capsule: usize,
    /// The obstacle, as listed in the scene.
    pub obstacle: usize,
    /// The pair's gap two steps before, one step before and after this step, m (the first
    /// steps of an episode repeat the reset's gap).
    pub gaps: [f64; 3],
    /// How fast the pair closed over this step, m/s (the gap's fall over the control period).
    pub approach: f64,
}

/// What a step of KukaReach reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachInfo {
    /// A link capsule intersects an obstacle after the step.
    pub collision: bool,
    /// ‖x − x*‖ after the step, m.
    pub distance: f64,
    /// The smallest capsule–obstacle gap after the step, m.
    pub clearance: f64,
    /// The flange is within `success_tolerance` of the target and no step of the episode so far
    /// collided (on the last step: the episode succeeded).
    pub success: bool,
    /// On a collision step, its deepest pair (`None` otherwise).
    pub contact: Option<ReachContact>,
}

/// The reaching task (see the module docs).
#[derive(Debug)]
pub struct KukaReach {
    cfg: ReachConfig,
    scene: Scene,
    arm: Arm,
    q: Vec<f64>,
    qd: Vec<f64>,
    target: [f64; 3],
    t: usize,
    collided: bool,
    /// Every capsule–obstacle gap two steps and one step back.
    gaps: [Vec<f64>; 2],
    rng: StdRng,
    obs_space: BoxSpace,
    act_space: BoxSpace,
}

impl KukaReach {
    /// The env with a validated config, reset with `seed`.
    pub fn new(cfg: ReachConfig, seed: u64) -> Result<Self, EnvConfigError> {
        cfg.validate()?;
        let scene = cfg.scene()?;
        let mut env = Self {
            act_space: BoxSpace::symmetric(7, cfg.max_acceleration),
            obs_space: BoxSpace::symmetric(obs::DIM, f64::INFINITY),
            scene,
            arm: Arm::kuka_lwr(),
            q: vec![0.0; 7],
            qd: vec![0.0; 7],
            target: [0.0; 3],
            t: 0,
            collided: false,
            gaps: [Vec::new(), Vec::new()],
            rng: StdRng::seed_from_u64(seed),
            cfg,
        };
        env.reset(Some(seed));
        Ok(env)
    }

    /// The scene's obstacles.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Every capsule–obstacle gap now (`arm::gaps_of`; their least is the clearance).
    fn pair_gaps(&self) -> Vec<f64> {
        gaps_of(
            &self.arm.forward(&self.q),
            &self.scene.obstacles,
            self.cfg.link_radius,
        )
    }

    fn observation(&self) -> Vec<f64> {
        let x = Kinematics::new(&self.arm, &self.q).flange();
        let mut o = Vec::with_capacity(obs::DIM);
        o.extend_from_slice(&self.q);
        o.extend_from_slice(&self.qd);
        o.extend_from_slice(x.as_slice());
        o.extend_from_slice(&self.target);
        o.extend((0..3).map(|i| x[i] - self.target[i]));
        o
    }
}

impl Env for KukaReach {
    type Info = ReachInfo;

    fn observation_space(&self) -> &BoxSpace {
        &self.obs_space
    }

    fn action_space(&self) -> &BoxSpace {
        &self.act_space
    }

    fn spec(&self) -> crate::EnvSpec {
        crate::EnvSpec {
            control_period: Some(1.0 / self.cfg.rate_hz),
            max_episode_steps: Some(self.cfg.episode_steps),
        }
    }

    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        if let Some(seed) = seed {
            self.rng = StdRng::seed_from_u64(seed);
        }
        let c = &self.cfg;
        let spread = c.target_spread;
        let mut target = self.scene.target;
        for t in &mut target {
            *t += if spread > 0.0 {
                self.rng.random_range(-spread..=spread)
            } else {
                0.0
            };
        }
        self.target = target;
        // The validated region has starts; a target offset that leaves none keeps the home.
        self.q = sample_start(
            &self.arm,
            &c.start,
            target,
            &self.scene.obstacles,
            c.link_radius,
            &mut self.rng,
        )
        .unwrap_or_else(|| c.start.home.clone());
        self.qd = vec![0.0; 7];
        self.t = 0;
        self.collided = false;
        let now = self.pair_gaps();
        self.gaps = [now.clone(), now];
        self.observation()
    }

    /// The LWR's link capsules (its collision model, `arm::LINKS`), the obstacles and the
    /// target (a marker sphere, no collider).
    fn bodies(&self) -> Vec<crate::Body> {
        use crate::bodies::{Body, Shape, capsule_between};
        let frames = self.arm.forward(&self.q);
        let origin = |i: usize| -> [f64; 3] { frames[i].translation.vector.into() };
        let mut out: Vec<Body> = arm::LINKS
            .iter()
            .enumerate()
            .map(|(k, &(a, b))| {
                capsule_between(
                    format!("arm/link_{k}"),
                    origin(a),
                    origin(b),
                    self.cfg.link_radius,
                )
            })
            .collect();
        for (i, o) in self.scene.obstacles.iter().enumerate() {
            let sphere = Shape::Sphere { radius: o.radius };
            out.push(Body::at(format!("obstacle_{i}"), sphere, o.center, false));
        }
        out.push(Body::at(
            "target",
            Shape::Sphere { radius: 0.02 },
            self.target,
            false,
        ));
        out
    }

    fn step(&mut self, action: &[f64]) -> Result<Step<ReachInfo>, ActionError> {
        self.act_space.check(action)?;
        if self.t >= self.cfg.episode_steps {
            return Err(ActionError::NeedsReset);
        }
        let dt = 1.0 / self.cfg.rate_hz;
        for (i, &a) in action.iter().enumerate() {
            self.qd[i] += self.act_space.clip(i, a) * dt;
            self.q[i] += self.qd[i] * dt;
            let limit = self.arm.joints[i].limit;
            if self.q[i].abs() > limit {
                self.q[i] = self.q[i].clamp(-limit, limit);
                self.qd[i] = 0.0;
            }
        }
        self.t += 1;
        let o = self.observation();
        let distance =
            (o[obs::ERROR].powi(2) + o[obs::ERROR + 1].powi(2) + o[obs::ERROR + 2].powi(2)).sqrt();
        let gaps = self.pair_gaps();
        let gap = gaps.iter().copied().fold(f64::INFINITY, f64::min);
        let collision = gap < 0.0;
        self.collided |= collision;
        let contact = collision.then(|| {
            let k = (0..gaps.len())
                .min_by(|&a, &b| gaps[a].total_cmp(&gaps[b]))
                .expect("a collision has a pair");
            let n = self.scene.obstacles.len();
            ReachContact {
                step: self.t,
                capsule: k / n,
                obstacle: k % n,
                gaps: [self.gaps[0][k], self.gaps[1][k], gaps[k]],
                approach: (self.gaps[1][k] - gaps[k]) * self.cfg.rate_hz,
            }
        });
        let [_, before] = std::mem::take(&mut self.gaps);
        self.gaps = [before, gaps];
        Ok(Step {
            obs: o,
            reward: -distance
                - if collision {
                    self.cfg.collision_penalty
                } else {
                    0.0
                },
            terminated: false,
            truncated: self.t == self.cfg.episode_steps,
            info: ReachInfo {
                collision,
                distance,
                clearance: gap,
                success: !self.collided && distance <= self.cfg.success_tolerance,
                contact,
            },
        })
    }
}
