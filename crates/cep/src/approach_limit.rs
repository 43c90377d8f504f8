//! The paper's one-dimensional "approach limit" rule (obstacle avoidance, joint limits) and the
//! table-avoidance expert built on it. Near a limit, actions that approach it faster than allowed
//! are forbidden (−∞) and the rest are uniform: a hard half-space along the limit's direction.

use serde::{Deserialize, Serialize};

use crate::energy::HalfSpace;
use crate::error::{CepError, check_finite, check_range};

/// Parameters of the rule (paper: γ, α, β).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ApproachLimit {
    /// Activation distance: beyond it the rule allows everything.
    pub gamma: f64,
    /// Gain of the allowed-approach bound.
    pub alpha: f64,
    /// Margin of the bound.
    pub beta: f64,
}

impl ApproachLimit {
    fn validate(&self) -> Result<(), CepError> {
        check_range("gamma", self.gamma, self.gamma > 0.0, "a finite number > 0")?;
        check_range("alpha", self.alpha, self.alpha > 0.0, "a finite number > 0")?;
        check_range("beta", self.beta, self.beta >= 0.0, "a finite number >= 0")
    }

    fn unit(direction: &[f64]) -> Result<Vec<f64>, CepError> {
        check_finite("limit direction", direction)?;
        let norm = direction.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm == 0.0 {
            return Err(CepError::OutOfRange {
                name: "limit direction",
                value: 0.0,
                allowed: "a non-zero vector pointing from the robot towards the limit",
            });
        }
        Ok(direction.iter().map(|v| v / norm).collect())
    }

    /// Acceleration level (paper): `direction` points from the robot point towards the limit,
    /// `distance` is the gap, `velocity` the task-space velocity. With n the unit direction and
    /// ẋ_p = n·ẋ the approach speed, the rule is active when `distance <= gamma` and ẋ_p > 0, and
    /// then forbids n·ẍ > -α ẋ_p - β. `None` when inactive.
    pub fn acceleration(
        &self,
        direction: &[f64],
        distance: f64,
        velocity: &[f64],
    ) -> Result<Option<HalfSpace>, CepError> {
        self.validate()?;
        let n = Self::unit(direction)?;
        check_finite("limit distance", &[distance])?;
        check_finite("limit velocity", velocity)?;
        let approach: f64 = n.iter().zip(velocity).map(|(a, b)| a * b).sum();
        if distance > self.gamma || approach <= 0.0 {
            return Ok(None);
        }
        HalfSpace::new(&n, -self.alpha * approach - self.beta).map(Some)
    }

    /// Acceleration level with an approach allowance (ours): the paper's rule drives the
    /// approach speed ẋ_p towards -β/α, a retreat, wherever it is active, so a point inside γ
    /// can never keep closing on the limit. This variant drives it towards the speed bound
    /// `rate` · (`distance` - `floor`) instead: active as the paper's (`distance <= gamma`,
    /// ẋ_p > 0), it forbids n·ẍ > α (rate (d - floor) - ẋ_p) - β. At d = `floor` it is the
    /// paper's rule; with `rate` = α / 4 the gap e = d - floor follows
    /// ë = -α ė - α rate e - β, critically damped, so a point that enters γ slower than
    /// 2 rate (γ - floor) settles at the floor without passing it. `None` when inactive.
    pub fn acceleration_graded(
        &self,
        direction: &[f64],
        distance: f64,
        velocity: &[f64],
        rate: f64,
        floor: f64,
    ) -> Result<Option<HalfSpace>, CepError> {
        check_range("rate", rate, rate >= 0.0, "a finite number >= 0")?;
        check_range("floor", floor, floor >= 0.0, "a finite number >= 0")?;
        let Some(paper) = self.acceleration(direction, distance, velocity)? else {
            return Ok(None);
        };
        let allowance = self.alpha * rate * (distance - floor);
        HalfSpace::new(paper.normal(), paper.offset() + allowance).map(Some)
    }

    /// Velocity level (ours, the same rule one derivative down, the gap in the role of the
    /// velocity): active when `distance <= gamma`, it forbids approach speeds n·a > α d - β. With
    /// α ≤ 1 / dt and β > 0 a point that follows the allowed velocity for dt never reaches the
    /// limit. `None` when inactive.
    pub fn velocity(
        &self,
        direction: &[f64],
        distance: f64,
    ) -> Result<Option<HalfSpace>, CepError> {
        self.validate()?;
        let n = Self::unit(direction)?;
        check_finite("limit distance", &[distance])?;
        if distance > self.gamma {
            return Ok(None);
        }
        HalfSpace::new(&n, self.alpha * distance - self.beta).map(Some)
    }
}

/// Table avoidance for an end-effector sphere above the plane z = `table_height`, at velocity
/// level: the limit lies straight down, at the gap between the sphere's lowest point and the
/// table.
pub fn table_avoidance(
    rule: &ApproachLimit,
    ee_position: &[f64; 3],
    ee_radius: f64,
    table_height: f64,
) -> Result<Option<HalfSpace>, CepError> {
    let gap = ee_position[2] - ee_radius - table_height;
    rule.velocity(&[0.0, 0.0, -1.0], gap)
}

#[cfg(test)]
mod tests {
    use super::*;

    const RULE: ApproachLimit = ApproachLimit {
        gamma: 0.2,
        alpha: 4.0,
        beta: 0.1,
    };

    #[test]
    fn graded_rule_allows_a_slow_approach_down_to_its_floor() {
        // 0.15 m away, approaching at 0.05 m/s: the paper's bound -4·0.05-0.1 = -0.3 plus the
        // allowance 4·1·(0.15-0.07) = 0.32 → 0.02: a slow approach may go on.
        let h = RULE
            .acceleration_graded(&[0.0, 2.0], 0.15, &[0.3, 0.05], 1.0, 0.07)
            .unwrap()
            .unwrap();
        assert!((h.offset() - 0.02).abs() < 1e-12, "{}", h.offset());
        assert_eq!(h.normal(), [0.0, 1.0]);
        // At the floor it is the paper's rule, below it stricter.
        let at = RULE
            .acceleration_graded(&[0.0, 1.0], 0.07, &[0.0, 0.05], 1.0, 0.07)
            .unwrap()
            .unwrap();
        let paper = RULE
            .acceleration(&[0.0, 1.0], 0.07, &[0.0, 0.05])
            .unwrap()
            .unwrap();
        assert!((at.offset() - paper.offset()).abs() < 1e-12);
        let below = RULE
            .acceleration_graded(&[0.0, 1.0], 0.05, &[0.0, 0.05], 1.0, 0.07)
            .unwrap()
            .unwrap();
        assert!(below.offset() < paper.offset());
        // Inactive where the paper's is: beyond γ, or moving away.
        assert!(
            RULE.acceleration_graded(&[1.0], 0.3, &[1.0], 1.0, 0.07)
                .unwrap()
                .is_none()
        );
        assert!(
            RULE.acceleration_graded(&[1.0], 0.1, &[-1.0], 1.0, 0.07)
                .unwrap()
                .is_none()
        );
        assert!(
            RULE.acceleration_graded(&[1.0], 0.1, &[1.0], -1.0, 0.07)
                .is_err()
        );
    }

    #[test]
    fn acceleration_rule_matches_the_paper() {
        // Approaching at 0.5 m/s from 0.1 m: accelerations towards the limit above -4·0.5-0.1
        // are forbidden.
        let h = RULE
            .acceleration(&[2.0, 0.0], 0.1, &[0.5, 0.3])
            .unwrap()
            .unwrap();
        assert!(h.contains(&[-2.1, 7.0]) && !h.contains(&[-2.0, 0.0]));
        assert!(
            RULE.acceleration(&[1.0, 0.0], 0.3, &[0.5, 0.0])
                .unwrap()
                .is_none()
        );
        assert!(
            RULE.acceleration(&[1.0, 0.0], 0.1, &[-0.5, 0.0])
                .unwrap()
                .is_none()
        );
    }

    #[test]
    fn velocity_rule_and_table() {
        let rule = ApproachLimit {
            gamma: 0.05,
            alpha: 20.0,
            beta: 0.02,
        };
        // 1 cm above the table: downward speed at most 20·0.01 - 0.02 = 0.18 m/s.
        let h = table_avoidance(&rule, &[0.0, 0.0, 0.04], 0.03, 0.0)
            .unwrap()
            .unwrap();
        assert!(h.contains(&[0.0, 0.0, -0.17]) && !h.contains(&[0.0, 0.0, -0.19]));
        assert!(
            table_avoidance(&rule, &[0.0, 0.0, 0.2], 0.03, 0.0)
                .unwrap()
                .is_none()
        );
        let bad = ApproachLimit {
            alpha: -1.0,
            ..rule
        };
        assert!(matches!(
            bad.velocity(&[0.0, 0.0, -1.0], 0.01),
            Err(CepError::OutOfRange { name: "alpha", .. })
        ));
        assert!(rule.velocity(&[0.0, 0.0, 0.0], 0.01).is_err());
    }
}
