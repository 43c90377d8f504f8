//! `Env::bodies`, what a viewer draws, says where the simulated bodies are: PuckHit's mallet,
//! puck and striker rod where the simulation has them, KukaReach's capsules where its
//! clearance is measured from.

use env::kuka_reach::{KukaReach, ReachConfig};
use env::puck_hit::{EnvConfig, PuckHit};
use env::{Body, Env, Shape};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// The point `along` the body's z axis from its origin, in the world.
fn on_axis(b: &Body, along: f64) -> Vector3<f64> {
    let [x, y, z, w] = b.rotation;
    let r = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
    Vector3::from(b.position) + r * Vector3::new(0.0, 0.0, along)
}

fn named<'a>(bodies: &'a [Body], name: &str) -> &'a Body {
    bodies
        .iter()
        .find(|b| b.name == name)
        .unwrap_or_else(|| panic!("no body {name}"))
}

#[test]
fn puck_hits_bodies_are_where_the_simulation_has_them() {
    let mut env = PuckHit::new(EnvConfig::default(), 4).unwrap();
    env.reset(Some(4));
    for step in 0..60 {
        let bodies = env.bodies();
        let names: std::collections::BTreeSet<_> = bodies.iter().map(|b| &b.name).collect();
        assert_eq!(names.len(), bodies.len(), "names repeat");
        assert_eq!(named(&bodies, "mallet").position, env.ee_position());
        assert_eq!(named(&bodies, "puck").position, env.puck_position());
        // The striker rod (link 7's cylinder) ends at the mallet's centre.
        let rod = bodies
            .iter()
            .find(|b| {
                b.name.starts_with("arm/link_7/") && matches!(b.shape, Shape::Cylinder { .. })
            })
            .expect("the striker rod");
        let Shape::Cylinder { length, .. } = rod.shape else {
            unreachable!()
        };
        let tip = on_axis(rod, 0.5 * length);
        let gap = (tip - Vector3::from(env.ee_position())).norm();
        assert!(
            gap < 1e-3,
            "step {step}: the rod ends {gap} m from the mallet"
        );
        // The table's top is under the puck: its upper face at z = 0.
        let top = named(&bodies, "table/top");
        let Shape::Cuboid { half_extents } = top.shape else {
            panic!("the table top is a box")
        };
        assert!((top.position[2] + half_extents[2]).abs() < 1e-12);
        env.step(&[0.4, -0.2, -0.1]).unwrap();
    }
}

#[test]
fn kuka_reachs_capsules_give_the_clearance_the_env_reports() {
    let mut env = KukaReach::new(ReachConfig::default(), 2).unwrap();
    env.reset(Some(2));
    let radius = ReachConfig::default().link_radius;
    for _ in 0..40 {
        let step = env.step(&[1.0, -1.0, 0.5, 1.0, 0.0, -0.5, 0.2]).unwrap();
        let bodies = env.bodies();
        let mut clearance = f64::INFINITY;
        for b in bodies.iter().filter(|b| b.name.starts_with("arm/")) {
            let Shape::Capsule { radius: r, length } = b.shape else {
                panic!("{} is a capsule", b.name)
            };
            assert_eq!(r, radius);
            let (pa, pb) = (on_axis(b, -0.5 * length), on_axis(b, 0.5 * length));
            for o in &env.scene().obstacles {
                let c = Vector3::from(o.center);
                let ab = pb - pa;
                let t = ((c - pa).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
                let gap = (pa + ab * t - c).norm() - o.radius - r;
                clearance = clearance.min(gap);
            }
        }
        assert!(
            (clearance - step.info.clearance).abs() < 1e-9,
            "bodies give {clearance}, the env {}",
            step.info.clearance
        );
        let obstacles = bodies
            .iter()
            .filter(|b| b.name.starts_with("obstacle_"))
            .count();
        assert_eq!(obstacles, env.scene().obstacles.len());
    }
}
