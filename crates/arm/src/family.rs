//! Scene families: each of the paper's six environments ("Reactive Motion Generation
//! Environments": 1 sphere, 3 spheres, a cross, a double cross, cage I, cage II around the
//! target) as a layout with two continuous parameters, so that a scene of the benchmark can be
//! chosen from its family by calibrating on the baselines (docs/reactive.md, "Calibrated
//! scenes"). A scene file gives `[family]` instead of `[[obstacle]]` entries:
//!
//! ```toml
//! name = "Cross"
//! target = [0.45, 0.45, 0.45]
//! target_rpy = [3.1416, 0.0, -2.3562]
//! [family]
//! kind = "cross"
//! spacing = 0.08
//! offset = 0.1
//! ```
//!
//! Geometry (base frame, m). Starts are drawn around the flange position (0.43, -0.45, 0.41)
//! and the target sits at (0.45, 0.45, 0.45), so the straight start–target line runs along +y at
//! x ≈ 0.44, z ≈ 0.43. `offset` moves a layout along +x, away from the robot's base and off that
//! line; 0 puts it on the line. Five of the six hard scenes (configs/reactive/*.toml) are members:
//! 1 Obstacle (radius 0.1, offset 0.05), Cross and Double Cross (spacing 0.1, offset 0.05),
//! Cage I (size 0.6, radius 0.05), Cage II (size 0.64, radius 0.05); 3 Obstacles is the
//! three-sphere layout at offset 0 with radii 0.08, 0.07, 0.07.

use serde::{Deserialize, Serialize};

use crate::Sphere;

/// Where the layouts of the line-blocking families are centred for `offset` 0 (m): on the
/// straight start–target line at its crossing of y = 0.
const LINE: [f64; 3] = [0.45, 0.0, 0.45];

/// Radius of the spheres of the crosses, m (the hard scenes').
const CROSS_SPHERE: f64 = 0.05;

/// One family and its member's parameters (`kind` picks the family).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Family {
    /// One sphere of `radius` centred at (0.45 + offset, 0, 0.45).
    OneSphere {
        /// Sphere radius, m.
        radius: f64,
        /// Shift along +x off the line, m.
        offset: f64,
    },
    /// Three spheres of `radius`: one on the line at (0.45 + offset, -0.05, 0.45), and two
    /// further on at y = 0.2, 0.15 m above and below the line and 0.1 m either side of it in x
    /// (all shifted by `offset` along +x).
    ThreeSpheres {
        /// Radius of each sphere, m.
        radius: f64,
        /// Shift along +x off the line, m.
        offset: f64,
    },
    /// Nine spheres (r = 0.05 m) forming a plus sign in the plane y = 0.05: a centre at
    /// (0.45 + offset, 0.05, 0.45) and two spheres on each of the four arms (along x and z),
    /// `spacing` apart.
    Cross {
        /// Distance between neighbouring sphere centres, m.
        spacing: f64,
        /// Shift along +x off the line, m.
        offset: f64,
    },
    /// Two crosses one behind the other: the plus sign of [`Family::Cross`] in the plane
    /// y = -0.05, then an "×" in the plane y = 0.2 — a centre sphere and two on each diagonal,
    /// at (±0.8, ±0.8) and (±1.6, ±1.6) × `spacing` (18 spheres of r = 0.05 m, all shifted by
    /// `offset` along +x).
    DoubleCross {
        /// Distance between neighbouring sphere centres of the plus sign, m.
        spacing: f64,
        /// Shift along +x off the line, m.
        offset: f64,
    },
    /// Spheres of `radius` on the 8 corners of a cube of edge `size` centred on the target.
    CageI {
        /// Edge length of the cube, m.
        size: f64,
        /// Sphere radius, m.
        radius: f64,
    },
    /// Spheres of `radius` on the 8 corners and the 12 edge midpoints of a cube of edge `size`
    /// centred on the target (only the six face centres stay open).
    CageIi {
        /// Edge length of the cube, m.
        size: f64,
        /// Sphere radius, m.
        radius: f64,
    },
}

impl Family {
    /// The family's config key (`one_sphere`, …, `cage_ii`).
    pub fn kind(&self) -> &'static str {
        match self {
            Self::OneSphere { .. } => "one_sphere",
            Self::ThreeSpheres { .. } => "three_spheres",
            Self::Cross { .. } => "cross",
            Self::DoubleCross { .. } => "double_cross",
            Self::CageI { .. } => "cage_i",
            Self::CageIi { .. } => "cage_ii",
        }
    }

    /// The member's parameters as `key=value` pairs, in declaration order.
    pub fn parameters(&self) -> Vec<(&'static str, f64)> {
        match *self {
            Self::OneSphere { radius, offset } | Self::ThreeSpheres { radius, offset } => {
                vec![("radius", radius), ("offset", offset)]
            }
            Self::Cross { spacing, offset } | Self::DoubleCross { spacing, offset } => {
                vec![("spacing", spacing), ("offset", offset)]
            }
            Self::CageI { size, radius } | Self::CageIi { size, radius } => {
                vec![("size", size), ("radius", radius)]
            }
        }
    }

    /// Checks the parameters: every length finite, radii and sizes > 0, offsets within ±0.5 m.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        for (key, v) in self.parameters() {
            let ok = v.is_finite()
                && if key == "offset" {
                    v.abs() <= 0.5
                } else {
                    v > 0.0 && v <= 1.0
                };
            if !ok {
                let want = if key == "offset" {
                    "a finite number within ±0.5 m"
                } else {
                    "a finite number in (0, 1] m"
                };
                return Err((key, format!("{v} is out of range; expected {want}")));
            }
        }
        Ok(())
    }

    /// The member's spheres for a scene whose target position is `target`.
    pub fn obstacles(&self, target: [f64; 3]) -> Vec<Sphere> {
        let sphere = |c: [f64; 3], radius: f64| Sphere { center: c, radius };
        let at = |offset: f64, y: f64, dx: f64, dz: f64| [LINE[0] + offset + dx, y, LINE[2] + dz];
        match *self {
            Self::OneSphere { radius, offset } => vec![sphere(at(offset, 0.0, 0.0, 0.0), radius)],
            Self::ThreeSpheres { radius, offset } => vec![
                sphere(at(offset, -0.05, 0.0, 0.0), radius),
                sphere(at(offset, 0.2, 0.1, 0.15), radius),
                sphere(at(offset, 0.2, -0.1, -0.15), radius),
            ],
            Self::Cross { spacing, offset } => plus(offset, 0.05, spacing)
                .into_iter()
                .map(|c| sphere(c, CROSS_SPHERE))
                .collect(),
            Self::DoubleCross { spacing, offset } => {
                let mut centres = plus(offset, -0.05, spacing);
                centres.push(at(offset, 0.2, 0.0, 0.0));
                for k in [0.8, 1.6] {
                    let d = k * spacing;
                    for (dx, dz) in [(-d, -d), (-d, d), (d, -d), (d, d)] {
                        centres.push(at(offset, 0.2, dx, dz));
                    }
                }
                centres
                    .into_iter()
                    .map(|c| sphere(c, CROSS_SPHERE))
                    .collect()
            }
            Self::CageI { size, radius } => cube(target, size, false)
                .into_iter()
                .map(|c| sphere(c, radius))
                .collect(),
            Self::CageIi { size, radius } => cube(target, size, true)
                .into_iter()
                .map(|c| sphere(c, radius))
                .collect(),
        }
    }
}

/// The nine centres of a plus sign in the plane `y`, centred `offset` along +x off the line.
fn plus(offset: f64, y: f64, spacing: f64) -> Vec<[f64; 3]> {
    let c = [LINE[0] + offset, y, LINE[2]];
    let mut out = vec![c];
    for k in [-2.0, -1.0, 1.0, 2.0] {
        out.push([c[0] + k * spacing, y, c[2]]);
        out.push([c[0], y, c[2] + k * spacing]);
    }
    out
}

/// The corners (and with `edges` the edge midpoints) of a cube of edge `size` centred on `c`.
fn cube(c: [f64; 3], size: f64, edges: bool) -> Vec<[f64; 3]> {
    let h = size / 2.0;
    let mut out = Vec::new();
    for i in [-1.0, 0.0, 1.0] {
        for j in [-1.0, 0.0, 1.0] {
            for k in [-1.0, 0.0, 1.0] {
                let zeros = [i, j, k].iter().filter(|v| **v == 0.0).count();
                if zeros == 0 || (edges && zeros == 1) {
                    out.push([c[0] + i * h, c[1] + j * h, c[2] + k * h]);
                }
            }
        }
    }
    out
}
