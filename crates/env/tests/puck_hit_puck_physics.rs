//! The puck under rapier's own contacts (no guard, no hand-written friction): it rests still,
//! slides at the Coulomb deceleration μg, bounces off a rim with the configured restitution, and
//! fast shots never leave the table.

use env::Env;
use env::puck_hit::{EnvConfig, PuckHit};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// The arm parked out of the way (near its base, high), the puck placed by the test.
fn scene(cfg: EnvConfig) -> PuckHit {
    let mut env = PuckHit::new(cfg, 0).unwrap();
    env.set_ee([-0.62, 0.0, 0.15]);
    env
}

fn planar_speed(env: &PuckHit) -> f64 {
    let v = env.puck_velocity();
    v[0].hypot(v[1])
}

#[test]
fn a_puck_at_rest_stays_put() {
    let cfg = EnvConfig::default();
    let mut env = scene(cfg.clone());
    env.set_puck([0.3, -0.2], [0.0, 0.0]);
    let start = env.puck_position();
    let mut worst = 0.0_f64;
    for _ in 0..cfg.episode_steps {
        env.step(&[0.0; 3]).unwrap();
        let p = env.puck_position();
        let d = ((0..3).map(|i| (p[i] - start[i]).powi(2)).sum::<f64>()).sqrt();
        worst = worst.max(d);
    }
    assert!(worst < 1e-4, "a resting puck moved {worst} m");
}

/// Shoots the puck from `from` at `v` and returns its speed after each control step until it
/// first comes within `stop_short` of a rim's inner face (or stops).
fn slide(cfg: &EnvConfig, from: [f64; 2], v: [f64; 2]) -> Vec<f64> {
    let mut env = scene(cfg.clone());
    env.set_puck(from, v);
    let [rx, ry] = cfg.puck_reach();
    let mut speeds = vec![planar_speed(&env)];
    for _ in 0..2000 {
        env.step(&[0.0; 3]).unwrap();
        let p = env.puck_position();
        if p[0].abs() > rx - 0.05 || p[1].abs() > ry - 0.05 {
            break;
        }
        speeds.push(planar_speed(&env));
        if speeds.last() == Some(&0.0) {
            break;
        }
    }
    speeds
}

#[test]
fn a_sliding_puck_slows_at_mu_g() {
    let cfg = EnvConfig::default();
    let a = cfg.puck_table_friction * cfg.gravity;
    // 3 m/s along the long axis: the speed falls linearly at μg until the far rim.
    let speeds = slide(&cfg, [-0.6, 0.2], [3.0, 0.0]);
    let t = (speeds.len() - 1) as f64 * cfg.ctrl_dt;
    assert!(t > 0.3, "reached the rim after {t} s");
    let decel = (speeds[0] - speeds[speeds.len() - 1]) / t;
    assert!(
        (decel - a).abs() < 0.1 * a,
        "decelerated at {decel} m/s², μg = {a}"
    );
    // 1 m/s: it stops after v²/(2μg).
    let mut env = scene(cfg.clone());
    env.set_puck([-0.3, 0.25], [1.0, 0.0]);
    for _ in 0..(2.0 / a / cfg.ctrl_dt) as usize {
        env.step(&[0.0; 3]).unwrap();
    }
    assert!(
        planar_speed(&env) < 1e-3,
        "still sliding at {}",
        planar_speed(&env)
    );
    let travelled = env.puck_position()[0] + 0.3;
    let expected = 1.0 / (2.0 * a);
    assert!(
        (travelled - expected).abs() < 0.1 * expected,
        "stopped after {travelled} m, v²/(2μg) = {expected}"
    );
}

/// Sends the puck along +x at `v` into the far rim and returns (speed just before, just after).
fn bounce(restitution: f64, v: f64) -> (f64, f64) {
    let cfg = EnvConfig {
        rim_restitution: restitution,
        ..EnvConfig::default()
    };
    let mut env = scene(cfg);
    env.set_puck([0.6, 0.1], [v, 0.0]);
    let mut before = 0.0;
    for _ in 0..480 {
        let vx = env.puck_velocity()[0];
        env.step(&[0.0; 3]).unwrap();
        let after = env.puck_velocity();
        if after[0] < 0.0 {
            return (vx, -after[0]);
        }
        before = vx;
    }
    panic!("no bounce within 2 s, last vx {before}");
}

#[test]
fn a_rim_returns_the_configured_restitution() {
    for e in [0.5, 0.8] {
        let (before, after) = bounce(e, 5.0);
        let ratio = after / before;
        assert!(
            (ratio - e).abs() < 0.1,
            "restitution {e}: came back at {after} from {before} (ratio {ratio})"
        );
    }
}

#[test]
fn fast_shots_never_leave_the_table() {
    let cfg = EnvConfig {
        rim_restitution: 0.95,
        ..EnvConfig::default()
    };
    let [rx, ry] = cfg.puck_reach();
    // Contacts resolve with a small penetration; anything past 5 mm (an eighth of the rim's
    // thickness) would be on its way through.
    let slack = 5e-3;
    let mut deepest = 0.0_f64;
    let mut env = scene(cfg.clone());
    let mut rng = StdRng::seed_from_u64(2024);
    // Rim hits: a velocity component reversing between two steps, with the speed before it.
    let (mut fastest_hit, mut fast_hits) = (0.0_f64, 0);
    for shot in 0..1000 {
        env.reset(Some(shot));
        env.set_ee([-0.62, 0.0, 0.15]);
        let speed = rng.random_range(0.5..10.0);
        let angle = rng.random_range(0.0..std::f64::consts::TAU);
        // Away from the arm's reach, anywhere else on the surface.
        let start = [rng.random_range(-0.2..rx), rng.random_range(-ry..ry)];
        env.set_puck(start, [speed * angle.cos(), speed * angle.sin()]);
        let mut before = env.puck_velocity();
        for step in 0..240 {
            env.step(&[0.0; 3]).unwrap();
            let [x, y, z] = env.puck_position();
            assert!(
                x.abs() <= rx + slack && y.abs() <= ry + slack && z > 0.0 && z < cfg.rim_height,
                "shot {shot} at {speed:.2} m/s left the table at step {step}: ({x}, {y}, {z})"
            );
            deepest = deepest.max(x.abs() - rx).max(y.abs() - ry);
            let v = env.puck_velocity();
            let speed = before[0].hypot(before[1]);
            if (v[0] * before[0] < 0.0 || v[1] * before[1] < 0.0) && speed > 0.5 {
                fastest_hit = fastest_hit.max(speed);
                fast_hits += usize::from(speed > 5.0);
            }
            before = v;
        }
    }
    eprintln!(
        "deepest rim penetration {deepest:.5} m, fastest rim hit {fastest_hit:.2} m/s, \
         {fast_hits} hits above 5 m/s"
    );
    // The shots did reach the rims fast, again and again: the bound above was tested where it
    // is hardest. (2490 hits above 5 m/s here; a puck damped at 2 /s, which loses speed on its
    // way, makes 562, at 10 /s 139; a shot starting next to a rim hits at its set speed, so the
    // count, not the fastest, is what tells.)
    assert!(
        fastest_hit > 8.0 && fast_hits > 1500,
        "{fastest_hit} m/s, {fast_hits}"
    );
}
