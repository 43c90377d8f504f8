//! A prior declared expert by expert: the PuckHit prior written as experts decides exactly as the
//! coded one, subsets of the action compose, and bad declarations name the expert.

use cep::{
    CepError, ExpertConfig, ExpertsPrior, ExpertsPriorConfig, Gaussian, GaussianExpert, GoToExpert,
    Goal, HalfSpaceExpert, Prior,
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

fn bits(a: &[f64]) -> Vec<u64> {
    a.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn puck_hit_prior_as_experts_decides_bit_for_bit_as_the_coded_one() {
    let cfg = PuckHitPriorConfig {
        // Off zero, so that the order of the table's sums matters.
        table_height: 0.01,
        strike_height: 0.045,
        descend_tolerance: 0.05,
        approach_height: 0.07,
        ..PuckHitPriorConfig::default()
    };
    let coded = PuckHitPrior::new(cfg.clone()).unwrap();
    let declared = ExpertsPrior::new(cfg.as_experts(), 18).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let (mut fallbacks, mut constrained) = (0, 0);
    for k in 0..300 {
        let obs = observation(&mut rng);
        let (a, b) = (
            coded.optimum(&obs, k).unwrap(),
            declared.optimum(&obs, k).unwrap(),
        );
        assert_eq!(bits(&a.action), bits(&b.action), "optimum, obs {obs:?}");
        assert_eq!(a.fallback, b.fallback);
        let mean: Vec<f64> = (0..3).map(|_| rng.random_range(-1.5..1.5)).collect();
        let var: Vec<f64> = (0..3).map(|_| rng.random_range(0.01..1.0)).collect();
        let h = Gaussian::diagonal(&mean, &var).unwrap();
        let (a, b) = (
            coded.compose(&obs, &h, k).unwrap(),
            declared.compose(&obs, &h, k).unwrap(),
        );
        assert_eq!(bits(&a.action), bits(&b.action), "composed, obs {obs:?}");
        assert_eq!(a.fallback, b.fallback);
        fallbacks += usize::from(a.fallback);
        constrained += usize::from(coded.table_constraint(&obs).unwrap().is_some());
    }
    // The comparison went through every branch: table rule active and inactive, fallbacks.
    assert!(
        fallbacks > 0 && constrained > 50 && constrained < 250,
        "{fallbacks} {constrained}"
    );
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
