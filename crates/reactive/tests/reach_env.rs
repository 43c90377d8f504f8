//! KukaReach: the benchmark's integration (semi-implicit Euler, hard stops), its observation,
//! its collisions and success, the prior driving it without a collision, determinism and
//! config errors.

use cep::Prior;
use env::Env;
use env::kuka_reach::{KukaReach, ReachConfig, obs};
use reactive::ReachPriorConfig;

fn env(cfg: ReachConfig, seed: u64) -> KukaReach {
    KukaReach::new(cfg, seed).unwrap()
}

#[test]
fn joint_accelerations_integrate_as_the_benchmark() {
    let mut e = env(ReachConfig::default(), 3);
    let o0 = e.reset(Some(3));
    let a = [1.0, -2.0, 0.5, 0.0, 3.0, -1.0, 0.25];
    let mut o = o0.clone();
    for _ in 0..10 {
        o = e.step(&a).unwrap().obs;
    }
    let dt = 1.0 / 500.0;
    for i in 0..7 {
        // q̇_n = n a dt, q_n = q_0 + a dt² n (n + 1) / 2 (velocity first, then position).
        let qd = o[obs::QD + i];
        assert!((qd - 10.0 * a[i] * dt).abs() < 1e-12, "joint {i}: {qd}");
        let q = o0[obs::Q + i] + a[i] * dt * dt * 55.0;
        assert!((o[obs::Q + i] - q).abs() < 1e-12, "joint {i}");
    }
    // The observation's flange and error blocks agree with each other.
    for k in 0..3 {
        let err = o[obs::FLANGE + k] - o[obs::TARGET + k];
        assert!((o[obs::ERROR + k] - err).abs() < 1e-12);
    }
    // Accelerations beyond the bound are clipped, malformed ones refused.
    let before = e.step(&[0.0; 7]).unwrap().obs;
    let after = e.step(&[1e6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap().obs;
    assert!((after[obs::QD] - before[obs::QD] - 50.0 * dt).abs() < 1e-12);
    assert!(e.step(&[f64::NAN; 7]).is_err() && e.step(&[0.0; 6]).is_err());
}

#[test]
fn the_prior_reaches_through_the_obstacles_without_a_collision() {
    for scene in ["three_obstacles", "cross"] {
        let cfg = ReachConfig {
            scene: scene.into(),
            ..ReachConfig::default()
        };
        let prior = ReachPriorConfig::default().prior(&cfg).unwrap();
        let mut e = env(cfg, 0);
        for episode in 0..3 {
            let mut o = e.reset(Some(episode));
            let start = (0..3)
                .map(|k| o[obs::ERROR + k].powi(2))
                .sum::<f64>()
                .sqrt();
            loop {
                let a = prior.optimum(&o, 0).unwrap().action;
                let step = e.step(&a).unwrap();
                assert!(
                    !step.info.collision,
                    "{scene} episode {episode}: a collision"
                );
                assert!(step.info.clearance > 0.0);
                let done = step.done();
                o = step.obs;
                if done {
                    assert!(
                        step.info.distance < 0.8 * start,
                        "{scene}: {start} -> {}",
                        step.info.distance
                    );
                    break;
                }
            }
        }
    }
}

#[test]
fn a_collision_is_counted_and_spoils_success() {
    // Drive the shoulder hard towards the obstacles: some step collides, and then the episode
    // cannot succeed.
    let cfg = ReachConfig {
        scene: "cross".into(),
        episode_steps: 400,
        ..ReachConfig::default()
    };
    let mut e = env(cfg, 1);
    e.reset(Some(1));
    let (mut collided, mut last) = (false, None);
    for _ in 0..400 {
        let s = e.step(&[50.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
        collided |= s.info.collision;
        if collided {
            assert!(!s.info.success);
        }
        last = Some(s);
    }
    assert!(collided, "swinging joint 1 through the cross hits it");
    assert!(last.unwrap().truncated);
}

#[test]
fn same_seed_same_episode_and_bad_configs_name_the_key() {
    let run = |seed| {
        let mut e = env(ReachConfig::default(), seed);
        let mut o = e.reset(Some(seed));
        for _ in 0..50 {
            o = e.step(&[0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1]).unwrap().obs;
        }
        o
    };
    assert_eq!(run(7), run(7));
    assert_ne!(run(7), run(8));
    let err = KukaReach::new(
        ReachConfig {
            scene: "crosss".into(),
            ..ReachConfig::default()
        },
        0,
    )
    .unwrap_err();
    assert_eq!(err.key, "scene");
    assert!(err.reason.contains("three_obstacles"), "{err}");
    let err = KukaReach::new(
        ReachConfig {
            rate_hz: 0.0,
            ..ReachConfig::default()
        },
        0,
    )
    .unwrap_err();
    assert_eq!(err.key, "rate_hz");
    // The barrier predicts the env's own step: a rate it does not share is refused, by key.
    let env = ReachConfig {
        rate_hz: 250.0,
        ..ReachConfig::default()
    };
    let err = ReachPriorConfig::default().prior(&env).unwrap_err();
    assert_eq!(err.key, "prior.discrete_barrier.rate_hz");
    assert!(err.reason.contains("250"), "{err}");
    let mut prior = ReachPriorConfig::default();
    prior.cep.discrete_barrier.as_mut().unwrap().kappa = 1.5;
    let err = prior.prior(&ReachConfig::default()).unwrap_err();
    assert_eq!(err.key, "prior.discrete_barrier");
    assert!(err.reason.contains("kappa"), "{err}");
}

#[test]
fn the_prior_succeeds_where_it_reaches_and_success_needs_the_end() {
    // In 3 Obstacles the prior alone ends within 5 cm in every one of 40 episodes after 8 s
    // (and in about half after the default 5 s), so here success must come true, and only where
    // the flange is within the tolerance.
    let cfg = ReachConfig {
        episode_steps: 4000,
        ..ReachConfig::default()
    };
    let tolerance = cfg.success_tolerance;
    let prior = ReachPriorConfig::default().prior(&cfg).unwrap();
    let mut e = env(cfg, 0);
    for episode in 0..2 {
        let mut o = e.reset(Some(episode));
        let mut first = true;
        loop {
            let step = e.step(&prior.optimum(&o, 0).unwrap().action).unwrap();
            assert_eq!(step.info.success, step.info.distance <= tolerance);
            if first {
                assert!(!step.info.success, "starts are away from the target");
                first = false;
            }
            let done = step.done();
            o = step.obs;
            if done {
                assert!(
                    step.info.success,
                    "episode {episode}: {}",
                    step.info.distance
                );
                break;
            }
        }
    }
}

/// A collision step reports its deepest pair: the gap after the step is the clearance (the least
/// of every capsule's gap, recomputed here from the posture), the gaps before are that pair's
/// one and two steps back, and the approach is the fall of the gap over the control period.
#[test]
fn a_collision_step_names_its_deepest_pair_and_its_gaps() {
    let cfg = ReachConfig {
        scene: "cross".into(),
        episode_steps: 400,
        ..ReachConfig::default()
    };
    let (radius, rate) = (cfg.link_radius, cfg.rate_hz);
    let mut e = env(cfg, 1);
    e.reset(Some(1));
    let obstacles = e.scene().obstacles.clone();
    let arm = reactive::kinematics::Arm::kuka_lwr();
    let pair = |q: &[f64]| reactive::gaps_of(&arm.forward(q), &obstacles, radius);
    let mut history: Vec<Vec<f64>> = Vec::new();
    let mut seen = 0;
    for t in 1..=400 {
        let s = e.step(&[50.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
        let gaps = pair(&s.obs[obs::Q..obs::Q + 7]);
        match s.info.contact {
            None => assert!(!s.info.collision, "step {t}: a collision without its pair"),
            Some(c) => {
                assert!(s.info.collision);
                let k = c.capsule * obstacles.len() + c.obstacle;
                assert_eq!(c.step, t);
                assert_eq!(c.gaps[2], s.info.clearance, "step {t}: the deepest pair");
                assert_eq!(gaps[k], c.gaps[2], "step {t}: recomputed from the posture");
                let back = |n: usize| history.len().checked_sub(n).map(|i| history[i][k]);
                assert_eq!(Some(c.gaps[1]), back(1), "step {t}: one step back");
                assert_eq!(Some(c.gaps[0]), back(2), "step {t}: two steps back");
                assert!((c.approach - (c.gaps[1] - c.gaps[2]) * rate).abs() < 1e-9);
                seen += 1;
            }
        }
        history.push(gaps);
    }
    assert!(seen > 0, "swinging joint 1 through the cross hits it");
}

/// The paper's rule on the reaching task's prior, whose default is the barrier: `[prior]
/// discrete_barrier = false` in TOML, written back as `false`, and `true` refused with what is accepted.
#[test]
fn the_papers_rule_is_said_in_toml_and_survives_a_round_trip() {
    let paper: ReachPriorConfig = toml::from_str("discrete_barrier = false\n").unwrap();
    assert!(paper.cep.discrete_barrier.is_none());
    let text = toml::to_string(&paper).unwrap();
    assert!(text.contains("discrete_barrier = false"), "{text}");
    let again: ReachPriorConfig = toml::from_str(&text).unwrap();
    assert_eq!(again, paper);
    let barrier: ReachPriorConfig = toml::from_str("[discrete_barrier]\nkappa = 0.02\n").unwrap();
    assert_eq!(barrier.cep.discrete_barrier.unwrap().kappa, 0.02);
    let barrier: ReachPriorConfig = toml::from_str(&toml::to_string(&barrier).unwrap()).unwrap();
    assert_eq!(barrier.cep.discrete_barrier.unwrap().kappa, 0.02);
    let err = toml::from_str::<ReachPriorConfig>("discrete_barrier = true\n").unwrap_err();
    assert!(
        err.to_string().contains("`false` for the paper's rules"),
        "{err}"
    );
    let err = toml::from_str::<ReachPriorConfig>("[discrete_barrier]\nkapa = 1.0\n").unwrap_err();
    assert!(err.to_string().contains("kapa"), "{err}");
}
