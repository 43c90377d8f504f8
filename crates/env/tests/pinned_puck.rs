//! The end effector cannot squeeze the puck out of the table: driven at full speed into a puck
//! resting against a rim (each of the four, and a corner) or pinning it from any angle, the puck
//! stays inside the rims. (A kinematic sphere that could reach the rims pushed a pinned puck
//! through them: CEP-PPO found this, the puck left the table and the distance term exploded.)

use env::{Env, EnvConfig, PuckHit, obs_index};

fn inside(cfg: &EnvConfig, p: [f64; 3]) -> bool {
    p[0].abs() <= 0.5 * cfg.table_length - cfg.puck_radius + 1e-3
        && p[1].abs() <= 0.5 * cfg.table_width - cfg.puck_radius + 1e-3
}

#[test]
fn a_pinned_puck_stays_on_the_table() {
    let cfg = EnvConfig::default();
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
    ];
    for (puck, dir) in cases {
        for height in [cfg.ee_radius, cfg.ee_radius + 0.01, 0.06] {
            env.reset(Some(1));
            env.set_puck(puck, [0.0, 0.0]);
            let norm = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
            let back = 0.12;
            env.set_ee([
                puck[0] - dir[0] / norm * back,
                puck[1] - dir[1] / norm * back,
                height,
            ]);
            let v = [2.0 * dir[0] / norm, 2.0 * dir[1] / norm, 0.0];
            for step in 0..300 {
                let s = env.step(&v).unwrap();
                let p = [
                    s.obs[obs_index::PUCK_POS],
                    s.obs[obs_index::PUCK_POS + 1],
                    s.obs[obs_index::PUCK_POS + 2],
                ];
                assert!(
                    inside(&cfg, p),
                    "puck {puck:?} pushed along {dir:?} at height {height}: {p:?} after {step} steps"
                );
            }
        }
    }
}
