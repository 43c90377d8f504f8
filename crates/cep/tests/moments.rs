//! π_q's moments by self-normalised importance sampling ([`cep::tree_moments`]): a Gaussian
//! expert cut at its mean by a hard constraint is a half-normal along the cut, whose mean and
//! variance are known in closed form.

use cep::{EnergyTree, Gaussian, HalfSpace, Prior, TaskMap, tree_moments};

#[test]
fn a_gaussian_cut_at_its_mean_has_the_half_normals_moments() {
    let sigma = 0.5;
    let mut tree = EnergyTree::new(2);
    let g = Gaussian::diagonal(&[1.0, -2.0], &[sigma * sigma, 4.0]).unwrap();
    tree.push(1.0, TaskMap::Identity, g).unwrap();
    // a_0 <= 1: the upper half of the first coordinate's Gaussian is forbidden.
    tree.push(
        1.0,
        TaskMap::Identity,
        HalfSpace::new(&[1.0, 0.0], 1.0).unwrap(),
    )
    .unwrap();
    let m = tree_moments(&tree, 200_000, 7).unwrap();
    let pi = std::f64::consts::PI;
    let shift = sigma * (2.0 / pi).sqrt();
    let var = sigma * sigma * (1.0 - 2.0 / pi);
    assert!((m.mean[0] - (1.0 - shift)).abs() < 0.01, "{:?}", m.mean);
    assert!(
        (m.variance[0] - var).abs() < 0.01 * var.max(0.1),
        "{:?}",
        m.variance
    );
    // The free coordinate keeps its own moments.
    assert!((m.mean[1] + 2.0).abs() < 0.02, "{:?}", m.mean);
    assert!((m.variance[1] - 4.0).abs() < 0.08, "{:?}", m.variance);
    // The same seed, the same numbers.
    assert_eq!(tree_moments(&tree, 200_000, 7), Some(m));
}

#[test]
fn a_tree_that_forbids_every_draw_has_no_moments_and_a_prior_falls_back() {
    let mut tree = EnergyTree::new(1);
    tree.push(
        1.0,
        TaskMap::Identity,
        Gaussian::isotropic(&[0.0], 0.01).unwrap(),
    )
    .unwrap();
    tree.push(
        1.0,
        TaskMap::Identity,
        HalfSpace::new(&[1.0], -50.0).unwrap(),
    )
    .unwrap();
    assert_eq!(tree_moments(&tree, 1000, 1), None);
    // A prior without moments says so.
    #[derive(Debug)]
    struct Silent;
    impl Prior for Silent {
        fn decide(
            &self,
            _: &[f64],
            _: Option<&Gaussian>,
            _: u64,
        ) -> Result<cep::PriorAction, cep::CepError> {
            Ok(cep::PriorAction {
                action: vec![0.0],
                fallback: false,
            })
        }
    }
    assert_eq!(Silent.moments(&[], 10, 0).unwrap(), None);
}
