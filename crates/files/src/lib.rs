//! What the programs read and write, below every crate that has a program: config files read
//! strictly ([`strict_config`]: unknown keys refused with the closest valid one, values checked
//! at their key path, `--set` overrides), files written atomically ([`atomic`]: a reader never
//! sees half a file), and the figures' common parts ([`figure`]: the bundled font, so that a PNG
//! renders without system fonts). Used by the run lifecycle (`train`) and the reactive benchmark
//! (`reactive`).
//!
//! # Example
//!
//! A config read strictly: a typo is refused with the closest key, an override applies at its
//! dotted key:
//!
//! ```
//! use files::strict_config::{into_config, parse_config};
//!
//! #[derive(Default, serde::Serialize, serde::Deserialize)]
//! struct Fit {
//!     lr: f64,
//!     steps: usize,
//! }
//!
//! let template = toml::Value::try_from(Fit::default())?;
//! let err = parse_config("lrr = 0.1", &[], &template).unwrap_err();
//! assert_eq!(err.key, "lrr");
//! assert!(err.reason.contains("`lr`"), "{err}");
//! let doc = parse_config("lr = 0.1\nsteps = 1", &["steps=5".into()], &template)?;
//! let fit: Fit = into_config(doc, "config")?;
//! assert_eq!((fit.lr, fit.steps), (0.1, 5));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod atomic;
pub mod figure;
pub mod strict_config;
