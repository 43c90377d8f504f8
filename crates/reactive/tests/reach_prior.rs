//! The reaching prior composed with a high-level Gaussian over the flange's acceleration: the
//! pulled-back expert moves J q̈ towards μ_H where no rule binds, and never past the rules.

use cep::{Gaussian, Prior};
use env::kuka_reach::obs;
use nalgebra::DVector;
use reactive::ReachPrior;
use reactive::{Kinematics, ReactiveCep, Sphere, kinematics::Arm};

fn observation(q: &[f64], qd: &[f64], target: [f64; 3]) -> Vec<f64> {
    let x = Kinematics::new(&Arm::kuka_lwr(), q).flange();
    let mut o = q.to_vec();
    o.extend_from_slice(qd);
    o.extend_from_slice(x.as_slice());
    o.extend_from_slice(&target);
    o.extend((0..3).map(|i| x[i] - target[i]));
    assert_eq!(o.len(), obs::DIM);
    o
}

#[test]
fn a_sharp_high_level_gaussian_sets_the_flange_acceleration() {
    let prior = ReachPrior::new(ReactiveCep::default(), Vec::new(), 0.06).unwrap();
    assert_eq!(prior.high_level_dim(), Some(3));
    let q = [-0.8, -0.6, 0.0, 1.4, 0.0, -0.6, 0.0];
    let o = observation(&q, &[0.0; 7], [0.45, 0.45, 0.45]);
    let kin = Kinematics::new(&Arm::kuka_lwr(), &q);
    let j = kin.flange_jacobian.rows(0, 3).into_owned();
    let accel = |a: &[f64]| &j * DVector::from_column_slice(a);
    let free = accel(&prior.optimum(&o, 0).unwrap().action);
    let mu = [0.0, 0.0, 5.0];
    let high = Gaussian::isotropic(&mu, 1e-4).unwrap();
    let a = prior.compose(&o, &high, 0).unwrap();
    assert!(!a.fallback);
    let got = accel(&a.action);
    for k in 0..3 {
        assert!(
            (got[k] - mu[k]).abs() < 0.1,
            "{got} vs {mu:?} (prior alone {free})"
        );
    }
    // A broad one leaves the prior's choice nearly alone.
    let broad = Gaussian::isotropic(&mu, 1e6).unwrap();
    let b = accel(&prior.compose(&o, &broad, 0).unwrap().action);
    assert!(
        (&b - &free).norm() < 0.05 * free.norm().max(1.0),
        "{b} vs {free}"
    );
}

#[test]
fn the_obstacle_rule_holds_against_the_high_level_gaussian() {
    // An obstacle 8 cm in front of the flange, the flange moving towards it at 0.5 m/s, the
    // agent pulling straight into it at 50 m/s²: the acceleration-level rule on the hand
    // capsule's closest point (n · p̈ <= -α ṗ_n - β) cuts the pull down.
    let q = [-0.8, -0.6, 0.0, 1.4, 0.0, -0.6, 0.0];
    let arm = Arm::kuka_lwr();
    let kin = Kinematics::new(&arm, &q);
    let x = kin.flange();
    let centre = [x[0], x[1] + 0.08 + 0.06 + 0.03, x[2]];
    let obstacles = vec![Sphere {
        center: centre,
        radius: 0.03,
    }];
    let prior = ReachPrior::new(ReactiveCep::default(), obstacles.clone(), 0.06).unwrap();
    let j = kin.flange_jacobian.rows(0, 3).into_owned();
    let pinv = j.clone().pseudo_inverse(1e-9).unwrap();
    let qd: Vec<f64> = (&pinv * DVector::from_column_slice(&[0.0, 0.5, 0.0]))
        .iter()
        .copied()
        .collect();
    let o = observation(&q, &qd, [0.45, 0.45, 0.45]);
    let into = Gaussian::isotropic(&[0.0, 50.0, 0.0], 1e-4).unwrap();
    let a = prior.compose(&o, &into, 0).unwrap().action;
    let y_accel = (&j * DVector::from_column_slice(&a))[1];
    assert!(y_accel < 10.0, "the rule cut the pull: {y_accel}");
    // Without the obstacle the same pull goes through.
    let free = ReachPrior::new(ReactiveCep::default(), Vec::new(), 0.06).unwrap();
    let b = free.compose(&o, &into, 0).unwrap().action;
    assert!((&j * DVector::from_column_slice(&b))[1] > 45.0);
    assert!(reactive::clearance(&arm, &q, &obstacles, 0.06) > 0.0);
}

#[test]
fn the_acceleration_bound_keeps_the_argmax_executable() {
    let q = [-0.8, -0.6, 0.0, 1.4, 0.0, -0.6, 0.0];
    let o = observation(&q, &[0.0; 7], [0.45, 0.45, 0.45]);
    let pull = Gaussian::isotropic(&[0.0, 0.0, 40.0], 1e-4).unwrap();
    let free = ReachPrior::new(ReactiveCep::default(), Vec::new(), 0.06).unwrap();
    let a = free.compose(&o, &pull, 0).unwrap().action;
    assert!(
        a.iter().any(|v| v.abs() > 2.0),
        "the pull needs more than 2 rad/s²: {a:?}"
    );
    let bounded = free.with_acceleration_bound(2.0);
    let b = bounded.compose(&o, &pull, 0).unwrap();
    assert!(
        !b.fallback && b.action.iter().all(|v| v.abs() <= 2.0),
        "{:?}",
        b.action
    );
}
