//! A puck sliding alone slows down as its sliding friction and damping predict.
//!
//! With Coulomb deceleration a = mu g and viscous damping c, dv/dt = -a - c v, so
//! v(t) = (v0 + a/c) e^{-c t} - a/c until it stops. The simulation integrates this with explicit
//! steps of 1/240 s, which differs from the exact law by O(c dt) relative: the tolerance is 0.5 %.

use env::{Env, EnvConfig, PuckHit};

fn speed(env: &PuckHit) -> f64 {
    let v = env.puck_velocity();
    v[0].hypot(v[1])
}

fn slide(cfg: EnvConfig, v0: [f64; 2], seconds: f64) -> f64 {
    let steps = (seconds / cfg.ctrl_dt).round() as usize;
    let mut env = PuckHit::new(cfg, 0).unwrap();
    env.set_ee([-0.9, 0.4, 0.25]);
    env.set_puck([-0.6, -0.2], v0);
    for _ in 0..steps {
        env.step(&[0.0; 3]).unwrap();
    }
    speed(&env)
}

#[test]
fn friction_and_damping_follow_the_closed_form() {
    let cfg = EnvConfig {
        puck_table_friction: 0.05,
        puck_linear_damping: 0.3,
        ..EnvConfig::default()
    };
    let (a, c) = (
        cfg.puck_table_friction * cfg.gravity,
        cfg.puck_linear_damping,
    );
    let v0 = 1.2_f64;
    for t in [0.25, 0.5, 0.75] {
        let expected = (v0 + a / c) * (-c * t).exp() - a / c;
        let got = slide(cfg.clone(), [v0 * 0.8, v0 * 0.6], t);
        assert!(
            (got - expected).abs() <= 5e-3 * expected,
            "t = {t}: speed {got}, closed form {expected}"
        );
    }
}

#[test]
fn pure_coulomb_friction_stops_the_puck_at_v0_over_mu_g() {
    let cfg = EnvConfig {
        puck_table_friction: 0.2,
        puck_linear_damping: 0.0,
        ..EnvConfig::default()
    };
    let a = cfg.puck_table_friction * cfg.gravity;
    let v0 = 0.9;
    // Linear decay before the stop, rest after it.
    let t = 0.2;
    let got = slide(cfg.clone(), [v0, 0.0], t);
    assert!(
        (got - (v0 - a * t)).abs() < 1e-3 * v0,
        "speed {got} at {t} s"
    );
    assert_eq!(slide(cfg, [v0, 0.0], 1.1 * v0 / a), 0.0);
}

#[test]
fn pure_damping_decays_exponentially() {
    let cfg = EnvConfig {
        puck_table_friction: 0.0,
        puck_linear_damping: 0.8,
        ..EnvConfig::default()
    };
    let got = slide(cfg, [0.0, 0.7], 0.5);
    let expected = 0.7 * (-0.8_f64 * 0.5).exp();
    assert!(
        (got - expected).abs() < 5e-3 * expected,
        "{got} vs {expected}"
    );
}
