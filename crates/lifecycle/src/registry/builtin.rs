//! The built-in tasks, `env::puck_hit` and `env::kuka_reach`, registered through the same
//! [`Registration`] a user's crate uses; the rest of the registry knows no task.

use serde::Serialize;

use super::{Entry, Registration, path_in, to_table};

/// The built-in tasks' registrations (the registry starts with them).
pub(crate) fn builtins() -> Vec<(String, Entry)> {
    vec![
        Registration::new(env::puck_hit::NAME, env::puck_hit::make)
            .validated_by(env::puck_hit::EnvConfig::validate)
            .with_prior_resolved(
                |env: &env::puck_hit::EnvConfig, given: &[&str], prior| {
                    let prior = env::puck_hit::resolve_prior(env, given, prior)?;
                    // Its range checks, under their keys.
                    env::puck_hit::prior(&prior).map_err(|e| under_prior(e, &prior))?;
                    Ok(prior)
                },
                |_, prior| env::puck_hit::prior(prior).map_err(|e| e.to_string()),
            )
            .into_parts(),
        Registration::new(env::kuka_reach::NAME, env::kuka_reach::make)
            .validated_by(env::kuka_reach::ReachConfig::validate)
            .with_prior_resolved(
                |env: &env::kuka_reach::ReachConfig,
                 _: &[&str],
                 prior: env::kuka_reach::ReachPriorConfig| {
                    prior.prior(env).map_err(|e| (e.key, e.reason))?;
                    Ok(prior)
                },
                env::kuka_reach::reach_prior,
            )
            .moved_keys(&env::kuka_reach::MOVED_KEYS)
            .into_parts(),
    ]
}

/// A task prior's range error under its dotted key in `[prior]` (the first key of that name,
/// looked up in the prior's own table).
fn under_prior<P: Serialize>(e: cep::CepError, prior: &P) -> (String, String) {
    match e {
        cep::CepError::OutOfRange {
            name,
            value,
            allowed,
        } => (
            path_in(&toml::Value::Table(to_table(prior)), name, "prior")
                .unwrap_or_else(|| format!("prior.{name}")),
            format!("{value} is out of range: {allowed}"),
        ),
        other => ("prior".into(), other.to_string()),
    }
}
