//! 1000 seeded shots at up to 10 m/s: continuous collision detection keeps the puck on the table.

use env::{Env, EnvConfig, PuckHit};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

#[test]
fn fast_shots_never_leave_the_table() {
    let cfg = EnvConfig {
        puck_table_friction: 0.0,
        puck_linear_damping: 0.0,
        rim_restitution: 0.95,
        ..EnvConfig::default()
    };
    let [rx, ry] = cfg.puck_reach();
    // Contacts resolve with a small allowed penetration; anything past a millimetre is a leak.
    let slack = 1e-3;
    let mut env = PuckHit::new(cfg, 0).unwrap();
    let mut rng = StdRng::seed_from_u64(2024);
    let mut fastest = 0.0_f64;
    for shot in 0..1000 {
        env.reset(Some(shot));
        env.set_ee([-0.9, 0.45, 0.28]);
        let speed = rng.random_range(0.5..10.0);
        let angle = rng.random_range(0.0..std::f64::consts::TAU);
        let start = [rng.random_range(-rx..rx), rng.random_range(-ry..ry)];
        env.set_puck(start, [speed * angle.cos(), speed * angle.sin()]);
        for step in 0..240 {
            env.step(&[0.0; 3]).unwrap();
            let [x, y, _] = env.puck_position();
            assert!(
                x.abs() <= rx + slack && y.abs() <= ry + slack,
                "shot {shot} at {speed:.2} m/s left the table at step {step}: ({x}, {y})"
            );
            let v = env.puck_velocity();
            fastest = fastest.max(v[0].hypot(v[1]));
        }
    }
    assert!(fastest > 9.0, "the shots never got fast: {fastest}");
}
