//! The paper's puck-hitting task on rapier3d: an end effector driven by a Cartesian velocity
//! pushes a puck across a rimmed table towards a target.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rapier3d::prelude::*;

use crate::config::{EnvConfig, EnvConfigError};
use crate::environment::{Env, Step};
use crate::error::ActionError;
use crate::space::BoxSpace;

/// Observation dimension: x_ee, x_puck, x_ee - x_puck, v_puck, v_ee, x_target.
pub const OBS_DIM: usize = 18;
/// Action dimension: the end-effector Cartesian velocity.
pub const ACT_DIM: usize = 3;

/// Where each block of the 18-D observation starts (paper's order, three entries each).
pub mod obs_index {
    /// End-effector position x_ee.
    pub const EE_POS: usize = 0;
    /// Puck position x_puck.
    pub const PUCK_POS: usize = 3;
    /// Relative position r_p-ee = x_ee - x_puck.
    pub const EE_MINUS_PUCK: usize = 6;
    /// Puck velocity v_puck.
    pub const PUCK_VEL: usize = 9;
    /// End-effector velocity v_ee (realised over the last control period).
    pub const EE_VEL: usize = 12;
    /// Target position x_target (at the puck centre's height).
    pub const TARGET: usize = 15;
}

/// Diagnostics of one PuckHit step: the reward's named terms and the collision flag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PuckHitInfo {
    /// Distance term, -distance_weight ||x_puck - x_target||^2.
    pub reward_distance: f64,
    /// Table term r_T: -table_penalty on a contact step, else 0.
    pub reward_table: f64,
    /// The end effector touched the table during this control step.
    pub table_collision: bool,
    /// ||x_puck - x_target|| after the step (m).
    pub puck_target_distance: f64,
}

impl PuckHitInfo {
    /// The reward terms by name; they sum to the step's reward.
    pub fn reward_terms(&self) -> [(&'static str, f64); 2] {
        [
            ("distance", self.reward_distance),
            ("table", self.reward_table),
        ]
    }
}

/// The end effector as a point that integrates its commanded velocity inside the workspace box.
///
/// This is the seam where a simulated arm tracking the Cartesian command will plug in: the env only
/// asks it for the next position and whether it touched the table.
#[derive(Debug, Clone, Copy)]
struct PointEndEffector {
    position: Vector,
    /// Lowest and highest allowed centre: the table surface plus the radius, and the workspace top.
    lo: Vector,
    hi: Vector,
    /// Height of the centre at or below which the sphere touches the table.
    contact_height: f32,
}

impl PointEndEffector {
    fn new(cfg: &EnvConfig, position: Vector) -> Self {
        let [rx, ry] = cfg.ee_reach();
        let radius = cfg.ee_radius as f32;
        Self {
            position,
            lo: Vector::new(-rx as f32, -ry as f32, radius),
            hi: Vector::new(rx as f32, ry as f32, cfg.ee_max_height as f32),
            contact_height: radius + cfg.table_contact_tolerance as f32,
        }
    }

    /// Moves by `velocity * dt`, stopped by the table, the workspace walls and the top of the
    /// puck (centre `puck`, top face at `puck_top`, radius `puck_radius`); returns whether the
    /// sphere touches the table afterwards.
    ///
    /// The puck's height is locked, so a sphere descending onto it cannot push it into the table:
    /// rapier resolved that penetration through the contact's small horizontal component and
    /// launched the puck at thousands of m/s. The sphere rests on the puck's top face and rounded
    /// edge instead (as on a puck pressed against the table), and pushes it from the side.
    fn advance(
        &mut self,
        velocity: Vector,
        dt: f32,
        puck: Vector,
        puck_top: f32,
        puck_radius: f32,
        radius: f32,
    ) -> bool {
        let mut p = (self.position + velocity * dt).clamp(self.lo, self.hi);
        let rho = ((p.x - puck.x).powi(2) + (p.y - puck.y).powi(2)).sqrt();
        let over_edge = (rho - puck_radius).max(0.0);
        if over_edge < radius {
            let rest = puck_top + (radius * radius - over_edge * over_edge).sqrt();
            p.z = p.z.max(rest.min(self.hi.z));
        }
        self.position = p;
        self.position.z <= self.contact_height
    }
}

const TABLE_GROUP: Group = Group::GROUP_1;
const RIM_GROUP: Group = Group::GROUP_2;
const PUCK_GROUP: Group = Group::GROUP_3;
const EE_GROUP: Group = Group::GROUP_4;

/// The puck-hitting environment (paper: "Prior Based Policies for RL").
///
/// The table surface is z = 0. The puck slides in the plane (its height is fixed, its spin free);
/// sliding friction and air drag act on it as configured, rims bounce it with the configured
/// restitution, and continuous collision detection keeps it from tunnelling. The end effector is a
/// kinematic sphere: it follows the clipped velocity command, cannot enter the table or leave the
/// workspace, and pushes the puck through rapier contacts.
pub struct PuckHit {
    cfg: EnvConfig,
    world: PhysicsWorld,
    puck: RigidBodyHandle,
    ee_body: RigidBodyHandle,
    ee: PointEndEffector,
    ee_velocity: Vector,
    target: [f64; 3],
    rng: StdRng,
    t: usize,
    obs_space: BoxSpace,
    act_space: BoxSpace,
}

impl std::fmt::Debug for PuckHit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PuckHit")
            .field("t", &self.t)
            .field("ee", &self.ee_position())
            .field("puck", &self.puck_position())
            .field("target", &self.target)
            .finish_non_exhaustive()
    }
}

impl PuckHit {
    /// A validated env, reset with `seed`.
    pub fn new(cfg: EnvConfig, seed: u64) -> Result<Self, EnvConfigError> {
        cfg.validate()?;
        let obs_space = BoxSpace::symmetric(OBS_DIM, f64::INFINITY);
        let act_space = BoxSpace::symmetric(ACT_DIM, cfg.ee_max_speed);
        let ee = PointEndEffector::new(&cfg, Vector::new(0.0, 0.0, cfg.ee_max_height as f32));
        let mut env = Self {
            world: PhysicsWorld::new(),
            puck: RigidBodyHandle::invalid(),
            ee_body: RigidBodyHandle::invalid(),
            ee,
            ee_velocity: Vector::ZERO,
            target: [0.0; 3],
            rng: StdRng::seed_from_u64(seed),
            t: 0,
            obs_space,
            act_space,
            cfg,
        };
        env.reset(Some(seed));
        Ok(env)
    }

    /// The configuration this env runs.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    /// Control steps taken in the current episode.
    pub fn elapsed_steps(&self) -> usize {
        self.t
    }

    /// Puck centre (m).
    pub fn puck_position(&self) -> [f64; 3] {
        to_f64(self.world.bodies[self.puck].translation())
    }

    /// Puck velocity (m/s).
    pub fn puck_velocity(&self) -> [f64; 3] {
        to_f64(self.world.bodies[self.puck].linvel())
    }

    /// End-effector centre (m).
    pub fn ee_position(&self) -> [f64; 3] {
        to_f64(self.ee.position)
    }

    /// End-effector velocity realised over the last control period (m/s).
    pub fn ee_velocity(&self) -> [f64; 3] {
        to_f64(self.ee_velocity)
    }

    /// Target position (m), at the height of the puck centre.
    pub fn target(&self) -> [f64; 3] {
        self.target
    }

    /// Places the puck at `(x, y)` with planar velocity `(vx, vy)`, for scripted scenarios.
    /// The position is clamped to the reachable surface.
    pub fn set_puck(&mut self, position: [f64; 2], velocity: [f64; 2]) {
        let [rx, ry] = self.cfg.puck_reach();
        let z = 0.5 * self.cfg.puck_height;
        let body = &mut self.world.bodies[self.puck];
        body.set_translation(
            Vector::new(
                position[0].clamp(-rx, rx) as f32,
                position[1].clamp(-ry, ry) as f32,
                z as f32,
            ),
            true,
        );
        body.set_linvel(
            Vector::new(velocity[0] as f32, velocity[1] as f32, 0.0),
            true,
        );
        body.set_angvel(Vector::ZERO, true);
    }

    /// Places the end effector at `position` (clamped to the workspace), at rest.
    pub fn set_ee(&mut self, position: [f64; 3]) {
        let p = Vector::new(position[0] as f32, position[1] as f32, position[2] as f32);
        self.ee.position = p.clamp(self.ee.lo, self.ee.hi);
        self.ee_velocity = Vector::ZERO;
        self.world.bodies[self.ee_body].set_translation(self.ee.position, true);
    }

    /// Builds the scene from scratch, so that a reset never depends on what happened before.
    fn build_world(&mut self, ee_start: Vector, puck_start: [f64; 2]) {
        let cfg = &self.cfg;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO; // the puck is planar; its sliding friction is applied below
        world.integration_parameters.dt = cfg.sim_dt as f32;
        world.integration_parameters.num_solver_iterations = cfg.solver_iterations;
        world.integration_parameters.normalized_prediction_distance =
            cfg.contact_prediction_distance as f32; // length_unit is 1 m
        // Recycled manifolds kept a far-away empty manifold while the puck closed 3 cm per step
        // onto a rim: it sank 6 mm at 8 m/s. Fresh manifolds every step cost little here.
        world.integration_parameters.contact_recycling = false;

        let (hl, hw) = (0.5 * cfg.table_length as f32, 0.5 * cfg.table_width as f32);
        let thickness = cfg.table_thickness as f32;
        let table = world.insert_body(RigidBodyBuilder::fixed());
        let top = ColliderBuilder::cuboid(hl, hw, 0.5 * thickness)
            .translation(Vector::new(0.0, 0.0, -0.5 * thickness))
            .collision_groups(InteractionGroups::new(
                TABLE_GROUP,
                Group::NONE,
                InteractionTestMode::And,
            ));
        world.insert_collider(top, Some(table));

        let (rim_w, rim_h) = (cfg.rim_width as f32, cfg.rim_height as f32);
        let rim_groups = InteractionGroups::new(RIM_GROUP, PUCK_GROUP, InteractionTestMode::And);
        // Long rims along x (at y = ±hw) cover the corners; short rims sit between them.
        let rims = [
            (
                hl + rim_w,
                0.5 * rim_w,
                Vector::new(0.0, hw + 0.5 * rim_w, 0.5 * rim_h),
            ),
            (
                hl + rim_w,
                0.5 * rim_w,
                Vector::new(0.0, -hw - 0.5 * rim_w, 0.5 * rim_h),
            ),
            (
                0.5 * rim_w,
                hw,
                Vector::new(hl + 0.5 * rim_w, 0.0, 0.5 * rim_h),
            ),
            (
                0.5 * rim_w,
                hw,
                Vector::new(-hl - 0.5 * rim_w, 0.0, 0.5 * rim_h),
            ),
        ];
        for (hx, hy, centre) in rims {
            let rim = ColliderBuilder::cuboid(hx, hy, 0.5 * rim_h)
                .translation(centre)
                .restitution(cfg.rim_restitution as f32)
                .restitution_combine_rule(CoefficientCombineRule::Max)
                .friction(cfg.rim_friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .collision_groups(rim_groups);
            world.insert_collider(rim, Some(table));
        }

        let puck_body = RigidBodyBuilder::dynamic()
            .translation(Vector::new(
                puck_start[0] as f32,
                puck_start[1] as f32,
                0.5 * cfg.puck_height as f32,
            ))
            .enabled_translations(true, true, false)
            .enabled_rotations(false, false, true)
            .linear_damping(cfg.puck_linear_damping as f32)
            .angular_damping(cfg.puck_angular_damping as f32)
            .can_sleep(false)
            .ccd_enabled(true);
        // Two colliders share the puck body. Against the striker, a cylinder (rapier's run along
        // y: a quarter turn about x stands it on the table) carries the mass. Against the rims, a
        // massless ball of the same radius at the same centre: the rims are vertical walls taller
        // than the puck, so its planar contacts are exactly the cylinder's, and parry's
        // cylinder–cuboid contact misses fast approaches (the puck passed through a rim at 3.7 m/s).
        // Rapier's CCD skips a ball that moves less than half its diameter per step, so the
        // speculative contact distance (`contact_prediction_distance`) catches those hits.
        let puck_collider =
            ColliderBuilder::cylinder(0.5 * cfg.puck_height as f32, cfg.puck_radius as f32)
                .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0))
                .mass(cfg.puck_mass as f32)
                .restitution(0.0)
                .friction(1.0)
                .collision_groups(InteractionGroups::new(
                    PUCK_GROUP,
                    EE_GROUP,
                    InteractionTestMode::And,
                ));
        let puck_rim_collider = ColliderBuilder::ball(cfg.puck_radius as f32)
            .density(0.0)
            .restitution(0.0)
            .friction(1.0)
            .collision_groups(InteractionGroups::new(
                PUCK_GROUP,
                RIM_GROUP,
                InteractionTestMode::And,
            ));
        let (puck, _) = world.insert(puck_body, puck_rim_collider);
        world.insert_collider(puck_collider, Some(puck));

        let ee_body = RigidBodyBuilder::kinematic_position_based().translation(ee_start);
        let ee_collider = ColliderBuilder::ball(cfg.ee_radius as f32)
            .restitution(cfg.ee_restitution as f32)
            .restitution_combine_rule(CoefficientCombineRule::Max)
            .friction(cfg.ee_friction as f32)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(InteractionGroups::new(
                EE_GROUP,
                PUCK_GROUP,
                InteractionTestMode::And,
            ));
        let (ee_body, _) = world.insert(ee_body, ee_collider);

        self.world = world;
        self.puck = puck;
        self.ee_body = ee_body;
        self.ee = PointEndEffector::new(cfg, ee_start);
        self.ee_velocity = Vector::ZERO;
    }

    /// Guards against solver artefacts (rare: the sphere pressing the height-locked puck from
    /// above has kicked it through a rim): the puck's planar speed is capped at `puck_max_speed`
    /// (a 2 m/s end effector gives it at most ~(1 + e) times that), and a puck centre found past
    /// a rim's inner face is put back on it with its normal velocity reflected at the rim
    /// restitution, as a rim bounce would leave it.
    fn guard_puck(&mut self) {
        let cap = self.cfg.puck_max_speed as f32;
        let [rx, ry] = self.cfg.puck_reach();
        let (rx, ry) = (rx as f32, ry as f32);
        let e = self.cfg.rim_restitution as f32;
        let body = &mut self.world.bodies[self.puck];
        let mut v = body.linvel();
        let speed = v.length();
        if speed > cap {
            v *= cap / speed;
        }
        let mut p = body.translation();
        let moved = p.x.abs() > rx || p.y.abs() > ry;
        if p.x.abs() > rx {
            p.x = p.x.clamp(-rx, rx);
            if v.x * p.x > 0.0 {
                v.x *= -e;
            }
        }
        if p.y.abs() > ry {
            p.y = p.y.clamp(-ry, ry);
            if v.y * p.y > 0.0 {
                v.y *= -e;
            }
        }
        if moved {
            body.set_translation(p, true);
        }
        if moved || speed > cap {
            body.set_linvel(v, true);
        }
    }

    /// Coulomb sliding friction on the surface over one physics step: the planar speed drops by
    /// mu * g * dt, never below zero.
    fn apply_table_friction(&mut self) {
        let decel = (self.cfg.puck_table_friction * self.cfg.gravity * self.cfg.sim_dt) as f32;
        if decel == 0.0 {
            return;
        }
        let body = &mut self.world.bodies[self.puck];
        let v = body.linvel();
        let speed = v.length();
        if speed > 0.0 {
            let scale = (speed - decel).max(0.0) / speed;
            body.set_linvel(v * scale, true);
        }
    }

    fn observation(&self) -> Vec<f64> {
        let ee = self.ee_position();
        let puck = self.puck_position();
        let mut obs = Vec::with_capacity(OBS_DIM);
        obs.extend_from_slice(&ee);
        obs.extend_from_slice(&puck);
        obs.extend((0..3).map(|i| ee[i] - puck[i]));
        obs.extend_from_slice(&self.puck_velocity());
        obs.extend_from_slice(&self.ee_velocity());
        obs.extend_from_slice(&self.target);
        obs
    }
}

fn to_f64(v: Vector) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}

fn sample(rng: &mut StdRng, [lo, hi]: [f64; 2]) -> f64 {
    if lo == hi {
        lo
    } else {
        rng.random_range(lo..hi)
    }
}

impl Env for PuckHit {
    type Info = PuckHitInfo;

    fn observation_space(&self) -> &BoxSpace {
        &self.obs_space
    }

    fn action_space(&self) -> &BoxSpace {
        &self.act_space
    }

    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        if let Some(seed) = seed {
            self.rng = StdRng::seed_from_u64(seed);
        }
        let cfg = &self.cfg;
        let (ee_start, puck_start, target) = (cfg.ee_start, cfg.puck_start, cfg.target);
        let rng = &mut self.rng;
        let ee = Vector::new(
            sample(rng, ee_start.x) as f32,
            sample(rng, ee_start.y) as f32,
            sample(rng, ee_start.z) as f32,
        );
        let puck = [sample(rng, puck_start.x), sample(rng, puck_start.y)];
        // Stored at f32 precision, like every other position in the observation.
        let puck_z = (0.5 * self.cfg.puck_height) as f32 as f64;
        self.target = [
            sample(rng, target.x) as f32 as f64,
            sample(rng, target.y) as f32 as f64,
            puck_z,
        ];
        self.build_world(ee, puck);
        self.t = 0;
        self.observation()
    }

    fn step(&mut self, action: &[f64]) -> Result<Step<PuckHitInfo>, ActionError> {
        self.act_space.check(action)?;
        if self.t >= self.cfg.episode_steps {
            return Err(ActionError::NeedsReset);
        }
        let command = Vector::new(
            self.act_space.clip(0, action[0]) as f32,
            self.act_space.clip(1, action[1]) as f32,
            self.act_space.clip(2, action[2]) as f32,
        );
        let start = self.ee.position;
        let dt = self.cfg.sim_dt as f32;
        let mut touched = false;
        let (puck_top, puck_radius, radius) = (
            self.cfg.puck_height as f32,
            self.cfg.puck_radius as f32,
            self.cfg.ee_radius as f32,
        );
        for _ in 0..self.cfg.substeps() {
            let puck = self.world.bodies[self.puck].translation();
            touched |= self
                .ee
                .advance(command, dt, puck, puck_top, puck_radius, radius);
            self.world.bodies[self.ee_body].set_next_kinematic_translation(self.ee.position);
            self.apply_table_friction();
            self.world.step();
            self.guard_puck();
        }
        self.ee_velocity = (self.ee.position - start) / self.cfg.ctrl_dt as f32;
        self.t += 1;

        let puck = self.puck_position();
        let d2: f64 = (0..3).map(|i| (puck[i] - self.target[i]).powi(2)).sum();
        let info = PuckHitInfo {
            reward_distance: -self.cfg.distance_weight * d2,
            reward_table: if touched {
                -self.cfg.table_penalty
            } else {
                0.0
            },
            table_collision: touched,
            puck_target_distance: d2.sqrt(),
        };
        Ok(Step {
            obs: self.observation(),
            reward: info.reward_distance + info.reward_table,
            terminated: false,
            truncated: self.t >= self.cfg.episode_steps,
            info,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_actions_leave_the_state_unchanged() {
        let mut env = PuckHit::new(EnvConfig::default(), 3).unwrap();
        env.step(&[0.5, 0.0, -0.1]).unwrap();
        let before = env.observation();
        let t = env.elapsed_steps();
        for bad in [
            vec![f64::NAN, 0.0, 0.0],
            vec![0.0, f64::INFINITY, 0.0],
            vec![0.0, 0.0, f64::NEG_INFINITY],
            vec![0.0, 0.0],
            vec![0.0; 4],
        ] {
            assert!(env.step(&bad).is_err(), "{bad:?} accepted");
        }
        assert_eq!(env.observation(), before);
        assert_eq!(env.elapsed_steps(), t);
    }

    #[test]
    fn episode_truncates_at_the_limit_then_needs_reset() {
        let cfg = EnvConfig {
            episode_steps: 5,
            ..EnvConfig::default()
        };
        let mut env = PuckHit::new(cfg, 0).unwrap();
        for k in 1..=5 {
            let step = env.step(&[0.0; 3]).unwrap();
            assert!(!step.terminated);
            assert_eq!(step.truncated, k == 5);
        }
        assert_eq!(env.step(&[0.0; 3]), Err(ActionError::NeedsReset));
        env.reset(None);
        assert!(env.step(&[0.0; 3]).is_ok());
    }

    #[test]
    fn actions_are_clipped_to_the_speed_bound() {
        let mut env = PuckHit::new(EnvConfig::default(), 1).unwrap();
        env.set_ee([0.0, 0.0, 0.2]);
        let step = env.step(&[100.0, -100.0, 0.0]).unwrap();
        let v = &step.obs[obs_index::EE_VEL..obs_index::EE_VEL + 3];
        assert!(
            (v[0] - 2.0).abs() < 1e-4 && (v[1] + 2.0).abs() < 1e-4,
            "{v:?}"
        );
    }
}
