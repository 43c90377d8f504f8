//! The KUKA LBR iiwa 14 R820 of PuckHit: loaded from `robots/iiwa14.urdf` with `rapier3d-urdf`
//! as a reduced-coordinate multibody, its striker driven in Cartesian velocity by damped least
//! squares and rapier's force-limited joint velocity motors.

use std::sync::OnceLock;

use nalgebra::{SMatrix, Vector3};
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};

use crate::puck_hit::config::{EnvConfig, IiwaConfig};
use arm::kinematics::Arm;

/// The robot description, compiled in so that the env needs no files at run time.
pub const URDF: &str = include_str!("../../robots/iiwa14.urdf");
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
    /// The links' collision primitives, from the URDF.
    shapes: Vec<LinkShape>,
}

/// One collision primitive of the URDF in its link's frame, the link's body pose being
/// [`PuckHit::link_poses`](crate::puck_hit::PuckHit::link_poses)' entry: what a viewer draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkShape {
    /// The link: 0 (the fixed base) ..= 7 (flange and striker rod).
    pub link: usize,
    /// Centre in the link's frame (m); the shape's axis is the link frame's z.
    pub centre: [f64; 3],
    /// Radius (m).
    pub radius: f64,
    /// Length of the straight part (m): a capsule's between its caps, a cylinder's whole.
    pub length: f64,
    /// A capsule (hemispherical caps) rather than a cylinder (flat ends).
    pub capsule: bool,
}

/// The links' collision primitives in their order in the URDF (the striker rod is link 7's
/// cylinder; the mallet at its end is the env's, [`STRIKER_LENGTH`] from the flange).
pub fn link_shapes() -> &'static [LinkShape] {
    &model().shapes
}

/// [`LinkShape`]s of the parsed URDF: capsules and cylinders along their link's z axis.
fn shapes_of(urdf: &rapier3d_urdf::urdf_rs::Robot) -> Vec<LinkShape> {
    use rapier3d_urdf::urdf_rs::Geometry;
    let mut out = Vec::new();
    for link in &urdf.links {
        let Some(index) = link.name.strip_prefix("link_").and_then(|i| i.parse().ok()) else {
            continue;
        };
        for c in &link.collision {
            // The committed URDF's primitives are unrotated capsules and cylinders.
            assert!(
                c.origin.rpy.iter().all(|&a| a == 0.0),
                "{} is rotated",
                link.name
            );
            let (radius, length, capsule) = match c.geometry {
                Geometry::Capsule { radius, length } => (radius, length, true),
                Geometry::Cylinder { radius, length } => (radius, length, false),
                ref other => panic!("{}: no viewer shape for {other:?}", link.name),
            };
            let o = &c.origin.xyz;
            out.push(LinkShape {
                link: index,
                centre: [o[0], o[1], o[2]],
                radius,
                length,
                capsule,
            });
        }
    }
    out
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
            shapes: shapes_of(&urdf),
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

/// The largest c in [0, 1] with lo_i <= base_i + c · add_i <= hi_i for every joint (0 where
/// `base` already leaves no room in the direction of `add`).
fn fit(base: &Vec7, add: &Vec7, lo: &Vec7, hi: &Vec7) -> f64 {
    (0..DOF)
        .map(|i| {
            let (b, a) = (base[i], add[i]);
            if a > 0.0 {
                (hi[i] - b) / a
            } else if a < 0.0 {
                (lo[i] - b) / a
            } else {
                1.0
            }
        })
        .fold(1.0f64, f64::min)
        .max(0.0)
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
    /// The kinematic model's frames at this configuration.
    frames: Vec<nalgebra::Isometry3<f64>>,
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

    /// Striker centre (m), as simulated.
    pub fn striker_position(&self, world: &PhysicsWorld) -> Vector {
        // From the body, whose pose a posture change updates at once (colliders follow at the
        // next step). The body's velocity is not used: after a step it still reads the
        // previous control period's.
        let body = &world.bodies[self.links[DOF]];
        let tip = (FLANGE_IN_LINK_7 + STRIKER_LENGTH) as f32;
        body.position().transform_point(Vector::new(0.0, 0.0, tip))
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
            frames,
        }
    }

    /// Joint velocities realising the striker velocity `v` at `q` with the tool axis held
    /// vertical: damped least squares on one 5-D task (the striker's velocity and the two
    /// angular-velocity components across the tool axis), the posture term in its null space.
    /// At the joint velocity limits the task gives way in this order: the posture first, then
    /// the striker's speed (keeping its direction), and the tool's levelling last.
    #[cfg(test)]
    fn joint_velocities(&self, q: &[f64; DOF], v: Vector3<f64>) -> [f64; DOF] {
        self.joint_velocities_with(&self.tracking(q), q, v, None)
    }

    /// [`Iiwa::joint_velocities`] at the tracking `t` of `q`. With a control period `dt`,
    /// joints approaching a position limit brake 0.02 rad short of it as they could at
    /// `max_joint_acceleration / 2`: their allowed range narrows, and the task gives way to it
    /// in the same order.
    fn joint_velocities_with(
        &self,
        t: &Tracking,
        q: &[f64; DOF],
        v: Vector3<f64>,
        dt: Option<f64>,
    ) -> [f64; DOF] {
        let lambda2 = self.cfg.dls_damping * self.cfg.dls_damping;
        let eye = SMatrix::<f64, DOF, DOF>::identity();
        // Joint velocities in units of their limits (q̇ = S u): the pseudo-inverse then spreads
        // motion over the joints in proportion to what each can do.
        let limits = Vec7::from(model().velocity) * self.cfg.velocity_limit_fraction;
        let s = SMatrix::<f64, DOF, DOF>::from_diagonal(&limits);
        // The two directions across the tool axis (the roll about it stays free).
        let e1 = t.axis.cross(&Vector3::x());
        let e1 = if e1.norm() > 0.1 {
            e1.normalize()
        } else {
            t.axis.cross(&Vector3::y()).normalize()
        };
        let e2 = t.axis.cross(&e1);
        let across = SMatrix::<f64, 2, 3>::from_rows(&[e1.transpose(), e2.transpose()]);
        // One task: rows 0..3 the striker velocity, rows 3..5 the tool axis' turn rate.
        let mut j = SMatrix::<f64, 5, DOF>::zeros();
        j.fixed_view_mut::<3, DOF>(0, 0).copy_from(&t.jp);
        j.fixed_view_mut::<2, DOF>(3, 0).copy_from(&(across * t.jw));
        let js = j * s;
        let pinv = dls_pinv(&js, lambda2);
        let mut task = SMatrix::<f64, 5, 1>::zeros();
        task.fixed_view_mut::<3, 1>(0, 0).copy_from(&v);
        // The velocity part, with the tool's turn rate held at zero: moving keeps it level.
        let moving = pinv * task;
        // The levelling part: turn the axis towards vertical at `orientation_gain`.
        let mut level = SMatrix::<f64, 5, 1>::zeros();
        let omega = across * t.axis.cross(&-Vector3::z()) * self.cfg.orientation_gain;
        level.fixed_view_mut::<2, 1>(3, 0).copy_from(&omega);
        let levelling = pinv * level;
        // The posture term, in the task's null space.
        let q_v = Vec7::from_column_slice(q);
        let nominal = Vec7::from_column_slice(&self.cfg.nominal_posture);
        let pull = (nominal - q_v).component_div(&limits) * self.cfg.posture_gain;
        let posture = (eye - pinv * js) * pull;
        // Within the limits |u_i| <= 1 (narrower near a position limit), each part scaled by the
        // largest factor in [0, 1] that the parts before it leave room for.
        let position = model().position;
        let brake = |gap: f64| match dt {
            Some(dt) => {
                let gap = (gap - 0.02).max(0.0);
                (gap / dt).min((self.cfg.max_joint_acceleration * gap).sqrt())
            }
            None => f64::INFINITY,
        };
        let lo = Vec7::from_fn(|i, _| (-brake(q[i] + position[i]) / limits[i]).max(-1.0));
        let hi = Vec7::from_fn(|i, _| (brake(position[i] - q[i]) / limits[i]).min(1.0));
        let zero = Vec7::zeros();
        let l = fit(&zero, &levelling, &lo, &hi);
        let base = levelling * l;
        let m = fit(&base, &moving, &lo, &hi);
        let base = base + moving * m;
        let p = fit(&base, &posture, &lo, &hi);
        let u = base + posture * p;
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
    /// joint, scaled as a whole, and, while a joint runs near its speed limit, by no more than
    /// the motors' torques can follow (`torque_fraction`).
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
        let want = self.joint_velocities_with(&t, &q, v, Some(dt));
        // The change is scaled as a whole, so that the joints keep their proportions and the
        // striker its direction while they speed up.
        let step = self.cfg.max_joint_acceleration * dt;
        let change = Vec7::from_fn(|i, _| want[i] - self.last_command[i]);
        let largest = change.amax();
        let mut scale = if largest > step { step / largest } else { 1.0 };
        // Near the speed limits, where a saturated motor lets its joint be dragged past them,
        // the accelerations must also fit the motors' torques.
        if self.cfg.torque_fraction > 0.0 {
            let qd = self.qd(world);
            let speed_limits = model().velocity;
            let fastest = (0..DOF)
                .map(|i| qd[i].abs() / speed_limits[i])
                .fold(0.0, f64::max);
            if fastest >= self.cfg.torque_guard {
                let last = Vec7::from(self.last_command);
                let qd = Vec7::from(qd);
                let s = self.torque_scale(world, &t.frames, [&qd, &last, &change], dt);
                scale = scale.min(s);
            }
        }
        for (last, want) in self.last_command.iter_mut().zip(want) {
            *last += (want - *last) * scale;
        }
        let qd = self.last_command;
        self.set_motors(world, &qd);
    }

    /// The joint torques that realise the accelerations `qdd` at the joint velocities `qd`
    /// (gravity included when `gravity`): recursive Newton–Euler on the kinematic model's
    /// joint axes with the simulated links' masses, centres of mass and inertias, in the world
    /// frame. Outward, each link's angular velocity and acceleration and the accelerations of
    /// its joint origin and centre of mass; inward, the forces and moments each joint passes on,
    /// projected on its axis.
    fn inverse_dynamics(
        &self,
        world: &PhysicsWorld,
        frames: &[nalgebra::Isometry3<f64>],
        qd: &Vec7,
        qdd: &Vec7,
        gravity: bool,
    ) -> Vec7 {
        let g = if gravity {
            Vector3::new(0.0, 0.0, -(world.gravity.z.abs() as f64))
        } else {
            Vector3::zeros()
        };
        // Joint k (0-based) turns about the z axis of frame k, through its origin.
        let axis: [Vector3<f64>; DOF] = std::array::from_fn(|k| frames[k].rotation * Vector3::z());
        let origin: [Vector3<f64>; DOF] = std::array::from_fn(|k| frames[k].translation.vector);
        let mut force = [Vector3::zeros(); DOF];
        let mut moment = [Vector3::zeros(); DOF];
        let mut com = [Vector3::zeros(); DOF];
        // w, dw: the angular velocity and acceleration of link k + 1; a: the acceleration of
        // joint k's origin.
        let (mut w, mut dw, mut a) = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        for k in 0..DOF {
            let turn = axis[k] * qd[k];
            dw += axis[k] * qdd[k] + w.cross(&turn);
            w += turn;
            let body = &world.bodies[self.links[k + 1]];
            let mprops = body.mass_properties();
            let c = mprops.world_com;
            com[k] = Vector3::new(c.x as f64, c.y as f64, c.z as f64) - self.base;
            let r = com[k] - origin[k];
            let a_com = a + dw.cross(&r) + w.cross(&w.cross(&r));
            let local = mprops.local_mprops.reconstruct_inertia_matrix();
            let axes = [Vector::X, Vector::Y, Vector::Z].map(|e| *body.rotation() * e);
            let rot = nalgebra::Matrix3::from_fn(|i, c| axes[c][i] as f64);
            let inertia = nalgebra::Matrix3::from_fn(|i, c| local.col(c)[i] as f64);
            let inertia = rot * inertia * rot.transpose();
            force[k] = (a_com - g) * mprops.local_mprops.mass() as f64;
            moment[k] = inertia * dw + w.cross(&(inertia * w));
            // The next joint's origin, on this link.
            if k + 1 < DOF {
                let d = origin[k + 1] - origin[k];
                a += dw.cross(&d) + w.cross(&w.cross(&d));
            }
        }
        let mut tau = Vec7::zeros();
        let (mut f, mut n) = (Vector3::zeros(), Vector3::zeros());
        for k in (0..DOF).rev() {
            // f, n: what link k + 1 takes from link k, about joint k + 1's origin.
            let lever = if k + 1 < DOF {
                origin[k + 1] - origin[k]
            } else {
                Vector3::zeros()
            };
            n = moment[k] + (com[k] - origin[k]).cross(&force[k]) + n + lever.cross(&f);
            f += force[k];
            tau[k] = axis[k].dot(&n);
        }
        tau
    }

    /// The largest s in [0, 1] with which the motors can realise the joint velocity command
    /// `last + s · change` within the control period `dt` from the joint velocities `qd`:
    /// through [`Iiwa::inverse_dynamics`] (gravity, Coriolis and centrifugal torques included),
    /// every joint needs at most `torque_fraction` of its torque limit. A torque-limited joint
    /// saturates otherwise, and the saturated joints are dragged past their speed limits by the
    /// others' accelerations. A joint already beyond it (s = 0) may not be pushed further.
    fn torque_scale(
        &self,
        world: &PhysicsWorld,
        frames: &[nalgebra::Isometry3<f64>],
        [qd, last, change]: [&Vec7; 3],
        dt: f64,
    ) -> f64 {
        let owed = (last - qd) / dt;
        let h = self.inverse_dynamics(world, frames, qd, &owed, true);
        let b = self.inverse_dynamics(world, frames, &Vec7::zeros(), &(change / dt), false);
        let effort = model().effort;
        (0..DOF)
            .map(|i| {
                let room = self.cfg.torque_fraction * effort[i];
                let (h, b) = (h[i], b[i]);
                if b.abs() < 1e-12 {
                    1.0
                } else if h.abs() > room {
                    // Only a change that turns the torque back may go on, up to its mirror image.
                    if h * b < 0.0 {
                        (-2.0 * h / b).min(1.0)
                    } else {
                        0.0
                    }
                } else {
                    // |h + s b| <= room.
                    let bound = if b > 0.0 { room - h } else { -room - h };
                    (bound / b).min(1.0)
                }
            })
            .fold(1.0f64, f64::min)
            .max(0.0)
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
            let qd = self.joint_velocities_with(&t, &q, err * 5.0, None);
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
    /// the start region with the wrist tilted: a slow command in full; a fast one in its own
    /// direction, cut to the joint speed limits, with the joints inside them; and the tool axis
    /// turning back towards vertical, never further away, either way.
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
        let limits = model().velocity;
        for target in [[-0.45, -0.085, 0.032], [-0.6, 0.2, 0.1], [-0.5, 0.0, 0.05]] {
            let mut q = arm.inverse_kinematics(Vector3::from(target)).unwrap();
            q[5] += 0.05;
            let t = arm.tracking(&q);
            let tilt_rate = |qd: &Vec7| {
                // d/dt of the tilt angle: the axis' rate along the vertical, over sin(tilt).
                let w = t.jw * qd;
                w.cross(&t.axis).dot(&-Vector3::z())
            };
            for (v, full) in [
                (Vector3::new(-0.03, 0.03, 0.0), true),
                (Vector3::new(1.5, 0.42, 0.0), false),
            ] {
                let qd = Vec7::from(arm.joint_velocities(&q, v));
                let got = t.jp * qd;
                let s = got.dot(&v) / v.norm_squared();
                // Up to the damping, which the levelling's rows leak into the velocity's (2 mm/s).
                assert!(
                    (got - v * s).norm() < 0.01 * v.norm() + 2e-3,
                    "at {target:?}: {got:?} is not along {v:?}"
                );
                if full {
                    assert!((s - 1.0).abs() < 0.05, "at {target:?}: {s} of {v:?}");
                } else {
                    assert!(s > 0.05 && s < 0.99, "at {target:?}: {s} of {v:?}");
                }
                for i in 0..DOF {
                    assert!(qd[i].abs() <= limits[i], "A{}: {} rad/s", i + 1, qd[i]);
                }
                assert!(
                    tilt_rate(&qd) > 0.0,
                    "at {target:?}, {v:?}: the tool tilts further"
                );
            }
        }
    }

    /// The torque guard's inverse dynamics against rapier's own multibody: with the motors
    /// off, the arm swinging at up to 1.2 rad/s per joint falls freely under gravity for one
    /// 1 ms step (after a first one), and the torques that the inverse dynamics finds for the simulated
    /// accelerations are those the motors gave: none. Leaving out the velocity terms (Coriolis
    /// and centrifugal) misses by far more, so the check sees them.
    #[test]
    fn the_inverse_dynamics_matches_the_simulated_arm() {
        let cfg = EnvConfig::default();
        let q0 = [0.4, 0.7, -0.5, -1.4, 0.6, 0.9, 0.3];
        let qd0 = [1.2, -1.0, 1.1, 1.2, -1.1, 1.0, 1.2];
        let dt = 1e-3;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = dt as f32;
        world.integration_parameters.num_internal_pgs_iterations = 8;
        let mut arm = Iiwa::insert(
            &mut world,
            &cfg,
            &q0,
            InteractionGroups::none(),
            ColliderBuilder::ball(0.03),
        );
        arm.set_posture(&mut world, &q0);
        for (i, &v) in qd0.iter().enumerate() {
            let (multibody, _) = world.multibody_joints.get_mut(arm.joints[0]).unwrap();
            let id = multibody.link(i + 1).unwrap().assembly_id();
            multibody.generalized_velocity_mut()[id] = v as f32;
            let joint = &mut multibody.link_mut(i + 1).unwrap().joint.data;
            joint.set_motor_max_force(JointAxis::AngX, 0.0);
        }
        // The first step lets rapier fill in the links' mass properties.
        world.step();
        let q = arm.q(&world);
        let qd = Vec7::from(arm.qd(&world));
        let frames = arm.kin.forward(&q);
        // Inverse dynamics is affine in the accelerations: the bias torques h(q, q̇) (gravity,
        // Coriolis, centrifugal) plus M(q) q̈, its columns M e_i, all read before the step.
        let zero = Vec7::zeros();
        let bias = arm.inverse_dynamics(&world, &frames, &qd, &zero, true);
        let gravity = arm.inverse_dynamics(&world, &frames, &zero, &zero, true);
        let mass = SMatrix::<f64, DOF, DOF>::from_fn(|r, c| {
            let e = Vec7::from_fn(|i, _| if i == c { 1.0 } else { 0.0 });
            arm.inverse_dynamics(&world, &frames, &zero, &e, false)[r]
        });
        world.step();
        let qdd = (Vec7::from(arm.qd(&world)) - qd) / dt;
        let tau = bias + mass * qdd;
        let no_velocity_terms = gravity + mass * qdd;
        let scale = gravity.amax();
        assert!(scale > 10.0, "gravity torques {gravity:?}");
        assert!(
            tau.amax() < 0.03 * scale,
            "free fall needs torques {tau:?} (gravity {gravity:?})"
        );
        assert!(
            no_velocity_terms.amax() > 0.1 * scale,
            "the velocity terms are too small to be checked: {no_velocity_terms:?}"
        );
    }
}
