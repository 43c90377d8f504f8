//! The energy tree (paper eq. cep_generic, Fig. energy_tree): children are energies or subtrees,
//! each behind a task map and weighted by β; the tree's energy is Σ_k β_k E_k(f_k(a)).

use crate::batch::Batch;
use crate::energy::Energy;
use crate::error::{CepError, check_range};
use crate::task_map::TaskMap;

#[derive(Debug)]
struct Term {
    beta: f64,
    map: TaskMap,
    child: Box<dyn Energy>,
}

/// A weighted sum of energies defined in task spaces of the tree's action space. A tree is itself
/// an [`Energy`], so it nests: a child tree's energies are weighted by the product of the β on
/// the way down.
#[derive(Debug)]
pub struct EnergyTree {
    dim: usize,
    terms: Vec<Term>,
}

impl EnergyTree {
    /// An empty tree over `dim`-dimensional actions (its energy is 0 everywhere).
    pub fn new(dim: usize) -> Self {
        Self {
            dim,
            terms: Vec::new(),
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
        self.terms.push(Term {
            beta,
            map,
            child: Box::new(child),
        });
        Ok(self)
    }

    /// Number of direct children.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether the tree has no child.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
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

    fn accumulate(&self, actions: Batch<'_>, beta: f64, out: &mut [f64]) {
        let n = actions.len();
        let mut mapped = Vec::new();
        for term in &self.terms {
            let beta = beta * term.beta;
            if beta == 0.0 {
                continue; // 0 · (−∞) would be NaN: a switched-off constraint constrains nothing
            }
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
