//! Task maps: from configuration-space actions to a task space — identity, selection of
//! coordinates, and linear maps ẍ = J q̈ + b (kinematic task spaces, paper eq. kinematics).

use nalgebra::DMatrix;

use crate::batch::Batch;
use crate::error::{CepError, check_finite};

/// A deterministic map f from a parent action space to a child task space.
///
/// States are mapped by the caller when it builds the child's energies for the current state
/// (x = f_kin(q) needs the kinematics; ẋ = J q̇ is [`TaskMap::map_velocity`]); the tree maps the
/// batch of candidate actions.
#[derive(Debug, Clone, PartialEq)]
pub enum TaskMap {
    /// The child lives in the parent's space.
    Identity,
    /// The child sees coordinates `indices` of the parent action.
    Selection {
        /// Parent coordinates, in child order.
        indices: Vec<usize>,
        /// Dimension of the parent action.
        input_dim: usize,
    },
    /// a_child = J a_parent + b.
    Linear {
        /// J, `output_dim × input_dim`, row-major.
        jacobian: Vec<f64>,
        /// b (zero when absent).
        bias: Vec<f64>,
        /// Rows of J.
        output_dim: usize,
        /// Columns of J.
        input_dim: usize,
    },
}

impl TaskMap {
    /// Selects coordinates `indices` of a `input_dim`-dimensional action.
    pub fn selection(indices: &[usize], input_dim: usize) -> Result<Self, CepError> {
        if let Some(&bad) = indices.iter().find(|&&i| i >= input_dim) {
            return Err(CepError::DimensionMismatch {
                what: "selection index",
                expected: input_dim,
                got: bad,
            });
        }
        Ok(Self::Selection {
            indices: indices.to_vec(),
            input_dim,
        })
    }

    /// The linear map a ↦ J a + b; `bias` defaults to zero.
    pub fn linear(jacobian: &DMatrix<f64>, bias: Option<&[f64]>) -> Result<Self, CepError> {
        let (m, n) = jacobian.shape();
        let rows: Vec<f64> = (0..m)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| jacobian[(i, j)])
            .collect();
        check_finite("jacobian", &rows)?;
        let bias = match bias {
            Some(b) if b.len() != m => {
                return Err(CepError::DimensionMismatch {
                    what: "task map bias",
                    expected: m,
                    got: b.len(),
                });
            }
            Some(b) => {
                check_finite("task map bias", b)?;
                b.to_vec()
            }
            None => vec![0.0; m],
        };
        Ok(Self::Linear {
            jacobian: rows,
            bias,
            output_dim: m,
            input_dim: n,
        })
    }

    /// The parent dimension this map accepts, or `None` for the identity (any).
    pub fn input_dim(&self) -> Option<usize> {
        match self {
            Self::Identity => None,
            Self::Selection { input_dim, .. } | Self::Linear { input_dim, .. } => Some(*input_dim),
        }
    }

    /// Dimension of the child space for a parent of dimension `input_dim`.
    pub fn output_dim(&self, input_dim: usize) -> usize {
        match self {
            Self::Identity => input_dim,
            Self::Selection { indices, .. } => indices.len(),
            Self::Linear { output_dim, .. } => *output_dim,
        }
    }

    /// The map's matrix J for a parent of dimension `input_dim` (identity and selection as 0/1
    /// matrices).
    pub fn jacobian(&self, input_dim: usize) -> DMatrix<f64> {
        match self {
            Self::Identity => DMatrix::identity(input_dim, input_dim),
            Self::Selection { indices, .. } => {
                let mut j = DMatrix::zeros(indices.len(), input_dim);
                for (t, &i) in indices.iter().enumerate() {
                    j[(t, i)] = 1.0;
                }
                j
            }
            Self::Linear {
                jacobian,
                output_dim,
                input_dim,
                ..
            } => DMatrix::from_row_slice(*output_dim, *input_dim, jacobian),
        }
    }

    /// The map's offset b (zero for identity and selection).
    pub fn bias(&self, input_dim: usize) -> Vec<f64> {
        match self {
            Self::Linear { bias, .. } => bias.clone(),
            _ => vec![0.0; self.output_dim(input_dim)],
        }
    }

    /// Maps every action of `actions` into `out` (`output_dim × n`, coordinate-major).
    pub fn map_actions(&self, actions: Batch<'_>, out: &mut [f64]) {
        let n = actions.len();
        match self {
            Self::Identity => {
                for j in 0..actions.dim() {
                    out[j * n..(j + 1) * n].copy_from_slice(actions.coord(j));
                }
            }
            Self::Selection { indices, .. } => {
                for (t, &j) in indices.iter().enumerate() {
                    out[t * n..(t + 1) * n].copy_from_slice(actions.coord(j));
                }
            }
            Self::Linear {
                jacobian,
                bias,
                output_dim,
                input_dim,
            } => {
                for t in 0..*output_dim {
                    let row = &mut out[t * n..(t + 1) * n];
                    row.fill(bias[t]);
                    for j in 0..*input_dim {
                        let w = jacobian[t * input_dim + j];
                        if w == 0.0 {
                            continue;
                        }
                        for (o, a) in row.iter_mut().zip(actions.coord(j)) {
                            *o += w * a;
                        }
                    }
                }
            }
        }
    }

    /// The task-space velocity of a parent velocity: ẋ = J q̇ (no bias), a selection, or itself.
    pub fn map_velocity(&self, velocity: &[f64]) -> Vec<f64> {
        match self {
            Self::Identity => velocity.to_vec(),
            Self::Selection { indices, .. } => indices.iter().map(|&i| velocity[i]).collect(),
            Self::Linear {
                jacobian,
                output_dim,
                input_dim,
                ..
            } => (0..*output_dim)
                .map(|t| {
                    (0..*input_dim)
                        .map(|j| jacobian[t * input_dim + j] * velocity[j])
                        .sum()
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_match_matrix_products() {
        let j = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 0.0, -1.0, 0.5, 3.0]);
        let map = TaskMap::linear(&j, Some(&[0.1, -0.2])).unwrap();
        // Two samples (1, 0, 2) and (0, 1, -1), coordinate-major.
        let data = [1.0, 0.0, 0.0, 1.0, 2.0, -1.0];
        let mut out = [0.0; 4];
        map.map_actions(Batch::new(&data, 3, 2), &mut out);
        assert_eq!(out, [1.1, 2.1, 4.8, -2.7]);
        assert_eq!(map.map_velocity(&[1.0, 0.0, 2.0]), vec![1.0, 5.0]);
        let sel = TaskMap::selection(&[2, 0], 3).unwrap();
        let mut out = [0.0; 4];
        sel.map_actions(Batch::new(&data, 3, 2), &mut out);
        assert_eq!(out, [2.0, -1.0, 1.0, 0.0]);
        assert!(TaskMap::selection(&[3], 3).is_err());
        assert!(TaskMap::linear(&j, Some(&[0.0])).is_err());
    }
}
