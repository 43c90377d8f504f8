//! Sweeps: a config with a `[sweep]` table and `[[member]]` entries runs every member × seed as
//! its own run (in parallel, up to the machine's cores) inside one sweep directory, then writes
//! the comparison into it: returns.png, collisions.png (mean ± std over seeds vs env steps, the
//! prior as a dashed reference line — the paper's pair of training-curve figures),
//! returns_zoom.png (the returns on the range of their last quarter) and summary.md. [`report`]
//! regenerates those four files from the runs' metrics.csv alone.
//!
//! # Example
//!
//! A sweep of two of the repository's configs over two seeds, validated member by member before
//! anything is written:
//!
//! ```
//! use std::path::Path;
//!
//! let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
//! let text = r#"
//!     [sweep]
//!     seeds = [0, 1]
//!     [[member]]
//!     name = "cep_ppo"
//!     config = "cep_ppo"
//!     [[member]]
//!     name = "prior"
//!     config = "prior"
//! "#;
//! let sweep = sweep::Sweep::from_toml(text, "doc", &configs, &[], None)?;
//! assert_eq!(sweep.jobs.len(), 4);
//! // A member whose config does not exist is refused, naming it.
//! let typo = text.replace("config = \"prior\"", "config = \"priorr\"");
//! let err = sweep::Sweep::from_toml(&typo, "doc", &configs, &[], None).unwrap_err();
//! assert_eq!(err.key, "member[1].config");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fs;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use files::strict_config::{check_keys, check_run_name, into_config, parse_config, read_config};
use lifecycle::{ConfigError, RunConfig, resolve_config_path};

mod group;
mod report;
mod runner;
mod slurm;
mod statistics;

pub use report::{REPORT_FILES, report};
pub use runner::{open_sweep, resume_sweep, run_sweep};
pub use slurm::{JobOutcome, SlurmSection, plan_sweep, run_job};
pub use statistics::STATISTICS_COLUMNS;

/// `[sweep]`: what every member shares.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SweepSection {
    /// Name of the sweep, the first part of its directory's name (default: the file's stem).
    pub name: String,
    /// Seeds each member runs with (default: [0, 1, 2]).
    pub seeds: Vec<u64>,
    /// Runs at once; 0 = the machine's cores (default: 0).
    pub parallel: usize,
    /// Parent folder of the sweep directory (default: "runs").
    pub out_dir: PathBuf,
    /// Overrides (`KEY=VALUE`, as `--set`) applied to every member's run config (default: none).
    pub set: Vec<String>,
    /// Episodes of each finished run's last checkpoint, deterministic, on `train eval`'s
    /// episodes (seeds 1 000 000 + k), written to its evaluation.json; the report scores them as
    /// the deterministic return. 0: none (default: 30; ours).
    pub eval_episodes: usize,
    /// `[[sweep.score]]`: scores the report's statistics add to its own (the final and
    /// last-quarter return, the training collisions, the deterministic return), each a
    /// metrics.csv column by name, a task's or a learner's named one included, scored by its
    /// last fit's value (default: none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub score: Vec<ColumnScore>,
}

/// One `[[sweep.score]]`: a metrics.csv column the report's statistics score by each run's
/// last fit, e.g. `column = "ball_travel"` with `better = "higher"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnScore {
    /// The column's name in metrics.csv's header.
    pub column: String,
    /// Which way is better: `"higher"` or `"lower"`.
    pub better: Better,
}

/// Which way a score is better.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Better {
    /// Higher values are better (a return, a distance travelled).
    Higher,
    /// Lower values are better (collisions, a final distance).
    Lower,
}

impl Default for SweepSection {
    fn default() -> Self {
        Self {
            name: String::new(),
            seeds: vec![0, 1, 2],
            parallel: 0,
            out_dir: PathBuf::from("runs"),
            set: Vec::new(),
            eval_episodes: 30,
            score: Vec::new(),
        }
    }
}

/// `[[member]]`: one method (or one setting) of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Member {
    /// Run name of the member's runs (`<name>__seed<k>__<stamp>`); unique in the sweep.
    pub name: String,
    /// Legend and table entry (default: the name).
    #[serde(default)]
    pub label: String,
    /// A run config: a path, or a bare name looked up next to the sweep file.
    pub config: String,
    /// Overrides applied after the sweep's (default: none).
    #[serde(default)]
    pub set: Vec<String>,
}

/// A sweep file: `[sweep]` and the `[[member]]` list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// `[sweep]`.
    #[serde(default)]
    pub sweep: SweepSection,
    /// `[[member]]`, in legend order.
    #[serde(rename = "member", default)]
    pub members: Vec<Member>,
    /// `[slurm]`: what `train plan` writes into the job array's sbatch script.
    #[serde(default)]
    pub slurm: SlurmSection,
}

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Index into the sweep's members.
    pub member: usize,
    /// The member's resolved run config with its seed (`run.out_dir` is set when it runs).
    pub cfg: RunConfig,
}

/// A validated sweep: the resolved file and its runs, seed-major (every member's seed 0 first).
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The resolved file (name, labels and extra overrides filled in), saved as sweep.toml.
    pub file: SweepFile,
    /// The runs.
    pub jobs: Vec<Job>,
}

/// Whether a config text is a sweep (has a top-level `[sweep]` table).
pub fn is_sweep(text: &str) -> bool {
    files::strict_config::has_table(text, "sweep")
}

/// Every member × seed run config of a sweep file (member configs at resolved paths), loaded
/// and validated; an error names the member and its config.
fn jobs(file: &SweepFile) -> Result<Vec<Job>, ConfigError> {
    let mut jobs = Vec::new();
    for &seed in &file.sweep.seeds {
        for (i, m) in file.members.iter().enumerate() {
            let path = PathBuf::from(&m.config);
            let member_text = fs::read_to_string(&path).map_err(|e| {
                ConfigError::new(
                    format!("member[{i}].config"),
                    format!("cannot read {}: {e}", path.display()),
                )
            })?;
            if is_sweep(&member_text) {
                return Err(ConfigError::new(
                    format!("member[{i}].config"),
                    format!("{} is a sweep; members must be run configs", path.display()),
                ));
            }
            let sets: Vec<String> = file
                .sweep
                .set
                .iter()
                .chain(&m.set)
                .cloned()
                .chain([format!("run.name={:?}", m.name), format!("run.seed={seed}")])
                .collect();
            let cfg = RunConfig::from_toml(&member_text, &sets).map_err(|e| {
                ConfigError::new(
                    e.key,
                    format!(
                        "{} (member `{}`, config {})",
                        e.reason,
                        m.name,
                        path.display()
                    ),
                )
            })?;
            // Resolved here to refuse a bad member before any run starts; each run resolves its
            // own config again where it runs (its out_dir is the sweep's).
            jobs.push(Job {
                member: i,
                cfg: cfg.config().clone(),
            });
        }
    }
    Ok(jobs)
}

impl Sweep {
    /// Parses and validates a sweep: `stem` names it unless `[sweep] name` does, member configs
    /// are looked up in `configs_dir`, `overrides` (from `--set`) apply to every member after
    /// the file's own, and `out_dir` (from `--out`) replaces `sweep.out_dir`. Every member × seed
    /// config is loaded and validated here, before anything is written.
    pub fn from_toml(
        text: &str,
        stem: &str,
        configs_dir: &Path,
        overrides: &[String],
        out_dir: Option<&Path>,
    ) -> Result<Self, ConfigError> {
        // The template names every key, `[[sweep.score]]` (left out when empty) included.
        let template = toml::Value::try_from(SweepFile {
            sweep: SweepSection {
                score: vec![ColumnScore {
                    column: String::new(),
                    better: Better::Higher,
                }],
                ..SweepSection::default()
            },
            members: Vec::new(),
            slurm: SlurmSection::default(),
        })
        .expect("the sweep template serialises");
        // `--set` applies to the members, not to the sweep file.
        let doc = parse_config(text, &[], &template)?;
        if let Some(sweep) = doc.get("sweep") {
            check_keys(sweep, &template["sweep"], "sweep")?;
        }
        if let Some(slurm) = doc.get("slurm") {
            check_keys(slurm, &template["slurm"], "slurm")?;
        }
        let member_tmpl = toml::Value::try_from(Member {
            name: String::new(),
            label: String::new(),
            config: String::new(),
            set: Vec::new(),
        })
        .expect("the member template serialises");
        for m in doc
            .get("member")
            .and_then(|m| m.as_array())
            .into_iter()
            .flatten()
        {
            check_keys(m, &member_tmpl, "member")?;
        }
        let mut file: SweepFile = into_config(doc, "sweep")?;
        if file.sweep.name.is_empty() {
            file.sweep.name = stem.to_string();
        }
        check_run_name("sweep.name", &file.sweep.name)?;
        if let Some(out) = out_dir {
            file.sweep.out_dir = out.to_path_buf();
        }
        file.sweep.set.extend(overrides.iter().cloned());
        let seeds = &file.sweep.seeds;
        if seeds.is_empty() {
            return Err(ConfigError::new(
                "sweep.seeds",
                "must list at least one seed",
            ));
        }
        if let Some(s) = seeds
            .iter()
            .find(|s| seeds.iter().filter(|t| t == s).count() > 1)
        {
            return Err(ConfigError::new(
                "sweep.seeds",
                format!("seed {s} is listed twice; seeds must be distinct"),
            ));
        }
        file.slurm.validate()?;
        if file.members.is_empty() {
            return Err(ConfigError::new(
                "member",
                "a sweep needs at least one [[member]] with name and config",
            ));
        }
        for (i, m) in file.members.iter_mut().enumerate() {
            check_run_name(format!("member[{i}].name"), &m.name)?;
            if m.label.is_empty() {
                m.label = m.name.clone();
            }
        }
        for (i, m) in file.members.iter().enumerate() {
            if file.members[..i].iter().any(|n| n.name == m.name) {
                return Err(ConfigError::new(
                    format!("member[{i}].name"),
                    format!(
                        "`{}` is used by an earlier member; names must be unique",
                        m.name
                    ),
                ));
            }
        }
        // Member configs are kept as resolved paths, so sweep.toml resumes from the same folder.
        for m in &mut file.members {
            m.config = resolve_config_path(&m.config, configs_dir)
                .display()
                .to_string();
        }
        let jobs = jobs(&file)?;
        Ok(Self { file, jobs })
    }

    /// Reads and validates a sweep file; member configs are looked up next to it.
    pub fn load(
        path: &Path,
        overrides: &[String],
        out_dir: Option<&Path>,
    ) -> Result<Self, ConfigError> {
        let text = read_config(path)?;
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("sweep");
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_toml(&text, stem, dir, overrides, out_dir)
    }

    /// Total fits over every run (for progress bars).
    pub fn total_fits(&self) -> usize {
        self.jobs.iter().map(|j| j.cfg.run.fits).sum()
    }

    /// Runs at once: `sweep.parallel`, or the machine's cores when 0, at most one per job.
    pub fn workers(&self) -> usize {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let n = match self.file.sweep.parallel {
            0 => cores,
            n => n,
        };
        n.clamp(1, self.jobs.len().max(1))
    }
}
