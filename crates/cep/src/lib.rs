//! Composable Energy Policies: energies over actions, task maps, the energy tree and the
//! stochastic-search optimiser of the paper's Algorithm 1, the [`Prior`] trait with the decision
//! procedure every prior shares ([`decide`]), and priors declared as data ([`ExpertsPrior`]).
//! Task-free: a task's coded prior lives with its task (`env::puck_hit`, `env::kuka_reach`).
//! Depends on nalgebra only for linear algebra; knows nothing of simulators or networks.
//!
//! # Example
//!
//! A prior declared as data: a velocity Go-To from the position `obs[0..2]` to the point
//! `obs[2..4]`, under a speed box, and its optimum at one observation:
//!
//! ```
//! use cep::{ExpertsPrior, ExpertsPriorConfig, Prior};
//!
//! let cfg: ExpertsPriorConfig = toml::from_str(
//!     r#"
//!     action_dim = 2
//!     expert = [
//!       { kind = "go_to", position = [0, 1], goal = { kind = "obs", index = [2, 3] },
//!         gain = 2.0, alpha = 1.0, variance_floor = 0.01 },
//!       { kind = "box", low = [-1.0, -1.0], high = [1.0, 1.0] },
//!     ]
//!     "#,
//! )?;
//! let prior = ExpertsPrior::new(cfg, 4)?;
//! let a = prior.optimum(&[0.0, 0.0, 0.2, 0.0], 0)?.action;
//! // Towards the goal (the Go-To's mean is K (goal - x) = (0.4, 0)), inside the box.
//! assert!(a[0] > 0.2 && a[0] <= 1.0 && a[1].abs() < 0.2, "{a:?}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod approach_limit;
mod batch;
mod custom_expert;
mod declared;
mod energy;
mod energy_tree;
mod error;
mod exact;
mod go_to;
mod optimizer;
mod prior;
mod search;
mod task_map;

pub use approach_limit::{ApproachLimit, table_avoidance};
pub use batch::Batch;
pub use custom_expert::{
    BUILTIN_EXPERTS, CustomExpert, ExpertEnergy, ExpertRole, expert_kinds, is_registered_expert,
    register_expert,
};
pub use declared::{
    ApproachLimitExpert, BoxExpert, ExpertConfig, ExpertsPrior, ExpertsPriorConfig, GaussianExpert,
    GoToExpert, Goal, HalfSpaceExpert,
};
pub use energy::{BoxBounds, Energy, Gaussian, HalfSpace, PulledBack, Quadratic};
pub use energy_tree::{EnergyTree, Qp};
pub use error::{CepError, check_finite, check_range};
pub use exact::least_violating;
pub use go_to::{go_to_acceleration, go_to_velocity};
pub use optimizer::{Optimizer, OptimizerConfig, Solver, UpdateRule};
pub use prior::{
    Moments, Prior, PriorAction, SearchStart, StrikeGoal, StrikeShape, decide, gaussian_product,
    project, tree_moments,
};
pub use search::{Outcome, SearchDistribution, Solution};
pub use task_map::TaskMap;
