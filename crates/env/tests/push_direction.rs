//! The end effector moving into the puck sets it moving in the push direction.

use env::{Env, EnvConfig, PuckHit};

#[test]
fn pushes_move_the_puck_along_the_push() {
    for angle_deg in [0.0_f64, 30.0, 90.0, 135.0, 200.0, 300.0] {
        let a = angle_deg.to_radians();
        let (ux, uy) = (a.cos(), a.sin());
        let cfg = EnvConfig::default();
        let height = cfg.ee_radius + 0.002;
        let mut env = PuckHit::new(cfg, 1).unwrap();
        env.set_puck([0.0, 0.0], [0.0, 0.0]);
        env.set_ee([-0.15 * ux, -0.15 * uy, height]);
        let speed = 1.0;
        for _ in 0..60 {
            env.step(&[speed * ux, speed * uy, 0.0]).unwrap();
        }
        let v = env.puck_velocity();
        let p = env.puck_position();
        let along = v[0] * ux + v[1] * uy;
        let across = (v[0] * uy - v[1] * ux).abs();
        assert!(
            along > 0.5 * speed,
            "{angle_deg}°: puck speed along the push {along}"
        );
        assert!(
            across < 0.05 * along,
            "{angle_deg}°: sideways {across} vs along {along}"
        );
        assert!(
            p[0] * ux + p[1] * uy > 0.02,
            "{angle_deg}°: puck did not move: {p:?}"
        );
    }
}

#[test]
fn passing_over_the_puck_does_not_move_it() {
    let cfg = EnvConfig::default();
    let mut env = PuckHit::new(cfg, 1).unwrap();
    env.set_puck([0.0, 0.0], [0.0, 0.0]);
    env.set_ee([-0.15, 0.0, 0.05]);
    for _ in 0..60 {
        env.step(&[1.0, 0.0, 0.0]).unwrap();
    }
    assert_eq!(env.puck_velocity(), [0.0; 3]);
}
