//! Running one experiment into its run directory: the resolved config, metrics.csv (one row per
//! fit, flushed), checkpoints every k fits (written to a temporary file, then renamed), and
//! summary.json at the end.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use cep::Prior;
use env::Env;

use crate::registry::{LearnerInputs, TrainEnv, build_learner};
use rl::{Composed, FitMetrics, Learner, Method, RlError, try_roll_out};
use serde::Serialize;

use crate::config::RunConfig;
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

/// Index of a metrics.csv column.
///
/// # Panics
/// If `name` is not one of [`CSV_COLUMNS`] (a programmer error).
pub fn column(name: &str) -> usize {
    CSV_COLUMNS
        .iter()
        .position(|c| *c == name)
        .unwrap_or_else(|| panic!("`{name}` is not a metrics.csv column"))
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
fn csv_values(m: &FitMetrics, bc_loss: f64, wall: f64) -> [f64; CSV_COLUMNS.len()] {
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

/// UTC `YYYYMMDDTHHMMSSZ` of now.
pub fn timestamp() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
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
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so a
/// reader never sees a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), TrainError> {
    Ok(crate::atomic::write(path, bytes)?)
}

/// Runs `cfg` into `out_dir/<name>__seed<k>__<timestamp>/` and returns that directory.
/// `on_fit` sees each fit's metrics (the CLI prints progress with it); when `stop` becomes true
/// the run ends after the current fit with a checkpoint ([`TrainError::Interrupted`]).
pub fn run(
    cfg: &RunConfig,
    stamp: &str,
    on_fit: impl FnMut(&FitMetrics),
    stop: &AtomicBool,
) -> Result<PathBuf, TrainError> {
    let dir = cfg
        .run
        .out_dir
        .join(format!("{}__seed{}__{stamp}", cfg.run.name, cfg.run.seed));
    fs::create_dir_all(&cfg.run.out_dir).map_err(io(&cfg.run.out_dir))?;
    if dir.exists() {
        return Err(TrainError::Clash(dir));
    }
    fs::create_dir(&dir).map_err(io(&dir))?;
    fs::write(dir.join("config.toml"), cfg.to_toml()).map_err(io(&dir))?;
    let csv_path = dir.join("metrics.csv");
    fs::write(&csv_path, format!("{}\n", CSV_COLUMNS.join(","))).map_err(io(&csv_path))?;
    if cfg.run.log_collisions {
        let path = dir.join(COLLISIONS_CSV);
        fs::write(&path, format!("{}\n", COLLISION_COLUMNS.join(","))).map_err(io(&path))?;
    }
    let ckpt_dir = dir.join("checkpoints");
    fs::create_dir(&ckpt_dir).map_err(io(&ckpt_dir))?;
    execute(cfg, &dir, None, on_fit, stop)?;
    Ok(dir)
}

/// The collision log of a run with `run.log_collisions`.
pub const COLLISIONS_CSV: &str = "collisions.csv";

/// collisions.csv's columns: the fit, the env's index in the vector env, the episode's step,
/// the deepest capsule–obstacle pair (`robot::LINKS` index, 0 = the base column; the scene's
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

/// The `.ckpt` files of a checkpoint folder, oldest first (names sort by fit).
fn checkpoint_files(ckpt_dir: &Path) -> Result<Vec<PathBuf>, TrainError> {
    let mut files: Vec<PathBuf> = fs::read_dir(ckpt_dir)
        .map_err(io(ckpt_dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ckpt"))
        .collect();
    files.sort();
    Ok(files)
}

/// The newest checkpoint of a run directory, if any.
pub fn latest_checkpoint(dir: &Path) -> Result<Option<PathBuf>, TrainError> {
    Ok(checkpoint_files(&dir.join("checkpoints"))?.pop())
}

/// The newest checkpoint of a run directory that reads back intact, with its path. A newer one
/// that does not (truncated or garbled: its checksum fails) is skipped with a warning naming
/// it. `Ok(None)` when the run has no checkpoint at all; an error naming every file when none
/// is intact.
pub fn newest_intact_checkpoint(
    dir: &Path,
) -> Result<Option<(PathBuf, rl::Checkpoint)>, TrainError> {
    let ckpt_dir = dir.join("checkpoints");
    let files = checkpoint_files(&ckpt_dir)?;
    let mut broken = Vec::new();
    for path in files.iter().rev() {
        let bytes = fs::read(path).map_err(io(path))?;
        match rl::Checkpoint::from_bytes(&bytes) {
            Ok(ckpt) => return Ok(Some((path.clone(), ckpt))),
            Err(e) => {
                eprintln!(
                    "warning: {}: {e}; falling back to an older checkpoint",
                    path.display()
                );
                broken.push(format!("{}: {e}", path.display()));
            }
        }
    }
    if broken.is_empty() {
        Ok(None)
    } else {
        Err(TrainError::Build(format!(
            "no intact checkpoint in {}: {}",
            ckpt_dir.display(),
            broken.join("; ")
        )))
    }
}

/// Continues the run in `dir` from its newest intact checkpoint (or, for the prior, its last
/// metrics row): metrics.csv keeps the rows up to that fit and grows from there, so the
/// finished run has the same metrics as an uninterrupted one. A run stopped before its first
/// checkpoint (killed hard) starts again from fit 0.
pub fn resume(
    dir: &Path,
    on_fit: impl FnMut(&FitMetrics),
    stop: &AtomicBool,
) -> Result<RunConfig, TrainError> {
    let cfg =
        RunConfig::load(&dir.join("config.toml"), &[]).map_err(|source| TrainError::Config {
            path: dir.join("config.toml"),
            source,
        })?;
    let csv_path = dir.join("metrics.csv");
    let text = fs::read_to_string(&csv_path).map_err(io(&csv_path))?;
    let (fits_done, learner) = if cfg.method == Method::Prior {
        (text.lines().count().saturating_sub(1), None)
    } else {
        let mut learner = learner_of(&cfg, false)?;
        match restore_newest(dir, learner.as_mut())? {
            Some(fits) => (fits, Some(learner)),
            None => {
                eprintln!(
                    "warning: {} has no checkpoint (stopped before its first); starting it \
                     again from fit 0",
                    dir.display()
                );
                (0, None)
            }
        }
    };
    let kept: Vec<&str> = text.lines().take(1 + fits_done).collect();
    write_atomic(&csv_path, format!("{}\n", kept.join("\n")).as_bytes())?;
    // The collision log keeps the fits before the resumed one, as metrics.csv does.
    let log = dir.join(COLLISIONS_CSV);
    if cfg.run.log_collisions {
        let text = match fs::read_to_string(&log) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
            Err(e) => return Err(io(&log)(e)),
        };
        let mut kept = vec![COLLISION_COLUMNS.join(",")];
        kept.extend(
            text.lines()
                .skip(1)
                .filter(|l| {
                    l.split(',')
                        .next()
                        .and_then(|f| f.parse::<usize>().ok())
                        .is_some_and(|f| f < fits_done)
                })
                .map(str::to_string),
        );
        write_atomic(&log, format!("{}\n", kept.join("\n")).as_bytes())?;
    }
    execute(&cfg, dir, Some((fits_done, learner)), on_fit, stop)?;
    Ok(cfg)
}

/// A resumed run's fits done and its learner restored from a checkpoint (`None`: no intact
/// checkpoint, the learner starts afresh).
type ResumeFrom = (usize, Option<Box<dyn Learner>>);

/// The fits of a run from `from` (fits done, learner) to `run.fits`, appending to the run
/// directory's metrics.csv: the prior's evaluation fits, or the learner's (after behavioural
/// cloning for BC + PPO), then summary.json.
fn execute(
    cfg: &RunConfig,
    dir: &Path,
    from: Option<ResumeFrom>,
    on_fit: impl FnMut(&FitMetrics),
    stop: &AtomicBool,
) -> Result<(), TrainError> {
    let mut log = RunLog::open(dir, from.is_some())?;
    if cfg.method == Method::Prior {
        prior_fits(cfg, from.map_or(0, |f| f.0), &mut log, on_fit, stop)?;
    } else {
        learner_fits(cfg, from, &mut log, on_fit, stop)?;
    }
    write_summary((&cfg.run.name, cfg.run.seed, cfg.method), dir)?;
    Ok(())
}

/// Where a run's fits are written: metrics.csv (the source of truth) and TensorBoard.
struct RunLog {
    dir: PathBuf,
    csv_path: PathBuf,
    csv: fs::File,
    tb: tensorboard_rs::summary_writer::SummaryWriter,
    /// Wall seconds of the run before this process (cumulative across resumes).
    wall_before: f64,
    start: Instant,
    /// How many of [`CSV_COLUMNS`] the file holds: all of them, or, for a run resumed from an
    /// earlier version's metrics.csv, the prefix its header names (its rows keep that width).
    columns: usize,
    /// The named scalars' columns after [`CSV_COLUMNS`] ([`FitMetrics::scalars`]), in the
    /// header's order: those of the run's first fit.
    named: Vec<String>,
    /// No fit has been written yet: the first one's named scalars still extend the header.
    fresh: bool,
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
    if (fixed < CSV_COLUMNS.len() && !named.is_empty()) || fixed <= column("wall_seconds") {
        return Err(TrainError::Build(format!(
            "{}: the header is not this version's metrics.csv columns (or a prefix of them \
             through `wall_seconds`, or them and named columns after them)",
            path.display()
        )));
    }
    Ok((fixed, named.iter().map(|n| n.to_string()).collect()))
}

impl RunLog {
    fn open(dir: &Path, resumed: bool) -> Result<Self, TrainError> {
        let csv_path = dir.join("metrics.csv");
        let text = fs::read_to_string(&csv_path).map_err(io(&csv_path))?;
        let (columns, named) = split_header(text.lines().next().unwrap_or(""), &csv_path)?;
        // A resumed run continues from the last kept row's wall time.
        let walls: Vec<f64> = metrics_rows(&text)
            .iter()
            .map(|r| r[column("wall_seconds")])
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
            fresh: walls.is_empty() && columns == CSV_COLUMNS.len() && named.is_empty(),
            named,
        })
    }

    /// Before the run's first row: the header gains a column per named scalar of that fit.
    fn extend_header(&mut self, m: &FitMetrics) -> Result<(), TrainError> {
        if !std::mem::take(&mut self.fresh) || m.scalars.is_empty() {
            return Ok(());
        }
        self.named = m.scalars.iter().map(|(n, _)| n.to_string()).collect();
        let header = [
            &CSV_COLUMNS[..],
            &self.named.iter().map(String::as_str).collect::<Vec<_>>(),
        ]
        .concat()
        .join(",");
        write_atomic(&self.csv_path, format!("{header}\n").as_bytes())?;
        self.csv = fs::OpenOptions::new()
            .append(true)
            .open(&self.csv_path)
            .map_err(io(&self.csv_path))?;
        Ok(())
    }

    /// One fit's row, in metrics.csv and in TensorBoard (with the named reward terms, which
    /// metrics.csv leaves out, and the named scalars under `task/<name>`).
    fn row(&mut self, m: &FitMetrics, bc_loss: f64) -> Result<(), TrainError> {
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
            let v = values[column(name)];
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
    fn interrupted(&self, fit: usize) -> TrainError {
        TrainError::Interrupted {
            dir: self.dir.clone(),
            fit,
        }
    }
}

/// The prior's evaluation fits: each "fit" is num_envs episodes of the prior, seeded by its
/// index.
fn prior_fits(
    cfg: &RunConfig,
    first_fit: usize,
    log: &mut RunLog,
    mut on_fit: impl FnMut(&FitMetrics),
    stop: &AtomicBool,
) -> Result<(), TrainError> {
    let seed = cfg.run.seed;
    let mut env = cfg.make_env(seed)?;
    let prior = cfg.build_prior(env.observation_space().dim())?;
    // Envs with a fixed horizon (`episode_steps`, PuckHit's) count num_envs full episodes per
    // fit, as training does; others the steps taken.
    let horizon = cfg.env.get("episode_steps").and_then(|v| v.as_integer());
    let mut env_steps = 0;
    for fit in first_fit..cfg.run.fits {
        let t = Instant::now();
        let seed0 = seed
            .wrapping_mul(1_000_003)
            .wrapping_add((fit * cfg.ppo.num_envs) as u64);
        let fallbacks = std::cell::Cell::new(0);
        let r = try_roll_out(
            &mut env,
            prior_policy(prior.as_ref(), seed, &fallbacks),
            cfg.ppo.num_envs,
            seed0,
        )
        .map_err(in_env(cfg))?;
        let steps = r.obs.len() / env.observation_space().dim();
        env_steps = match horizon {
            Some(h) => (fit + 1) * cfg.ppo.num_envs * h as usize,
            None => env_steps + steps,
        };
        let m = FitMetrics {
            fit,
            env_steps,
            episodes: r.metrics.episodes,
            episodic_return: r.metrics.episodic_return,
            untouched_return: r.metrics.untouched_return,
            collisions_per_episode: r.metrics.collisions_per_episode,
            final_distance: r.metrics.final_distance,
            success_rate: r.metrics.success_rate,
            max_joint_speed_ratio: r.metrics.max_joint_speed_ratio,
            max_joint_angle_ratio: r.metrics.max_joint_angle_ratio,
            steps_per_second: steps as f64 / t.elapsed().as_secs_f64(),
            prior_fallbacks: fallbacks.get() as f64,
            scalars: r.metrics.scalars,
            ..nan_metrics()
        };
        log.row(&m, f64::NAN)?;
        on_fit(&m);
        if stop.load(Ordering::SeqCst) && fit + 1 < cfg.run.fits {
            return Err(log.interrupted(fit + 1));
        }
    }
    Ok(())
}

/// `cfg`'s learner ([`build_learner`]) over its composed envs (env i seeded `run.seed + i`,
/// each with its own prior), to train or, with `evaluation`, to evaluate a checkpoint.
fn learner_of(cfg: &RunConfig, evaluation: bool) -> Result<Box<dyn Learner>, TrainError> {
    let make_env = |i: u64| composed_env(cfg, i);
    let inputs = LearnerInputs {
        make_env: &make_env,
        seed: cfg.run.seed,
        evaluation,
    };
    build_learner(cfg, &inputs)
}

/// Env `i` of the run behind its composer.
fn composed_env(cfg: &RunConfig, i: u64) -> Result<Composed<TrainEnv>, String> {
    let seed = cfg.run.seed;
    let env = cfg
        .make_env(seed.wrapping_add(i))
        .map_err(|e| e.to_string())?;
    let prior: Option<Arc<dyn Prior>> = if cfg.method.uses_prior() {
        let dim = env.observation_space().dim();
        Some(cfg.build_prior(dim).map_err(|e| e.to_string())?)
    } else {
        None
    };
    Ok(Composed::new(env, cfg.method, prior, seed))
}

/// Restores `learner` from the newest checkpoint of `dir` that it reads back intact, and
/// returns the fits it had done; a newer one that does not (truncated or garbled) is skipped
/// with a warning naming it. `Ok(None)` when the run has no checkpoint at all; an error naming
/// every file when none is intact.
fn restore_newest(dir: &Path, learner: &mut dyn Learner) -> Result<Option<usize>, TrainError> {
    let ckpt_dir = dir.join("checkpoints");
    let files = checkpoint_files(&ckpt_dir)?;
    let mut broken = Vec::new();
    for path in files.iter().rev() {
        let bytes = fs::read(path).map_err(io(path))?;
        match learner.restore_state(&bytes) {
            Ok(fits) => return Ok(Some(fits)),
            Err(e) => {
                eprintln!(
                    "warning: {}: {e}; falling back to an older checkpoint",
                    path.display()
                );
                broken.push(format!("{}: {e}", path.display()));
            }
        }
    }
    if broken.is_empty() {
        Ok(None)
    } else {
        Err(TrainError::Build(format!(
            "no intact checkpoint in {}: {}",
            ckpt_dir.display(),
            broken.join("; ")
        )))
    }
}

/// A capability the config asks of the learner that it does not have.
fn lacks(cfg: &RunConfig, what: &str) -> TrainError {
    TrainError::Build(format!(
        "{what}, and learner `{}` has none",
        cfg.learner_kind()
    ))
}

/// The learner's fits from `from` (restored from a checkpoint, or built here with behavioural
/// cloning first for BC + PPO), with a checkpoint every `run.checkpoint_every` fits, at the end
/// and on a stop.
fn learner_fits(
    cfg: &RunConfig,
    from: Option<ResumeFrom>,
    log: &mut RunLog,
    mut on_fit: impl FnMut(&FitMetrics),
    stop: &AtomicBool,
) -> Result<(), TrainError> {
    let seed = cfg.run.seed;
    let (first_fit, restored) = from.map_or((0, None), |(fits, l)| (fits, l));
    let mut bc_loss = f64::NAN;
    let mut learner = match restored {
        Some(learner) => learner,
        None => {
            let mut learner = learner_of(cfg, false)?;
            if cfg.method == Method::BcPpo {
                let mut env = cfg.make_env(seed.wrapping_add(10_000))?;
                let prior = cfg.build_prior(env.observation_space().dim())?;
                bc_loss = clone_prior(cfg, &log.dir, prior.as_ref(), &mut env, learner.as_mut())?;
            }
            learner
        }
    };
    if cfg.run.log_collisions {
        learner
            .collision_log()
            .ok_or_else(|| lacks(cfg, "run.log_collisions keeps a collision log"))?
            .start();
    }
    let ckpt_dir = log.dir.join("checkpoints");
    for fit in first_fit..cfg.run.fits {
        let m = learner.fit().map_err(in_env(cfg))?;
        log.row(&m, if fit == 0 { bc_loss } else { f64::NAN })?;
        if let Some(records) = learner.collision_log().map(|c| c.take())
            && cfg.run.log_collisions
        {
            append_collisions(&log.dir, fit, &records, cfg.method.uses_prior())?;
        }
        on_fit(&m);
        let last = fit + 1 == cfg.run.fits;
        let interrupted = stop.load(Ordering::SeqCst) && !last;
        let due = cfg.run.checkpoint_every > 0 && (fit + 1) % cfg.run.checkpoint_every == 0;
        if last || due || interrupted {
            match learner.state() {
                Ok(state) => {
                    let path = ckpt_dir.join(format!("fit_{:06}.ckpt", fit + 1));
                    write_atomic(&path, &state)?;
                    prune(&ckpt_dir, cfg.run.keep_checkpoints)?;
                }
                // No exact state now (PPO: envs mid-episode, steps_per_fit not a multiple of
                // num_envs × episode length): the run goes on.
                Err(e) => eprintln!("warning: no checkpoint after fit {}: {e}", fit + 1),
            }
        }
        if interrupted {
            return Err(log.interrupted(fit + 1));
        }
    }
    Ok(())
}

/// Behavioural cloning for BC + PPO: the actor's mean fitted to the prior's actions on
/// `bc.episodes` of its roll-outs, the losses written to bc_loss.csv; returns the last loss.
fn clone_prior(
    cfg: &RunConfig,
    dir: &Path,
    prior: &dyn Prior,
    env: &mut TrainEnv,
    learner: &mut dyn Learner,
) -> Result<f64, TrainError> {
    let seed = cfg.run.seed;
    let fallbacks = std::cell::Cell::new(0);
    let policy = prior_policy(prior, seed, &fallbacks);
    let data = try_roll_out(env, policy, cfg.bc.episodes, seed.wrapping_add(20_000))
        .map_err(in_env(cfg))?;
    let losses = learner
        .imitation()
        .ok_or_else(|| {
            lacks(
                cfg,
                "method.kind = \"bc_ppo\" pretrains by behavioural cloning",
            )
        })?
        .imitate(&data.obs, &data.actions, &cfg.bc, seed)?;
    let bc_path = dir.join("bc_loss.csv");
    let text: String = std::iter::once("epoch,loss\n".to_string())
        .chain(losses.iter().enumerate().map(|(e, l)| format!("{e},{l}\n")))
        .collect();
    write_atomic(&bc_path, text.as_bytes())?;
    Ok(*losses.last().unwrap_or(&f64::NAN))
}

/// Appends one fit's collision steps to the run's collisions.csv.
fn append_collisions(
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
pub(crate) fn write_summary(
    (name, seed, method): (&str, u64, Method),
    dir: &Path,
) -> Result<Summary, TrainError> {
    let csv_path = dir.join("metrics.csv");
    let text = fs::read_to_string(&csv_path).map_err(io(&csv_path))?;
    let rows = metrics_rows(&text);
    let col = column;
    let last = rows.last().cloned().unwrap_or_default();
    let get = |name: &str| last.get(col(name)).copied().unwrap_or(f64::NAN);
    let wall = cumulative_wall(
        &rows
            .iter()
            .map(|r| r[col("wall_seconds")])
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
            .map(|r| r[col("collisions_per_episode")] * r[col("episodes")])
            .sum(),
        wall_seconds: wall,
        steps_per_second: env_steps / wall,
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
/// assert_eq!(train::cumulative_wall(&[10.0, 20.0, 30.0]), 30.0);
/// // resumed after the second fit by a version that restarted the clock
/// assert_eq!(train::cumulative_wall(&[10.0, 20.0, 12.0, 25.0]), 45.0);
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

/// Seed of the first evaluation episode (episode k uses this + k), apart from training's.
pub const EVAL_SEED: u64 = 1_000_000;

/// A deterministic policy from agent observations to agent actions a_H.
pub use rl::Policy;

/// The run in `dir`'s config, its env behind its composer, and its deterministic policy:
/// a_H = μ_θ(s) from the newest intact checkpoint (ignored by the `prior` method, whose env
/// action is the prior's optimum). What [`evaluate`] and [`render_episode`] run.
pub fn eval_policy(dir: &Path) -> Result<(RunConfig, Composed<TrainEnv>, Policy), TrainError> {
    let cfg =
        RunConfig::load(&dir.join("config.toml"), &[]).map_err(|source| TrainError::Config {
            path: dir.join("config.toml"),
            source,
        })?;
    let seed = cfg.run.seed;
    let build = |e: String| TrainError::Build(e);
    let new_env = || cfg.make_env(seed);
    let prior = cfg.build_prior(new_env()?.observation_space().dim())?;
    let p = cfg.method.uses_prior().then(|| prior.clone());
    if cfg.method == Method::Prior {
        let env = Composed::new(new_env()?, cfg.method, p, seed);
        let dim = env.action_space().dim();
        return Ok((cfg, env, Box::new(move |_: &[f64]| vec![0.0; dim])));
    }
    let mut learner = learner_of(&cfg, true)?;
    restore_newest(dir, learner.as_mut())?
        .ok_or_else(|| build(format!("{} has no checkpoint to evaluate", dir.display())))?;
    let policy = learner.policy();
    let env = Composed::new(new_env()?, cfg.method, p, seed);
    Ok((cfg, env, policy))
}

/// Evaluates the run in `dir` with its last checkpoint: `episodes` episodes (seeds
/// 1 000 000 + k, apart from training's) of the deterministic policy a_H = μ_θ(s) through the
/// run's composer (the prior's optimum for `prior` runs).
pub fn evaluate(dir: &Path, episodes: usize) -> Result<rl::EvalMetrics, TrainError> {
    let (cfg, mut env, policy) = eval_policy(dir)?;
    let r = try_roll_out(&mut env, |o| Ok(policy(o)), episodes, EVAL_SEED);
    Ok(r.map_err(in_env(&cfg))?.metrics)
}

/// Draws the first evaluation episode of the run in `dir` (the one [`evaluate`] starts with)
/// from above into the PNG `out`: table, rims, target, end-effector and puck paths, table
/// contacts. Returns that episode's metrics.
pub fn render_episode(dir: &Path, out: &Path) -> Result<rl::EvalMetrics, TrainError> {
    use puck_hit::obs_index::{EE_POS, PUCK_POS, TARGET};
    let (cfg, mut env, policy) = eval_policy(dir)?;
    let puck_hit = cfg.puck_hit_env().ok_or_else(|| {
        TrainError::Build(format!(
            "--render draws PuckHit episodes; this run's env is `{}`",
            cfg.env_name()
        ))
    })?;
    let r = try_roll_out(&mut env, |o| Ok(policy(o)), 1, EVAL_SEED).map_err(in_env(&cfg))?;
    let dim = env.observation_space().dim();
    let mut trace = crate::plot::EpisodeTrace::default();
    // An end-effector centre this close to the table is a contact (the env's own test).
    let contact_height = puck_hit.ee_radius + puck_hit.table_contact_tolerance;
    for obs in r.obs.chunks_exact(dim) {
        let ee = (obs[EE_POS], obs[EE_POS + 1]);
        trace.ee.push(ee);
        trace.puck.push((obs[PUCK_POS], obs[PUCK_POS + 1]));
        trace.target = (obs[TARGET], obs[TARGET + 1]);
        if obs[EE_POS + 2] <= contact_height {
            trace.contacts.push(ee);
        }
    }
    let title = format!(
        "{} seed {}: return {:.1}, final distance {:.3} m, {} table contacts",
        cfg.run.name,
        cfg.run.seed,
        r.metrics.episodic_return,
        r.metrics.final_distance,
        r.metrics.collisions_per_episode
    );
    crate::plot::episode_png(out, &title, &puck_hit, &trace)?;
    Ok(r.metrics)
}

/// The prior's optimum as a policy; `fallbacks` counts the decisions that fell back.
fn prior_policy<'a>(
    prior: &'a dyn Prior,
    seed: u64,
    fallbacks: &'a std::cell::Cell<u64>,
) -> impl Fn(&[f64]) -> Result<Vec<f64>, RlError> + 'a {
    move |obs| {
        let d = prior.optimum(obs, seed)?;
        fallbacks.set(fallbacks.get() + u64::from(d.fallback));
        Ok(d.action)
    }
}

/// The learner's error, with the run's env named where the env is at fault (a non-finite
/// observation).
fn in_env(cfg: &RunConfig) -> impl Fn(RlError) -> TrainError + '_ {
    move |e| match e {
        RlError::NonFiniteObservation { .. } | RlError::NonFiniteRollOut { .. } => {
            TrainError::EnvOutput {
                env: cfg.env_name().to_string(),
                source: e,
            }
        }
        e => TrainError::Rl(e),
    }
}

fn nan_metrics() -> FitMetrics {
    FitMetrics {
        discounted_return: f64::NAN,
        policy_loss: f64::NAN,
        value_loss: f64::NAN,
        entropy: f64::NAN,
        approx_kl: f64::NAN,
        clip_fraction: f64::NAN,
        explained_variance: f64::NAN,
        mean_std: f64::NAN,
        mean_sigma_h: f64::NAN,
        ..FitMetrics::default()
    }
}

/// Keeps the newest `keep` checkpoints (names sort by fit).
fn prune(dir: &Path, keep: usize) -> Result<(), TrainError> {
    let files = checkpoint_files(dir)?;
    let excess = files.len().saturating_sub(keep);
    for f in &files[..excess] {
        fs::remove_file(f).map_err(io(f))?;
    }
    Ok(())
}
