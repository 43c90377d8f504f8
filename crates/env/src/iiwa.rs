//! The KUKA LBR iiwa 14 R820 of PuckHit: loaded from `robots/iiwa14.urdf` with `rapier3d-urdf`
//! as a reduced-coordinate multibody, its striker driven in Cartesian velocity by damped least
//! squares and rapier's force-limited joint velocity motors.

use std::sync::OnceLock;

use nalgebra::{SMatrix, Vector3};
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};

use crate::config::{EnvConfig, IiwaConfig};
use crate::kinematics::Arm;

/// The robot description, compiled in so that the env needs no files at run time.
pub const URDF: &str = include_str!("../robots/iiwa14.urdf");
/// Number of joints.
pub const DOF: usize = 7;
/// Flange to mallet centre along the tool axis (m): the URDF's striker rod.
pub const STRIKER_LENGTH: f64 = 0.12;
/// Height of the flange above the origin of `link_7` (m): the URDF's joint a7 to flange.
const FLANGE_IN_LINK_7: f64 = 0.045;

type Jac3 = SMatrix<f64, 3, DOF>;
type Vec7 = SMatrix<f64, DOF, 1>;

/// The parsed URDF and the joint data it carries that rapier's joint does not.
struct Model {
    robot: UrdfRobot,
    /// Joint velocity limits (rad/s) and torque limits (N·m), from the URDF's `<limit>`.
    velocity: [f64; DOF],
    effort: [f64; DOF],
    /// Joint position limits (rad), from the URDF.
    position: [f64; DOF],
}

fn model() -> &'static Model {
    static MODEL: OnceLock<Model> = OnceLock::new();
    MODEL.get_or_init(|| {
        let options = UrdfLoaderOptions {
            make_roots_fixed: true,
            rigid_body_blueprint: RigidBodyBuilder::dynamic().can_sleep(false),
            ..UrdfLoaderOptions::default()
        };
        // The committed URDF is part of the build: failing to parse it is a programmer error.
        let (robot, urdf) = UrdfRobot::from_str(URDF, options, std::path::Path::new("."))
            .expect("robots/iiwa14.urdf parses");
        let joints: Vec<_> = urdf
            .joints
            .iter()
            .filter(|j| j.joint_type == rapier3d_urdf::urdf_rs::JointType::Revolute)
            .collect();
        assert_eq!(joints.len(), DOF, "seven revolute joints");
        Model {
            robot,
            velocity: std::array::from_fn(|i| joints[i].limit.velocity),
            effort: std::array::from_fn(|i| joints[i].limit.effort),
            position: std::array::from_fn(|i| joints[i].limit.upper),
        }
    })
}

/// Joint velocity limits (rad/s) from the URDF (KUKA's spec sheet).
pub fn velocity_limits() -> [f64; DOF] {
    model().velocity
}

/// Joint position limits ±q_max (rad) from the URDF (KUKA's spec sheet).
pub fn position_limits() -> [f64; DOF] {
    model().position
}

/// Joint torque limits (N·m) from the URDF (KUKA's spec sheet).
pub fn effort_limits() -> [f64; DOF] {
    model().effort
}

/// The damped pseudo-inverse Jᵀ(JJᵀ + λ²I)⁻¹ of an R × 7 Jacobian.
fn dls_pinv<const R: usize>(j: &SMatrix<f64, R, DOF>, lambda2: f64) -> SMatrix<f64, DOF, R> {
    let a = j * j.transpose() + SMatrix::<f64, R, R>::identity() * lambda2;
    // J Jᵀ + λ²I is symmetric positive definite for λ > 0.
    j.transpose() * a.try_inverse().expect("damped JJᵀ is invertible")
}

/// The arm inside one rapier world.
#[derive(Debug, Clone)]
pub(crate) struct Iiwa {
    /// Rigid bodies of link_0 (the fixed base) .. link_7 (flange and striker).
    pub links: [RigidBodyHandle; DOF + 1],
    /// Multibody handles of joints a1 .. a7.
    joints: [MultibodyJointHandle; DOF],
    /// Colliders of the links (link index, handle), striker rod included (link 7).
    pub link_colliders: Vec<(usize, ColliderHandle)>,
    /// The mallet at the striker's end: the end effector.
    pub striker: ColliderHandle,
    kin: Arm,
    cfg: IiwaConfig,
    /// Base position in the world.
    base: Vector3<f64>,
    /// The joint velocities last sent to the motors.
    last_command: [f64; DOF],
}

/// What the tracking law computes at a configuration.
struct Tracking {
    /// Striker centre (m, world).
    point: Vector3<f64>,
    /// Tool axis (unit, world): flange towards the striker.
    axis: Vector3<f64>,
    jp: Jac3,
    jw: Jac3,
}

impl Iiwa {
    /// Inserts the arm at the configured base with the joints at `q`, its links' colliders in
    /// `link_groups`, and the mallet collider `striker` centred at the striker rod's end.
    pub fn insert(
        world: &mut PhysicsWorld,
        cfg: &EnvConfig,
        q: &[f64; DOF],
        link_groups: InteractionGroups,
        striker: ColliderBuilder,
    ) -> Self {
        let model = model();
        let mut robot = model.robot.clone();
        let [bx, by, bz] = cfg.iiwa.base;
        robot.append_transform(&Pose::from_translation(Vector::new(
            bx as f32, by as f32, bz as f32,
        )));
        let handles = robot.insert_using_multibody_joints(
            &mut world.bodies,
            &mut world.colliders,
            &mut world.multibody_joints,
            UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
        );
        let links: [RigidBodyHandle; DOF + 1] = std::array::from_fn(|i| handles.links[i].body);
        let joints: [MultibodyJointHandle; DOF] = std::array::from_fn(|i| {
            handles.joints[i]
                .joint
                .expect("a revolute joint of a fixed-root chain is a multibody joint")
        });
        let mut link_colliders = Vec::new();
        for (i, link) in handles.links.iter().enumerate().skip(1) {
            for c in &link.colliders {
                world.colliders[c.handle].set_collision_groups(link_groups);
                link_colliders.push((i, c.handle));
            }
        }
        let tip = (FLANGE_IN_LINK_7 + STRIKER_LENGTH) as f32;
        let striker = world.insert_collider(
            striker.translation(Vector::new(0.0, 0.0, tip)),
            Some(links[DOF]),
        );
        let mut arm = Self {
            links,
            joints,
            link_colliders,
            striker,
            kin: Arm::kuka_iiwa14(),
            cfg: cfg.iiwa.clone(),
            base: Vector3::from(cfg.iiwa.base),
            last_command: [0.0; DOF],
        };
        arm.set_posture(world, q);
        arm
    }

    /// Puts the joints at `q` at rest (a reset, not a step).
    pub fn set_posture(&mut self, world: &mut PhysicsWorld, q: &[f64; DOF]) {
        self.last_command = [0.0; DOF];
        self.set_motors(world, &[0.0; DOF]);
        let (multibody, _) = world
            .multibody_joints
            .get_mut(self.joints[0])
            .expect("the arm is in this world");
        // The first forward kinematics also turns the free root of a new multibody fixed (its
        // rigid body is), dropping its six degrees of freedom.
        multibody.forward_kinematics(&world.bodies, true);
        let mut disp = vec![0.0f32; multibody.ndofs()];
        for (i, &qi) in q.iter().enumerate() {
            let link = multibody.link(i + 1).expect("seven links");
            disp[link.assembly_id()] = qi as f32 - Self::coord(multibody, i + 1);
        }
        multibody.apply_displacements(&disp);
        multibody.generalized_velocity_mut().fill(0.0);
        multibody.forward_kinematics(&world.bodies, true);
        multibody.update_rigid_bodies(&mut world.bodies, true);
    }

    fn coord(multibody: &Multibody, link: usize) -> f32 {
        // A revolute joint frees AngX only: its angle is coordinate 3 (after x, y, z).
        multibody.link(link).expect("seven links").joint.coords()[3]
    }

    /// Joint angles (rad).
    pub fn q(&self, world: &PhysicsWorld) -> [f64; DOF] {
        let (multibody, _) = world
            .multibody_joints
            .get(self.joints[0])
            .expect("the arm is in this world");
        std::array::from_fn(|i| Self::coord(multibody, i + 1) as f64)
    }

    /// Joint velocities (rad/s).
    pub fn qd(&self, world: &PhysicsWorld) -> [f64; DOF] {
        let (multibody, _) = world
            .multibody_joints
            .get(self.joints[0])
            .expect("the arm is in this world");
        std::array::from_fn(|i| {
            let link = multibody.link(i + 1).expect("seven links");
            multibody.joint_velocity(link)[0] as f64
        })
    }

    /// Striker centre (m) and its velocity (m/s), as simulated.
    pub fn striker_state(&self, world: &PhysicsWorld) -> (Vector, Vector) {
        // From the body, whose pose a posture change updates at once (colliders follow at the
        // next step).
        let body = &world.bodies[self.links[DOF]];
        let tip = (FLANGE_IN_LINK_7 + STRIKER_LENGTH) as f32;
        let p = body.position().transform_point(Vector::new(0.0, 0.0, tip));
        (p, body.velocity_at_point(p))
    }

    /// Striker centre, tool axis and Jacobians of the kinematic model at `q`, in the world.
    fn tracking(&self, q: &[f64; DOF]) -> Tracking {
        let frames = self.kin.forward(q);
        let flange = &frames[DOF];
        let axis = flange.rotation * Vector3::z();
        let local = flange.translation.vector + axis * STRIKER_LENGTH;
        let j = self.kin.point_jacobian(&frames, DOF, &local);
        Tracking {
            point: local + self.base,
            axis,
            jp: j.fixed_view::<3, DOF>(0, 0).into_owned(),
            jw: j.fixed_view::<3, DOF>(3, 0).into_owned(),
        }
    }

    /// Joint velocities realising the striker velocity `v` at `q`: damped least squares on the
    /// position Jacobian, the striker-vertical and posture terms in its null space, scaled down
    /// uniformly to the joint velocity limits.
    #[cfg(test)]
    fn joint_velocities(&self, q: &[f64; DOF], v: Vector3<f64>) -> [f64; DOF] {
        self.joint_velocities_with(&self.tracking(q), q, v)
    }

    fn joint_velocities_with(&self, t: &Tracking, q: &[f64; DOF], v: Vector3<f64>) -> [f64; DOF] {
        let lambda2 = self.cfg.dls_damping * self.cfg.dls_damping;
        let eye = SMatrix::<f64, DOF, DOF>::identity();
        // Joint velocities in units of their limits (q̇ = S u): the pseudo-inverses then spread
        // motion over the joints in proportion to what each can do.
        let limits = Vec7::from(model().velocity) * self.cfg.velocity_limit_fraction;
        let s = SMatrix::<f64, DOF, DOF>::from_diagonal(&limits);
        // Priority 1, the striker velocity: damped least squares on the position Jacobian.
        let jp = t.jp * s;
        let jp_pinv = dls_pinv(&jp, lambda2);
        let u1 = jp_pinv * v;
        let n1 = eye - jp_pinv * jp;
        // Priority 2, inside its null space: turn the tool axis towards vertical, through the two
        // angular-velocity components across the axis (the roll about it stays free).
        let e1 = t.axis.cross(&Vector3::x());
        let e1 = if e1.norm() > 0.1 {
            e1.normalize()
        } else {
            t.axis.cross(&Vector3::y()).normalize()
        };
        let e2 = t.axis.cross(&e1);
        let across = SMatrix::<f64, 2, 3>::from_rows(&[e1.transpose(), e2.transpose()]);
        let j2 = across * t.jw * s;
        let omega = across * t.axis.cross(&-Vector3::z()) * self.cfg.orientation_gain;
        let j2n = j2 * n1;
        let j2n_pinv = dls_pinv(&j2n, lambda2);
        let u2 = j2n_pinv * (omega - j2 * u1);
        // Priority 3, in what is left: pull the joints towards the nominal posture.
        let n2 = n1 * (eye - j2n_pinv * j2n);
        let q_v = Vec7::from_column_slice(q);
        let nominal = Vec7::from_column_slice(&self.cfg.nominal_posture);
        let pull = (nominal - q_v).component_div(&limits) * self.cfg.posture_gain;
        let u3 = n2 * pull;
        // Within the limits |u_i| <= 1: the lower priorities are scaled down first, then the
        // striker velocity (keeping its direction).
        let primary = u1 / u1.amax().max(1.0);
        let rest = u2 + u3;
        let alpha = (0..DOF)
            .map(|i| {
                let (p, r) = (primary[i], rest[i]);
                if r > 0.0 {
                    (1.0 - p) / r
                } else if r < 0.0 {
                    (1.0 + p) / -r
                } else {
                    1.0
                }
            })
            .fold(1.0f64, f64::min)
            .max(0.0);
        let u = primary + rest * alpha;
        std::array::from_fn(|i| u[i] * limits[i])
    }

    /// Sets the joint motors' target velocities.
    pub fn set_motors(&self, world: &mut PhysicsWorld, qd: &[f64; DOF]) {
        let effort = model().effort;
        let (multibody, _) = world
            .multibody_joints
            .get_mut(self.joints[0])
            .expect("the arm is in this world");
        for i in 0..DOF {
            let joint = &mut multibody.link_mut(i + 1).expect("seven links").joint.data;
            joint
                .set_motor_velocity(JointAxis::AngX, qd[i] as f32, self.cfg.motor_damping as f32)
                .set_motor_max_force(JointAxis::AngX, effort[i] as f32);
        }
    }

    /// Drives the striker at `v` (m/s) for the next `dt` seconds: the joint velocities of the
    /// tracking law, moved from the last command by at most `max_joint_acceleration · dt` per
    /// joint.
    ///
    /// Like a Cartesian controller with workspace limits, the tracking law never asks the
    /// striker centre to leave the box `lo`..`hi` (the table surface plus the mallet's radius
    /// below, the workspace walls and ceiling): each component towards a face is cut to what
    /// reaches it within `dt` and to what can brake from at `iiwa.floor_deceleration` over the
    /// gap, so that the arm lands softly instead of slamming into the table or a rim. A command
    /// into the table leaves the striker resting on it (a contact); the arm's lag can still
    /// carry it in. The reach (`iiwa.max_reach` from the base, horizontally) and joints
    /// approaching a position limit brake likewise.
    pub fn command(
        &mut self,
        world: &mut PhysicsWorld,
        v: Vector3<f64>,
        dt: f64,
        [lo, hi]: [[f64; 3]; 2],
    ) {
        let q = self.q(world);
        let t = self.tracking(&q);
        let landing = |gap: f64| {
            let gap = gap.max(0.0);
            (gap / dt).min((2.0 * self.cfg.floor_deceleration * gap).sqrt())
        };
        let mut v = v;
        for i in 0..3 {
            v[i] = v[i].clamp(-landing(t.point[i] - lo[i]), landing(hi[i] - t.point[i]));
        }
        // The same for the reach: the striker's horizontal distance from the base stays under
        // `iiwa.max_reach`, short of the stretched arm's singularity, where the null space has
        // no room left to keep the tool vertical.
        let out = Vector3::new(t.point.x - self.base.x, t.point.y - self.base.y, 0.0);
        let r = out.norm();
        if r > 1e-9 {
            let e = out / r;
            let outward = v.dot(&e);
            let gap = (self.cfg.max_reach - r).max(0.0);
            let allowed = (gap / dt).min((2.0 * self.cfg.reach_deceleration * gap).sqrt());
            if outward > allowed {
                v -= e * (outward - allowed);
            }
        }
        let mut want = self.joint_velocities_with(&t, &q, v);
        // Joints approaching a position limit brake the same way, 0.02 rad short of it, at
        // half the acceleration bound.
        let limits = model().position;
        let brake = |gap: f64| {
            let gap = (gap - 0.02).max(0.0);
            (gap / dt).min((self.cfg.max_joint_acceleration * gap).sqrt())
        };
        for i in 0..DOF {
            want[i] = want[i].clamp(-brake(q[i] + limits[i]), brake(limits[i] - q[i]));
        }
        // The change is scaled as a whole, so that the joints keep their proportions and the
        // striker its direction while they speed up.
        let step = self.cfg.max_joint_acceleration * dt;
        let largest = (0..DOF)
            .map(|i| (want[i] - self.last_command[i]).abs())
            .fold(0.0, f64::max);
        let scale = if largest > step { step / largest } else { 1.0 };
        for (last, want) in self.last_command.iter_mut().zip(want) {
            *last += (want - *last) * scale;
        }
        let qd = self.last_command;
        self.set_motors(world, &qd);
    }

    /// Joint angles that put the striker centre at `target` (world) pointing down, from the
    /// nominal posture by iterating the tracking law on the kinematic model; `None` if it does
    /// not get within 0.1 mm (and, with an orientation gain, 0.01 rad of vertical) in 400
    /// iterations.
    pub fn inverse_kinematics(&self, target: Vector3<f64>) -> Option<[f64; DOF]> {
        let (q, converged) = self.solve_ik(target);
        converged.then_some(q)
    }

    /// [`Iiwa::inverse_kinematics`], or where it does not converge the last iterate: as close
    /// as the arm gets.
    pub fn inverse_kinematics_or_closest(&self, target: Vector3<f64>) -> [f64; DOF] {
        self.solve_ik(target).0
    }

    fn solve_ik(&self, target: Vector3<f64>) -> ([f64; DOF], bool) {
        let mut q = self.cfg.nominal_posture;
        let limits = model().position;
        for _ in 0..400 {
            let t = self.tracking(&q);
            let err = target - t.point;
            let tilt = t.axis.angle(&-Vector3::z());
            let upright = tilt < 0.01 || self.cfg.orientation_gain == 0.0;
            if err.norm() < 1e-4 && upright {
                return (q, true);
            }
            // One step of 0.1 s at a 5/s gain on the position error (shorter for orientation
            // gains above 10/s, whose iteration would overshoot; 0.1 s up to 10/s).
            let dt = (1.0 / self.cfg.orientation_gain).min(0.1);
            let qd = self.joint_velocities_with(&t, &q, err * 5.0);
            for i in 0..DOF {
                q[i] = (q[i] + dt * qd[i]).clamp(-limits[i], limits[i]);
            }
        }
        (q, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The striker velocity the law's joint velocities give on the model itself, at poses across
    /// the start region and with the secondary terms active: the command, up to the damping.
    #[test]
    fn the_law_realises_the_command_on_the_model() {
        let cfg = EnvConfig::default();
        let mut world = PhysicsWorld::new();
        let arm = Iiwa::insert(
            &mut world,
            &cfg,
            &cfg.iiwa.nominal_posture,
            InteractionGroups::default(),
            ColliderBuilder::ball(0.03),
        );
        for target in [[-0.365, -0.085, 0.032], [-0.6, 0.2, 0.1], [-0.5, 0.0, 0.05]] {
            let q = arm.inverse_kinematics(Vector3::from(target)).unwrap();
            // Tilt the wrist a little, so that the orientation term works.
            let mut q = q;
            q[5] += 0.05;
            let v = Vector3::new(-0.42, 0.42, 0.0);
            let qd = Vec7::from(arm.joint_velocities(&q, v));
            let got = arm.tracking(&q).jp * qd;
            assert!((got - v).norm() < 0.01 * v.norm(), "at {target:?}: {got:?}");
        }
    }
}
