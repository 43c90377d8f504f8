//! Composable Energy Policies: energies over actions, task maps, the energy tree and the
//! stochastic-search optimiser of the paper's Algorithm 1, the [`Prior`] trait with the decision
//! procedure every prior shares ([`decide`]), and priors declared as data ([`ExpertsPrior`]).
//! Task-free: a task's coded prior lives with its task (`env::puck_hit`) or its controllers
//! (`reactive::ReachPrior`).
//! Depends on nalgebra only for linear algebra; knows nothing of simulators or networks.

mod approach_limit;
mod batch;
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
    Prior, PriorAction, SearchStart, StrikeGoal, StrikeShape, decide, gaussian_product, project,
};
pub use search::{Outcome, SearchDistribution, Solution};
pub use task_map::TaskMap;
