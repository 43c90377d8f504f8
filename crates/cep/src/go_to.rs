//! Go-To experts (paper, "Go To a target"): a Gaussian whose mean drives the task-space point to
//! its goal and whose variance grows with the distance, Σ = (α ‖x - x*‖² + floor) I.

use crate::energy::Gaussian;
use crate::error::{CepError, check_finite, check_range};

fn squared_distance(x: &[f64], goal: &[f64]) -> f64 {
    x.iter().zip(goal).map(|(a, b)| (a - b) * (a - b)).sum()
}

fn check(x: &[f64], goal: &[f64], alpha: f64, floor: f64) -> Result<(), CepError> {
    check_finite("go-to position", x)?;
    check_finite("go-to goal", goal)?;
    if x.len() != goal.len() {
        return Err(CepError::DimensionMismatch {
            what: "go-to goal",
            expected: x.len(),
            got: goal.len(),
        });
    }
    check_range("alpha", alpha, alpha >= 0.0, "a finite number >= 0")?;
    check_range("variance_floor", floor, floor > 0.0, "a finite number > 0")
}

/// Velocity level: π(ẋ | x) = N(-K (x - x*), (α ‖x - x*‖² + floor) I) — a proportional controller.
pub fn go_to_velocity(
    x: &[f64],
    goal: &[f64],
    gain: f64,
    alpha: f64,
    variance_floor: f64,
) -> Result<Gaussian, CepError> {
    check(x, goal, alpha, variance_floor)?;
    check_range("gain", gain, gain >= 0.0, "a finite number >= 0")?;
    let mean: Vec<f64> = x.iter().zip(goal).map(|(a, g)| -gain * (a - g)).collect();
    Gaussian::isotropic(&mean, alpha * squared_distance(x, goal) + variance_floor)
}

/// Acceleration level (paper): π(ẍ | x, ẋ) = N(-K_p (x - x*) - K_v ẋ, (α ‖x - x*‖² + floor) I),
/// a PD controller.
pub fn go_to_acceleration(
    x: &[f64],
    velocity: &[f64],
    goal: &[f64],
    kp: f64,
    kv: f64,
    alpha: f64,
    variance_floor: f64,
) -> Result<Gaussian, CepError> {
    check(x, goal, alpha, variance_floor)?;
    check_finite("go-to velocity", velocity)?;
    if velocity.len() != x.len() {
        return Err(CepError::DimensionMismatch {
            what: "go-to velocity",
            expected: x.len(),
            got: velocity.len(),
        });
    }
    check_range("kp", kp, kp >= 0.0, "a finite number >= 0")?;
    check_range("kv", kv, kv >= 0.0, "a finite number >= 0")?;
    let mean: Vec<f64> = (0..x.len())
        .map(|i| -kp * (x[i] - goal[i]) - kv * velocity[i])
        .collect();
    Gaussian::isotropic(&mean, alpha * squared_distance(x, goal) + variance_floor)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn means_and_variances_follow_the_paper() {
        let g = go_to_velocity(&[1.0, 0.0, 0.0], &[0.0, 0.0, 0.0], 2.0, 3.0, 0.1).unwrap();
        assert_eq!(g.mean(), &[-2.0, 0.0, 0.0]);
        assert!((g.covariance()[(0, 0)] - 3.1).abs() < 1e-12);
        let g = go_to_acceleration(
            &[1.0, 2.0],
            &[0.5, 0.0],
            &[0.0, 0.0],
            20.0,
            30.0,
            10.0,
            0.01,
        )
        .unwrap();
        assert_eq!(g.mean(), &[-35.0, -40.0]);
        assert!((g.covariance()[(1, 1)] - 50.01).abs() < 1e-9);
        assert!(matches!(
            go_to_velocity(&[f64::NAN], &[0.0], 1.0, 1.0, 0.1),
            Err(CepError::NonFinite { .. })
        ));
        assert!(go_to_velocity(&[0.0], &[0.0], 1.0, 1.0, 0.0).is_err());
    }
}
