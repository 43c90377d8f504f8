//! The puck-hitting scene, built as rapier's examples build theirs: an empty world
//! ([`new_world`]), then the table with its rims, the puck and the robot inserted one by one, in
//! a fixed order so that rapier hands out the same handles; the robot that drives the end
//! effector ([`Driver`]), and the mallet's own material against the table top.

use nalgebra::Vector3;
use rapier3d::prelude::*;

use crate::puck_hit::config::{EnvConfig, Robot};
use crate::puck_hit::iiwa::Iiwa;

/// The point robot: a mallet that integrates its commanded velocity inside the workspace box.
#[derive(Debug, Clone, Copy)]
pub(super) struct PointEndEffector {
    pub(super) position: Vector,
    /// Lowest and highest allowed centre: the table surface plus the radius, and the workspace top.
    pub(super) lo: Vector,
    pub(super) hi: Vector,
    /// Height of the centre at or below which the mallet touches the table.
    pub(super) contact_height: f32,
}

impl PointEndEffector {
    pub(super) fn new(cfg: &EnvConfig, position: Vector) -> Self {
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
    /// puck (top face at `puck_top`, radius `puck_radius`); returns whether the mallet touches
    /// the table afterwards.
    ///
    /// A kinematic body is not force-limited: coming down onto the puck it would press it into
    /// the table without bound. A mallet whose flat bottom (the centre less `radius`) was above
    /// the puck's top rests on it while it overlaps the puck; from the side it pushes it
    /// through rapier's contacts.
    pub(super) fn advance(
        &mut self,
        velocity: Vector,
        dt: f32,
        puck: Vector,
        puck_top: f32,
        puck_radius: f32,
        radius: f32,
    ) -> bool {
        let above = self.position.z - radius >= puck_top - 1e-4;
        let mut p = (self.position + velocity * dt).clamp(self.lo, self.hi);
        let rho = ((p.x - puck.x).powi(2) + (p.y - puck.y).powi(2)).sqrt();
        if above && rho < puck_radius + radius {
            p.z = p.z.max((puck_top + radius).min(self.hi.z));
        }
        self.position = p;
        self.position.z <= self.contact_height
    }
}

/// What drives the end effector in the current world.
#[derive(Debug, Clone)]
pub(super) enum Driver {
    Point {
        ee: PointEndEffector,
        body: RigidBodyHandle,
    },
    Iiwa(Box<Iiwa>),
}

pub(super) const TABLE_GROUP: Group = Group::GROUP_1;
pub(super) const RIM_GROUP: Group = Group::GROUP_2;
pub(super) const PUCK_GROUP: Group = Group::GROUP_3;
pub(super) const EE_GROUP: Group = Group::GROUP_4;
pub(super) const LINK_GROUP: Group = Group::GROUP_5;
pub(super) const PUCK_RIM_GROUP: Group = Group::GROUP_6;

pub(super) fn groups(member: Group, filter: Group) -> InteractionGroups {
    InteractionGroups::new(member, filter, InteractionTestMode::And)
}

/// The mallet's contact material against the table top, set on rapier's contact manifolds of
/// that pair each step (`ee_table_friction`, `ee_table_restitution`): rapier combines one
/// coefficient per collider, and the mallet's (`ee_friction`, `ee_restitution`) are the
/// puck's.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct MalletOnTable {
    /// (mallet, table top), with the iiwa.
    pub(super) pair: Option<(ColliderHandle, ColliderHandle)>,
    pub(super) friction: f32,
    pub(super) restitution: f32,
}

impl PhysicsHooks for MalletOnTable {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let Some((mallet, table)) = self.pair else {
            return;
        };
        let (a, b) = (context.collider1, context.collider2);
        if (a, b) != (mallet, table) && (a, b) != (table, mallet) {
            return;
        }
        if let Some(manifold) = context.rigid_mut() {
            *manifold.friction = self.friction;
            *manifold.restitution = self.restitution;
        }
    }
}

/// An empty world with the scene's gravity, time step and solver settings.
pub(super) fn new_world(cfg: &EnvConfig) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -cfg.gravity as f32);
    world.integration_parameters.dt = cfg.sim_dt as f32;
    world.integration_parameters.num_solver_iterations = cfg.solver_iterations;
    world.integration_parameters.num_internal_pgs_iterations = match cfg.robot {
        Robot::Iiwa => cfg.iiwa.solver_pgs_iterations,
        Robot::Point => cfg.solver_pgs_iterations,
    };
    world.integration_parameters.normalized_prediction_distance =
        cfg.contact_prediction_distance as f32; // length_unit is 1 m
    // Recycled manifolds kept a far-away empty manifold while the puck closed 3 cm per step
    // onto a rim: it sank 6 mm at 8 m/s. Fresh manifolds every step cost little here.
    world.integration_parameters.contact_recycling = false;
    world
}

/// The table: its top (returned, the collider table contacts are read from) and four rims, on
/// one fixed body.
pub(super) fn insert_table(world: &mut PhysicsWorld, cfg: &EnvConfig) -> ColliderHandle {
    let (hl, hw) = (0.5 * cfg.table_length as f32, 0.5 * cfg.table_width as f32);
    let thickness = cfg.table_thickness as f32;
    let table = world.insert_body(RigidBodyBuilder::fixed());
    let top = ColliderBuilder::cuboid(
        hl + cfg.rim_width as f32,
        hw + cfg.rim_width as f32,
        0.5 * thickness,
    )
    .translation(Vector::new(0.0, 0.0, -0.5 * thickness))
    .friction(cfg.puck_table_friction as f32)
    .friction_combine_rule(CoefficientCombineRule::Min)
    .restitution(0.0)
    .collision_groups(groups(TABLE_GROUP, PUCK_GROUP | EE_GROUP | LINK_GROUP));
    let table_top = world.insert_collider(top, Some(table));

    let (rim_w, rim_h) = (cfg.rim_width as f32, cfg.rim_height as f32);
    let rim_groups = groups(RIM_GROUP, PUCK_RIM_GROUP | EE_GROUP | LINK_GROUP);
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
    table_top
}

/// The puck at rest on the table at `start` (x, y).
pub(super) fn insert_puck(
    world: &mut PhysicsWorld,
    cfg: &EnvConfig,
    puck_start: [f64; 2],
) -> RigidBodyHandle {
    let puck_body = RigidBodyBuilder::dynamic()
        .translation(Vector::new(
            puck_start[0] as f32,
            puck_start[1] as f32,
            0.5 * cfg.puck_height as f32,
        ))
        .linear_damping(cfg.puck_linear_damping as f32)
        .angular_damping(cfg.puck_angular_damping as f32)
        .can_sleep(false)
        .ccd_enabled(true);
    // Two colliders share the puck body. Against the table, the striker and the arm, a
    // cylinder (rapier's runs along y: a quarter turn about x lays it flat) carries the
    // mass. Against the rims, a massless ball of the same radius at the same centre: the
    // rims are vertical walls taller than the puck, so while it lies flat its contacts
    // with them are exactly the cylinder's, and parry's cylinder–cuboid contact misses
    // fast approaches (the puck passed through a rim at 3.7 m/s). Rapier's CCD skips a
    // ball that moves less than half its diameter per step, so the speculative contact
    // distance (`contact_prediction_distance`) catches those hits.
    let puck_collider =
        ColliderBuilder::cylinder(0.5 * cfg.puck_height as f32, cfg.puck_radius as f32)
            .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0))
            .mass(cfg.puck_mass as f32)
            .restitution(0.0)
            .friction(1.0)
            .collision_groups(groups(PUCK_GROUP, TABLE_GROUP | EE_GROUP | LINK_GROUP));
    let puck_rim_collider = ColliderBuilder::ball(cfg.puck_radius as f32)
        .density(0.0)
        .restitution(0.0)
        .friction(1.0)
        .collision_groups(groups(PUCK_RIM_GROUP, RIM_GROUP));
    let (puck, _) = world.insert(puck_body, puck_collider);
    world.insert_collider(puck_rim_collider, Some(puck));
    puck
}

/// The robot carrying the mallet, its end effector at `ee_start`: the kinematic point or the
/// iiwa.
pub(super) fn insert_robot(world: &mut PhysicsWorld, cfg: &EnvConfig, ee_start: Vector) -> Driver {
    // The mallet: a vertical cylinder of the configured radius and as tall as it is wide,
    // centred on the end effector, so its lowest point is where the configured sphere's
    // would be. A sphere cannot push a 4.9 mm puck: its contact sits on the sphere's
    // underside, the normal 64° below horizontal, and it pins the puck to the table (a
    // sphere driven at 1 m/s moved the puck at 0.06 m/s); the cylinder's side pushes level.
    let striker = ColliderBuilder::cylinder(cfg.ee_radius as f32, cfg.ee_radius as f32)
        .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0))
        .restitution(cfg.ee_restitution as f32)
        .restitution_combine_rule(CoefficientCombineRule::Max)
        .friction(cfg.ee_friction as f32)
        .friction_combine_rule(CoefficientCombineRule::Min);
    match cfg.robot {
        Robot::Point => {
            let body = RigidBodyBuilder::kinematic_position_based().translation(ee_start);
            let striker = striker.collision_groups(groups(EE_GROUP, PUCK_GROUP));
            let (body, _) = world.insert(body, striker);
            Driver::Point {
                ee: PointEndEffector::new(cfg, ee_start),
                body,
            }
        }
        Robot::Iiwa => {
            let striker = striker
                .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS)
                .density(0.0)
                .collision_groups(groups(EE_GROUP, TABLE_GROUP | RIM_GROUP | PUCK_GROUP));
            let links = groups(LINK_GROUP, TABLE_GROUP | RIM_GROUP | PUCK_GROUP);
            let mut arm = Iiwa::insert(world, cfg, &cfg.iiwa.nominal_posture, links, striker);
            let q = arm.inverse_kinematics_or_closest(to_vector3(ee_start));
            arm.set_posture(world, &q);
            Driver::Iiwa(Box::new(arm))
        }
    }
}

pub(super) fn to_f64(v: Vector) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}

pub(super) fn to_vector3(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// The table's top and rims as the colliders the scene inserts: (name, half extents,
/// centre), in f64 for a viewer.
pub fn table_boxes(cfg: &EnvConfig) -> [(&'static str, [f64; 3], [f64; 3]); 5] {
    let (hl, hw) = (0.5 * cfg.table_length, 0.5 * cfg.table_width);
    let (rim_w, rim_h, th) = (cfg.rim_width, cfg.rim_height, cfg.table_thickness);
    let rim = |hx: f64, hy: f64, x: f64, y: f64| [hx, hy, 0.5 * rim_h, x, y, 0.5 * rim_h];
    let r = [
        rim(hl + rim_w, 0.5 * rim_w, 0.0, hw + 0.5 * rim_w),
        rim(hl + rim_w, 0.5 * rim_w, 0.0, -hw - 0.5 * rim_w),
        rim(0.5 * rim_w, hw, hl + 0.5 * rim_w, 0.0),
        rim(0.5 * rim_w, hw, -hl - 0.5 * rim_w, 0.0),
    ];
    let split = |b: [f64; 6]| ([b[0], b[1], b[2]], [b[3], b[4], b[5]]);
    let (top_half, top_centre) = ([hl + rim_w, hw + rim_w, 0.5 * th], [0.0, 0.0, -0.5 * th]);
    let names = ["table/rim_0", "table/rim_1", "table/rim_2", "table/rim_3"];
    let [a, b, c, d] = [0, 1, 2, 3].map(|i| {
        let (h, c) = split(r[i]);
        (names[i], h, c)
    });
    [("table/top", top_half, top_centre), a, b, c, d]
}

/// [`Env::bodies`](crate::Env::bodies) of PuckHit: the table's top and rims, the target (a
/// disc on the table, no collider), the puck, the mallet, and the iiwa's links as their URDF
/// collision shapes.
pub(super) fn bodies(env: &super::PuckHit) -> Vec<crate::Body> {
    use crate::bodies::{Body, Shape, z_onto};
    let cfg = env.config();
    let mut out: Vec<Body> = table_boxes(cfg)
        .into_iter()
        .map(|(name, half_extents, centre)| {
            Body::at(name, Shape::Cuboid { half_extents }, centre, false)
        })
        .collect();
    let [tx, ty, _] = env.target();
    out.push(Body::at(
        "target",
        Shape::Cylinder {
            radius: cfg.puck_radius,
            length: 0.002,
        },
        [tx, ty, 0.001],
        false,
    ));
    out.push(Body {
        rotation: z_onto(env.puck_axis()),
        ..Body::at(
            "puck",
            Shape::Cylinder {
                radius: cfg.puck_radius,
                length: cfg.puck_height,
            },
            env.puck_position(),
            true,
        )
    });
    out.push(Body::at(
        "mallet",
        Shape::Cylinder {
            radius: cfg.ee_radius,
            length: 2.0 * cfg.ee_radius,
        },
        env.ee_position(),
        true,
    ));
    let poses = env.link_poses().unwrap_or_default();
    for (j, s) in super::iiwa::link_shapes().iter().enumerate() {
        let Some((p, q)) = poses.get(s.link) else {
            continue;
        };
        let r = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[3], q[0], q[1], q[2],
        ));
        let c = r * nalgebra::Vector3::from(s.centre);
        let shape = if s.capsule {
            Shape::Capsule {
                radius: s.radius,
                length: s.length,
            }
        } else {
            Shape::Cylinder {
                radius: s.radius,
                length: s.length,
            }
        };
        out.push(Body {
            name: format!("arm/link_{}/collision_{j}", s.link),
            shape,
            position: [p[0] + c[0], p[1] + c[1], p[2] + c[2]],
            rotation: *q,
            moves: true,
        });
    }
    out
}
