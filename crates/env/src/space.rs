//! Box spaces: the dimensions and bounds of observations and actions (Gymnasium's `Box`).

use crate::error::ActionError;

/// A box in R^n: per-dimension `[low, high]` bounds, either of which may be infinite.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxSpace {
    /// Lower bound of each dimension.
    pub low: Vec<f64>,
    /// Upper bound of each dimension.
    pub high: Vec<f64>,
}

impl BoxSpace {
    /// A box with the given bounds.
    ///
    /// # Panics
    /// If `low` and `high` differ in length or some `low[i] > high[i]` (a programmer error).
    pub fn new(low: Vec<f64>, high: Vec<f64>) -> Self {
        assert_eq!(low.len(), high.len(), "BoxSpace bounds differ in length");
        assert!(
            low.iter().zip(&high).all(|(l, h)| l <= h),
            "BoxSpace needs low <= high in every dimension"
        );
        Self { low, high }
    }

    /// The same bound `[-limit, limit]` in each of `dim` dimensions.
    pub fn symmetric(dim: usize, limit: f64) -> Self {
        Self::new(vec![-limit; dim], vec![limit; dim])
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.low.len()
    }

    /// Whether `x` has the right length and lies inside the bounds.
    pub fn contains(&self, x: &[f64]) -> bool {
        x.len() == self.dim()
            && x.iter()
                .zip(self.low.iter().zip(&self.high))
                .all(|(v, (l, h))| (*l..=*h).contains(v))
    }

    /// Checks an action's length and that every entry is finite; bounds are not checked (an env
    /// clips out-of-bound actions, see [`BoxSpace::clip`]).
    pub fn check(&self, action: &[f64]) -> Result<(), ActionError> {
        if action.len() != self.dim() {
            return Err(ActionError::WrongLength {
                expected: self.dim(),
                got: action.len(),
            });
        }
        match action.iter().position(|v| !v.is_finite()) {
            Some(index) => Err(ActionError::NonFinite {
                index,
                value: action[index],
            }),
            None => Ok(()),
        }
    }

    /// Component `i` of `x` clipped to the bounds.
    pub fn clip(&self, i: usize, x: f64) -> f64 {
        x.clamp(self.low[i], self.high[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_names_the_bad_entry() {
        let space = BoxSpace::symmetric(3, 1.0);
        assert_eq!(
            space.check(&[0.0, f64::NAN, 0.0]).unwrap_err().to_string(),
            "action[1] is NaN; every entry must be finite"
        );
        assert_eq!(
            space.check(&[0.0, 0.0]),
            Err(ActionError::WrongLength {
                expected: 3,
                got: 2
            })
        );
        assert!(space.check(&[5.0, -5.0, 0.0]).is_ok());
        assert!(!space.contains(&[5.0, -5.0, 0.0]));
        assert_eq!(space.clip(0, 5.0), 1.0);
    }

    #[test]
    #[should_panic(expected = "low <= high")]
    fn inverted_bounds_panic() {
        BoxSpace::new(vec![1.0], vec![0.0]);
    }
}
