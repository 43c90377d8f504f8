//! The energy tree (paper eq. cep_generic, Fig. energy_tree): children are energies or subtrees,
//! each behind a task map and weighted by β; the tree's energy is Σ_k β_k E_k(f_k(a)).

use crate::batch::Batch;
use crate::energy::{Energy, HalfSpace, PulledBack, Quadratic};
use crate::error::{CepError, check_range};
use crate::search::SearchDistribution;
use crate::task_map::TaskMap;

#[derive(Debug)]
struct Term {
    beta: f64,
    map: TaskMap,
    child: Box<dyn Energy>,
}

/// A tree of Gaussians, half-spaces and boxes as a quadratic programme ([`EnergyTree::as_qp`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Qp {
    /// H, row-major `d × d` (positive semi-definite).
    pub h: Vec<f64>,
    /// g.
    pub g: Vec<f64>,
    /// Constraint rows n_k (each `d` long): n_k · a <= bounds\[k\].
    pub rows: Vec<Vec<f64>>,
    /// The constraints' right-hand sides.
    pub bounds: Vec<f64>,
}

impl Qp {
    /// The programme's objective ½ aᵀ H a − gᵀ a (the tree's energy, negated, up to a constant,
    /// where no constraint forbids `a`).
    pub fn objective(&self, a: &[f64]) -> f64 {
        let d = self.g.len();
        let mut v = 0.0;
        for i in 0..d {
            let hi: f64 = (0..d).map(|j| self.h[i * d + j] * a[j]).sum();
            v += 0.5 * a[i] * hi - self.g[i] * a[i];
        }
        v
    }

    /// The cost of `a` above the unconstrained optimum μ = H⁻¹ g: ½ (a − μ)ᵀ H (a − μ), 0 where
    /// no constraint binds. `None` when H is singular.
    pub fn cost(&self, a: &[f64]) -> Option<f64> {
        let d = self.g.len();
        let h = nalgebra::DMatrix::from_row_slice(d, d, &self.h);
        let mu = h
            .cholesky()?
            .solve(&nalgebra::DVector::from_column_slice(&self.g));
        Some(self.objective(a) - self.objective(mu.as_slice()))
    }
}

/// A weighted sum of energies defined in task spaces of the tree's action space. A tree is itself
/// an [`Energy`], so it nests: a child tree's energies are weighted by the product of the β on
/// the way down.
///
/// Children with a closed-form pull-back ([`Energy::pull_back`]: Gaussians, quadratics,
/// half-spaces) behind identity, selection or linear maps are folded into the tree's own space
/// when pushed — all Gaussians into one quadratic, each half-space into one over the tree's
/// action — so a batch is never mapped for them. The energies are the same functions; only the
/// order of the floating-point operations changes.
#[derive(Debug)]
pub struct EnergyTree {
    dim: usize,
    terms: Vec<Term>,
    quadratic: Option<Quadratic>,
    half_spaces: Vec<HalfSpace>,
}

impl EnergyTree {
    /// An empty tree over `dim`-dimensional actions (its energy is 0 everywhere).
    pub fn new(dim: usize) -> Self {
        Self {
            dim,
            terms: Vec::new(),
            quadratic: None,
            half_spaces: Vec::new(),
        }
    }

    /// Adds `beta * child(map(a))`. `beta` must be finite and >= 0 (0 switches the term off), and
    /// the map must take this tree's actions to the child's dimension.
    pub fn push(
        &mut self,
        beta: f64,
        map: TaskMap,
        child: impl Energy + 'static,
    ) -> Result<&mut Self, CepError> {
        self.push_boxed(beta, map, Box::new(child))
    }

    /// [`push`](Self::push) of an energy already behind a box (a registered expert's).
    pub fn push_boxed(
        &mut self,
        beta: f64,
        map: TaskMap,
        child: Box<dyn Energy>,
    ) -> Result<&mut Self, CepError> {
        check_range("beta", beta, beta >= 0.0, "a finite number >= 0")?;
        if let Some(input) = map.input_dim()
            && input != self.dim
        {
            return Err(CepError::DimensionMismatch {
                what: "task map input",
                expected: self.dim,
                got: input,
            });
        }
        let out = map.output_dim(self.dim);
        if out != child.dim() {
            return Err(CepError::DimensionMismatch {
                what: "energy dimension behind its task map",
                expected: out,
                got: child.dim(),
            });
        }
        if beta == 0.0 {
            return Ok(self); // 0 · (−∞) would be NaN: a switched-off constraint constrains nothing
        }
        match child.pull_back(&map.jacobian(self.dim), &map.bias(self.dim), beta) {
            Some(PulledBack::Quadratic(q)) => {
                self.quadratic
                    .get_or_insert_with(|| Quadratic::zero(self.dim))
                    .add(&q);
                return Ok(self);
            }
            Some(PulledBack::HalfSpace(h)) => {
                self.half_spaces.push(h);
                return Ok(self);
            }
            None => {}
        }
        self.terms.push(Term { beta, map, child });
        Ok(self)
    }

    /// The product of the tree's Gaussian experts (its folded quadratic) as a search
    /// distribution: N(H⁻¹ g, H⁻¹), whose mean maximises the tree wherever no hard constraint or
    /// unfolded child is active — a natural start for the optimiser. `None` when the tree has no
    /// folded Gaussian or their precision is singular (a Gaussian does not cover every
    /// direction).
    pub fn gaussian_proposal(&self) -> Option<SearchDistribution> {
        let (mean, cov) = self.quadratic.as_ref()?.as_gaussian()?;
        SearchDistribution::new(&mean, cov).ok()
    }

    /// The tree as a quadratic programme: maximise -½ aᵀ H a + gᵀ a subject to `rows · a <=
    /// bounds` — its folded Gaussians and half-spaces, and its boxes behind their linear maps.
    /// `Err` names the first child that is none of those (a nested tree, a user's energy).
    pub fn as_qp(&self) -> Result<Qp, CepError> {
        let d = self.dim;
        let (h, g) = match &self.quadratic {
            Some(q) => {
                let (h, g) = q.parts();
                (h.to_vec(), g.to_vec())
            }
            None => (vec![0.0; d * d], vec![0.0; d]),
        };
        let mut rows = Vec::new();
        let mut bounds = Vec::new();
        for hs in &self.half_spaces {
            rows.push(hs.normal().to_vec());
            bounds.push(hs.offset());
        }
        for term in &self.terms {
            let Some((low, high)) = term.child.box_bounds() else {
                return Err(CepError::NotQuadratic {
                    what: "a child that is not a Gaussian, a half-space or a box",
                });
            };
            // low <= J a + b <= high, row by row.
            let j = term.map.jacobian(d);
            let b = term.map.bias(d);
            for k in 0..low.len() {
                let row: Vec<f64> = (0..d).map(|c| j[(k, c)]).collect();
                if high[k].is_finite() {
                    bounds.push(high[k] - b[k]);
                    rows.push(row.clone());
                }
                if low[k].is_finite() {
                    bounds.push(b[k] - low[k]);
                    rows.push(row.iter().map(|v| -v).collect());
                }
            }
        }
        Ok(Qp { h, g, rows, bounds })
    }

    /// Whether the tree has no child (its energy is 0 everywhere).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty() && self.quadratic.is_none() && self.half_spaces.is_empty()
    }

    /// Writes the tree's energy of every action into `out` (`n` entries).
    ///
    /// # Shapes
    /// `actions`: `dim() × n`, `out`: `n`.
    pub fn evaluate(&self, actions: Batch<'_>, out: &mut [f64]) {
        out.fill(0.0);
        self.accumulate(actions, 1.0, out);
    }
}

impl Energy for EnergyTree {
    fn dim(&self) -> usize {
        self.dim
    }

    fn as_tree(&self) -> Option<&EnergyTree> {
        Some(self)
    }

    fn accumulate(&self, actions: Batch<'_>, beta: f64, out: &mut [f64]) {
        let n = actions.len();
        if let Some(q) = &self.quadratic {
            q.accumulate(actions, beta, out);
        }
        for h in &self.half_spaces {
            h.accumulate(actions, beta, out);
        }
        let mut mapped = Vec::new();
        for term in &self.terms {
            let beta = beta * term.beta;
            if let TaskMap::Identity = term.map {
                term.child.accumulate(actions, beta, out);
            } else {
                let d = term.child.dim();
                mapped.resize(d * n, 0.0);
                term.map.map_actions(actions, &mut mapped);
                term.child.accumulate(Batch::new(&mapped, d, n), beta, out);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy::{Gaussian, HalfSpace};
    use nalgebra::DMatrix;
    #[test]
    fn gaussian_proposal_is_the_closed_form_product() {
        // N(1, 1) on a_0 + a_1 and N(0, 0.5) on a_1: the product's precision is
        // [[1, 1], [1, 1 + 2]] and its mean solves H μ = [1, 1].
        let j = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        let mut tree = EnergyTree::new(2);
        assert!(tree.gaussian_proposal().is_none());
        tree.push(
            1.0,
            TaskMap::linear(&j, None).unwrap(),
            Gaussian::isotropic(&[1.0], 1.0).unwrap(),
        )
        .unwrap();
        // One 1-D Gaussian leaves a direction free: no proposal.
        assert!(tree.gaussian_proposal().is_none());
        tree.push(
            1.0,
            TaskMap::selection(&[1], 2).unwrap(),
            Gaussian::isotropic(&[0.0], 0.5).unwrap(),
        )
        .unwrap();
        let p = tree.gaussian_proposal().unwrap();
        let (mean, cov) = (p.mean, p.covariance);
        assert!(
            (mean[0] - 1.0).abs() < 1e-12 && mean[1].abs() < 1e-12,
            "{mean:?}"
        );
        // H⁻¹ = [[3, -1], [-1, 1]] / 2.
        let expected = DMatrix::from_row_slice(2, 2, &[1.5, -0.5, -0.5, 0.5]);
        assert!((cov - expected).abs().max() < 1e-12);
        // Its mean is the tree's maximiser: the energy's gradient vanishes there.
        let e0 = tree.energy(&mean);
        for k in 0..2 {
            let mut a = mean.clone();
            a[k] += 1e-4;
            assert!(tree.energy(&a) < e0);
        }
    }

    #[test]
    fn nested_trees_multiply_betas() {
        let g = Gaussian::isotropic(&[1.0], 1.0).unwrap();
        let mut inner = EnergyTree::new(1);
        inner.push(3.0, TaskMap::Identity, g.clone()).unwrap();
        let mut tree = EnergyTree::new(2);
        tree.push(2.0, TaskMap::selection(&[1], 2).unwrap(), inner)
            .unwrap();
        let j = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        tree.push(0.5, TaskMap::linear(&j, None).unwrap(), g.clone())
            .unwrap();
        let a = [0.5, -1.0];
        let expected = 6.0 * g.energy(&[-1.0]) + 0.5 * g.energy(&[-0.5]);
        assert!((tree.energy(&a) - expected).abs() < 1e-12);
    }

    #[test]
    fn folded_children_equal_mapped_evaluation() {
        // Gaussians and half-spaces behind linear maps are folded; a subtree is not. Both must
        // give the energies of mapping each sample.
        let j1 = DMatrix::from_row_slice(2, 3, &[1.0, -0.5, 0.2, 0.3, 0.8, -1.0]);
        let j2 = DMatrix::from_row_slice(1, 3, &[0.4, 0.4, 0.1]);
        let cov = DMatrix::from_row_slice(2, 2, &[0.5, 0.1, 0.1, 0.3]);
        let g = Gaussian::full(&[0.2, -0.3], &cov).unwrap();
        let h = HalfSpace::new(&[1.0], 0.25).unwrap();
        let mut tree = EnergyTree::new(3);
        tree.push(
            1.5,
            TaskMap::linear(&j1, Some(&[0.1, 0.0])).unwrap(),
            g.clone(),
        )
        .unwrap();
        tree.push(
            1.0,
            TaskMap::linear(&j2, Some(&[-0.05])).unwrap(),
            h.clone(),
        )
        .unwrap();
        let mut inner = EnergyTree::new(1);
        inner
            .push(
                2.0,
                TaskMap::Identity,
                Gaussian::isotropic(&[0.1], 0.5).unwrap(),
            )
            .unwrap();
        tree.push(0.5, TaskMap::selection(&[2], 3).unwrap(), inner)
            .unwrap();
        for a in [
            [0.1, 0.2, 0.3],
            [-0.4, 0.9, 0.0],
            [0.5, 0.5, 0.5],
            [1.0, -1.0, 0.2],
        ] {
            let x1 = [
                a[0] - 0.5 * a[1] + 0.2 * a[2] + 0.1,
                0.3 * a[0] + 0.8 * a[1] - a[2],
            ];
            let x2 = [0.4 * a[0] + 0.4 * a[1] + 0.1 * a[2] - 0.05];
            let inner_e = 2.0 * Gaussian::isotropic(&[0.1], 0.5).unwrap().energy(&[a[2]]);
            let expected = 1.5 * g.energy(&x1) + h.energy(&x2) + 0.5 * inner_e;
            let got = tree.energy(&a);
            if expected == f64::NEG_INFINITY {
                assert_eq!(got, expected, "{a:?}");
            } else {
                assert!((got - expected).abs() < 1e-12, "{a:?}: {got} vs {expected}");
            }
        }
        assert_eq!(tree.energy(&[0.5, 0.5, 0.5]), f64::NEG_INFINITY);
    }

    #[test]
    fn zero_beta_switches_a_constraint_off_and_negative_beta_is_rejected() {
        let mut tree = EnergyTree::new(1);
        tree.push(0.0, TaskMap::Identity, HalfSpace::new(&[1.0], 0.0).unwrap())
            .unwrap();
        assert_eq!(tree.energy(&[1.0]), 0.0);
        tree.push(1.0, TaskMap::Identity, HalfSpace::new(&[1.0], 0.0).unwrap())
            .unwrap();
        assert_eq!(tree.energy(&[1.0]), f64::NEG_INFINITY);
        let err = tree.push(
            -1.0,
            TaskMap::Identity,
            HalfSpace::new(&[1.0], 0.0).unwrap(),
        );
        assert!(matches!(
            err,
            Err(CepError::OutOfRange { name: "beta", .. })
        ));
        let err = tree.push(
            1.0,
            TaskMap::Identity,
            Gaussian::isotropic(&[0.0, 0.0], 1.0).unwrap(),
        );
        assert!(matches!(err, Err(CepError::DimensionMismatch { .. })));
    }
}
