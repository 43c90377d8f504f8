//! What a run writes per fit: metrics.csv (the fixed columns, then the named scalars, a column
//! added when a scalar is first reported), its
//! TensorBoard events, collisions.csv, and summary.json.

use std::collections::BTreeMap;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use rl::{FitMetrics, Method};
use serde::Serialize;

use super::write_atomic;
use crate::error::{TrainError, io};

/// The columns of metrics.csv, in order (CleanRL's names for the shared quantities live in the
/// TensorBoard tags; the CSV keeps the field names).
pub const CSV_COLUMNS: [&str; 29] = [
    "fit",
    "env_steps",
    "episodes",
    "episodic_return",
    "discounted_return",
    "collisions_per_episode",
    "final_distance",
    "policy_loss",
    "value_loss",
    "entropy",
    "approx_kl",
    "clip_fraction",
    "explained_variance",
    "mean_std",
    "mean_sigma_h",
    "steps_per_second",
    "env_seconds",
    "composer_cpu_seconds",
    "physics_cpu_seconds",
    "inference_seconds",
    "update_seconds",
    "bc_loss",
    "wall_seconds",
    "link_collisions_per_episode",
    "success_rate",
    "prior_fallbacks",
    "untouched_return",
    "max_joint_speed_ratio",
    "max_joint_angle_ratio",
];

/// TensorBoard tags, under CleanRL's names (charts/…, losses/…) plus ours, and the metrics.csv
/// column each one logs: the event file holds, per fit, every finite value of these columns at
/// step = env_steps.
pub const TENSORBOARD_TAGS: [(&str, &str); 19] = [
    ("charts/episodic_return", "episodic_return"),
    ("charts/untouched_return", "untouched_return"),
    ("charts/discounted_return", "discounted_return"),
    ("charts/collisions_per_episode", "collisions_per_episode"),
    (
        "charts/link_collisions_per_episode",
        "link_collisions_per_episode",
    ),
    ("charts/final_distance", "final_distance"),
    ("charts/success_rate", "success_rate"),
    ("charts/max_joint_speed_ratio", "max_joint_speed_ratio"),
    ("charts/max_joint_angle_ratio", "max_joint_angle_ratio"),
    ("charts/SPS", "steps_per_second"),
    ("charts/mean_std", "mean_std"),
    ("charts/mean_sigma_h", "mean_sigma_h"),
    ("charts/episodes", "episodes"),
    ("losses/policy_loss", "policy_loss"),
    ("losses/value_loss", "value_loss"),
    ("losses/entropy", "entropy"),
    ("losses/approx_kl", "approx_kl"),
    ("losses/clipfrac", "clip_fraction"),
    ("losses/explained_variance", "explained_variance"),
];

/// Index of one of this version's fixed metrics.csv columns ([`CSV_COLUMNS`]); an error names
/// `name` and the fixed columns. [`MetricsTable`] finds any column of a given file by its
/// name, a task's or a learner's named ones included.
///
/// ```
/// assert_eq!(lifecycle::column("episodic_return").unwrap(), 3);
/// let e = lifecycle::column("ball_travel").unwrap_err().to_string();
/// assert!(e.contains("`ball_travel` is not one of metrics.csv's fixed columns"), "{e}");
/// ```
pub fn column(name: &str) -> Result<usize, TrainError> {
    CSV_COLUMNS.iter().position(|c| *c == name).ok_or_else(|| {
        TrainError::Build(format!(
            "`{name}` is not one of metrics.csv's fixed columns ({}); a task's or a learner's \
             named column is read by name from its file (lifecycle::MetricsTable)",
            CSV_COLUMNS.join(", ")
        ))
    })
}

/// The fixed column `name`'s index, for names this crate and the sweep report spell out.
pub(crate) fn fixed_column(name: &str) -> usize {
    column(name).unwrap_or_else(|e| panic!("{e}"))
}

/// A metrics.csv read back by column names: its header (the fixed columns, or a prefix of them
/// in files of earlier versions, then the named scalars in the order they were first reported)
/// and its rows (an empty or unparsable cell, as a fit before a named scalar's first report
/// writes, reads as NaN).
///
/// ```
/// let text = "fit,env_steps,ball_travel\n0,100,0.25\n1,200,0.5\n";
/// let table = lifecycle::MetricsTable::parse(text);
/// assert_eq!(table.column("ball_travel").unwrap(), [0.25, 0.5]);
/// assert_eq!(table.last("env_steps"), Some(200.0));
/// assert_eq!(table.named().collect::<Vec<_>>(), ["ball_travel"]);
/// let e = table.column("ball_trvel").unwrap_err().to_string();
/// assert!(e.contains("no column `ball_trvel`") && e.contains("ball_travel"), "{e}");
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MetricsTable {
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl MetricsTable {
    /// The table of a metrics.csv text.
    pub fn parse(text: &str) -> Self {
        // Every header cell keeps its place (an empty file has no columns).
        let columns = match text.lines().next() {
            Some(header) if !header.is_empty() => header.split(',').map(str::to_string).collect(),
            _ => Vec::new(),
        };
        Self {
            columns,
            rows: metrics_rows(text),
        }
    }

    /// The table of `run_dir`'s metrics.csv.
    pub fn read(run_dir: &Path) -> Result<Self, TrainError> {
        let path = run_dir.join("metrics.csv");
        Ok(Self::parse(&fs::read_to_string(&path).map_err(io(&path))?))
    }

    /// The header's names, in order.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The named scalars' columns (the header's names outside [`CSV_COLUMNS`]), in order.
    pub fn named(&self) -> impl Iterator<Item = &str> {
        self.columns
            .iter()
            .map(String::as_str)
            .filter(|c| !CSV_COLUMNS.contains(c))
    }

    /// The rows, one per fit, in the header's order.
    pub fn rows(&self) -> &[Vec<f64>] {
        &self.rows
    }

    /// The index of column `name`, if the file has it.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// Column `name`, one value per fit; an error names it and the file's columns.
    pub fn column(&self, name: &str) -> Result<Vec<f64>, TrainError> {
        let i = self.index(name).ok_or_else(|| {
            TrainError::Build(format!(
                "metrics.csv has no column `{name}`; its columns: {}",
                self.columns.join(", ")
            ))
        })?;
        Ok(self
            .rows
            .iter()
            .map(|r| r.get(i).copied().unwrap_or(f64::NAN))
            .collect())
    }

    /// The last fit's value of column `name`, where the file has the column and a fit.
    pub fn last(&self, name: &str) -> Option<f64> {
        let i = self.index(name)?;
        self.rows
            .last()
            .map(|r| r.get(i).copied().unwrap_or(f64::NAN))
    }
}

/// Index of column `name` in the metrics.csv `text` (its header: the fixed columns, then the
/// task's named scalars), or `None` when the file has no such column.
///
/// ```
/// let text = "fit,env_steps\n0,100\n";
/// assert_eq!(lifecycle::metrics_column(text, "env_steps"), Some(1));
/// assert_eq!(lifecycle::metrics_column(text, "late"), None);
/// ```
pub fn metrics_column(text: &str, name: &str) -> Option<usize> {
    text.lines().next()?.split(',').position(|c| c == name)
}

/// The columns of metrics.csv that measure time, which differ between otherwise identical runs.
pub const TIMING_COLUMNS: [&str; 7] = [
    "steps_per_second",
    "env_seconds",
    "composer_cpu_seconds",
    "physics_cpu_seconds",
    "inference_seconds",
    "update_seconds",
    "wall_seconds",
];

/// The values of one metrics.csv row, in [`CSV_COLUMNS`] order.
pub(crate) fn csv_values(m: &FitMetrics, bc_loss: f64, wall: f64) -> [f64; CSV_COLUMNS.len()] {
    [
        m.fit as f64,
        m.env_steps as f64,
        m.episodes as f64,
        m.episodic_return,
        m.discounted_return,
        m.collisions_per_episode,
        m.final_distance,
        m.policy_loss,
        m.value_loss,
        m.entropy,
        m.approx_kl,
        m.clip_fraction,
        m.explained_variance,
        m.mean_std,
        m.mean_sigma_h,
        m.steps_per_second,
        m.env_seconds,
        m.composer_cpu_seconds,
        m.physics_cpu_seconds,
        m.inference_seconds,
        m.update_seconds,
        bc_loss,
        wall,
        m.link_collisions_per_episode,
        m.success_rate,
        m.prior_fallbacks,
        m.untouched_return,
        m.max_joint_speed_ratio,
        m.max_joint_angle_ratio,
    ]
}

/// What summary.json holds.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// `run.name`.
    pub name: String,
    /// The seed.
    pub seed: u64,
    /// The method.
    pub method: Method,
    /// Fits run.
    pub fits: usize,
    /// Env steps run.
    pub env_steps: usize,
    /// Mean return of the last fit's episodes.
    pub final_return: f64,
    /// Mean collisions per episode over the last fit.
    pub final_collisions_per_episode: f64,
    /// Mean final puck–target distance over the last fit.
    pub final_distance: f64,
    /// Collisions summed over every training episode.
    pub total_collisions: f64,
    /// Wall seconds of the run.
    pub wall_seconds: f64,
    /// Mean env steps per second.
    pub steps_per_second: f64,
    /// The last fit's value of every named scalar of metrics.csv (the task's per-step and
    /// per-episode metrics, the learner's own scalars), by name; `null` where the last fit
    /// did not report it.
    pub final_scalars: BTreeMap<String, f64>,
}

/// The collision log of a run with `run.log_collisions`.
pub const COLLISIONS_CSV: &str = "collisions.csv";

/// collisions.csv's columns: the fit, the env's index in the vector env, the episode's step,
/// the deepest capsule–obstacle pair (`arm::LINKS` index, 0 = the base column; the scene's
/// obstacle index), that pair's gap two steps before, one step before and after the step (m),
/// its approach speed over the step (m/s), and whether the prior fell back on the step before
/// and on this one (empty for methods without a prior).
pub const COLLISION_COLUMNS: [&str; 11] = [
    "fit",
    "env",
    "step",
    "capsule",
    "obstacle",
    "gap_two_before",
    "gap_one_before",
    "gap_after",
    "approach",
    "fallback_before",
    "fallback_now",
];

/// Where a run's fits are written: metrics.csv (the source of truth) and TensorBoard.
pub(crate) struct RunLog {
    pub(crate) dir: PathBuf,
    pub(crate) csv_path: PathBuf,
    pub(crate) csv: fs::File,
    pub(crate) tb: tensorboard_rs::summary_writer::SummaryWriter,
    /// Wall seconds of the run before this process (cumulative across resumes).
    pub(crate) wall_before: f64,
    pub(crate) start: Instant,
    /// How many of [`CSV_COLUMNS`] the file holds: all of them, or, for a run resumed from an
    /// earlier version's metrics.csv, the prefix its header names (its rows keep that width).
    pub(crate) columns: usize,
    /// The named scalars' columns after [`CSV_COLUMNS`] ([`FitMetrics::scalars`]), in the
    /// header's order: in the order the run first reported them.
    pub(crate) named: Vec<String>,
}

/// The header of a metrics.csv: how many of [`CSV_COLUMNS`] it starts with, and the named
/// columns after them; an error unless it is today's columns, a prefix of them through
/// `wall_seconds`, or today's columns and named ones.
pub(crate) fn split_header(header: &str, path: &Path) -> Result<(usize, Vec<String>), TrainError> {
    let names: Vec<&str> = header.split(',').collect();
    let fixed = names
        .iter()
        .zip(CSV_COLUMNS)
        .take_while(|(a, b)| *a == b)
        .count();
    let named = &names[fixed..];
    if (fixed < CSV_COLUMNS.len() && !named.is_empty()) || fixed <= fixed_column("wall_seconds") {
        return Err(TrainError::Build(format!(
            "{}: the header is not this version's metrics.csv columns (or a prefix of them \
             through `wall_seconds`, or them and named columns after them)",
            path.display()
        )));
    }
    Ok((fixed, named.iter().map(|n| n.to_string()).collect()))
}

/// A fit's named scalars each have a name of their own, outside the fixed columns: a task's
/// per-step and per-episode metric, or a learner's scalar, of one name would share a column.
fn check_names(m: &FitMetrics) -> Result<(), TrainError> {
    for (i, (name, _)) in m.scalars.iter().enumerate() {
        let why = if CSV_COLUMNS.contains(name) {
            "is one of metrics.csv's fixed columns"
        } else if m.scalars[..i].iter().any(|(n, _)| n == name) {
            "is reported twice in one fit (a per-step and a per-episode metric, or a learner's \
             scalar, of the same name)"
        } else {
            continue;
        };
        return Err(TrainError::Build(format!(
            "the named scalar `{name}` {why}: give each metric a name of its own"
        )));
    }
    Ok(())
}

impl RunLog {
    pub(crate) fn open(dir: &Path, resumed: bool) -> Result<Self, TrainError> {
        let csv_path = dir.join("metrics.csv");
        let text = fs::read_to_string(&csv_path).map_err(io(&csv_path))?;
        let (columns, named) = split_header(text.lines().next().unwrap_or(""), &csv_path)?;
        // A resumed run continues from the last kept row's wall time.
        let walls: Vec<f64> = metrics_rows(&text)
            .iter()
            .map(|r| r[fixed_column("wall_seconds")])
            .collect();
        let wall_before = if resumed && !walls.is_empty() {
            cumulative_wall(&walls)
        } else {
            0.0
        };
        let csv = fs::OpenOptions::new()
            .append(true)
            .open(&csv_path)
            .map_err(io(&csv_path))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            csv_path,
            csv,
            // One TensorBoard writer per run directory (tensorboard-rs: two opened in the same
            // second overwrite each other).
            tb: tensorboard_rs::summary_writer::SummaryWriter::new(dir),
            wall_before,
            start: Instant::now(),
            columns,
            named,
        })
    }

    /// The header gains a column for each named scalar not seen before (the run's first fit's,
    /// or one a task reports first in a later fit): metrics.csv is rewritten, atomically, with
    /// the wider header, the rows so far holding `NaN` there, as a missing value is written. An
    /// earlier version's metrics.csv (a prefix of today's columns) takes no named column.
    fn extend_header(&mut self, m: &FitMetrics) -> Result<(), TrainError> {
        let mut new: Vec<String> = Vec::new();
        for (name, _) in &m.scalars {
            if !self.named.iter().chain(&new).any(|n| n == name) {
                new.push(name.to_string());
            }
        }
        if new.is_empty() || self.columns < CSV_COLUMNS.len() {
            return Ok(());
        }
        let text = fs::read_to_string(&self.csv_path).map_err(io(&self.csv_path))?;
        self.named.extend(new.iter().cloned());
        let header = [
            &CSV_COLUMNS[..],
            &self.named.iter().map(String::as_str).collect::<Vec<_>>(),
        ]
        .concat()
        .join(",");
        let pad = format!(",{}", f64::NAN).repeat(new.len());
        let mut out = format!("{header}\n");
        for line in text.lines().skip(1) {
            out.push_str(line);
            out.push_str(&pad);
            out.push('\n');
        }
        write_atomic(&self.csv_path, out.as_bytes())?;
        self.csv = fs::OpenOptions::new()
            .append(true)
            .open(&self.csv_path)
            .map_err(io(&self.csv_path))?;
        Ok(())
    }

    /// One fit's row, in metrics.csv and in TensorBoard (with the named reward terms, which
    /// metrics.csv leaves out, and the named scalars under `task/<name>`).
    pub(crate) fn row(&mut self, m: &FitMetrics, bc_loss: f64) -> Result<(), TrainError> {
        check_names(m)?;
        self.extend_header(m)?;
        let wall = self.wall_before + self.start.elapsed().as_secs_f64();
        let values = csv_values(m, bc_loss, wall);
        let named = self.named.iter().map(|name| {
            m.scalars
                .iter()
                .find(|(n, _)| n == name)
                .map_or(f64::NAN, |s| s.1)
        });
        let row: Vec<String> = values[..self.columns]
            .iter()
            .copied()
            .chain(named)
            .map(|v| v.to_string())
            .collect();
        writeln!(self.csv, "{}", row.join(",")).map_err(io(&self.csv_path))?;
        self.csv.flush().map_err(io(&self.csv_path))?;
        for (tag, name) in TENSORBOARD_TAGS {
            let v = values[fixed_column(name)];
            if v.is_finite() {
                self.tb.add_scalar(tag, v as f32, m.env_steps);
            }
        }
        let terms = m
            .reward_terms
            .iter()
            .map(|(n, v)| (format!("rewards/{n}"), *v));
        let scalars = m.scalars.iter().map(|(n, v)| (format!("task/{n}"), *v));
        for (tag, v) in terms.chain(scalars) {
            if v.is_finite() {
                self.tb.add_scalar(&tag, v as f32, m.env_steps);
            }
        }
        self.tb.flush();
        Ok(())
    }

    /// An error that stops the run after `fit` fits, to be resumed.
    pub(crate) fn interrupted(&self, fit: usize) -> TrainError {
        TrainError::Interrupted {
            dir: self.dir.clone(),
            fit,
        }
    }
}

/// Appends one fit's collision steps to the run's collisions.csv.
pub(crate) fn append_collisions(
    dir: &Path,
    fit: usize,
    records: &[(usize, rl::CollisionRecord)],
    prior: bool,
) -> Result<(), TrainError> {
    let path = dir.join(COLLISIONS_CSV);
    let mut text = String::new();
    for (env, r) in records {
        let [g2, g1, g0] = r.gaps;
        let fallback = |b: bool| if prior { b.to_string() } else { String::new() };
        text.push_str(&format!(
            "{fit},{env},{},{},{},{g2},{g1},{g0},{},{},{}\n",
            r.step,
            r.capsule,
            r.obstacle,
            r.approach,
            fallback(r.fallback[0]),
            fallback(r.fallback[1]),
        ));
    }
    let mut file = fs::OpenOptions::new()
        .append(true)
        .open(&path)
        .map_err(io(&path))?;
    file.write_all(text.as_bytes()).map_err(io(&path))?;
    file.flush().map_err(io(&path))
}

/// The rows of a metrics.csv text (header skipped), in [`CSV_COLUMNS`] order; an empty or
/// unparsable cell is NaN.
pub fn metrics_rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect()
}

/// Writes the run's summary.json from its config and its whole metrics.csv (so a resumed run's
/// summary covers the fits before the resume too), and returns it.
pub fn write_summary(
    (name, seed, method): (&str, u64, Method),
    dir: &Path,
) -> Result<Summary, TrainError> {
    let table = MetricsTable::read(dir)?;
    let rows = table.rows();
    // Files of earlier versions hold a prefix of the fixed columns: a missing one reads NaN.
    let at = |row: &[f64], name: &str| {
        table
            .index(name)
            .and_then(|i| row.get(i).copied())
            .unwrap_or(f64::NAN)
    };
    let get = |name: &str| table.last(name).unwrap_or(f64::NAN);
    let wall = cumulative_wall(
        &rows
            .iter()
            .map(|r| at(r, "wall_seconds"))
            .collect::<Vec<_>>(),
    );
    let env_steps = get("env_steps");
    let summary = Summary {
        name: name.to_string(),
        seed,
        method,
        fits: rows.len(),
        env_steps: env_steps as usize,
        final_return: get("episodic_return"),
        final_collisions_per_episode: get("collisions_per_episode"),
        final_distance: get("final_distance"),
        total_collisions: rows
            .iter()
            .map(|r| at(r, "collisions_per_episode") * at(r, "episodes"))
            .sum(),
        wall_seconds: wall,
        steps_per_second: env_steps / wall,
        final_scalars: table.named().map(|n| (n.to_string(), get(n))).collect(),
    };
    let json = serde_json::to_string_pretty(&summary).expect("the summary serialises");
    write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    Ok(summary)
}

/// The wall seconds of a run from its metrics.csv `wall_seconds` column: the last value, where
/// each drop (a resume before the column was made cumulative restarted it from zero) adds the
/// value before it.
///
/// ```
/// assert_eq!(lifecycle::cumulative_wall(&[10.0, 20.0, 30.0]), 30.0);
/// // resumed after the second fit by a version that restarted the clock
/// assert_eq!(lifecycle::cumulative_wall(&[10.0, 20.0, 12.0, 25.0]), 45.0);
/// ```
pub fn cumulative_wall(walls: &[f64]) -> f64 {
    let mut offset = 0.0;
    for w in walls.windows(2) {
        if w[1] < w[0] {
            offset += w[0];
        }
    }
    offset + walls.last().copied().unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_named_scalar_of_a_fixed_columns_name_or_reported_twice_is_refused() {
        let mut m = FitMetrics::unmeasured();
        m.scalars = vec![("gap", 0.1), ("travel", 0.2)];
        assert!(check_names(&m).is_ok());
        m.scalars.push(("gap", 0.3));
        let e = check_names(&m).unwrap_err().to_string();
        assert!(e.contains("`gap` is reported twice"), "{e}");
        m.scalars = vec![("final_distance", 0.1)];
        let e = check_names(&m).unwrap_err().to_string();
        assert!(
            e.contains("`final_distance` is one of metrics.csv's fixed columns"),
            "{e}"
        );
    }
}
