//! The reaching task in one place: the 7-dof KUKA LWR of the reactive benchmark reaching a target
//! through one of its obstacle scenes in joint accelerations ([`KukaReach`], `[env]` of
//! `name = "kuka_reach"`: [`ReachConfig`]), its observation layout ([`obs`]) and its step
//! statistics, and its prior: the benchmark's CEP ([`ReactiveCep`], the paper's reactive policy,
//! also run by the `reactive` benchmark against its baselines) with the agent's Gaussian over the
//! flange's acceleration ([`ReachPrior`]). `lifecycle` registers both under [`NAME`] with the
//! same call a user's crate makes (`train::register_env_with_prior`).

pub mod obs;
mod reach_prior;
mod reactive_cep;
mod sim;
mod stats;

pub use reach_prior::{ReachPrior, ReachPriorConfig, reach_prior};
pub use reactive_cep::{
    Controller, DiscreteBarrier, ReachState, ReactiveCep, RobotError, SlowApproach,
};
pub use sim::{KukaReach, ReachConfig, ReachContact, ReachInfo};

/// The task's registered name.
pub const NAME: &str = "kuka_reach";

/// `[env]` keys this task once had, and where they went (a config that still gives one is
/// refused with this).
pub const MOVED_KEYS: [(&str, &str); 2] = [
    (
        "cep",
        "the prior's config is under [prior] (kind = \"env\"): its keys, [prior.optimizer], \
         [prior.discrete_barrier], … as [env.cep] had them",
    ),
    (
        "cep_bounds_acceleration",
        "it is `bounds_acceleration` under [prior] (kind = \"env\")",
    ),
];

/// The env of a validated config, seeded (what `train` registers).
pub fn make(cfg: &ReachConfig, seed: u64) -> Result<KukaReach, String> {
    KukaReach::new(cfg.clone(), seed).map_err(|e| e.to_string())
}
