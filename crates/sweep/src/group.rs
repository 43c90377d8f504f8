//! A sweep's runs as the report and its statistics read them: each member's runs with their
//! metrics rows.

use rl::Method;

/// The index of one of metrics.csv's fixed columns, which every run's rows hold (files of
/// earlier versions, a prefix of them, read NaN in the rest).
pub(super) fn column(name: &str) -> usize {
    lifecycle::column(name).unwrap_or_else(|e| panic!("{e}"))
}

/// One run's rows, read back from its directory.
pub(super) struct RunRows {
    pub(super) seed: u64,
    /// One row per fit: the fixed columns ([`lifecycle::CSV_COLUMNS`]), then the named ones.
    pub(super) rows: Vec<Vec<f64>>,
    /// The names of the named columns after the fixed ones (a task's or a learner's scalars).
    pub(super) named: Vec<String>,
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

impl RunRows {
    /// The index of column `name` (fixed or named) in the rows, where the run has it.
    fn index(&self, name: &str) -> Option<usize> {
        let fixed = lifecycle::CSV_COLUMNS.iter().position(|c| *c == name);
        fixed.or_else(|| {
            let k = self.named.iter().position(|c| c == name)?;
            Some(lifecycle::CSV_COLUMNS.len() + k)
        })
    }

    /// The last fit's value of column `name`, where the run has it.
    pub(super) fn last(&self, name: &str) -> Option<f64> {
        let i = self.index(name)?;
        self.rows.last().map(|r| r[i])
    }

    /// Column `name`'s value of every fit, where the run has it.
    pub(super) fn values(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.index(name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}
