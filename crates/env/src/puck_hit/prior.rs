//! The prior of the puck-hitting task (paper: "Go-To energy in the end effector's task space" +
//! "Table avoidance"), built from PuckHit's 18-D observation, and its composition with the
//! high-level Gaussian N(a | μ_H, Σ_H) of CEP-PPO (paper eq. hrl_policy).
//!
//! The Go-To goal is a waypoint that makes the prior alone hit the puck towards the target: with
//! u the unit vector from puck to target, the end effector first flies (above the puck) to a point
//! `behind_distance` behind the puck along -u, descends there to striking height, then aims at a
//! point `follow_through` past the puck along u, which pushes the puck towards the target.
//! The prior reads the observation at the env's own indices ([`obs_index`]): one layout. It is
//! written as cep's declared experts (a Go-To to that waypoint, the table's approach limit and
//! the speed box), so it has one implementation, the one `[prior] kind = "experts"` runs.

use cep::{
    ApproachLimit, CepError, EnergyTree, ExpertsPrior, ExpertsPriorConfig, Gaussian, Optimizer,
    OptimizerConfig, Prior, PriorAction, StrikeGoal, StrikeShape, check_finite, check_range,
};
use cep::{ApproachLimitExpert, BoxExpert, ExpertConfig, GoToExpert, Goal};
use serde::{Deserialize, Serialize};

use crate::puck_hit::sim::{OBS_DIM, obs_index};

/// Constants of the PuckHit prior (`[prior]` in a run config). Geometry must match the env's: a
/// run config takes `ee_radius`, `table_height` and `max_speed` from `[env]` (and rejects
/// different values).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PuckHitPriorConfig {
    /// Go-To gain K in ẋ = -K (x - x*), 1/s (default: 4.0; ours).
    pub gain: f64,
    /// Go-To variance growth α in Σ = α ‖x - x*‖² + floor, (1/s)² (default: 1.0; ours).
    pub alpha: f64,
    /// Go-To variance floor, (m/s)² (default: 0.01; ours).
    pub variance_floor: f64,
    /// Weight β of the Go-To energy (default: 1.0; paper: β_k > 0).
    pub beta: f64,
    /// The strike's waypoints, as keys of `[prior]` ([`StrikeShape`]'s fields). Defaults, all
    /// ours: `approach_height` 0.06 (above the puck while repositioning), `strike_height`
    /// 0.032 (2 mm of clearance, low enough to meet the 4.9 mm puck), `descend_tolerance`
    /// 0.036, `behind_distance` 0.12, `follow_through` 0.3, `lateral_tolerance` 0.015, and
    /// `launch_angle` 0.4 with `swing_angle` 0.8, measured: on the iiwa a level striker moves
    /// radially at most ≈ 0.39 m/s, A4 at its speed limit, and sideways (A1) twice as fast, so
    /// a glancing swing launches the puck faster than a straight strike can; over 100 prior
    /// episodes launch/swing 0.4/0.8 brought the puck 0.42 m closer to the target, 0/0 (a
    /// straight strike, the point model's) 0.12 m, 0.5/0.6 0.40 m, 0.3/1.0 0.31 m.
    #[serde(flatten)]
    pub strike: StrikeShape,
    /// End-effector radius, as in the env (default: 0.03).
    pub ee_radius: f64,
    /// Puck radius, as in the env (default: 0.03165).
    pub puck_radius: f64,
    /// Height of the table surface, as in the env (default: 0.0).
    pub table_height: f64,
    /// Table avoidance (velocity-level approach limit): γ activation gap (m), α gain (1/s), β
    /// margin (m/s) (default: γ = 0.05, α = 20, β = 0.02; ours: α·ctrl_dt < 1 and β/α = 1 mm of
    /// stand-off keep the sphere off the table at 240 Hz).
    pub table: ApproachLimit,
    /// Bound on each action component, as the env's `ee_max_speed` (default: 2.0).
    pub max_speed: f64,
    /// Initial search std of the optimiser relative to the std of the Gaussian experts' product
    /// (default: 1.0; ours).
    pub init_std_scale: f64,
    /// The optimiser (default: N = 1000, I = 3, cross-entropy with 10 % elites, noise reused
    /// across iterations: the decision runs once per env step, and drawing normals dominates it;
    /// chunks scored on the calling thread, `parallel = false`).
    pub optimizer: OptimizerConfig,
}

impl PuckHitPriorConfig {
    /// The strike waypoints over PuckHit's observation layout.
    pub fn strike_goal(&self) -> StrikeGoal {
        let block = |s: usize| [s, s + 1, s + 2];
        StrikeGoal {
            puck: block(obs_index::PUCK_POS),
            target: block(obs_index::TARGET),
            shape: self.strike,
            table_height: self.table_height,
            contact_distance: self.ee_radius + self.puck_radius,
        }
    }
}

impl Default for PuckHitPriorConfig {
    fn default() -> Self {
        Self {
            gain: 4.0,
            alpha: 1.0,
            variance_floor: 0.01,
            beta: 1.0,
            strike: StrikeShape {
                approach_height: 0.06,
                strike_height: 0.032,
                descend_tolerance: 0.036,
                behind_distance: 0.12,
                follow_through: 0.3,
                lateral_tolerance: 0.015,
                launch_angle: 0.4,
                swing_angle: 0.8,
            },
            ee_radius: 0.03,
            puck_radius: 0.03165,
            table_height: 0.0,
            table: ApproachLimit {
                gamma: 0.05,
                alpha: 20.0,
                beta: 0.02,
            },
            max_speed: 2.0,
            init_std_scale: 1.0,
            // One core per decision: in training the VecEnv already steps the envs on every
            // core, and rayon inside each decision would oversubscribe them (docs/benchmarks.md;
            // the bits do not depend on it).
            optimizer: OptimizerConfig {
                reuse_noise: true,
                parallel: false,
                ..OptimizerConfig::default()
            },
        }
    }
}

/// The PuckHit prior π_q(a | s): its config written as declared experts
/// ([`PuckHitPriorConfig::as_experts`]) over the env's observation layout, decided by cep's
/// [`ExpertsPrior`], so that the coded and the declared prior are one implementation.
#[derive(Debug, Clone)]
pub struct PuckHitPrior {
    cfg: PuckHitPriorConfig,
    experts: ExpertsPrior,
}

impl PuckHitPrior {
    /// A prior with a validated config (errors name the config's own keys).
    pub fn new(cfg: PuckHitPriorConfig) -> Result<Self, CepError> {
        for (name, v) in [("gain", cfg.gain), ("alpha", cfg.alpha), ("beta", cfg.beta)] {
            check_range(name, v, v >= 0.0, "a finite number >= 0")?;
        }
        for (name, v) in [
            ("variance_floor", cfg.variance_floor),
            ("ee_radius", cfg.ee_radius),
            ("puck_radius", cfg.puck_radius),
            ("max_speed", cfg.max_speed),
            ("init_std_scale", cfg.init_std_scale),
        ] {
            check_range(name, v, v > 0.0, "a finite number > 0")?;
        }
        cfg.strike_goal().validate()?;
        // Heights are above the table (the goal adds table_height).
        check_range(
            "strike_height",
            cfg.strike.strike_height,
            cfg.strike.strike_height > cfg.ee_radius,
            "above ee_radius (heights are measured from the table surface)",
        )?;
        // Validates γ, α, β.
        cfg.table.velocity(&[0.0, 0.0, -1.0], 1.0)?;
        Optimizer::new(cfg.optimizer.clone())?;
        let experts = ExpertsPrior::new(cfg.as_experts(), OBS_DIM)?;
        Ok(Self { cfg, experts })
    }

    /// Its config.
    pub fn config(&self) -> &PuckHitPriorConfig {
        &self.cfg
    }

    /// The Go-To goal x* for this observation (see the module docs).
    pub fn goal(&self, obs: &[f64]) -> Result<[f64; 3], CepError> {
        if obs.len() != OBS_DIM {
            return Err(CepError::DimensionMismatch {
                what: "observation",
                expected: OBS_DIM,
                got: obs.len(),
            });
        }
        check_finite("observation", obs)?;
        let ee = obs_index::EE_POS;
        Ok(self
            .cfg
            .strike_goal()
            .goal(&[obs[ee], obs[ee + 1], obs[ee + 2]], obs))
    }

    /// π_q(a | s) as an energy tree over the 3-D velocity, times N(a | μ_H, Σ_H) when given.
    pub fn tree(&self, obs: &[f64], high_level: Option<&Gaussian>) -> Result<EnergyTree, CepError> {
        self.experts.tree(obs, high_level)
    }
}

impl Prior for PuckHitPrior {
    fn decide(
        &self,
        obs: &[f64],
        high_level: Option<&Gaussian>,
        seed: u64,
    ) -> Result<PriorAction, CepError> {
        self.experts.decide(obs, high_level, seed)
    }

    fn obs_dim(&self) -> Option<usize> {
        Some(OBS_DIM)
    }

    fn moments(
        &self,
        obs: &[f64],
        samples: usize,
        seed: u64,
    ) -> Result<Option<cep::Moments>, CepError> {
        self.experts.moments(obs, samples, seed)
    }
}

impl PuckHitPriorConfig {
    /// This prior written as declared experts (what `configs/cep_ppo_experts.toml` writes out):
    /// a Go-To to the strike waypoints, the table's approach limit and the speed box, over
    /// PuckHit's observation layout.
    pub fn as_experts(&self) -> ExpertsPriorConfig {
        let block = |s: usize| vec![s, s + 1, s + 2];
        let ee = obs_index::EE_POS;
        let v = self.max_speed;
        ExpertsPriorConfig {
            action_dim: 3,
            init_std_scale: self.init_std_scale,
            optimizer: self.optimizer.clone(),
            expert: vec![
                ExpertConfig::GoTo(GoToExpert {
                    beta: self.beta,
                    action: Vec::new(),
                    position: block(ee),
                    goal: Goal::PuckStrike(self.strike_goal()),
                    gain: self.gain,
                    alpha: self.alpha,
                    variance_floor: self.variance_floor,
                }),
                ExpertConfig::ApproachLimit(ApproachLimitExpert {
                    beta: 1.0,
                    action: Vec::new(),
                    position: block(ee),
                    velocity: Vec::new(),
                    normal: vec![0.0, 0.0, 1.0],
                    surface: self.table_height,
                    clearance: self.ee_radius,
                    gamma: self.table.gamma,
                    alpha: self.table.alpha,
                    margin: self.table.beta,
                }),
                ExpertConfig::Box(BoxExpert {
                    beta: 1.0,
                    action: Vec::new(),
                    low: vec![-v; 3],
                    high: vec![v; 3],
                }),
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(ee: [f64; 3], puck: [f64; 3], target: [f64; 3]) -> Vec<f64> {
        let mut o = vec![0.0; 18];
        o[0..3].copy_from_slice(&ee);
        o[3..6].copy_from_slice(&puck);
        for i in 0..3 {
            o[6 + i] = ee[i] - puck[i];
        }
        o[15..18].copy_from_slice(&target);
        o
    }

    #[test]
    fn goal_phases() {
        // The straight strike.
        let mut straight = PuckHitPriorConfig::default();
        (straight.strike.launch_angle, straight.strike.swing_angle) = (0.0, 0.0);
        let prior = PuckHitPrior::new(straight).unwrap();
        let target = [0.6, 0.0, 0.00245];
        // Far away: fly to the point behind the puck at approach height.
        let g = prior
            .goal(&obs([-0.8, 0.2, 0.1], [-0.4, 0.0, 0.00245], target))
            .unwrap();
        assert!((g[0] + 0.52).abs() < 1e-12 && g[1].abs() < 1e-12 && g[2] == 0.06);
        // Lined up but high: descend.
        let g = prior
            .goal(&obs([-0.52, 0.0, 0.06], [-0.4, 0.0, 0.00245], target))
            .unwrap();
        assert!(g[2] == 0.032 && (g[0] + 0.52).abs() < 1e-12);
        // Lined up and low: strike through the puck.
        let g = prior
            .goal(&obs([-0.52, 0.0, 0.033], [-0.4, 0.0, 0.00245], target))
            .unwrap();
        assert!((g[0] + 0.1).abs() < 1e-12 && g[2] == 0.032);
    }

    /// The glancing strike: its path runs at launch + swing from the puck–target line, turned
    /// towards the target's side, and passes the puck so that the striker meets it where the
    /// contact normal is the launch direction.
    #[test]
    fn swing_strike_meets_the_puck_at_the_launch_normal() {
        let cfg = PuckHitPriorConfig::default();
        let goal = cfg.strike_goal();
        let (puck, target) = ([-0.4, 0.0, 0.00245], [0.6, 0.3, 0.00245]);
        let u = (1.0f64, 0.3f64);
        let u_angle = u.1.atan2(u.0);
        let behind = goal.goal(&[-0.9, 0.5, 0.1], &obs([-0.9, 0.5, 0.1], puck, target));
        let through = {
            // From `behind`, low: the strike's aim point.
            let ee = [behind[0], behind[1], 0.033];
            goal.goal(&ee, &obs(ee, puck, target))
        };
        let path = (through[0] - behind[0], through[1] - behind[1]);
        let path_angle = path.1.atan2(path.0);
        let want = u_angle + cfg.strike.launch_angle + cfg.strike.swing_angle;
        assert!((path_angle - want).abs() < 1e-9, "{path_angle} vs {want}");
        // The path's nearest point to the puck lies at r sin(swing) from its centre, on the
        // side the contact normal n points away from.
        let d = (path_angle.cos(), path_angle.sin());
        let (px, py) = (puck[0] - behind[0], puck[1] - behind[1]);
        let miss = px * d.1 - py * d.0;
        let r = cfg.ee_radius + cfg.puck_radius;
        assert!(
            (miss.abs() - r * cfg.strike.swing_angle.sin()).abs() < 1e-9,
            "{miss}"
        );
        // Sliding along the path, the striker first touches the puck (centres r apart) where
        // the centre-to-centre direction is the launch direction.
        let along = px * d.0 + py * d.1;
        let s = along - (r * r - miss * miss).sqrt();
        let contact = (behind[0] + s * d.0, behind[1] + s * d.1);
        let n = ((puck[0] - contact.0) / r, (puck[1] - contact.1) / r);
        let launch = u_angle + cfg.strike.launch_angle;
        assert!((n.1.atan2(n.0) - launch).abs() < 1e-9);
        // Zero angles are the straight strike, to the bit.
        let mut straight = goal;
        (straight.shape.launch_angle, straight.shape.swing_angle) = (0.0, 0.0);
        let plain = StrikeGoal {
            contact_distance: 0.0,
            ..straight
        };
        let ee = [-0.52, 0.0, 0.033];
        let o = obs(ee, [-0.4, 0.0, 0.00245], [0.6, 0.0, 0.00245]);
        assert_eq!(straight.goal(&ee, &o), plain.goal(&ee, &o));
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let prior = PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap();
        assert!(matches!(
            prior.optimum(&[0.0; 17], 0),
            Err(CepError::DimensionMismatch { .. })
        ));
        let mut o = obs([0.0, 0.0, 0.1], [0.1, 0.0, 0.0], [0.5, 0.0, 0.0]);
        o[4] = f64::NAN;
        assert!(matches!(
            prior.optimum(&o, 0),
            Err(CepError::NonFinite { index: 4, .. })
        ));
        let mut cfg = PuckHitPriorConfig::default();
        cfg.strike.strike_height = 0.02;
        assert!(matches!(
            PuckHitPrior::new(cfg),
            Err(CepError::OutOfRange {
                name: "strike_height",
                ..
            })
        ));
    }
}
