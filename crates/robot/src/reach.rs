//! The reactive benchmark's CEP as a prior for RL (issue: "the paper's two experiments joined"):
//! the KUKA LWR reaching a target through an obstacle scene in joint accelerations, with the
//! agent's high-level Gaussian N(μ_H, Σ_H) over the flange's task-space acceleration pulled back
//! through the position Jacobian (paper eq. hrl_policy: π(q̈ | s) ∝ π_q(q̈ | s) · N(J q̈ | μ_H,
//! Σ_H)). The prior keeps the benchmark's obstacle and joint-limit rules (the paper's), or, as
//! `KukaReach` configures it by default, their discrete barrier ([`crate::DiscreteBarrier`]),
//! under which exploration through it keeps every link at least a margin off every obstacle
//! (measured: `cargo run --release -p rl --example reach_safety`).

use cep::{CepError, Energy, EnergyTree, Gaussian, Prior, PriorAction, TaskMap};
use nalgebra::Vector3;

use crate::kinematics::Arm;
use crate::{GoalPose, Kinematics, ReactiveCep, Sphere};

/// Entries of the reaching task's observation (`env::KukaReach`), each a block of the arm's.
pub mod obs {
    /// q, 7 entries.
    pub const Q: usize = 0;
    /// q̇, 7 entries.
    pub const QD: usize = 7;
    /// The flange position x, 3 entries.
    pub const FLANGE: usize = 14;
    /// The target x*, 3 entries.
    pub const TARGET: usize = 17;
    /// x − x*, 3 entries.
    pub const ERROR: usize = 20;
    /// The observation's length.
    pub const DIM: usize = 23;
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
        let (action, fallback) = self.cep.decide(
            &self.arm,
            &kin,
            q,
            qd,
            &goal,
            &self.obstacles,
            self.link_radius,
            &extra,
            seed,
        )?;
        Ok(PriorAction { action, fallback })
    }

    /// The flange position at `q`.
    pub fn flange(&self, q: &[f64]) -> Vector3<f64> {
        Kinematics::new(&self.arm, q).flange()
    }
}

impl Prior for ReachPrior {
    fn optimum(&self, obs: &[f64], seed: u64) -> Result<PriorAction, CepError> {
        self.decide(obs, None, seed)
    }

    fn compose(
        &self,
        obs: &[f64],
        high_level: &Gaussian,
        seed: u64,
    ) -> Result<PriorAction, CepError> {
        self.decide(obs, Some(high_level), seed)
    }

    fn high_level_dim(&self) -> Option<usize> {
        Some(3)
    }
}
