//! A prior declared expert by expert: the PuckHit prior (declared experts over the env's layout)
//! decides as the paper's formulas say, subsets of the action compose, and bad declarations name
//! the expert.

use cep::{
    CepError, ExpertConfig, ExpertsPrior, ExpertsPriorConfig, Gaussian, GaussianExpert, GoToExpert,
    Goal, HalfSpaceExpert, Prior, Solver,
};
use env::puck_hit::{PuckHitPrior, PuckHitPriorConfig};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

/// A PuckHit observation: the end effector, the puck and the target (other entries random).
fn observation(rng: &mut Xoshiro256PlusPlus) -> Vec<f64> {
    let mut o: Vec<f64> = (0..18).map(|_| rng.random_range(-1.0..1.0)).collect();
    o[0] = rng.random_range(-0.9..0.0);
    o[1] = rng.random_range(-0.4..0.4);
    // Mostly above the table, some within the table rule's reach, a few below the surface,
    // where no sample is feasible and the fallback decides.
    o[2] = match rng.random_range(0..10) {
        0 => rng.random_range(-0.6..-0.2),
        1..=4 => rng.random_range(0.04..0.09),
        _ => rng.random_range(0.03..0.3),
    };
    o[3] = rng.random_range(-0.6..0.2);
    o[4] = rng.random_range(-0.3..0.3);
    o[5] = 0.00245;
    o[15] = 0.6;
    o[16] = rng.random_range(-0.2..0.2);
    o[17] = 0.00245;
    o
}

/// The PuckHit prior against the paper's formulas, with the exact argmax: the Go-To expert
/// N(-K (x - x*), (α ‖x - x*‖² + floor) I) at weight β times N(μ_H, diag(v_H)) has a diagonal
/// precision, and the table's approach limit (a_z >= β_T - α_T gap when the sphere's gap to the
/// table is within γ_T) and the speed box are bounds on single entries, so the argmax is the
/// product's mean, entry by entry, pushed into those bounds.
#[test]
fn puck_hit_prior_decides_by_the_papers_formulas() {
    // Off zero, so that the table's height enters the gap.
    let mut cfg = PuckHitPriorConfig {
        table_height: 0.01,
        ..PuckHitPriorConfig::default()
    };
    cfg.strike.strike_height = 0.045;
    cfg.strike.descend_tolerance = 0.05;
    cfg.strike.approach_height = 0.07;
    cfg.optimizer.solver = Solver::Exact;
    let prior = PuckHitPrior::new(cfg.clone()).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let (mut constrained, mut boxed) = (0, 0);
    for k in 0..300 {
        let obs = observation(&mut rng);
        if obs[2] - cfg.ee_radius - cfg.table_height < 0.0 {
            continue; // below the surface: no sample is feasible and the fallback decides
        }
        let x = [obs[0], obs[1], obs[2]];
        let goal = prior.goal(&obs).unwrap();
        let d2: f64 = (0..3).map(|i| (x[i] - goal[i]).powi(2)).sum();
        let go_to_precision = cfg.beta / (cfg.alpha * d2 + cfg.variance_floor);
        let mean: Vec<f64> = (0..3).map(|_| rng.random_range(-2.5..2.5)).collect();
        let var: Vec<f64> = (0..3).map(|_| rng.random_range(0.01..1.0)).collect();
        let h = Gaussian::diagonal(&mean, &var).unwrap();
        let gap = x[2] - cfg.ee_radius - cfg.table_height;
        let floor_z = (gap <= cfg.table.gamma).then_some(cfg.table.beta - cfg.table.alpha * gap);
        let v = cfg.max_speed;
        let want: Vec<f64> = (0..3)
            .map(|i| {
                let go_to_mean = -cfg.gain * (x[i] - goal[i]);
                let p = go_to_precision + 1.0 / var[i];
                let m = (go_to_precision * go_to_mean + mean[i] / var[i]) / p;
                let m = match floor_z {
                    Some(f) if i == 2 => m.max(f),
                    _ => m,
                };
                m.clamp(-v, v)
            })
            .collect();
        let got = prior.compose(&obs, &h, k).unwrap();
        assert!(!got.fallback, "obs {obs:?}");
        for i in 0..3 {
            assert!(
                (got.action[i] - want[i]).abs() < 1e-5,
                "obs {k}: a {:?} against the formulas' {want:?}",
                got.action
            );
        }
        constrained += usize::from(floor_z.is_some_and(|f| want[2] == f.min(v)));
        boxed += usize::from(want.iter().any(|a| a.abs() == v));
    }
    // The comparison went through each bound: the table's limit and the speed box.
    assert!(constrained > 20 && boxed > 20, "{constrained} {boxed}");
}

#[test]
fn the_declared_prior_reads_and_writes_as_toml() {
    let cfg = PuckHitPriorConfig::default().as_experts();
    let text = toml::to_string(&cfg).unwrap();
    assert!(text.contains("kind = \"puck_strike\""), "{text}");
    let back: ExpertsPriorConfig = toml::from_str(&text).unwrap();
    assert_eq!(back, cfg);
    // A misspelt key inside an expert is refused, with the accepted keys.
    let bad = text.replace("variance_floor", "variance_flor");
    let err = toml::from_str::<ExpertsPriorConfig>(&bad)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("variance_flor") && err.contains("variance_floor"),
        "{err}"
    );
}

fn gaussian(action: &[usize], mean: &[f64], variance: &[f64]) -> ExpertConfig {
    ExpertConfig::Gaussian(GaussianExpert {
        beta: 1.0,
        action: action.to_vec(),
        mean: mean.to_vec(),
        mean_obs: Vec::new(),
        variance: variance.to_vec(),
    })
}

#[test]
fn experts_on_parts_of_the_action_compose() {
    // N(0.5, 0.04) on a_0 and N((0.2, -0.3), diag(0.04, 0.09)) on (a_2, a_1), a_1 <= -0.4:
    // the optimum is (0.5, -0.4, 0.2).
    let cfg = ExpertsPriorConfig {
        expert: vec![
            gaussian(&[0], &[0.5], &[0.04]),
            gaussian(&[2, 1], &[0.2, -0.3], &[0.04, 0.09]),
            ExpertConfig::HalfSpace(HalfSpaceExpert {
                beta: 1.0,
                action: vec![1],
                normal: vec![1.0],
                offset: -0.4,
            }),
        ],
        optimizer: cep::OptimizerConfig {
            samples: 2000,
            iterations: 10,
            ..Default::default()
        },
        ..ExpertsPriorConfig::default()
    };
    let prior = ExpertsPrior::new(cfg, 2).unwrap();
    let a = prior.optimum(&[0.0, 0.0], 3).unwrap();
    assert!(!a.fallback);
    for (got, want) in a.action.iter().zip([0.5, -0.4, 0.2]) {
        assert!((got - want).abs() < 0.01, "{:?}", a.action);
    }
}

#[test]
fn bad_declarations_name_the_expert() {
    let go_to = |position: Vec<usize>| {
        ExpertConfig::GoTo(GoToExpert {
            beta: 1.0,
            action: Vec::new(),
            position,
            goal: Goal::Fixed {
                point: vec![0.0; 3],
            },
            gain: 1.0,
            alpha: 0.0,
            variance_floor: 0.1,
        })
    };
    let with = |expert: Vec<ExpertConfig>| ExpertsPriorConfig {
        expert,
        ..ExpertsPriorConfig::default()
    };
    // Reads past the observation.
    let err = ExpertsPrior::new(with(vec![go_to(vec![0, 1, 18])]), 18).unwrap_err();
    assert!(
        matches!(&err, CepError::Expert { index: 0, source }
            if matches!(**source, CepError::Index { index: 18, len: 18, .. })),
        "{err}"
    );
    // A position of the wrong size for its action entries.
    let err = ExpertsPrior::new(with(vec![go_to(vec![0, 1])]), 18).unwrap_err();
    assert!(matches!(&err, CepError::Expert { index: 0, source }
        if matches!(**source, CepError::DimensionMismatch { expected: 3, got: 2, .. })));
    // A negative variance of the second expert.
    let err = ExpertsPrior::new(
        with(vec![go_to(vec![0, 1, 2]), gaussian(&[0], &[0.0], &[-1.0])]),
        18,
    )
    .unwrap_err();
    assert!(matches!(&err, CepError::Expert { index: 1, source }
        if matches!(**source, CepError::OutOfRange { name: "variance", .. })));
    // No Gaussian on a_2: the search would have no start there.
    let err =
        ExpertsPrior::new(with(vec![gaussian(&[0, 1], &[0.0; 2], &[1.0; 2])]), 18).unwrap_err();
    assert_eq!(err, CepError::Uncovered { action: 2 });
    // A repeated action entry.
    let err = ExpertsPrior::new(
        with(vec![
            go_to(vec![0, 1, 2]),
            gaussian(&[1, 1], &[0.0; 2], &[1.0; 2]),
        ]),
        18,
    )
    .unwrap_err();
    assert!(matches!(&err, CepError::Expert { index: 1, source }
        if matches!(**source, CepError::OutOfRange { name: "action", .. })));
    // The coded prior needs PuckHit's observation.
    let coded = PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap();
    assert!(coded.optimum(&[0.0; 17], 0).is_err());
    assert!(coded.optimum(&[0.0; 18], 0).is_ok());
    // The declared prior's defaults are the coded prior's search.
    let (declared, coded) = (ExpertsPriorConfig::default(), PuckHitPriorConfig::default());
    assert_eq!(declared.optimizer, coded.optimizer);
    assert_eq!(declared.init_std_scale, coded.init_std_scale);
}
