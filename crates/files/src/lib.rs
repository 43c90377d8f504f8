//! What the programs read and write, below every crate that has a program: config files read
//! strictly ([`strict_config`]: unknown keys refused with the closest valid one, values checked
//! at their key path, `--set` overrides), files written atomically ([`atomic`]: a reader never
//! sees half a file), and the figures' common parts ([`figure`]: the bundled font, so that a PNG
//! renders without system fonts). Used by the run lifecycle (`train`) and the reactive benchmark
//! (`reactive`).

pub mod atomic;
pub mod figure;
pub mod strict_config;
