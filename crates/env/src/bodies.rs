//! What a viewer draws of an env: its bodies, each a primitive shape at a world pose
//! ([`Env::bodies`](crate::Env::bodies)), as MuJoCo's geoms or PyBullet's visual shapes are.

/// A primitive shape, in its body's frame: centred on the origin, its axis along z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Two hemispheres joined by a cylinder; `length` is the cylinder's, between the caps' centres.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length of the straight part (m).
        length: f64,
    },
    /// A cylinder with flat ends.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// A box.
    Cuboid {
        /// Half the box's size along x, y and z (m).
        half_extents: [f64; 3],
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
}

/// One body of an env now: what it is, its shape and its pose in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// A path-like name, stable over an episode: `table/top`, `arm/link_3/collision_2`, `puck`.
    pub name: String,
    /// The shape, in the body's frame.
    pub shape: Shape,
    /// The frame's origin in the world (m).
    pub position: [f64; 3],
    /// The frame's rotation as a unit quaternion [x, y, z, w].
    pub rotation: [f64; 4],
    /// Whether it moves during an episode (the arm, the puck) or stays (the table, obstacles).
    pub moves: bool,
}

impl Body {
    /// A body that does not turn: `shape` at `position`.
    pub fn at(name: impl Into<String>, shape: Shape, position: [f64; 3], moves: bool) -> Self {
        Self {
            name: name.into(),
            shape,
            position,
            rotation: [0.0, 0.0, 0.0, 1.0],
            moves,
        }
    }
}

/// The rotation taking z onto the unit vector `axis` (half a turn about x for −z; none for a zero
/// vector), as a quaternion [x, y, z, w]: the pose of a shape whose axis is `axis`.
pub fn z_onto(axis: [f64; 3]) -> [f64; 4] {
    let to = nalgebra::Vector3::from(axis);
    let r = nalgebra::UnitQuaternion::rotation_between(&nalgebra::Vector3::z(), &to)
        .unwrap_or_else(|| {
            // Antiparallel: half a turn about x.
            nalgebra::UnitQuaternion::from_axis_angle(
                &nalgebra::Vector3::x_axis(),
                std::f64::consts::PI,
            )
        });
    let q = r.quaternion();
    [q.i, q.j, q.k, q.w]
}

/// A capsule from `a` to `b` (its caps' centres) of `radius`: centred between them, its z along
/// b − a.
pub(crate) fn capsule_between(name: String, a: [f64; 3], b: [f64; 3], radius: f64) -> Body {
    let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let length = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let axis = if length > 0.0 {
        d.map(|c| c / length)
    } else {
        [0.0, 0.0, 1.0]
    };
    Body {
        name,
        shape: Shape::Capsule { radius, length },
        position: [
            0.5 * (a[0] + b[0]),
            0.5 * (a[1] + b[1]),
            0.5 * (a[2] + b[2]),
        ],
        rotation: z_onto(axis),
        moves: true,
    }
}
