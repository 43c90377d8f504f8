//! The end effector cannot get the puck off the table, with no guard on the puck's state: driven
//! at full speed into a puck resting against a rim (each of the four, and a corner), landing on
//! it, or sliding over it, the puck stays inside the rims and below the ~(1 + e)·2 m/s a 2 m/s
//! striker can give it. For both robots: the kinematic point (not force-limited: the harsher
//! case) and the iiwa wherever it reaches. (CEP-PPO's exploration once found two ways out: a
//! sphere that could reach the rims squeezed a pinned puck through them, and one pressing a
//! height-locked puck from above made rapier kick it through a rim; returns fell to −10⁷.)

use env::Env;
use env::puck_hit::{EnvConfig, PuckHit, Robot, obs_index};

/// Both robots; cases whose end-effector start the iiwa cannot reach within 1 cm are skipped
/// for it (`placed` says whether a case ran).
fn robots() -> [EnvConfig; 2] {
    [Robot::Point, Robot::Iiwa].map(|robot| EnvConfig {
        robot,
        ..EnvConfig::default()
    })
}

fn placed(env: &mut PuckHit, at: [f64; 3]) -> bool {
    let got = env.set_ee(at);
    (0..3).map(|i| (got[i] - at[i]).powi(2)).sum::<f64>().sqrt() < 0.01
}

/// The puck position in an observation.
fn puck_of(obs: &[f64]) -> [f64; 3] {
    let p = &obs[obs_index::PUCK_POS..obs_index::PUCK_POS + 3];
    [p[0], p[1], p[2]]
}

fn inside(cfg: &EnvConfig, p: [f64; 3]) -> bool {
    p[0].abs() <= 0.5 * cfg.table_length - cfg.puck_radius + 1e-3
        && p[1].abs() <= 0.5 * cfg.table_width - cfg.puck_radius + 1e-3
}

#[test]
fn a_pinned_puck_stays_on_the_table() {
    for cfg in robots() {
        let mut ran = 0;
        let (hl, hw) = (0.5 * cfg.table_length, 0.5 * cfg.table_width);
        let r = cfg.puck_radius;
        let mut env = PuckHit::new(cfg.clone(), 0).unwrap();
        // Puck against a rim (or a corner), the end effector behind it, pushing towards the rim.
        let cases: Vec<([f64; 2], [f64; 2])> = vec![
            ([hl - r, 0.0], [1.0, 0.0]),
            ([-hl + r, 0.1], [-1.0, 0.0]),
            ([0.2, hw - r], [0.0, 1.0]),
            ([-0.3, -hw + r], [0.0, -1.0]),
            ([hl - r, hw - r], [1.0, 1.0]),
            ([hl - r, -0.2], [1.0, 0.3]),
            ([0.5, hw - r], [0.2, 1.0]),
            ([-0.45, hw - r], [0.0, 1.0]),
            ([-0.5, -hw + r], [-0.3, -1.0]),
        ];
        for (puck, dir) in cases {
            for height in [cfg.ee_radius, cfg.ee_radius + 0.01, 0.06] {
                env.reset(Some(1));
                env.set_puck(puck, [0.0, 0.0]);
                let norm = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
                let back = 0.12;
                let at = [
                    puck[0] - dir[0] / norm * back,
                    puck[1] - dir[1] / norm * back,
                    height,
                ];
                if !placed(&mut env, at) {
                    continue;
                }
                ran += 1;
                let v = [2.0 * dir[0] / norm, 2.0 * dir[1] / norm, 0.0];
                for step in 0..300 {
                    let s = env.step(&v).unwrap();
                    let p = puck_of(&s.obs);
                    assert!(
                        inside(&cfg, p),
                        "{:?}: puck {puck:?} pushed along {dir:?} at height {height}: {p:?} after {step} steps",
                        cfg.robot
                    );
                }
            }
        }
        assert!(ran >= 6, "{:?} ran only {ran} cases", cfg.robot);
    }
}

#[test]
fn an_end_effector_landing_on_the_puck_does_not_launch_it() {
    for cfg in robots() {
        let mut env = PuckHit::new(cfg.clone(), 0).unwrap();
        let mut fastest = 0.0f64;
        for (k, offset) in [0.0, 0.01, 0.02, 0.03, 0.04, 0.05].iter().enumerate() {
            for v in [
                [0.0, 0.0, -2.0],
                [1.0, 0.5, -2.0],
                [-2.0, 0.0, -1.0],
                [0.3, -2.0, -2.0],
            ] {
                env.reset(Some(k as u64));
                env.set_puck([-0.45, 0.0], [0.0, 0.0]);
                assert!(placed(&mut env, [-0.45 + offset, 0.0, 0.12]));
                for _ in 0..240 {
                    let s = env.step(&v).unwrap();
                    let p = puck_of(&s.obs);
                    let vel = &s.obs[obs_index::PUCK_VEL..obs_index::PUCK_VEL + 2];
                    fastest = fastest.max(vel[0].hypot(vel[1]));
                    assert!(
                        inside(&cfg, p),
                        "offset {offset}, command {v:?}: puck at {p:?}"
                    );
                }
            }
        }
        // A 2 m/s sphere gives a puck at most ~(1 + e)·2 m/s; anything far above is an artefact.
        assert!(fastest < 5.0, "{:?}: puck reached {fastest} m/s", cfg.robot);
    }
}

#[test]
fn an_end_effector_sliding_over_the_puck_does_not_launch_it() {
    // The case CEP-PPO's exploration found: the sphere low over the puck, off its centre,
    // drifting sideways and down. Before the point's end effector rested on the puck's top,
    // rapier launched the puck at ~20 000 m/s through a rim.
    for cfg in robots() {
        let mut env = PuckHit::new(cfg.clone(), 0).unwrap();
        for (dx, dy) in [(0.0145, 0.0153), (0.02, 0.0), (0.0, -0.025), (0.03, 0.01)] {
            for v in [
                [-0.78, 0.0, -0.07],
                [0.5, 0.5, -0.3],
                [0.0, -1.0, -0.1],
                [2.0, 0.0, -2.0],
            ] {
                env.reset(Some(7));
                env.set_puck([-0.46, 0.15], [-0.6, 0.36]);
                assert!(placed(
                    &mut env,
                    [
                        -0.46 - dx,
                        0.15 - dy,
                        cfg.puck_height + cfg.ee_radius + 0.002
                    ]
                ));
                for step in 0..240 {
                    let s = env.step(&v).unwrap();
                    let p = puck_of(&s.obs);
                    let vel = &s.obs[obs_index::PUCK_VEL..obs_index::PUCK_VEL + 2];
                    let speed = vel[0].hypot(vel[1]);
                    assert!(speed < 5.0, "{:?}: {speed} m/s at step {step}", cfg.robot);
                    assert!(
                        inside(&cfg, p),
                        "({dx}, {dy}) {v:?}: puck at {p:?} at step {step}"
                    );
                }
            }
        }
    }
}
