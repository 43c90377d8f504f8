//! The 18-D observation is x_ee, x_puck, x_ee - x_puck, v_puck, v_ee, x_target, checked against
//! the simulator's own state.

use env::Env;
use env::puck_hit::{EnvConfig, OBS_DIM, PuckHit, Robot, obs_index};

fn block(obs: &[f64], start: usize) -> [f64; 3] {
    [obs[start], obs[start + 1], obs[start + 2]]
}

#[test]
fn observation_blocks_match_the_simulator_state() {
    for robot in [Robot::Point, Robot::Iiwa] {
        let cfg = EnvConfig {
            robot,
            ..EnvConfig::default()
        };
        let mut env = PuckHit::new(cfg, 8).unwrap();
        assert_eq!(env.observation_space().dim(), OBS_DIM);
        let obs = env.reset(Some(8));
        assert_eq!(block(&obs, obs_index::EE_VEL), [0.0; 3]);
        env.set_puck([0.1, -0.2], [0.4, 0.25]);
        env.set_ee([-0.6, 0.1, 0.1]);
        // A command inside what the level arm can do from there (radially it reaches ≈ 0.39 m/s).
        let command = if robot == Robot::Point {
            [0.5, -0.25, 0.2]
        } else {
            [0.2, -0.25, 0.15]
        };
        for k in 0..30 {
            let step = env.step(&command).unwrap();
            let obs = step.obs;
            assert_eq!(obs.len(), OBS_DIM);
            // Only the arm has joints whose limits the step reports.
            assert_eq!(
                step.info.joint_limit_ratios.is_some(),
                robot == Robot::Iiwa,
                "{robot:?}"
            );
            let (ee, puck) = (env.ee_position(), env.puck_position());
            assert_eq!(block(&obs, obs_index::EE_POS), ee);
            assert_eq!(block(&obs, obs_index::PUCK_POS), puck);
            let rel = block(&obs, obs_index::EE_MINUS_PUCK);
            for i in 0..3 {
                assert_eq!(rel[i], ee[i] - puck[i]);
            }
            assert_eq!(block(&obs, obs_index::PUCK_VEL), env.puck_velocity());
            let v_ee = block(&obs, obs_index::EE_VEL);
            assert_eq!(v_ee, env.ee_velocity());
            // The point follows the command at once; the arm's striker after its ramp-up.
            let tol = if robot == Robot::Point { 1e-4 } else { 0.03 };
            if robot == Robot::Point || k >= 20 {
                for (got, want) in v_ee.iter().zip(command) {
                    assert!(
                        (got - want).abs() < tol,
                        "{robot:?} step {k}: v_ee {v_ee:?}"
                    );
                }
            }
            assert_eq!(block(&obs, obs_index::TARGET), env.target());
            // The puck is sliding in +x, +y (slowing at μg) and has not been hit.
            let v = env.puck_velocity();
            assert!(v[0] > 0.2 && v[1] > 0.1 && v[2].abs() < 1e-3, "{v:?}");
        }
        let cfg = env.config().clone();
        let t = env.target();
        assert!(t[0] >= cfg.target.x[0] && t[0] <= cfg.target.x[1]);
        assert!(t[1] >= cfg.target.y[0] && t[1] <= cfg.target.y[1]);
    }
}

#[test]
fn start_states_fall_in_their_regions() {
    let cfg = EnvConfig::default();
    let mut env = PuckHit::new(cfg.clone(), 0).unwrap();
    for seed in 0..200 {
        let obs = env.reset(Some(seed));
        let ee = block(&obs, obs_index::EE_POS);
        let puck = block(&obs, obs_index::PUCK_POS);
        let inside = |v: f64, [lo, hi]: [f64; 2]| v >= lo - 1e-6 && v <= hi + 1e-6;
        assert!(inside(ee[0], cfg.ee_start.x) && inside(ee[1], cfg.ee_start.y));
        assert!(inside(ee[2], cfg.ee_start.z));
        assert!(inside(puck[0], cfg.puck_start.x) && inside(puck[1], cfg.puck_start.y));
        assert!((puck[2] - 0.5 * cfg.puck_height).abs() < 1e-7);
    }
}

/// Every velocity in the observation is of the control period just finished: v_ee and v_puck
/// equal their block's position change over the period divided by ctrl_dt, within 1e-3 m/s,
/// from the first step on. On the arm from rest, a v_ee one period stale reads 0 after the first
/// step while the striker has moved about a millimetre.
#[test]
fn observed_velocities_are_of_the_period_just_finished() {
    for robot in [Robot::Point, Robot::Iiwa] {
        let cfg = EnvConfig {
            robot,
            ..EnvConfig::default()
        };
        let dt = cfg.ctrl_dt;
        let mut env = PuckHit::new(cfg, 3).unwrap();
        env.reset(Some(3));
        env.set_puck([0.2, -0.3], [0.5, 0.3]);
        env.set_ee([-0.6, 0.0, 0.1]);
        // Three periods at rest first. In the first period after set_puck's teleport, rapier
        // moves the puck at the velocity it was given before braking it (3.5 mm/s ahead of the
        // velocity it ends with), and in the first two its contact correction lifts the puck
        // without a velocity (about 1 mm/s).
        for _ in 0..3 {
            env.step(&[0.0; 3]).unwrap();
        }
        let mut before = env.ee_position();
        let mut puck_before = env.puck_position();
        let (mut moved, mut steps) = (0.0_f64, 0);
        // From rest along y, then a turn, then a stop: the reading must follow each change.
        let commands = (0..40).map(|k| match k {
            0..15 => [0.0, 0.5, 0.0],
            15..30 => [0.3, -0.2, 0.1],
            _ => [0.0, 0.0, 0.0],
        });
        for (k, command) in commands.enumerate() {
            let obs = env.step(&command).unwrap().obs;
            let (ee, puck) = (
                block(&obs, obs_index::EE_POS),
                block(&obs, obs_index::PUCK_POS),
            );
            let v_ee = block(&obs, obs_index::EE_VEL);
            let v_puck = block(&obs, obs_index::PUCK_VEL);
            for i in 0..3 {
                let want = (ee[i] - before[i]) / dt;
                assert!(
                    (v_ee[i] - want).abs() < 1e-3,
                    "{robot:?} step {k}: v_ee[{i}] {} against {want} from positions",
                    v_ee[i]
                );
                let want = (puck[i] - puck_before[i]) / dt;
                assert!(
                    (v_puck[i] - want).abs() < 1e-3,
                    "{robot:?} step {k}: v_puck[{i}] {} against {want} from positions",
                    v_puck[i]
                );
            }
            moved = moved.max((ee[1] - before[1]).abs());
            steps += 1;
            (before, puck_before) = (ee, puck);
        }
        // The check had something to see: the striker moved and the puck slid.
        assert_eq!(steps, 40);
        assert!(
            moved > 5e-4,
            "{robot:?}: the striker moved at most {moved} m a period"
        );
        assert!(env.puck_velocity()[0] > 0.2, "{robot:?}: the puck stopped");
    }
}
