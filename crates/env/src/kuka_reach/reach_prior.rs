//! The reactive benchmark's CEP as a prior for RL, joining the paper's two experiments:
//! the KUKA LWR reaching a target through an obstacle scene in joint accelerations, with the
//! agent's high-level Gaussian N(μ_H, Σ_H) over the flange's task-space acceleration pulled back
//! through the position Jacobian (paper eq. hrl_policy: π(q̈ | s) ∝ π_q(q̈ | s) · N(J q̈ | μ_H,
//! Σ_H)). The prior keeps the benchmark's obstacle and joint-limit rules (the paper's), or, as
//! `KukaReach` configures it by default, their discrete barrier ([`DiscreteBarrier`]),
//! under which exploration through it keeps every link at least a margin off every obstacle
//! (measured: `cargo run --release -p reactive --example reach_safety`).

use std::sync::Arc;

use crate::EnvConfigError;
use arm::kinematics::Arm;
use arm::{GoalPose, Kinematics, Sphere};
use cep::{CepError, Energy, EnergyTree, Gaussian, Prior, PriorAction, TaskMap};

use super::{ReachConfig, obs};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{DiscreteBarrier, ReachState, ReactiveCep};

/// `[prior]` of a reaching run (`kind = "env"`): the benchmark's CEP ([`ReactiveCep`]'s keys,
/// `[prior.optimizer]`, `[prior.discrete_barrier]`, …) and `bounds_acceleration`.
/// The default is the benchmark's CEP with N = 1000, I = 2 for speed (a decision per env step),
/// and its obstacle and joint-limit rules as the discrete barrier (ours: the paper's
/// rules let exploration collide; `discrete_barrier = false` for them, as the reactive
/// benchmark keeps them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ReachPriorConfig {
    /// The benchmark's CEP, its keys at the top of `[prior]` (the registry refuses unknown ones).
    #[serde(flatten)]
    pub cep: ReactiveCep,
    /// The prior also bounds |q̈| by the env's `max_acceleration` (a hard box), so that its argmax
    /// is never saturated by the env (default: false, the benchmark's CEP; ours).
    pub bounds_acceleration: bool,
}

impl Default for ReachPriorConfig {
    fn default() -> Self {
        let mut cep = ReactiveCep::default();
        cep.optimizer.samples = 1000;
        cep.discrete_barrier = Some(DiscreteBarrier::default());
        Self {
            cep,
            bounds_acceleration: false,
        }
    }
}

impl ReachPriorConfig {
    /// The prior of this config on `env`'s scene: [`ReachPrior`] over the scene's obstacles,
    /// with the |q̈| box when `bounds_acceleration` is set. Errors name the key under `[prior]`
    /// (or `[env]`).
    pub fn prior(&self, env: &ReachConfig) -> Result<ReachPrior, EnvConfigError> {
        let scene = env.scene()?;
        if let Some(b) = &self.cep.discrete_barrier {
            b.validate()
                .map_err(|e| EnvConfigError::new("prior.discrete_barrier", e.to_string()))?;
            for (key, theirs, ours, what) in [
                ("rate_hz", b.rate_hz, env.rate_hz, "rate_hz"),
                (
                    "max_acceleration",
                    b.max_acceleration,
                    env.max_acceleration,
                    "max_acceleration",
                ),
            ] {
                if theirs != ours {
                    return Err(EnvConfigError::new(
                        format!("prior.discrete_barrier.{key}"),
                        format!(
                            "{theirs} must equal `env.{what}` ({ours}): the barrier predicts \
                             the env's next control step"
                        ),
                    ));
                }
            }
        }
        let prior = ReachPrior::new(self.cep.clone(), scene.obstacles, env.link_radius)
            .map_err(|e| EnvConfigError::new("prior", e.to_string()))?;
        Ok(if self.bounds_acceleration {
            prior.with_acceleration_bound(env.max_acceleration)
        } else {
            prior
        })
    }
}

/// The reaching task's prior: [`ReactiveCep`]'s energies for the observation's state and target,
/// the scene's obstacles around capsules of `link_radius`.
#[derive(Debug, Clone)]
pub struct ReachPrior {
    cep: ReactiveCep,
    obstacles: Vec<Sphere>,
    link_radius: f64,
    arm: Arm,
    bound: Option<f64>,
}

impl ReachPrior {
    /// The prior of a scene.
    pub fn new(
        cep: ReactiveCep,
        obstacles: Vec<Sphere>,
        link_radius: f64,
    ) -> Result<Self, CepError> {
        cep::Optimizer::new(cep.optimizer.clone())?;
        Ok(Self {
            cep,
            obstacles,
            link_radius,
            arm: Arm::kuka_lwr(),
            bound: None,
        })
    }

    /// With a hard box |q̈_i| <= `bound` in the tree, so that its argmax is an action the env
    /// executes unsaturated (the benchmark's CEP has none: the env saturates after it).
    pub fn with_acceleration_bound(mut self, bound: f64) -> Self {
        self.bound = Some(bound);
        self
    }

    /// The flange position at `q`.
    pub fn flange(&self, q: &[f64]) -> Vector3<f64> {
        Kinematics::new(&self.arm, q).flange()
    }
}

impl Prior for ReachPrior {
    fn decide(
        &self,
        o: &[f64],
        high_level: Option<&Gaussian>,
        seed: u64,
    ) -> Result<PriorAction, CepError> {
        if o.len() != obs::DIM {
            return Err(CepError::DimensionMismatch {
                what: "observation",
                expected: obs::DIM,
                got: o.len(),
            });
        }
        cep::check_finite("observation", o)?;
        let (q, qd) = (&o[obs::Q..obs::Q + 7], &o[obs::QD..obs::QD + 7]);
        let goal = GoalPose {
            position: [o[obs::TARGET], o[obs::TARGET + 1], o[obs::TARGET + 2]],
            orientation: None,
        };
        let kin = Kinematics::new(&self.arm, q);
        if let Some(h) = high_level
            && h.dim() != 3
        {
            return Err(CepError::DimensionMismatch {
                what: "high-level Gaussian (the flange's acceleration)",
                expected: 3,
                got: h.dim(),
            });
        }
        let j_pos = kin.flange_jacobian.rows(0, 3).into_owned();
        let extra = |tree: &mut EnergyTree| -> Result<(), CepError> {
            if let Some(h) = high_level {
                tree.push(1.0, TaskMap::linear(&j_pos, None)?, h.clone())?;
            }
            if let Some(b) = self.bound {
                tree.push(
                    1.0,
                    TaskMap::Identity,
                    cep::BoxBounds::new(&[-b; 7], &[b; 7])?,
                )?;
            }
            Ok(())
        };
        let state = ReachState {
            arm: &self.arm,
            q,
            qd,
            goal: &goal,
            obstacles: &self.obstacles,
            link_radius: self.link_radius,
        };
        let (action, fallback) = self.cep.decide(&state, &kin, &extra, seed)?;
        Ok(PriorAction { action, fallback })
    }

    fn high_level_dim(&self) -> Option<usize> {
        Some(3)
    }

    fn obs_dim(&self) -> Option<usize> {
        Some(obs::DIM)
    }
}

/// The reaching task's prior of a run (what `train` registers for `[prior] kind = "env"` on
/// `kuka_reach`).
pub fn reach_prior(env: &ReachConfig, prior: &ReachPriorConfig) -> Result<Arc<dyn Prior>, String> {
    Ok(Arc::new(prior.prior(env).map_err(|e| e.to_string())?))
}
