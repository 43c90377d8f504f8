//! A puck sent square at a rim comes back with the configured restitution as its speed ratio.

use env::{Env, EnvConfig, PuckHit};

/// Sends the puck along +x at `v` into the far rim and returns (speed just before, just after).
fn bounce(restitution: f64, v: f64) -> (f64, f64) {
    let cfg = EnvConfig {
        rim_restitution: restitution,
        puck_table_friction: 0.0,
        puck_linear_damping: 0.0,
        ..EnvConfig::default()
    };
    let mut env = PuckHit::new(cfg, 0).unwrap();
    env.set_ee([-0.9, 0.4, 0.25]);
    env.set_puck([0.5, 0.1], [v, 0.0]);
    let mut before = None;
    for _ in 0..480 {
        let vx = env.puck_velocity()[0];
        env.step(&[0.0; 3]).unwrap();
        let after = env.puck_velocity();
        if after[0] < 0.0 {
            assert!(
                after[1].abs() < 1e-4,
                "a square hit came back sideways: {after:?}"
            );
            return (vx, -after[0]);
        }
        before = Some(vx);
    }
    panic!("no bounce within 2 s, last vx {before:?}");
}

#[test]
fn rebound_speed_ratio_is_the_restitution() {
    for e in [0.3, 0.6, 0.8, 0.95] {
        for v in [0.5, 2.0, 5.0] {
            let (before, after) = bounce(e, v);
            let ratio = after / before;
            assert!(
                (ratio - e).abs() < 0.02,
                "restitution {e}, speed {v}: came back at {after} from {before} (ratio {ratio})"
            );
        }
    }
}
