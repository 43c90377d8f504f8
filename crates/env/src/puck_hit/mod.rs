//! The puck-hitting task of the paper ("CEP for Hierarchical Reinforcement Learning"), in one
//! place: the env on rapier3d ([`PuckHit`], with the point end effector or the iiwa arm of
//! [`iiwa`]) and its config ([`EnvConfig`], `[env]`), its prior ([`PuckHitPrior`], declared experts,
//! `[prior] kind = "puck_hit"`) with the rule that takes the prior's geometry from the env
//! ([`resolve_prior`]), and its step statistics. `train` registers it under [`NAME`] with the
//! same calls a user's crate makes (`train::register_env_with_prior`).

mod config;
pub mod iiwa;
mod prior;
mod scene;
mod sim;
mod stats;

use std::sync::Arc;

pub use config::{EnvConfig, IiwaConfig, Region, Robot, TableRule, Volume};
pub use prior::{PuckHitPrior, PuckHitPriorConfig};
pub use scene::table_boxes;
pub use sim::{ACT_DIM, OBS_DIM, PuckHit, PuckHitInfo, obs_index};

/// The task's registered name, the default of `env.name`.
pub const NAME: &str = "puck_hit";

/// The prior's keys that are the env's geometry: (prior key, the env's key it comes from).
pub const PRIOR_GEOMETRY: [(&str, &str); 4] = [
    ("ee_radius", "env.ee_radius"),
    ("puck_radius", "env.puck_radius"),
    ("max_speed", "env.ee_max_speed"),
    ("table_height", "the table surface, z"),
];

/// The prior's config for this env: each geometry key ([`PRIOR_GEOMETRY`]) the `[prior]` table
/// did not give (`given`) is the env's; one it gave must agree with the env, or the error is
/// `(prior.<key>, why)`.
pub fn resolve_prior(
    env: &EnvConfig,
    given: &[&str],
    mut prior: PuckHitPriorConfig,
) -> Result<PuckHitPriorConfig, (String, String)> {
    let env_values = [env.ee_radius, env.puck_radius, env.ee_max_speed, 0.0];
    for ((key, source), value) in PRIOR_GEOMETRY.into_iter().zip(env_values) {
        let slot = match key {
            "ee_radius" => &mut prior.ee_radius,
            "puck_radius" => &mut prior.puck_radius,
            "max_speed" => &mut prior.max_speed,
            _ => &mut prior.table_height,
        };
        if !given.contains(&key) {
            *slot = value;
        } else if *slot != value {
            return Err((
                format!("prior.{key}"),
                format!(
                    "{} differs from {source} = {value}: the prior's geometry is the env's; leave \
                     prior.{key} out to take it from there",
                    *slot
                ),
            ));
        }
    }
    Ok(prior)
}

/// The env of a validated config, seeded (what `train` registers).
pub fn make(cfg: &EnvConfig, seed: u64) -> Result<PuckHit, String> {
    PuckHit::new(cfg.clone(), seed).map_err(|e| e.to_string())
}

/// The prior of a resolved config (what `train` registers for `kind = "puck_hit"`).
pub fn prior(prior: &PuckHitPriorConfig) -> Result<Arc<dyn cep::Prior>, cep::CepError> {
    Ok(Arc::new(PuckHitPrior::new(prior.clone())?))
}
