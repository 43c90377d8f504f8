//! The paper's puck-hitting task on rapier3d: an end effector driven by a Cartesian velocity
//! pushes a puck across a rimmed table towards a target.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rapier3d::prelude::*;

use nalgebra::Vector3;

use crate::{ActionError, BoxSpace, Env, EnvConfigError, Step};

use crate::puck_hit::config::{EnvConfig, Robot, TableRule};
use crate::puck_hit::iiwa;
use crate::puck_hit::scene::{
    Driver, MalletOnTable, PointEndEffector, insert_puck, insert_robot, insert_table, new_world,
    to_f64,
};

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
    /// End-effector velocity v_ee: the striker's displacement over the last control period
    /// divided by the period.
    pub const EE_VEL: usize = 12;
    /// Target position x_target (at the puck centre's height).
    pub const TARGET: usize = 15;
}

/// Diagnostics of one PuckHit step: the reward's named terms and which bodies touched the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PuckHitInfo {
    /// Distance term, -distance_weight ||x_puck - x_target||^2.
    pub reward_distance: f64,
    /// Table term r_T: -table_penalty on a collision step, else 0.
    pub reward_table: f64,
    /// A table collision in the sense of r_T: the striker touched the table top during this
    /// control step, by rapier's contacts or, with `env.table_rule = "position"`, its lowest
    /// point's height after it (with `env.penalise_links`, also any arm link).
    pub table_collision: bool,
    /// The striker (the end effector) touched the table top during this control step.
    pub striker_contact: bool,
    /// Bit i − 1 set: arm link i (1..=7, link 7 with the striker rod) touched the table top
    /// during this control step; always 0 for the point robot.
    pub link_contacts: u8,
    /// ||x_puck - x_target|| after the step (m).
    pub puck_target_distance: f64,
    /// The step's reward had the puck stayed at rest where the episode started (or where
    /// [`PuckHit::set_puck`] last put it) and the table been left alone:
    /// -distance_weight ||x_puck(0) - x_target||^2. Its sum over an episode is the
    /// untouched-puck return of that episode's own start.
    pub untouched_reward: f64,
    /// The iiwa's largest |q̇_i| / its speed limit and |q_i| / its position limit over its
    /// joints, read after each physics step of this control step (KUKA's limits,
    /// [`iiwa::velocity_limits`], [`iiwa::position_limits`]); `None` for the point robot.
    pub joint_limit_ratios: Option<[f64; 2]>,
}

impl PuckHitInfo {
    /// The reward terms by name; they sum to the step's reward.
    pub fn reward_terms(&self) -> [(&'static str, f64); 2] {
        [
            ("distance", self.reward_distance),
            ("table", self.reward_table),
        ]
    }

    /// An arm link touched the table top during this control step.
    pub fn link_collision(&self) -> bool {
        self.link_contacts != 0
    }

    /// The names of the bodies that touched the table top: `striker`, `link_1` .. `link_7`.
    pub fn touching(&self) -> Vec<&'static str> {
        const LINKS: [&str; 7] = [
            "link_1", "link_2", "link_3", "link_4", "link_5", "link_6", "link_7",
        ];
        let mut names = Vec::new();
        if self.striker_contact {
            names.push("striker");
        }
        names.extend(
            LINKS
                .iter()
                .enumerate()
                .filter(|(i, _)| self.link_contacts & (1 << i) != 0)
                .map(|(_, n)| *n),
        );
        names
    }
}

/// The puck-hitting environment (paper: "Prior Based Policies for RL").
///
/// The table surface is z = 0, its top a collider; rims bound it. The puck is a dynamic cylinder
/// resting on the table under gravity: its sliding friction and its bounces come from rapier's
/// contact model (the configured friction and restitution coefficients), continuous collision
/// detection keeps it from tunnelling. The end effector is, by `env.robot`, the mallet of
/// a simulated KUKA LBR iiwa 14 (the default: the arm tracks the velocity command with its own
/// lag, limits and torques, and any of its bodies can touch the table and the puck) or a
/// kinematic point that follows the clipped command exactly.
pub struct PuckHit {
    cfg: EnvConfig,
    world: PhysicsWorld,
    puck: RigidBodyHandle,
    table_top: ColliderHandle,
    /// The mallet's material against the table top (the iiwa's mallet only).
    mallet_on_table: MalletOnTable,
    driver: Driver,
    ee_velocity: Vector,
    target: [f64; 3],
    /// [`PuckHitInfo::untouched_reward`] of the current episode.
    untouched_reward: f64,
    rng: StdRng,
    t: usize,
    obs_space: BoxSpace,
    act_space: BoxSpace,
}

impl std::fmt::Debug for PuckHit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PuckHit")
            .field("robot", &self.cfg.robot)
            .field("t", &self.t)
            .field("ee", &self.ee_position())
            .field("puck", &self.puck_position())
            .field("target", &self.target)
            .finish_non_exhaustive()
    }
}

impl PuckHit {
    /// A validated env, reset with `seed`. With the iiwa, every corner of `ee_start` must be
    /// reachable with the striker vertical.
    pub fn new(cfg: EnvConfig, seed: u64) -> Result<Self, EnvConfigError> {
        cfg.validate()?;
        let obs_space = BoxSpace::symmetric(OBS_DIM, f64::INFINITY);
        let act_space = BoxSpace::symmetric(ACT_DIM, cfg.ee_max_speed);
        let mut env = Self {
            world: PhysicsWorld::new(),
            puck: RigidBodyHandle::invalid(),
            table_top: ColliderHandle::invalid(),
            mallet_on_table: MalletOnTable::default(),
            driver: Driver::Point {
                ee: PointEndEffector::new(&cfg, Vector::ZERO),
                body: RigidBodyHandle::invalid(),
            },
            ee_velocity: Vector::ZERO,
            target: [0.0; 3],
            untouched_reward: 0.0,
            rng: StdRng::seed_from_u64(seed),
            t: 0,
            obs_space,
            act_space,
            cfg,
        };
        if env.cfg.robot == Robot::Iiwa {
            env.check_reach()?;
        }
        env.reset(Some(seed));
        Ok(env)
    }

    /// Every corner of the end effector's start volume is reachable, striker vertical.
    fn check_reach(&mut self) -> Result<(), EnvConfigError> {
        let v = self.cfg.ee_start;
        self.build_world(
            Vector::new(v.x[0] as f32, v.y[0] as f32, v.z[1] as f32),
            [self.cfg.puck_start.x[0], self.cfg.puck_start.y[0]],
        );
        let Driver::Iiwa(arm) = &self.driver else {
            unreachable!("built for the iiwa")
        };
        for corner in 0..8 {
            let p = Vector3::new(
                v.x[corner & 1],
                v.y[(corner >> 1) & 1],
                v.z[(corner >> 2) & 1],
            );
            if arm.inverse_kinematics(p).is_none() {
                return Err(EnvConfigError {
                    key: "ee_start".into(),
                    reason: format!(
                        "corner ({:.3}, {:.3}, {:.3}) m is out of the iiwa's reach from its base \
                         at {:?} with the striker vertical; move the volume towards the base or \
                         the base (iiwa.base) towards it",
                        p.x, p.y, p.z, self.cfg.iiwa.base
                    ),
                });
            }
        }
        Ok(())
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

    /// The puck's axis (unit): (0, 0, 1) while it lies flat.
    pub fn puck_axis(&self) -> [f64; 3] {
        // rapier's cylinder runs along y; the collider turns it onto z.
        let body = &self.world.bodies[self.puck];
        to_f64(body.rotation() * Vector::Y)
    }

    /// End-effector centre (m).
    pub fn ee_position(&self) -> [f64; 3] {
        to_f64(self.striker_position())
    }

    /// The striker's centre in the world: the point robot's, or the iiwa's striker tip.
    fn striker_position(&self) -> Vector {
        match &self.driver {
            Driver::Point { ee, .. } => ee.position,
            Driver::Iiwa(arm) => arm.striker_position(&self.world),
        }
    }

    /// End-effector velocity (m/s): the striker's displacement over the last control period
    /// divided by the period, on either robot (zero after a reset or a teleport).
    pub fn ee_velocity(&self) -> [f64; 3] {
        to_f64(self.ee_velocity)
    }

    /// Joint angles (rad) of the iiwa; `None` for the point robot.
    pub fn joint_positions(&self) -> Option<[f64; iiwa::DOF]> {
        match &self.driver {
            Driver::Iiwa(arm) => Some(arm.q(&self.world)),
            Driver::Point { .. } => None,
        }
    }

    /// Joint velocities (rad/s) of the iiwa; `None` for the point robot.
    pub fn joint_velocities(&self) -> Option<[f64; iiwa::DOF]> {
        match &self.driver {
            Driver::Iiwa(arm) => Some(arm.qd(&self.world)),
            Driver::Point { .. } => None,
        }
    }

    /// World poses of the iiwa's links 0..=7 as (translation, rotation as a quaternion
    /// [x, y, z, w]); `None` for the point robot.
    pub fn link_poses(&self) -> Option<Vec<([f64; 3], [f64; 4])>> {
        match &self.driver {
            Driver::Iiwa(arm) => Some(
                arm.links
                    .iter()
                    .map(|&h| {
                        let p = self.world.bodies[h].position();
                        let r = p.rotation;
                        (
                            to_f64(p.translation),
                            [r.x as f64, r.y as f64, r.z as f64, r.w as f64],
                        )
                    })
                    .collect(),
            ),
            Driver::Point { .. } => None,
        }
    }

    /// Target position (m), at the height of the puck centre.
    pub fn target(&self) -> [f64; 3] {
        self.target
    }

    /// Places the puck flat on the surface at `(x, y)` with planar velocity `(vx, vy)`, for
    /// scripted scenarios. The position is clamped to the surface inside the rims.
    pub fn set_puck(&mut self, position: [f64; 2], velocity: [f64; 2]) {
        let [rx, ry] = self.cfg.puck_reach();
        let z = 0.5 * self.cfg.puck_height;
        let body = &mut self.world.bodies[self.puck];
        body.set_position(
            Pose::from_translation(Vector::new(
                position[0].clamp(-rx, rx) as f32,
                position[1].clamp(-ry, ry) as f32,
                z as f32,
            )),
            true,
        );
        body.set_linvel(
            Vector::new(velocity[0] as f32, velocity[1] as f32, 0.0),
            true,
        );
        body.set_angvel(Vector::ZERO, true);
        self.untouched_reward = -self.cfg.distance_weight * self.puck_target_d2();
    }

    /// ||x_puck - x_target||^2 of the puck where it is now.
    fn puck_target_d2(&self) -> f64 {
        let (puck, target) = (self.puck_position(), self.target);
        (0..3).map(|i| (puck[i] - target[i]).powi(2)).sum()
    }

    /// Places the end effector at `position`, at rest: the point robot clamped to its
    /// workspace; the iiwa by inverse kinematics from its nominal posture, striker vertical
    /// (where it cannot reach, as close as it gets). Returns the position reached.
    pub fn set_ee(&mut self, position: [f64; 3]) -> [f64; 3] {
        let p = Vector::new(position[0] as f32, position[1] as f32, position[2] as f32);
        match &mut self.driver {
            Driver::Point { ee, body } => {
                ee.position = p.clamp(ee.lo, ee.hi);
                self.world.bodies[*body].set_translation(ee.position, true);
            }
            Driver::Iiwa(arm) => {
                let q = arm.inverse_kinematics_or_closest(Vector3::from(position));
                arm.set_posture(&mut self.world, &q);
            }
        }
        self.ee_velocity = Vector::ZERO;
        self.ee_position()
    }

    /// Puts the iiwa's joints at `q` (rad) at rest, for scripted scenarios; `false` (nothing
    /// done) for the point robot.
    pub fn set_joint_positions(&mut self, q: &[f64; iiwa::DOF]) -> bool {
        let Driver::Iiwa(arm) = &mut self.driver else {
            return false;
        };
        arm.set_posture(&mut self.world, q);
        self.ee_velocity = Vector::ZERO;
        true
    }

    /// Builds the scene from scratch, so that a reset never depends on what happened before:
    /// the world, then the table, the puck and the robot, in that order (the order rapier
    /// hands out handles in, which the bits depend on).
    fn build_world(&mut self, ee_start: Vector, puck_start: [f64; 2]) {
        let cfg = &self.cfg;
        let mut world = new_world(cfg);
        let table_top = insert_table(&mut world, cfg);
        let puck = insert_puck(&mut world, cfg, puck_start);
        let driver = insert_robot(&mut world, cfg, ee_start);
        self.mallet_on_table = MalletOnTable {
            pair: match &driver {
                Driver::Iiwa(arm) => Some((arm.striker, table_top)),
                Driver::Point { .. } => None,
            },
            friction: cfg.ee_table_friction as f32,
            restitution: cfg.ee_table_restitution as f32,
        };
        self.world = world;
        self.puck = puck;
        self.table_top = table_top;
        self.driver = driver;
        self.ee_velocity = Vector::ZERO;
    }

    /// Which bodies touch the table top now: (striker, link bits).
    fn table_contacts(&self) -> (bool, u8) {
        let tol = self.cfg.table_contact_tolerance as f32;
        let Driver::Iiwa(arm) = &self.driver else {
            return (false, 0);
        };
        let (mut striker, mut links) = (false, 0u8);
        for pair in self.world.narrow_phase.contact_pairs_with(self.table_top) {
            let touching = pair
                .manifolds()
                .iter()
                .any(|m| m.points.iter().any(|p| p.dist <= tol));
            if !touching {
                continue;
            }
            let other = if pair.collider1 == self.table_top {
                pair.collider2
            } else {
                pair.collider1
            };
            if other == arm.striker {
                striker = true;
            } else if let Some(&(link, _)) = arm.link_colliders.iter().find(|(_, c)| *c == other) {
                links |= 1 << (link - 1);
            }
        }
        (striker, links)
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
        self.untouched_reward = -self.cfg.distance_weight * self.puck_target_d2();
        self.t = 0;
        self.observation()
    }

    fn bodies(&self) -> Vec<crate::Body> {
        super::scene::bodies(self)
    }

    fn spec(&self) -> crate::EnvSpec {
        crate::EnvSpec {
            control_period: Some(self.cfg.ctrl_dt),
            max_episode_steps: Some(self.cfg.episode_steps),
        }
    }

    fn step(&mut self, action: &[f64]) -> Result<Step<PuckHitInfo>, ActionError> {
        self.act_space.check(action)?;
        if self.t >= self.cfg.episode_steps {
            return Err(ActionError::NeedsReset);
        }
        let command = [0, 1, 2].map(|i| self.act_space.clip(i, action[i]));
        let command_f32 = Vector::new(command[0] as f32, command[1] as f32, command[2] as f32);
        let dt = self.cfg.sim_dt as f32;
        let (puck_height, puck_radius, radius) = (
            self.cfg.puck_height as f32,
            self.cfg.puck_radius as f32,
            self.cfg.ee_radius as f32,
        );
        let (mut striker, mut links) = (false, 0u8);
        let mut joint_limit_ratios = None;
        if let Driver::Iiwa(arm) = &mut self.driver {
            let [rx, ry] = self.cfg.ee_reach();
            let workspace = [
                [-rx, -ry, self.cfg.ee_radius],
                [rx, ry, self.cfg.ee_max_height],
            ];
            arm.command(
                &mut self.world,
                Vector3::from(command),
                self.cfg.ctrl_dt,
                workspace,
            );
        }
        let start = self.striker_position();
        for _ in 0..self.cfg.substeps() {
            if let Driver::Point { ee, body } = &mut self.driver {
                let puck = self.world.bodies[self.puck].translation();
                let top = puck.z + 0.5 * puck_height;
                striker |= ee.advance(command_f32, dt, puck, top, puck_radius, radius);
                self.world.bodies[*body].set_next_kinematic_translation(ee.position);
            }
            self.world.step_with_events(&self.mallet_on_table, &());
            let (s, l) = self.table_contacts();
            striker |= s;
            links |= l;
            if let Driver::Iiwa(arm) = &self.driver {
                let ratios = joint_limit_ratios.get_or_insert([0.0_f64; 2]);
                let (q, qd) = (arm.q(&self.world), arm.qd(&self.world));
                let (angles, speeds) = (iiwa::position_limits(), iiwa::velocity_limits());
                for i in 0..iiwa::DOF {
                    ratios[0] = ratios[0].max(qd[i].abs() / speeds[i]);
                    ratios[1] = ratios[1].max(q[i].abs() / angles[i]);
                }
            }
        }
        self.ee_velocity = (self.striker_position() - start) / self.cfg.ctrl_dt as f32;
        self.t += 1;

        let touch = match self.cfg.table_rule {
            TableRule::Contacts => striker,
            TableRule::Position => {
                self.ee_position()[2] - self.cfg.ee_radius <= self.cfg.table_contact_tolerance
            }
        };
        let collision = touch || (self.cfg.penalise_links && links != 0);
        let d2 = self.puck_target_d2();
        let info = PuckHitInfo {
            reward_distance: -self.cfg.distance_weight * d2,
            reward_table: if collision {
                -self.cfg.table_penalty
            } else {
                0.0
            },
            table_collision: collision,
            striker_contact: striker,
            link_contacts: links,
            puck_target_distance: d2.sqrt(),
            untouched_reward: self.untouched_reward,
            joint_limit_ratios,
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

    /// rapier's table contact alone holds the arm's striker up: the tracking law, given a floor
    /// 5 cm below the table (its landing clamp out of the way), drives the striker down at
    /// 0.2 m/s for 0.5 s from 1 cm above the table, and only the contact stops it (without the
    /// contact it would end 9 cm deep).
    #[test]
    fn the_table_contact_alone_holds_the_striker_up() {
        let cfg = EnvConfig::default();
        let mut env = PuckHit::new(cfg.clone(), 0).unwrap();
        env.reset(Some(0));
        env.set_puck([0.6, 0.4], [0.0, 0.0]);
        env.set_ee([-0.6, 0.0, cfg.ee_radius + 0.01]);
        let [rx, ry] = cfg.ee_reach();
        let below = [[-rx, -ry, -0.05], [rx, ry, cfg.ee_max_height]];
        let (mut contacts, mut lowest) = (0, f64::INFINITY);
        for _ in 0..120 {
            let Driver::Iiwa(arm) = &mut env.driver else {
                panic!("the default robot is the iiwa")
            };
            arm.command(
                &mut env.world,
                Vector3::new(0.0, 0.0, -0.2),
                cfg.ctrl_dt,
                below,
            );
            for _ in 0..cfg.substeps() {
                env.world.step();
                contacts += usize::from(env.table_contacts().0);
            }
            lowest = lowest.min(env.ee_position()[2]);
        }
        let depth = cfg.ee_radius - lowest;
        eprintln!("{contacts} contact substeps, deepest {depth:.5} m");
        assert!(
            contacts > 50,
            "the striker touched the table on {contacts} substeps"
        );
        assert!(depth < 2e-3, "the striker sank {depth} m into the table");
    }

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
        let cfg = EnvConfig {
            robot: Robot::Point,
            ..EnvConfig::default()
        };
        let mut env = PuckHit::new(cfg, 1).unwrap();
        env.set_ee([0.0, 0.0, 0.2]);
        let step = env.step(&[100.0, -100.0, 0.0]).unwrap();
        let v = &step.obs[obs_index::EE_VEL..obs_index::EE_VEL + 3];
        assert!(
            (v[0] - 2.0).abs() < 1e-4 && (v[1] + 2.0).abs() < 1e-4,
            "{v:?}"
        );
    }
}
