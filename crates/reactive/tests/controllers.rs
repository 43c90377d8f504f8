//! The reactive controllers' geometry (capsule clearance, closest-point Jacobians, the SO(3)
//! error) and every controller of the benchmark reaching a free target through the
//! [`Controller`] trait.

use nalgebra::{Rotation3, Vector3};
use reactive::kinematics::Arm;
use reactive::{
    Apf, Controller, GoalPose, Kinematics, ReachState, ReactiveCep, Rmp, Sphere, clearance,
    in_collision, orientation_error, proximities,
};

const LINK: f64 = 0.06;

#[test]
fn closest_point_jacobians_match_finite_differences_and_clearance_is_exact() {
    let arm = Arm::kuka_lwr();
    let q = vec![0.3, -0.7, 0.2, 1.3, -0.4, -0.6, 0.5];
    let obstacles = [
        Sphere {
            center: [0.4, 0.1, 0.5],
            radius: 0.08,
        },
        Sphere {
            center: [0.1, -0.3, 0.8],
            radius: 0.05,
        },
    ];
    let kin = Kinematics::new(&arm, &q);
    let prox = proximities(&arm, &kin, &obstacles, LINK);
    assert_eq!(prox.len(), 3 * obstacles.len());
    // The closest gap is the clearance (the base column is far from both obstacles).
    let min = prox
        .iter()
        .map(|p| p.distance)
        .fold(f64::INFINITY, f64::min);
    assert!((min - clearance(&arm, &q, &obstacles, LINK)).abs() < 1e-12);
    // Independently of the closest-point code both share: each capsule's gap to each sphere by
    // a dense sampling of its axis (10 001 points, so within 0.1 mm of the exact minimum).
    let frames = arm.forward(&q);
    let sampled = |a: usize, b: usize, s: &Sphere| {
        let (pa, pb) = (frames[a].translation.vector, frames[b].translation.vector);
        let c = Vector3::from(s.center);
        (0..=10_000)
            .map(|i| (pa + (pb - pa) * (i as f64 / 10_000.0) - c).norm())
            .fold(f64::INFINITY, f64::min)
            - s.radius
            - LINK
    };
    let mut k = 0;
    for &(a, b) in &reactive::LINKS[1..] {
        for s in &obstacles {
            let d = sampled(a, b, s);
            assert!(
                prox[k].distance <= d + 1e-9 && d - prox[k].distance < 1e-4,
                "capsule {a}-{b}: {} vs sampled {d}",
                prox[k].distance
            );
            k += 1;
        }
    }
    let all = reactive::LINKS
        .iter()
        .flat_map(|&(a, b)| obstacles.iter().map(move |s| (a, b, s)))
        .map(|(a, b, s)| sampled(a, b, s))
        .fold(f64::INFINITY, f64::min);
    let exact = clearance(&arm, &q, &obstacles, LINK);
    assert!(
        exact <= all + 1e-9 && all - exact < 1e-4,
        "{exact} vs {all}"
    );
    // d(gap)/dq = nᵀ J: the normal times the closest point's Jacobian, by central differences.
    for (k, p) in prox.iter().enumerate() {
        let grad = p.normal.transpose() * &p.jacobian;
        for i in 0..7 {
            let h = 1e-6;
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[i] += h;
            qm[i] -= h;
            let gap = |q: &[f64]| {
                proximities(&arm, &Kinematics::new(&arm, q), &obstacles, LINK)[k].distance
            };
            let fd = (gap(&qp) - gap(&qm)) / (2.0 * h);
            assert!(
                (fd - grad[i]).abs() < 1e-5,
                "pair {k} joint {i}: {fd} vs {}",
                grad[i]
            );
        }
    }
    // A sphere on the forearm's axis collides; moved 0.2 m away it does not.
    let frames = arm.forward(&q);
    let mid = (frames[4].translation.vector + frames[5].translation.vector) / 2.0;
    let on = [Sphere {
        center: mid.into(),
        radius: 0.01,
    }];
    assert!(in_collision(&arm, &q, &on, LINK));
    // 0.2 m off the forearm's axis, along its frame's x (perpendicular to the axis).
    let off = [Sphere {
        center: (mid + frames[4].rotation * Vector3::x() * 0.2).into(),
        radius: 0.01,
    }];
    assert!(clearance(&arm, &q, &off, LINK) > 0.1);
}

#[test]
fn orientation_error_is_the_rotation_vector_between_the_frames() {
    let target = Rotation3::from_euler_angles(0.3, -0.2, 1.0);
    assert!(orientation_error(&target, &target).norm() < 1e-12);
    let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.25);
    let e = orientation_error(&(turn * target), &target);
    assert!((e - Vector3::z() * 0.25).norm() < 1e-12, "{e}");
}

fn free_goal() -> GoalPose {
    GoalPose {
        position: [0.45, 0.3, 0.5],
        orientation: None,
    }
}

/// Integrates a controller for `steps` at 500 Hz; returns the final configuration.
fn drive(mut step: impl FnMut(&[f64], &[f64]) -> Vec<f64>, q0: &[f64], steps: usize) -> Vec<f64> {
    let arm = Arm::kuka_lwr();
    let (mut q, mut qd) = (q0.to_vec(), vec![0.0; 7]);
    for _ in 0..steps {
        let qdd = step(&q, &qd);
        for i in 0..7 {
            qd[i] += qdd[i].clamp(-50.0, 50.0) / 500.0;
            q[i] += qd[i] / 500.0;
            let l = arm.joints[i].limit;
            if q[i].abs() > l {
                q[i] = q[i].clamp(-l, l);
                qd[i] = 0.0;
            }
        }
    }
    q
}

#[test]
fn every_controller_reaches_a_free_target() {
    let arm = Arm::kuka_lwr();
    let q0 = [-0.8, -0.6, 0.0, 1.4, 0.0, -0.6, 0.0];
    let goal = free_goal();
    let error =
        |q: &[f64]| (Kinematics::new(&arm, q).flange() - Vector3::from(goal.position)).norm();
    let start = error(&q0);
    let controllers: [(&str, Box<dyn Controller>); 3] = [
        ("APF", Box::new(Apf::default())),
        ("RMP", Box::new(Rmp::default())),
        ("CEP", Box::new(ReactiveCep::default())),
    ];
    for (name, c) in controllers {
        let q = drive(
            |q, qd| {
                c.action(
                    &ReachState {
                        arm: &arm,
                        q,
                        qd,
                        goal: &goal,
                        obstacles: &[],
                        link_radius: LINK,
                    },
                    0,
                )
                .unwrap()
            },
            &q0,
            4000,
        );
        assert!(error(&q) < 0.02, "{name}: {start} -> {}", error(&q));
    }
}
