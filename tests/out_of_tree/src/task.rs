//! `push_ball`: a vertical-cylinder pusher, kinematic and driven in velocity, and a dynamic ball
//! on a floor, in rapier. Observation: pusher (x, y), ball (x, y), ball velocity (x, y), goal
//! (x, y); action: the pusher's velocity (x, y), m/s, within ±`max_speed`.

use env::{ActionError, BoxSpace, Env, EnvSpec, Step, StepStats};
use rand::{RngExt, SeedableRng, rngs::StdRng};
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

/// The ball's radius and the pusher's, m.
pub const BALL_RADIUS: f64 = 0.05;
/// The pusher's radius, m.
pub const PUSHER_RADIUS: f64 = 0.03;
/// Physics steps per control step.
const SUBSTEPS: usize = 10;

/// `[env]`: the episode's length, the control period and the speed bound.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PushBallConfig {
    /// Control steps per episode.
    pub episode_steps: usize,
    /// Control period, s (the physics steps at a tenth of it).
    pub control_period: f64,
    /// The pusher's speed bound per axis, m/s.
    pub max_speed: f64,
}

impl Default for PushBallConfig {
    fn default() -> Self {
        Self {
            episode_steps: 60,
            control_period: 0.05,
            max_speed: 0.5,
        }
    }
}

/// A step's statistics: the ball's distance to the goal (the task distance), the gap between
/// the pusher and the ball (per step), and at an episode's end the ball's path length.
#[derive(Debug, Clone)]
pub struct PushBallInfo {
    /// Ball to goal, m.
    pub distance: f64,
    /// Pusher surface to ball surface, m.
    pub gap: f64,
    /// The ball's path length over the episode, m, on its last step.
    pub travel: Option<f64>,
}

impl StepStats for PushBallInfo {
    fn collision(&self) -> bool {
        false
    }
    fn distance(&self) -> Option<f64> {
        Some(self.distance)
    }
    fn scalars(&self) -> Vec<(&'static str, f64)> {
        vec![("pusher_ball_gap", self.gap)]
    }
    fn episode_scalars(&self) -> Vec<(&'static str, f64)> {
        self.travel
            .map(|t| vec![("ball_travel", t)])
            .unwrap_or_default()
    }
}

/// The task.
pub struct PushBall {
    cfg: PushBallConfig,
    world: PhysicsWorld,
    pusher: RigidBodyHandle,
    ball: RigidBodyHandle,
    goal: [f64; 2],
    t: usize,
    travel: f64,
    rng: StdRng,
    spaces: [BoxSpace; 2],
}

fn xy(v: Vector) -> [f64; 2] {
    [f64::from(v.x), f64::from(v.y)]
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

impl PushBall {
    /// The task of `cfg`, its draws seeded by `seed` until a reset gives another.
    pub fn new(cfg: &PushBallConfig, seed: u64) -> Result<Self, String> {
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if cfg.episode_steps == 0 || !positive(cfg.control_period) || !positive(cfg.max_speed) {
            return Err("needs episode_steps >= 1, control_period > 0 and max_speed > 0".into());
        }
        let mut env = Self {
            cfg: cfg.clone(),
            world: PhysicsWorld::new(),
            pusher: RigidBodyHandle::invalid(),
            ball: RigidBodyHandle::invalid(),
            goal: [0.0; 2],
            t: 0,
            travel: 0.0,
            rng: StdRng::seed_from_u64(seed),
            spaces: [
                BoxSpace::symmetric(8, f64::INFINITY),
                BoxSpace::symmetric(2, cfg.max_speed),
            ],
        };
        env.build([0.0, -0.3], [0.0, 0.0]);
        Ok(env)
    }

    /// A fresh world: the floor, the ball at rest at `ball`, the pusher at `pusher`.
    fn build(&mut self, pusher: [f64; 2], ball: [f64; 2]) {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = (self.cfg.control_period / SUBSTEPS as f64) as f32;
        let floor = world.insert_body(RigidBodyBuilder::fixed());
        let top = ColliderBuilder::cuboid(2.0, 2.0, 0.05)
            .translation(Vector::new(0.0, 0.0, -0.05))
            .friction(0.5);
        world.insert_collider(top, Some(floor));
        let r = BALL_RADIUS as f32;
        let body = RigidBodyBuilder::dynamic()
            .translation(Vector::new(ball[0] as f32, ball[1] as f32, r))
            .linear_damping(4.0)
            .angular_damping(4.0)
            .can_sleep(false);
        let collider = ColliderBuilder::ball(r)
            .mass(0.1)
            .friction(0.5)
            .restitution(0.0);
        self.ball = world.insert(body, collider).0;
        // A vertical cylinder (rapier's runs along y: a quarter turn about x stands it up) whose
        // side meets the ball at its equator; it floats clear of the floor.
        let body = RigidBodyBuilder::kinematic_velocity_based().translation(Vector::new(
            pusher[0] as f32,
            pusher[1] as f32,
            r,
        ));
        let collider = ColliderBuilder::cylinder(0.04, PUSHER_RADIUS as f32)
            .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0))
            .friction(0.2)
            .restitution(0.0);
        self.pusher = world.insert(body, collider).0;
        self.world = world;
    }

    fn observation(&self) -> Vec<f64> {
        let p = xy(self.world.bodies[self.pusher].translation());
        let b = xy(self.world.bodies[self.ball].translation());
        let v = xy(self.world.bodies[self.ball].linvel());
        vec![
            p[0],
            p[1],
            b[0],
            b[1],
            v[0],
            v[1],
            self.goal[0],
            self.goal[1],
        ]
    }
}

impl Env for PushBall {
    type Info = PushBallInfo;

    fn observation_space(&self) -> &BoxSpace {
        &self.spaces[0]
    }

    fn action_space(&self) -> &BoxSpace {
        &self.spaces[1]
    }

    fn spec(&self) -> EnvSpec {
        EnvSpec {
            control_period: Some(self.cfg.control_period),
            max_episode_steps: Some(self.cfg.episode_steps),
        }
    }

    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        if let Some(seed) = seed {
            self.rng = StdRng::seed_from_u64(seed);
        }
        let mut u = |lo: f64, hi: f64| self.rng.random_range(lo..hi);
        let (pusher, ball) = ([u(-0.3, 0.3), -0.35], [u(-0.15, 0.15), u(-0.1, 0.05)]);
        self.goal = [u(-0.25, 0.25), 0.3];
        self.build(pusher, ball);
        (self.t, self.travel) = (0, 0.0);
        self.observation()
    }

    fn step(&mut self, action: &[f64]) -> Result<Step<PushBallInfo>, ActionError> {
        self.spaces[1].check(action)?;
        if self.t >= self.cfg.episode_steps {
            return Err(ActionError::NeedsReset);
        }
        let v = [
            self.spaces[1].clip(0, action[0]),
            self.spaces[1].clip(1, action[1]),
        ];
        self.world.bodies[self.pusher].set_linvel(Vector::new(v[0] as f32, v[1] as f32, 0.0), true);
        for _ in 0..SUBSTEPS {
            let before = xy(self.world.bodies[self.ball].translation());
            self.world.step();
            self.travel += dist(before, xy(self.world.bodies[self.ball].translation()));
        }
        self.t += 1;
        let obs = self.observation();
        let (p, b) = ([obs[0], obs[1]], [obs[2], obs[3]]);
        let distance = dist(b, self.goal);
        let gap = dist(p, b) - BALL_RADIUS - PUSHER_RADIUS;
        let truncated = self.t == self.cfg.episode_steps;
        Ok(Step {
            obs,
            reward: -distance - 0.2 * gap.max(0.0),
            terminated: false,
            truncated,
            info: PushBallInfo {
                distance,
                gap,
                travel: truncated.then_some(self.travel),
            },
        })
    }
}
