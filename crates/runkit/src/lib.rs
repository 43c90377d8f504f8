//! What every experiment runner here shares — train's RL runs and sweeps, robot's reactive
//! benchmark: config files whose keys are checked against the serialised defaults (the offending
//! key's path and the closest valid key in every error), `--set KEY=VALUE` overrides, atomic
//! writes, and the figures' bundled font, legend style and shapes.

mod config;
mod files;
pub mod plot;

pub use config::{
    ConfigError, apply_override, check_keys, check_run_name, has_table, into_config,
    into_config_at, parse_config, read_config,
};
pub use files::{FileError, write_atomic};
