//! The end effector moving into the puck sets it moving in the push direction, for both robots
//! (the iiwa from the pushes it can reach).

use env::Env;
use env::puck_hit::{EnvConfig, PuckHit, Robot};

fn speed_of(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[test]
fn pushes_move_the_puck_along_the_push() {
    for (robot, centre) in [
        (Robot::Point, [0.0, 0.0]),
        (Robot::Iiwa, [-0.55, 0.0]), /* every start inside iiwa.max_reach */
    ] {
        let mut ran = 0;
        for angle_deg in [0.0_f64, 30.0, 90.0, 135.0, 200.0, 300.0, -30.0] {
            let a = angle_deg.to_radians();
            let (ux, uy) = (a.cos(), a.sin());
            let cfg = EnvConfig {
                robot,
                ..EnvConfig::default()
            };
            let height = cfg.ee_radius + 0.002;
            let mut env = PuckHit::new(cfg, 1).unwrap();
            env.set_puck(centre, [0.0, 0.0]);
            let at = [centre[0] - 0.12 * ux, centre[1] - 0.12 * uy, height];
            let got = env.set_ee(at);
            if (0..3).any(|i| (got[i] - at[i]).abs() > 1e-3) {
                continue; // out of the arm's reach
            }
            ran += 1;
            // 1 m/s for the point; 0.6 m/s for the arm, which does what its speed limits allow
            // of it (radially ≈ 0.39 m/s), level, along the push.
            let speed = if robot == Robot::Point { 1.0 } else { 0.6 };
            for _ in 0..60 {
                env.step(&[speed * ux, speed * uy, 0.0]).unwrap();
            }
            let v = env.puck_velocity();
            let p = env.puck_position();
            let along = v[0] * ux + v[1] * uy;
            let across = (v[0] * uy - v[1] * ux).abs();
            assert!(
                along > 0.5 * speed,
                "{robot:?} {angle_deg}°: puck speed along the push {along}"
            );
            let tol = 0.05;
            assert!(
                across < tol * along,
                "{robot:?} {angle_deg}°: sideways {across} vs along {along}"
            );
            let moved = (p[0] - centre[0]) * ux + (p[1] - centre[1]) * uy;
            assert!(
                moved > 0.02,
                "{robot:?} {angle_deg}°: puck did not move: {p:?}"
            );
        }
        assert!(ran >= 3, "{robot:?}: only {ran} pushes in reach");
    }
}

#[test]
fn passing_over_the_puck_does_not_move_it() {
    for (robot, centre) in [
        (Robot::Point, [0.0, 0.0]),
        (Robot::Iiwa, [-0.55, 0.0]), /* every start inside iiwa.max_reach */
    ] {
        let cfg = EnvConfig {
            robot,
            ..EnvConfig::default()
        };
        let mut env = PuckHit::new(cfg, 1).unwrap();
        env.set_puck(centre, [0.0, 0.0]);
        env.set_ee([centre[0] - 0.15, centre[1], 0.05]);
        for _ in 0..60 {
            env.step(&[1.0, 0.0, 0.0]).unwrap();
        }
        // At rest on the table; a hit would leave it at least centimetres per second.
        let v = env.puck_velocity();
        assert!(speed_of(v) < 1e-4, "{robot:?}: {v:?}");
    }
}
