//! Every physical and task constant of [`PuckHit`](crate::puck_hit::PuckHit), with its default and source.
//! `validate()` rejects impossible values with an error naming the offending key.

use serde::{Deserialize, Serialize};

use crate::EnvConfigError;

/// An axis-aligned rectangle on the table surface, in table coordinates (metres; origin at the
/// table centre, x along the length towards the opponent, y across).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// `[min, max]` along x (m).
    pub x: [f64; 2],
    /// `[min, max]` along y (m).
    pub y: [f64; 2],
}

/// A box above the table surface: [`Region`] plus a height range measured from the surface.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Volume {
    /// `[min, max]` along x (m).
    pub x: [f64; 2],
    /// `[min, max]` along y (m).
    pub y: [f64; 2],
    /// `[min, max]` height of the end-effector centre above the table surface (m).
    pub z: [f64; 2],
}

/// What drives the end effector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Robot {
    /// The paper's setting: a KUKA LBR iiwa 14 R820 in rapier (reduced-coordinate multibody),
    /// its striker tracking the Cartesian velocity command through damped least squares and
    /// force-limited joint velocity motors ([`IiwaConfig`]).
    #[default]
    Iiwa,
    /// A fast abstraction, not the paper's setting: a kinematic mallet that follows the clipped
    /// command exactly inside the workspace box, stopped by the table at a height threshold.
    Point,
}

impl Robot {
    /// The name used in config files.
    pub fn name(self) -> &'static str {
        match self {
            Robot::Iiwa => "iiwa",
            Robot::Point => "point",
        }
    }
}

/// What counts as the striker touching the table (`env.table_rule`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TableRule {
    /// rapier's contacts of the mallet with the table top during the step.
    #[default]
    Contacts,
    /// The paper's: the end effector's lowest point below the surface plus the tolerance.
    Position,
}

/// The arm and its Cartesian velocity tracking (`[env.iiwa]`; used when `robot = "iiwa"`).
///
/// Each control step maps the commanded striker velocity v to joint velocities by damped least
/// squares on one 5-D task J = [J_p; E J_ω] (the striker's velocity, and the two components of
/// the angular velocity across the tool axis), in units of the joint speed limits S:
/// u = J⁺[v; 0] + J⁺[0; ω] + (I − J⁺J) u₀ with J⁺ = (JS)ᵀ(JSSᵀJᵀ + λ²I)⁻¹, where ω turns the
/// tool axis back to vertical and u₀ pulls the joints towards `nominal_posture`. At the speed
/// limits the posture term gives way first, then the velocity (scaled along itself), the
/// levelling last, so the mallet never tilts for speed. The change of q̇ = S u per step is
/// bounded (`max_joint_acceleration`, and near the speed limits `torque_fraction`), and
/// rapier's joint velocity motors, bounded by KUKA's joint torques, track it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IiwaConfig {
    /// Position of the robot base (m, table coordinates) (default: [-1.15, 0, -0.1]; ours: behind
    /// the table's short edge on the robot's side as in the paper's figure, 0.13 m behind the
    /// rim, its foot 0.1 m below the surface like the PyBullet anchor's).
    pub base: [f64; 3],
    /// Joint angles (rad) the null-space term pulls towards; the posture every reset starts
    /// its inverse kinematics from (default: [0, 0.6, 0, -1.6, 0, 0.94, 0]; ours: the striker
    /// vertical about 0.5 m in front of the base, elbow up).
    pub nominal_posture: [f64; 7],
    /// Damping λ of the least squares (m) (default: 0.02; ours: negligible error in the
    /// workspace, bounded joint speeds at full stretch).
    pub dls_damping: f64,
    /// Gain turning the striker axis towards vertical, rad/s per rad of tilt (default: 10).
    pub orientation_gain: f64,
    /// Gain pulling the joints towards `nominal_posture`, 1/s (default: 0.5).
    pub posture_gain: f64,
    /// Damping of rapier's acceleration-based velocity motors, 1/s: the higher, the stiffer the
    /// tracking, up to the joint torque limits (default: 1e5: rapier softens the motor by a
    /// factor 1 + 1/(d·dt), here 1.0024).
    pub motor_damping: f64,
    /// Largest change of a commanded joint velocity per second, rad/s² (default: 250; ours,
    /// measured with `cargo bench -p env --bench fidelity`: from 250 on, 0.5 m/s steps are
    /// realised within 5 control steps and white-noise commands of σ = 0.1 m/s with a slope
    /// above 0.9; KUKA states no acceleration limit). On its own it does not keep the speed
    /// limits: under ±2 m/s random steps A3 was dragged to 1.6× its limit by the others'
    /// accelerations, hence `torque_fraction`.
    pub max_joint_acceleration: f64,
    /// While some joint moves at `torque_guard` of its speed limit or faster, the commanded
    /// joint velocity change is also scaled down so that the motors can realise it within the
    /// control period: through the arm's inverse dynamics (recursive Newton–Euler on the
    /// simulated links' masses and inertias: gravity, Coriolis and centrifugal torques
    /// included), each joint needs at most this fraction of its torque limit; 0 turns it off
    /// (default: 0.9; ours, measured with `cargo run --release -p env --example
    /// speed_limit_tradeoff`: with `torque_guard` 0.5 and 8 `solver_pgs_iterations` the fastest
    /// joint stays under its limit under ±2 m/s random steps every 1/12 s (0.981×) and the
    /// white-noise slope at σ = 0.3 m/s is 0.51; 0.5 / 0.7 / 0.8 / 1.0 hold the limits too
    /// (0.973× to 0.983×) at slopes of 0.42 / 0.47 / 0.50 / 0.52, so 0.9 is the smallest
    /// fraction that reaches 0.5 and keeps a tenth of each torque for the model's errors; off,
    /// a joint runs to 1.62×. Before the mallet's own table material, `ee_table_friction`, the
    /// table's contacts had let a joint run to 1.18× at 0.5).
    pub torque_fraction: f64,
    /// See `torque_fraction` (default: 0.5; ours: always on, 0, the guard costs the slope 0.07
    /// at σ = 0.3 m/s; below half the speed limits no joint is dragged past them).
    pub torque_guard: f64,
    /// Gauss–Seidel passes over the constraints inside each solver iteration of the world
    /// holding the arm, in place of the env's `solver_pgs_iterations` (default: 8; ours,
    /// measured with `speed_limit_tradeoff`: 4 and 6 passes realise the motors' torques loosely
    /// enough that under the torque guard a joint ran 3 % and 1 % past its speed limit under random
    /// steps; 8 kept every joint inside at no cost in steps/s we could measure).
    pub solver_pgs_iterations: usize,
    /// Deceleration (m/s²) at which the tracking law lets the striker approach the table and
    /// the workspace walls (`ee_reach`, `ee_max_height`): a command towards one is cut to
    /// √(2 a h) at a gap h (default: 2; ours, measured like `max_joint_acceleration`: a 0.5 m/s
    /// descent from 10 cm is followed in full for 5 steps, 0.49 m/s is allowed 6 cm above the
    /// table, and white noise of σ = 0.3 m/s never lands the striker on it; at 3 it lands 9
    /// times in 7 000 steps, at 5 the contacts dragged A7 past its speed limit, measured before
    /// the mallet had its own table material, `ee_table_friction`).
    pub floor_deceleration: f64,
    /// The tracking law commands joint speeds up to this fraction of KUKA's velocity limits
    /// (default: 0.95; ours: contacts and the other joints' accelerations carry a torque-limited
    /// joint a few percent past its command, which must stay inside the hardware limit).
    pub velocity_limit_fraction: f64,
    /// Largest horizontal distance of the striker centre from the base the tracking law lets
    /// it reach, m, braking before it like before the table (default: 0.72; ours: the arm
    /// stretched with the striker vertical reaches ~0.82 m, where the null space has no room
    /// left to keep the tool vertical and the tilted mallet's rim dragged on the table).
    pub max_reach: f64,
    /// Deceleration (m/s²) at which the striker brakes before `max_reach` (default: 10; ours: a
    /// strike can stop within ~10 cm from 1.5 m/s; no contact is involved, unlike the table's
    /// `floor_deceleration`).
    pub reach_deceleration: f64,
}

impl Default for IiwaConfig {
    fn default() -> Self {
        Self {
            base: [-1.15, 0.0, -0.1],
            nominal_posture: [0.0, 0.6, 0.0, -1.6, 0.0, 0.94, 0.0],
            dls_damping: 0.02,
            orientation_gain: 10.0,
            posture_gain: 0.5,
            motor_damping: 1.0e5,
            max_joint_acceleration: 250.0,
            torque_fraction: 0.9,
            torque_guard: 0.5,
            solver_pgs_iterations: 8,
            floor_deceleration: 2.0,
            velocity_limit_fraction: 0.95,
            max_reach: 0.72,
            reach_deceleration: 10.0,
        }
    }
}

/// Configuration of the puck-hitting task (`[env]` in a run config).
///
/// The table surface is the plane z = 0, centred at the origin; the robot stands at x < 0 and the
/// target region is on the far half. Sizes are in metres, masses in kilograms, times in seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    /// What drives the end effector (default: `iiwa`, the paper's setting; `point` is a fast
    /// kinematic abstraction).
    pub robot: Robot,
    /// The arm and its tracking (`[env.iiwa]`).
    pub iiwa: IiwaConfig,
    /// With the iiwa: a contact of any arm link with the table top also counts as a table
    /// collision (r_T) (default: false, the paper's r_T penalises the striker; link contacts are
    /// counted either way).
    pub penalise_links: bool,
    /// What counts as the striker touching the table for r_T: `"contacts"`, rapier's contacts
    /// of the mallet with the table top during the step (default; ours, the simulated touch),
    /// or `"position"`, the paper's definition: the end effector's lowest point (centre −
    /// `ee_radius`) below the surface plus `table_contact_tolerance` after the step. Link
    /// contacts are counted by rapier's contacts either way.
    pub table_rule: TableRule,
    /// Inner length of the playing surface along x (default: 1.96; air-hockey literature, the
    /// standard table of the air-hockey challenge).
    pub table_length: f64,
    /// Inner width of the playing surface along y (default: 1.02; air-hockey literature).
    pub table_width: f64,
    /// Thickness of the table-top slab below the surface (default: 0.05; ours, only its top face
    /// matters).
    pub table_thickness: f64,
    /// Height of the rims above the surface (default: 0.02; ours, above the puck's 4.9 mm).
    pub rim_height: f64,
    /// Thickness of the rims (default: 0.04; ours).
    pub rim_width: f64,
    /// Coefficient of restitution of a puck–rim impact (default: 0.8; ours, within the 0.7–0.9
    /// range the air-hockey literature identifies for rim bounces).
    pub rim_restitution: f64,
    /// Coulomb friction coefficient of the puck sliding along a rim (default: 0.1; ours).
    pub rim_friction: f64,
    /// Puck radius (default: 0.03165; air-hockey literature).
    pub puck_radius: f64,
    /// Puck height (default: 0.0049; air-hockey literature).
    pub puck_height: f64,
    /// Puck mass (default: 0.013; air-hockey literature, a 13 g puck).
    pub puck_mass: f64,
    /// Coulomb friction coefficient of the table surface in rapier's contact model (combined
    /// with the others by taking the smaller; a puck sliding on it decelerates at
    /// `puck_table_friction * gravity`) (default: 0.1; ours, an unpowered table, so that a
    /// 1.5 m/s hit carries the puck about a metre).
    pub puck_table_friction: f64,
    /// Viscous damping of the puck's linear velocity, in 1/s: dv/dt = -c v (default: 0; air drag
    /// on a 13 g puck is ~0.05 v² m/s², small against the table's friction).
    pub puck_linear_damping: f64,
    /// Viscous damping of the puck's spin, in 1/s (default: 0.5; ours).
    pub puck_angular_damping: f64,
    /// Gravitational acceleration, along −z (default: 9.81).
    pub gravity: f64,
    /// Radius of the end effector (default: 0.03; paper's IIWA striker tip). The mallet is a
    /// vertical cylinder of this radius and twice it in height, centred on the end effector: its
    /// lowest point is that of a sphere of this radius (crates/env/src/puck_hit/sim.rs says why not
    /// a sphere).
    pub ee_radius: f64,
    /// Restitution of an end-effector–puck impact (default: 0.5; ours).
    pub ee_restitution: f64,
    /// Friction between end effector and puck (default: 0.2; ours).
    pub ee_friction: f64,
    /// With the iiwa: Coulomb friction of the mallet sliding on the table top, in place of the
    /// combination of `ee_friction` and `puck_table_friction` (default: 0.02; ours, a felt-padded
    /// mallet gliding on a smooth table, measured with `cargo run --release -p env --example
    /// joints_under_contact`: the table's friction turns the wrist; with the mallet pressed
    /// down as it slides, the puck's 0.1 (with restitution 0.5) dragged A7 to 1.80× and A5 to
    /// 1.27× their speed limits, 0.05 A7 to 1.23×; at 0.02 every joint stays inside, the
    /// fastest A4 at 0.98×. The point robot's mallet never touches the table.)
    pub ee_table_friction: f64,
    /// With the iiwa: restitution of the mallet landing on the table top, in place of
    /// `ee_restitution` (default: 0; ours, a felt pad does not bounce, measured like
    /// `ee_table_friction`: at `ee_restitution`'s 0.5, even without friction, the rebounds
    /// dragged A4, the elbow, to 1.03× its speed limit).
    pub ee_table_restitution: f64,
    /// Bound on each component of the commanded end-effector velocity; actions are clipped to
    /// `[-ee_max_speed, ee_max_speed]` (default: 2.0 m/s; ours, a fast striker).
    pub ee_max_speed: f64,
    /// Highest allowed end-effector centre above the surface (default: 0.3; ours, the
    /// workspace: the point robot is clamped to it, the iiwa's tracking law brakes before it).
    pub ee_max_height: f64,
    /// A contact point between the table top and a body counts as touching when the gap rapier
    /// reports is at most this (m); for the point robot, when the mallet's lowest point is at
    /// most this far above the surface (default: 1e-4; ours).
    pub table_contact_tolerance: f64,
    /// Physics step (default: 1/240; PyBullet's default step, the paper's simulator).
    pub sim_dt: f64,
    /// Control period, a whole multiple of `sim_dt` (default: 1/240; paper's env).
    pub ctrl_dt: f64,
    /// Control steps per episode; the episode is truncated there (default: 1400; paper).
    pub episode_steps: usize,
    /// Weight of the distance term: r_dist = -w ||x_puck - x_target||^2 (default: 1.0; paper).
    pub distance_weight: f64,
    /// Penalty for each control step on which the end effector touches the table: r_T = -p
    /// (default: 1000.0; paper).
    pub table_penalty: f64,
    /// Start volume of the end-effector centre (default: x ∈ [-0.65, -0.55], y ∈ [-0.2, 0.2],
    /// z ∈ [0.05, 0.15]; ours, the robot's side, inside the iiwa's comfortable reach with the
    /// striker vertical: 0.45 to 0.62 m from the base).
    pub ee_start: Volume,
    /// Start region of the puck centre (default: x ∈ [-0.5, -0.4], y ∈ [-0.15, 0.15]; ours: the
    /// striker reaches behind and through it, at most 0.72 m from the base).
    pub puck_start: Region,
    /// Region the target is drawn from (default: x ∈ [0.4, 0.8], y ∈ [-0.35, 0.35]; ours, the far
    /// half).
    pub target: Region,
    /// Solver iterations of rapier per physics step, each a substep that also rebuilds the arm's
    /// mass matrix (default: 1; ours: rapier's default of 4 ran the iiwa scene at 24 700
    /// steps/s, 2 at 41 700, 1 with `solver_pgs_iterations = 4` at 61 500, and every physics
    /// test in crates/env/tests passes there; docs/benchmarks.md).
    pub solver_iterations: usize,
    /// Gauss–Seidel passes over the constraints inside each solver iteration with the point
    /// robot (default: 4; ours: rapier's default of 1 with one solver iteration let a
    /// torque-limited joint run 4 % past its velocity limit, 2 still 0.4 %). The iiwa uses
    /// `iiwa.solver_pgs_iterations` instead.
    pub solver_pgs_iterations: usize,
    /// Gap below which rapier creates a (speculative) contact (default: 0.05; ours: above the
    /// 4.2 cm a 10 m/s puck travels in one 1/240 s step, so a rim hit is resolved before the puck
    /// sinks in; rapier's CCD skips a body moving under half its diameter per step, and with
    /// the 2 mm default the puck sank 6 mm into a rim at 8 m/s).
    pub contact_prediction_distance: f64,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            robot: Robot::Iiwa,
            iiwa: IiwaConfig::default(),
            penalise_links: false,
            table_rule: TableRule::Contacts,
            table_length: 1.96,
            table_width: 1.02,
            table_thickness: 0.05,
            rim_height: 0.02,
            rim_width: 0.04,
            rim_restitution: 0.8,
            rim_friction: 0.1,
            puck_radius: 0.03165,
            puck_height: 0.0049,
            puck_mass: 0.013,
            puck_table_friction: 0.1,
            puck_linear_damping: 0.0,
            puck_angular_damping: 0.5,
            gravity: 9.81,
            ee_radius: 0.03,
            ee_restitution: 0.5,
            ee_friction: 0.2,
            ee_table_friction: 0.02,
            ee_table_restitution: 0.0,
            ee_max_speed: 2.0,
            ee_max_height: 0.3,
            table_contact_tolerance: 1e-4,
            sim_dt: 1.0 / 240.0,
            ctrl_dt: 1.0 / 240.0,
            episode_steps: 1400,
            distance_weight: 1.0,
            table_penalty: 1000.0,
            ee_start: Volume {
                x: [-0.65, -0.55],
                y: [-0.2, 0.2],
                z: [0.05, 0.15],
            },
            puck_start: Region {
                x: [-0.5, -0.4],
                y: [-0.15, 0.15],
            },
            target: Region {
                x: [0.4, 0.8],
                y: [-0.35, 0.35],
            },
            solver_iterations: 1,
            solver_pgs_iterations: 4,
            contact_prediction_distance: 0.05,
        }
    }
}

impl EnvConfig {
    /// Physics steps per control step, `ctrl_dt / sim_dt` (validated to be a whole number).
    pub fn substeps(&self) -> usize {
        (self.ctrl_dt / self.sim_dt).round() as usize
    }

    /// Half extents `(x, y)` of the region the puck centre can reach: the surface inside the rims.
    pub fn puck_reach(&self) -> [f64; 2] {
        [
            0.5 * self.table_length - self.puck_radius,
            0.5 * self.table_width - self.puck_radius,
        ]
    }

    /// Half extents `(x, y)` of the region the end-effector centre can reach: it stays a puck
    /// diameter plus 5 mm off every rim, so a puck pinned between the end effector and a rim
    /// always fits and is never squeezed through it (a kinematic body cannot be stopped by the
    /// puck; reaching the rims let it push a pinned puck off the table).
    pub fn ee_reach(&self) -> [f64; 2] {
        let margin = self.ee_radius + 2.0 * self.puck_radius + 0.005;
        [
            0.5 * self.table_length - margin,
            0.5 * self.table_width - margin,
        ]
    }

    /// Each number within its range: the sizes, masses and steps above 0, frictions, dampings
    /// and weights at least 0, restitutions in [0, 1].
    fn validate_ranges(&self) -> Result<(), EnvConfigError> {
        let positive = [
            ("table_length", self.table_length),
            ("table_width", self.table_width),
            ("table_thickness", self.table_thickness),
            ("rim_height", self.rim_height),
            ("rim_width", self.rim_width),
            ("puck_radius", self.puck_radius),
            ("puck_height", self.puck_height),
            ("puck_mass", self.puck_mass),
            ("gravity", self.gravity),
            ("ee_radius", self.ee_radius),
            ("ee_max_speed", self.ee_max_speed),
            ("sim_dt", self.sim_dt),
            ("ctrl_dt", self.ctrl_dt),
            (
                "contact_prediction_distance",
                self.contact_prediction_distance,
            ),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(EnvConfigError::new(
                    field,
                    format!("must be a finite number > 0, got {value}"),
                ));
            }
        }
        let non_negative = [
            ("rim_friction", self.rim_friction),
            ("puck_table_friction", self.puck_table_friction),
            ("puck_linear_damping", self.puck_linear_damping),
            ("puck_angular_damping", self.puck_angular_damping),
            ("ee_friction", self.ee_friction),
            ("ee_table_friction", self.ee_table_friction),
            ("table_contact_tolerance", self.table_contact_tolerance),
            ("distance_weight", self.distance_weight),
            ("table_penalty", self.table_penalty),
        ];
        for (field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(EnvConfigError::new(
                    field,
                    format!("must be a finite number >= 0, got {value}"),
                ));
            }
        }
        for (field, value) in [
            ("rim_restitution", self.rim_restitution),
            ("ee_restitution", self.ee_restitution),
            ("ee_table_restitution", self.ee_table_restitution),
        ] {
            if !(0.0..=1.0).contains(&value) {
                return Err(EnvConfigError::new(
                    field,
                    format!("must lie in [0, 1], got {value}"),
                ));
            }
        }
        Ok(())
    }

    /// Checks that the configuration describes a scene that can be simulated.
    pub fn validate(&self) -> Result<(), EnvConfigError> {
        self.validate_ranges()?;
        if self.rim_height <= self.puck_height {
            return Err(EnvConfigError::new(
                "rim_height",
                format!(
                    "must exceed puck_height ({}) or the puck flies over the rim, got {}",
                    self.puck_height, self.rim_height
                ),
            ));
        }
        let ratio = self.ctrl_dt / self.sim_dt;
        if ratio < 0.5 || (ratio - ratio.round()).abs() > 1e-6 {
            return Err(EnvConfigError::new(
                "ctrl_dt",
                format!(
                    "must be a whole multiple (>= 1) of sim_dt = {}, got {} ({ratio:.4} × sim_dt)",
                    self.sim_dt, self.ctrl_dt
                ),
            ));
        }
        if self.episode_steps == 0 {
            return Err(EnvConfigError::new(
                "episode_steps",
                "must be at least 1, got 0",
            ));
        }
        if self.solver_iterations == 0 {
            return Err(EnvConfigError::new(
                "solver_iterations",
                "must be at least 1, got 0",
            ));
        }
        for (field, n) in [
            ("solver_pgs_iterations", self.solver_pgs_iterations),
            (
                "iiwa.solver_pgs_iterations",
                self.iiwa.solver_pgs_iterations,
            ),
        ] {
            if n == 0 {
                return Err(EnvConfigError::new(field, "must be at least 1, got 0"));
            }
        }
        let [ee_x, ee_y] = self.ee_reach();
        if ee_x <= 0.0 || ee_y <= 0.0 {
            return Err(EnvConfigError::new(
                "ee_radius",
                format!(
                    "the end effector ({}) plus a puck diameter off each rim does not fit on the table",
                    self.ee_radius
                ),
            ));
        }
        let lowest = self.ee_radius + self.table_contact_tolerance;
        if self.ee_max_height <= lowest {
            return Err(EnvConfigError::new(
                "ee_max_height",
                format!(
                    "must exceed ee_radius + table_contact_tolerance = {lowest}, got {}",
                    self.ee_max_height
                ),
            ));
        }
        self.validate_iiwa()?;
        let [puck_x, puck_y] = self.puck_reach();
        check_range("ee_start.x", self.ee_start.x, -ee_x, ee_x)?;
        check_range("ee_start.y", self.ee_start.y, -ee_y, ee_y)?;
        // Starting above the puck's top keeps the mallet from spawning inside the puck.
        let above_puck = self.ee_radius + self.puck_height;
        check_range(
            "ee_start.z",
            self.ee_start.z,
            above_puck,
            self.ee_max_height,
        )?;
        check_range("puck_start.x", self.puck_start.x, -puck_x, puck_x)?;
        check_range("puck_start.y", self.puck_start.y, -puck_y, puck_y)?;
        check_range("target.x", self.target.x, -puck_x, puck_x)?;
        check_range("target.y", self.target.y, -puck_y, puck_y)?;
        Ok(())
    }
}

impl EnvConfig {
    fn validate_iiwa(&self) -> Result<(), EnvConfigError> {
        let iiwa = &self.iiwa;
        if let Some(i) = iiwa.base.iter().position(|v| !v.is_finite()) {
            return Err(EnvConfigError::new(
                format!("iiwa.base[{i}]"),
                format!("must be a finite position (m), got {}", iiwa.base[i]),
            ));
        }
        let arm = arm::kinematics::Arm::kuka_iiwa14();
        for (i, (&q, joint)) in iiwa.nominal_posture.iter().zip(&arm.joints).enumerate() {
            if !(q.is_finite() && q.abs() < joint.limit) {
                return Err(EnvConfigError::new(
                    format!("iiwa.nominal_posture[{i}]"),
                    format!(
                        "must lie inside joint {}'s limits ±{:.4} rad, got {q}",
                        i + 1,
                        joint.limit
                    ),
                ));
            }
        }
        for (field, value) in [
            ("iiwa.dls_damping", iiwa.dls_damping),
            ("iiwa.motor_damping", iiwa.motor_damping),
            ("iiwa.max_joint_acceleration", iiwa.max_joint_acceleration),
            ("iiwa.floor_deceleration", iiwa.floor_deceleration),
            ("iiwa.max_reach", iiwa.max_reach),
            ("iiwa.reach_deceleration", iiwa.reach_deceleration),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(EnvConfigError::new(
                    field,
                    format!("must be a finite number > 0, got {value}"),
                ));
            }
        }
        let fraction = iiwa.velocity_limit_fraction;
        if !(fraction > 0.0 && fraction <= 1.0) {
            return Err(EnvConfigError::new(
                "iiwa.velocity_limit_fraction",
                format!("must lie in (0, 1], got {fraction}"),
            ));
        }
        for (field, value) in [
            ("iiwa.torque_fraction", iiwa.torque_fraction),
            ("iiwa.torque_guard", iiwa.torque_guard),
        ] {
            if !(0.0..=1.0).contains(&value) {
                return Err(EnvConfigError::new(
                    field,
                    format!("must lie in [0, 1] (torque_fraction 0: off), got {value}"),
                ));
            }
        }
        for (field, value) in [
            ("iiwa.orientation_gain", iiwa.orientation_gain),
            ("iiwa.posture_gain", iiwa.posture_gain),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(EnvConfigError::new(
                    field,
                    format!("must be a finite number >= 0, got {value}"),
                ));
            }
        }
        Ok(())
    }
}

/// `range` must be ordered and inside `[lo, hi]`.
fn check_range(field: &str, range: [f64; 2], lo: f64, hi: f64) -> Result<(), EnvConfigError> {
    let [a, b] = range;
    if !(a.is_finite() && b.is_finite() && a <= b) {
        return Err(EnvConfigError::new(
            field,
            format!("must be [min, max] with finite min <= max, got [{a}, {b}]"),
        ));
    }
    if a < lo || b > hi {
        return Err(EnvConfigError::new(
            field,
            format!("[{a}, {b}] leaves the reachable range [{lo:.4}, {hi:.4}] (off the table)"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_has_one_substep() {
        let cfg = EnvConfig::default();
        cfg.validate().unwrap();
        assert_eq!(cfg.substeps(), 1);
        let cfg = EnvConfig {
            sim_dt: 1.0 / 960.0,
            ..EnvConfig::default()
        };
        cfg.validate().unwrap();
        assert_eq!(cfg.substeps(), 4);
    }
}
