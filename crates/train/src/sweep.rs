//! Sweeps: a config with a `[sweep]` table and `[[member]]` entries runs every member × seed as
//! its own run (in parallel, up to the machine's cores) inside one sweep directory, then writes
//! the comparison into it: returns.png, collisions.png (mean ± std over seeds vs env steps, the
//! prior as a dashed reference line — the paper's pair of training-curve figures),
//! returns_zoom.png (the returns on the range of their last quarter) and summary.md. [`report`]
//! regenerates those four files from the runs' metrics.csv alone.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rl::{FitMetrics, Method};
use serde::{Deserialize, Serialize};

use crate::config::{
    ConfigError, RunConfig, check_keys, check_run_name, into_config, parse_config, read_config,
    resolve_config_path,
};
use plotters::chart::SeriesLabelPosition;

use crate::error::TrainError;
use crate::plot::{Curve, Reference, curves_png};
use crate::run::{CSV_COLUMNS, column, cumulative_wall, resume, run, write_atomic, write_summary};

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
}

impl Default for SweepSection {
    fn default() -> Self {
        Self {
            name: String::new(),
            seeds: vec![0, 1, 2],
            parallel: 0,
            out_dir: PathBuf::from("runs"),
            set: Vec::new(),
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
    crate::config::has_table(text, "sweep")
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
        let template = toml::Value::try_from(SweepFile {
            sweep: SweepSection::default(),
            members: Vec::new(),
        })
        .expect("the sweep template serialises");
        // `--set` applies to the members, not to the sweep file.
        let doc = parse_config(text, &[], &template)?;
        if let Some(sweep) = doc.get("sweep") {
            check_keys(sweep, &template["sweep"], "sweep")?;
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
                jobs.push(Job { member: i, cfg });
            }
        }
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

/// Runs every job of `sweep` into `<out_dir>/<name>__<stamp>/`, each into its own run
/// directory there, then writes the report ([`report`]). `on_fit` sees each fit of each job.
/// When `stop` becomes true (Ctrl-C), running jobs end after their current fit with a
/// checkpoint, no new job starts, and the error lists the runs to resume.
pub fn run_sweep(
    sweep: &Sweep,
    stamp: &str,
    on_fit: &(dyn Fn(&Job, &FitMetrics) + Sync),
    stop: &AtomicBool,
) -> Result<PathBuf, TrainError> {
    let out = &sweep.file.sweep.out_dir;
    let dir = out.join(format!("{}__{stamp}", sweep.file.sweep.name));
    fs::create_dir_all(out).map_err(|source| TrainError::Io {
        path: out.clone(),
        source,
    })?;
    if dir.exists() {
        return Err(TrainError::Clash(dir));
    }
    fs::create_dir(&dir).map_err(|source| TrainError::Io {
        path: dir.clone(),
        source,
    })?;
    let text = toml::to_string_pretty(&sweep.file).expect("the sweep serialises");
    write_atomic(&dir.join("sweep.toml"), text.as_bytes())?;
    resume_sweep(sweep, &dir, stamp, on_fit, stop)
}

/// The sweep of a sweep directory and its time stamp, read back from its sweep.toml (which
/// names the member configs by path: open it from the folder the sweep was started in).
pub fn open_sweep(dir: &Path) -> Result<(Sweep, String), TrainError> {
    let path = dir.join("sweep.toml");
    let text = fs::read_to_string(&path).map_err(|source| TrainError::Io {
        path: path.clone(),
        source,
    })?;
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned());
    let stamp = name
        .as_deref()
        .and_then(|n| n.rsplit_once("__"))
        .map(|(_, stamp)| stamp.to_string())
        .ok_or_else(|| {
            TrainError::Build(format!(
                "{} is not a sweep directory (<sweep>__<time>)",
                dir.display()
            ))
        })?;
    let sweep =
        Sweep::from_toml(&text, "sweep", Path::new("."), &[], Some(dir)).map_err(|source| {
            TrainError::Config {
                path: path.to_path_buf(),
                source,
            }
        })?;
    Ok((sweep, stamp))
}

/// Runs or continues every job of `sweep` (from [`open_sweep`], or a new one) in its directory
/// `dir`: finished runs (with summary.json) are kept, interrupted ones resume from their last
/// checkpoint, runs never started start; then the report is written. Stops on request like
/// [`run_sweep`].
pub fn resume_sweep(
    sweep: &Sweep,
    dir: &Path,
    stamp: &str,
    on_fit: &(dyn Fn(&Job, &FitMetrics) + Sync),
    stop: &AtomicBool,
) -> Result<PathBuf, TrainError> {
    let dir = dir.to_path_buf();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, Result<PathBuf, TrainError>)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..sweep.workers() {
            s.spawn(|| {
                loop {
                    if stop.load(Ordering::SeqCst) {
                        return;
                    }
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(job) = sweep.jobs.get(k) else { return };
                    let mut cfg = job.cfg.clone();
                    cfg.run.out_dir = dir.clone();
                    let run_dir =
                        dir.join(format!("{}__seed{}__{stamp}", cfg.run.name, cfg.run.seed));
                    let r = if run_dir.join("summary.json").is_file() {
                        Ok(run_dir)
                    } else if run_dir.is_dir() {
                        resume(&run_dir, |m| on_fit(job, m), stop).map(|_| run_dir)
                    } else {
                        run(&cfg, stamp, |m| on_fit(job, m), stop)
                    };
                    if let Err(e) = &r
                        && !matches!(e, TrainError::Interrupted { .. })
                    {
                        // A failed member stops the sweep; the others checkpoint and end.
                        stop.store(true, Ordering::SeqCst);
                    }
                    results.lock().expect("no worker panicked").push((k, r));
                }
            });
        }
    });
    let mut results = results.into_inner().expect("no worker panicked");
    results.sort_by_key(|r| r.0);
    let mut unfinished = Vec::new();
    let mut failure = None;
    for (_, r) in results {
        match r {
            Ok(_) => {}
            Err(TrainError::Interrupted { dir, .. }) => unfinished.push(dir),
            Err(e) => {
                failure.get_or_insert(e);
            }
        }
    }
    if let Some(e) = failure {
        return Err(e);
    }
    let started = next.load(Ordering::SeqCst).min(sweep.jobs.len());
    if !unfinished.is_empty() || started < sweep.jobs.len() {
        return Err(TrainError::SweepInterrupted {
            dir,
            unfinished,
            not_started: sweep.jobs.len() - started,
        });
    }
    report(&dir)?;
    Ok(dir)
}

/// One run's rows, read back from its directory.
struct RunRows {
    seed: u64,
    rows: Vec<Vec<f64>>,
}

/// One member's runs.
struct Group {
    label: String,
    method: Method,
    runs: Vec<RunRows>,
}

/// Mean and sample standard deviation (n − 1; 0 for one value).
fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, 0.0);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// How a method reads in tables.
fn method_name(m: &Method) -> String {
    match m {
        Method::Ppo => "PPO".into(),
        Method::CepPpoFixed { sigma_h } => format!("CEP-PPO, fixed σ_H = {sigma_h}"),
        Method::CepPpoLearned => "CEP-PPO, learned Σ_H".into(),
        Method::ResidualPpo => "residual PPO".into(),
        Method::BcPpo => "BC + PPO".into(),
        Method::Prior => "prior a* (no learning)".into(),
    }
}

fn read_run(dir: &Path) -> Result<Option<(RunConfig, RunRows)>, TrainError> {
    let (cfg_path, csv_path) = (dir.join("config.toml"), dir.join("metrics.csv"));
    if !cfg_path.is_file() || !csv_path.is_file() {
        return Ok(None);
    }
    let cfg = RunConfig::load(&cfg_path, &[]).map_err(|source| TrainError::Config {
        path: cfg_path.to_path_buf(),
        source,
    })?;
    let text = fs::read_to_string(&csv_path).map_err(|source| TrainError::Io {
        path: csv_path.clone(),
        source,
    })?;
    let mut lines = text.lines();
    if lines.next() != Some(CSV_COLUMNS.join(",").as_str()) {
        return Err(TrainError::Build(format!(
            "{}: the header is not this version's metrics.csv columns",
            csv_path.display()
        )));
    }
    let rows = lines
        .enumerate()
        .map(|(i, l)| {
            let row: Vec<f64> = l
                .split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect();
            if row.len() == CSV_COLUMNS.len() {
                Ok(row)
            } else {
                Err(TrainError::Build(format!(
                    "{}: row {} has {} values, expected {}",
                    csv_path.display(),
                    i + 1,
                    row.len(),
                    CSV_COLUMNS.len()
                )))
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    let seed = cfg.run.seed;
    Ok(Some((cfg, RunRows { seed, rows })))
}

/// The sweep's members with their runs, in sweep.toml's order (runs of other names after them,
/// by name).
fn groups(dir: &Path) -> Result<(String, Vec<Group>), TrainError> {
    let sweep_path = dir.join("sweep.toml");
    let file: Option<SweepFile> = match fs::read_to_string(&sweep_path) {
        Ok(text) => Some(
            toml::from_str(&text)
                .map_err(|e| TrainError::Build(format!("{}: {e}", sweep_path.display())))?,
        ),
        Err(_) => None,
    };
    let mut entries: Vec<PathBuf> = fs::read_dir(dir)
        .map_err(|source| TrainError::Io {
            path: dir.to_path_buf(),
            source,
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    entries.sort();
    let mut by_name: BTreeMap<String, Group> = BTreeMap::new();
    for entry in entries {
        if let Some((cfg, rows)) = read_run(&entry)? {
            // Each run's summary.json is regenerated from its metrics.csv with the rest.
            write_summary(&cfg, &entry)?;
            by_name
                .entry(cfg.run.name.clone())
                .or_insert_with(|| Group {
                    label: cfg.run.name.clone(),
                    method: cfg.method,
                    runs: Vec::new(),
                })
                .runs
                .push(rows);
        }
    }
    let mut out = Vec::new();
    let name = match &file {
        Some(f) => {
            for m in &f.members {
                if let Some(mut g) = by_name.remove(&m.name) {
                    g.label = m.label.clone();
                    out.push(g);
                }
            }
            f.sweep.name.clone()
        }
        None => dir
            .file_name()
            .map_or("sweep".into(), |n| n.to_string_lossy().into_owned()),
    };
    out.extend(by_name.into_values());
    for g in &mut out {
        g.runs.sort_by_key(|r| r.seed);
    }
    if out.is_empty() {
        return Err(TrainError::Build(format!(
            "{} holds no run directories (config.toml + metrics.csv) to report",
            dir.display()
        )));
    }
    Ok((name, out))
}

/// A column's curve over the fits every seed of the group has reached.
fn curve(g: &Group, name: &str) -> Curve {
    let n = g.runs.iter().map(|r| r.rows.len()).min().unwrap_or(0);
    let (steps, col) = (column("env_steps"), column(name));
    let mut c = Curve {
        label: g.label.clone(),
        x: Vec::with_capacity(n),
        mean: Vec::with_capacity(n),
        std: Vec::with_capacity(n),
    };
    for i in 0..n {
        let v: Vec<f64> = g.runs.iter().map(|r| r.rows[i][col]).collect();
        let (m, s) = mean_std(&v);
        c.x.push(g.runs[0].rows[i][steps]);
        c.mean.push(m);
        c.std.push(s);
    }
    c
}

/// Table-contact steps over a metrics row's training episodes.
fn contacts(row: &[f64]) -> f64 {
    row[column("collisions_per_episode")] * row[column("episodes")]
}

/// The prior's level of a column: its mean over every fit of every seed.
fn level(g: &Group, name: &str) -> f64 {
    let col = column(name);
    let v: Vec<f64> = g
        .runs
        .iter()
        .flat_map(|r| r.rows.iter().map(move |row| row[col]))
        .collect();
    mean_std(&v).0
}

/// What [`report`] writes into a sweep directory.
pub const REPORT_FILES: [&str; 4] = [
    "returns.png",
    "returns_zoom.png",
    "collisions.png",
    "summary.md",
];

/// Writes returns.png, returns_zoom.png (the y axis fitted to the curves' last quarter),
/// collisions.png and summary.md into the sweep directory `dir`, and each run's summary.json into
/// its run directory, from the metrics.csv of its runs (and the labels in its sweep.toml);
/// returns summary.md's text.
pub fn report(dir: &Path) -> Result<String, TrainError> {
    let (name, groups) = groups(dir)?;
    let (learners, priors): (Vec<&Group>, Vec<&Group>) =
        groups.iter().partition(|g| g.method != Method::Prior);
    let prior = priors.first();
    // Returns rise and collisions fall as agents learn: each legend sits where the curves end
    // least often.
    for (file, title, y_label, col, legend, late) in [
        (
            "returns.png",
            "Episodic return",
            "return per episode",
            "episodic_return",
            SeriesLabelPosition::LowerRight,
            false,
        ),
        (
            "returns_zoom.png",
            "Episodic return, zoom on the last quarter",
            "return per episode (points outside on the frame)",
            "episodic_return",
            SeriesLabelPosition::LowerRight,
            true,
        ),
        (
            "collisions.png",
            "Table collisions",
            "table collisions per episode",
            "collisions_per_episode",
            SeriesLabelPosition::UpperRight,
            false,
        ),
    ] {
        let curves: Vec<Curve> = learners.iter().map(|g| curve(g, col)).collect();
        let reference = prior.map(|g| Reference {
            label: g.label.clone(),
            value: level(g, col),
        });
        let title = format!("{name}: {title} (mean ± std over seeds)");
        curves_png(
            &dir.join(file),
            &title,
            y_label,
            &curves,
            reference.as_ref(),
            legend,
            late,
        )?;
    }

    let mut md = String::new();
    let seeds: Vec<String> = groups
        .iter()
        .flat_map(|g| g.runs.iter().map(|r| r.seed))
        .collect::<std::collections::BTreeSet<_>>()
        .iter()
        .map(u64::to_string)
        .collect();
    let _ = writeln!(md, "# Sweep `{name}`\n");
    let _ = writeln!(
        md,
        "{} members × seeds {{{}}}. \"Final\" is the last fit's training episodes, mean ± std \
         (n − 1) over seeds; training collisions count table contacts over every training \
         episode of every seed; the prior's row averages all its evaluation episodes. \
         Regenerate with `cargo run --release -p train -- report SWEEP_DIR`.\n",
        groups.len(),
        seeds.join(", "),
    );
    let _ = writeln!(
        md,
        "| member | method | seeds | fits | env steps | final return | final collisions / episode | final distance [m] | training collisions | wall time [s] | steps/s |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    let pm = |v: &[f64], digits: usize| {
        let (m, s) = mean_std(v);
        format!("{m:.digits$} ± {s:.digits$}")
    };
    for g in &groups {
        let last = |name: &str| -> Vec<f64> {
            g.runs
                .iter()
                .filter_map(|r| r.rows.last().map(|row| row[column(name)]))
                .collect()
        };
        let is_prior = g.method == Method::Prior;
        let pick = |name: &str| {
            if is_prior {
                g.runs
                    .iter()
                    .map(|r| {
                        mean_std(
                            &r.rows
                                .iter()
                                .map(|row| row[column(name)])
                                .collect::<Vec<_>>(),
                        )
                        .0
                    })
                    .collect()
            } else {
                last(name)
            }
        };
        let fits: Vec<usize> = g.runs.iter().map(|r| r.rows.len()).collect();
        let (fmin, fmax) = (
            fits.iter().min().copied().unwrap_or(0),
            fits.iter().max().copied().unwrap_or(0),
        );
        let fits = if fmin == fmax {
            fmin.to_string()
        } else {
            format!("{fmin}–{fmax}")
        };
        let collisions: f64 = g
            .runs
            .iter()
            .flat_map(|r| r.rows.iter())
            .map(|row| contacts(row))
            .sum();
        let steps = last("env_steps");
        let walls: Vec<f64> = g
            .runs
            .iter()
            .map(|r| {
                let column = column("wall_seconds");
                cumulative_wall(&r.rows.iter().map(|row| row[column]).collect::<Vec<_>>())
            })
            .collect();
        let sps: Vec<f64> = steps.iter().zip(&walls).map(|(s, w)| s / w).collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.0} | {} | {} | {} | {:.0} | {:.0} | {:.0} |",
            g.label,
            method_name(&g.method),
            g.runs.len(),
            fits,
            mean_std(&steps).0,
            pm(&pick("episodic_return"), 1),
            pm(&pick("collisions_per_episode"), 3),
            pm(&pick("final_distance"), 3),
            collisions.round(),
            mean_std(&walls).0,
            mean_std(&sps).0,
        );
    }
    let _ = writeln!(
        md,
        "\n## Per run\n\nReturns are the mean over each fit's training episodes (the prior's: \
         its evaluation episodes); \"best\" is the best fit, with its index; collisions count \
         table contacts over every training episode of the run.\n"
    );
    let _ = writeln!(
        md,
        "| member | seed | fits | first-fit return | best-fit return (fit) | final return | training collisions | fits with a collision |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    for g in &groups {
        for r in &g.runs {
            let ret: Vec<f64> = r
                .rows
                .iter()
                .map(|row| row[column("episodic_return")])
                .collect();
            let (best_fit, best) = ret
                .iter()
                .copied()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((0, f64::NAN));
            let per_fit: Vec<f64> = r.rows.iter().map(|row| contacts(row)).collect();
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.1} | {:.1} ({}) | {:.1} | {:.0} | {} |",
                g.label,
                r.seed,
                r.rows.len(),
                ret.first().copied().unwrap_or(f64::NAN),
                best,
                best_fit,
                ret.last().copied().unwrap_or(f64::NAN),
                per_fit.iter().sum::<f64>().round(),
                per_fit.iter().filter(|&&c| c > 0.0).count(),
            );
        }
    }
    write_atomic(&dir.join("summary.md"), md.as_bytes())?;
    Ok(md)
}
