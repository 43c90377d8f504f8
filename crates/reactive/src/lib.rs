//! Reactive motion generation on the 7-dof KUKA LWR (paper: "CEP for Robot Motion Generation",
//! eq. reactive_cep, and the experiment "Reactive Motion Generation"): the action is the joint
//! acceleration q̈ at state (q, q̇), for a Go-To a target position (3-D) or pose (6-D) while
//! avoiding spherical obstacles and the joint limits. Three controllers share the geometry: CEP
//! ([`ReactiveCep`], an energy tree solved by the cep optimiser; it is the reaching task's prior
//! too, so it lives in `env::kuka_reach` and is re-exported here) and the two baselines the paper
//! compares against, defined here, artificial potential fields ([`Apf`]) and Riemannian motion
//! policies ([`Rmp`]), each a [`Controller`]. The benchmark that runs them (its protocol, tables
//! and pictures) is [`benchmark`]; the reaching task's prior ([`ReachPrior`], for
//! `env::kuka_reach`) is [`ReactiveCep`] with the agent's Gaussian added.
//!
//! The arm, its kinematics and its collision model (four capsules around the segments between
//! DH frame origins, whose closest points to each obstacle carry exact Jacobians) are the `arm`
//! crate's, re-exported here: what a controller avoids is what is checked.
//!
//! # Example
//!
//! The paper's CEP controller on the LWR, one decision towards a goal in front of the arm:
//!
//! ```
//! use reactive::{Controller, GoalPose, ReachState, ReactiveCep, kinematics::Arm};
//!
//! let arm = Arm::kuka_lwr();
//! let q = vec![0.0, 0.5, 0.0, -1.2, 0.0, 0.6, 0.0];
//! let goal = GoalPose { position: [0.5, 0.2, 0.6], orientation: None };
//! let state = ReachState {
//!     arm: &arm,
//!     q: &q,
//!     qd: &[0.0; 7],
//!     goal: &goal,
//!     obstacles: &[],
//!     link_radius: 0.05,
//! };
//! let qdd = ReactiveCep::default().action(&state, 0)?;
//! assert_eq!(qdd.len(), 7);
//! assert!(qdd.iter().all(|a| a.is_finite()) && qdd.iter().any(|a| a.abs() > 1e-3));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod baselines;
pub mod benchmark;

/// The arm's geometry is the `arm` crate's; re-exported, as the controllers take it.
pub use arm::{
    GoalPose, Kinematics, LINKS, Proximity, Sphere, clearance, clearance_of, family, gaps_of,
    goal_errors, in_collision, kinematics, orientation_error, proximities,
};
pub use baselines::{Apf, Rmp};
/// The CEP controller and the reaching task's prior are the task's (`env::kuka_reach`), where
/// its registration finds them; re-exported, as the benchmark runs them.
pub use env::kuka_reach::{
    Controller, DiscreteBarrier, ReachPrior, ReachPriorConfig, ReachState, ReactiveCep, RobotError,
    SlowApproach, reach_prior,
};
