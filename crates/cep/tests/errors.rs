//! Each bad input gives its typed error.

use cep::{
    ApproachLimit, CepError, EnergyTree, Gaussian, HalfSpace, Optimizer, OptimizerConfig,
    SearchDistribution, TaskMap, UpdateRule, go_to_velocity,
};
use nalgebra::DMatrix;

#[test]
fn bad_inputs_are_typed_errors() {
    let indefinite = DMatrix::from_row_slice(2, 2, &[1.0, 3.0, 3.0, 1.0]);
    assert!(matches!(
        Gaussian::full(&[0.0, 0.0], &indefinite),
        Err(CepError::NotPositiveDefinite { .. })
    ));
    assert!(matches!(
        SearchDistribution::new(&[0.0, 0.0], indefinite),
        Err(CepError::NotPositiveDefinite { .. })
    ));
    assert!(matches!(
        go_to_velocity(&[0.0, f64::NAN, 0.0], &[0.0; 3], 1.0, 1.0, 0.1),
        Err(CepError::NonFinite {
            what: "go-to position",
            index: 1,
            ..
        })
    ));
    let rule = ApproachLimit {
        gamma: 0.2,
        alpha: 4.0,
        beta: 0.1,
    };
    assert!(matches!(
        rule.acceleration(&[1.0, 0.0], f64::NAN, &[0.0, 0.0]),
        Err(CepError::NonFinite { .. })
    ));
    let out_of_range = |cfg: OptimizerConfig| match Optimizer::new(cfg) {
        Err(CepError::OutOfRange { name, .. }) => name,
        other => panic!("{other:?}"),
    };
    let d = OptimizerConfig::default;
    assert_eq!(
        out_of_range(OptimizerConfig { samples: 0, ..d() }),
        "samples"
    );
    assert_eq!(
        out_of_range(OptimizerConfig {
            update: UpdateRule::CrossEntropy {
                elite_fraction: 1.01
            },
            ..d()
        }),
        "elite_fraction"
    );
    assert_eq!(
        out_of_range(OptimizerConfig {
            update: UpdateRule::CrossEntropy {
                elite_fraction: 0.0
            },
            ..d()
        }),
        "elite_fraction"
    );
    assert_eq!(
        out_of_range(OptimizerConfig {
            update: UpdateRule::RewardWeighted { temperature: -0.5 },
            ..d()
        }),
        "temperature"
    );
    for smoothing in [0.0, -0.2, 1.5, f64::NAN] {
        assert_eq!(
            out_of_range(OptimizerConfig { smoothing, ..d() }),
            "smoothing"
        );
    }
    assert!(
        Optimizer::new(OptimizerConfig {
            smoothing: 1.0,
            ..d()
        })
        .is_ok()
    );
    let mut tree = EnergyTree::new(1);
    assert!(matches!(
        tree.push(
            -0.1,
            TaskMap::Identity,
            HalfSpace::new(&[1.0], 0.0).unwrap()
        ),
        Err(CepError::OutOfRange { name: "beta", .. })
    ));
    let opt = Optimizer::new(d()).unwrap();
    let init = SearchDistribution::isotropic(&[0.0, 0.0], 1.0).unwrap();
    assert!(matches!(
        opt.optimize(&tree, &init, 0),
        Err(CepError::DimensionMismatch { .. })
    ));
}
