//! A sweep's runs as the report and its statistics read them: each member's runs with their
//! metrics rows.

use rl::Method;

use lifecycle::column;

/// One run's rows, read back from its directory.
pub(super) struct RunRows {
    pub(super) seed: u64,
    pub(super) rows: Vec<Vec<f64>>,
    /// The fits its config asks for (0 where an old config does not say).
    pub(super) fits: usize,
    /// The last checkpoint's deterministic return from its evaluation.json, where written.
    pub(super) evaluation: Option<f64>,
}

/// One member's runs.
pub(super) struct Group {
    pub(super) label: String,
    pub(super) method: Method,
    pub(super) runs: Vec<RunRows>,
}

/// Table-contact steps over a metrics row's training episodes.
pub(super) fn contacts(row: &[f64]) -> f64 {
    row[column("collisions_per_episode")] * row[column("episodes")]
}
