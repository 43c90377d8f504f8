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

use crate::registry::TrainEnv;
use rl::{Composed, FitMetrics, Method, Ppo, roll_out};
use serde::Serialize;

use crate::config::RunConfig;
use crate::error::{TrainError, io};

/// The columns of metrics.csv, in order (CleanRL's names for the shared quantities live in the
/// TensorBoard tags; the CSV keeps the field names).
pub const CSV_COLUMNS: [&str; 26] = [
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
];

/// TensorBoard tags, under CleanRL's names (charts/…, losses/…) plus ours, and the metrics.csv
/// column each one logs: the event file holds, per fit, every finite value of these columns at
/// step = env_steps.
pub const TENSORBOARD_TAGS: [(&str, &str); 16] = [
    ("charts/episodic_return", "episodic_return"),
    ("charts/discounted_return", "discounted_return"),
    ("charts/collisions_per_episode", "collisions_per_episode"),
    (
        "charts/link_collisions_per_episode",
        "link_collisions_per_episode",
    ),
    ("charts/final_distance", "final_distance"),
    ("charts/success_rate", "success_rate"),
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
    Ok(runkit::write_atomic(path, bytes)?)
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
    let ckpt_dir = dir.join("checkpoints");
    fs::create_dir(&ckpt_dir).map_err(io(&ckpt_dir))?;
    execute(cfg, &dir, None, on_fit, stop)?;
    Ok(dir)
}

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
    let (fits_done, ckpt) = if cfg.method == Method::Prior {
        (text.lines().count().saturating_sub(1), None)
    } else {
        match newest_intact_checkpoint(dir)? {
            Some((_, ckpt)) => (ckpt.fit, Some(ckpt)),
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
    execute(&cfg, dir, Some((fits_done, ckpt)), on_fit, stop)?;
    Ok(cfg)
}

/// The fits of a run from `from` (fits done, checkpoint) to `run.fits`, appending to the run
/// directory's metrics.csv.
fn execute(
    cfg: &RunConfig,
    dir: &Path,
    from: Option<(usize, Option<rl::Checkpoint>)>,
    mut on_fit: impl FnMut(&FitMetrics),
    stop: &AtomicBool,
) -> Result<(), TrainError> {
    let csv_path = dir.join("metrics.csv");
    let mut csv = fs::OpenOptions::new()
        .append(true)
        .open(&csv_path)
        .map_err(io(&csv_path))?;
    let ckpt_dir = dir.join("checkpoints");
    // Wall time is cumulative across resumes: a resumed run continues from the last kept row.
    let wall_before = match from {
        Some(_) => {
            let text = fs::read_to_string(&csv_path).map_err(io(&csv_path))?;
            let walls: Vec<f64> = metrics_rows(&text)
                .iter()
                .map(|r| r[column("wall_seconds")])
                .collect();
            if walls.is_empty() {
                0.0
            } else {
                cumulative_wall(&walls)
            }
        }
        None => 0.0,
    };
    let start = Instant::now();
    let seed = cfg.run.seed;
    let make_env = |i: u64| cfg.make_env(seed.wrapping_add(i));
    let obs_dim = make_env(0)?.observation_space().dim();
    let prior = || cfg.build_prior(obs_dim);
    let first_fit = from.as_ref().map_or(0, |f| f.0);
    // One TensorBoard writer per run directory (tensorboard-rs: two opened in the same second
    // overwrite each other); metrics.csv stays the source of truth.
    let mut tb = tensorboard_rs::summary_writer::SummaryWriter::new(dir);
    let mut write_row = |m: &FitMetrics, bc_loss: f64| -> Result<(), TrainError> {
        let values = csv_values(m, bc_loss, wall_before + start.elapsed().as_secs_f64());
        let row: Vec<String> = values.iter().map(f64::to_string).collect();
        writeln!(csv, "{}", row.join(",")).map_err(io(&csv_path))?;
        csv.flush().map_err(io(&csv_path))?;
        for (tag, name) in TENSORBOARD_TAGS {
            let v = values[column(name)];
            if v.is_finite() {
                tb.add_scalar(tag, v as f32, m.env_steps);
            }
        }
        // The named reward terms, TensorBoard only (metrics.csv keeps its columns).
        for (name, v) in &m.reward_terms {
            if v.is_finite() {
                tb.add_scalar(&format!("rewards/{name}"), *v as f32, m.env_steps);
            }
        }
        tb.flush();
        Ok(())
    };

    if cfg.method == Method::Prior {
        // Evaluation only: each "fit" is num_envs episodes of the prior, seeded by its index.
        let prior = prior()?;
        let mut env = make_env(0)?;
        // Envs with a fixed horizon (`episode_steps`, PuckHit's) count num_envs full episodes
        // per fit, as training does; others the steps taken.
        let horizon = cfg.env.get("episode_steps").and_then(|v| v.as_integer());
        let mut env_steps = 0;
        for fit in first_fit..cfg.run.fits {
            let t = Instant::now();
            let seed0 = seed
                .wrapping_mul(1_000_003)
                .wrapping_add((fit * cfg.ppo.num_envs) as u64);
            let fallbacks = std::cell::Cell::new(0);
            let r = roll_out(
                &mut env,
                prior_policy(prior.as_ref(), seed, &fallbacks),
                cfg.ppo.num_envs,
                seed0,
            );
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
                collisions_per_episode: r.metrics.collisions_per_episode,
                final_distance: r.metrics.final_distance,
                success_rate: r.metrics.success_rate,
                steps_per_second: steps as f64 / t.elapsed().as_secs_f64(),
                prior_fallbacks: fallbacks.get() as f64,
                ..nan_metrics()
            };
            write_row(&m, f64::NAN)?;
            on_fit(&m);
            if stop.load(Ordering::SeqCst) && fit + 1 < cfg.run.fits {
                return Err(TrainError::Interrupted {
                    dir: dir.to_path_buf(),
                    fit: fit + 1,
                });
            }
        }
    } else {
        let ppo_cfg = cfg.ppo.clone();
        let envs = (0..ppo_cfg.num_envs as u64)
            .map(|i| {
                let p: Option<Arc<dyn Prior>> = if cfg.method.uses_prior() {
                    Some(prior()?)
                } else {
                    None
                };
                Ok(Composed::new(make_env(i)?, cfg.method, p, seed))
            })
            .collect::<Result<Vec<_>, TrainError>>()?;
        let mut ppo = Ppo::new(envs, ppo_cfg, seed)?;
        let mut bc_loss = f64::NAN;
        match from {
            Some((_, Some(ckpt))) => ppo.restore(&ckpt)?,
            _ if cfg.method == Method::BcPpo => {
                let prior = prior()?;
                let mut env = make_env(10_000)?;
                let fallbacks = std::cell::Cell::new(0);
                let policy = prior_policy(prior.as_ref(), seed, &fallbacks);
                let data = roll_out(&mut env, policy, cfg.bc.episodes, seed.wrapping_add(20_000));
                let losses = ppo.clone_policy(&data.obs, &data.actions, &cfg.bc, seed)?;
                let bc_path = dir.join("bc_loss.csv");
                let text: String = std::iter::once("epoch,loss\n".to_string())
                    .chain(losses.iter().enumerate().map(|(e, l)| format!("{e},{l}\n")))
                    .collect();
                write_atomic(&bc_path, text.as_bytes())?;
                bc_loss = *losses.last().unwrap_or(&f64::NAN);
            }
            _ => {}
        }
        for fit in first_fit..cfg.run.fits {
            let m = ppo.fit()?;
            write_row(&m, if fit == 0 { bc_loss } else { f64::NAN })?;
            on_fit(&m);
            let last = fit + 1 == cfg.run.fits;
            let interrupted = stop.load(Ordering::SeqCst) && !last;
            let due = cfg.run.checkpoint_every > 0 && (fit + 1) % cfg.run.checkpoint_every == 0;
            if last || due || interrupted {
                match ppo.checkpoint() {
                    Ok(ckpt) => {
                        let path = ckpt_dir.join(format!("fit_{:06}.ckpt", fit + 1));
                        write_atomic(&path, &ckpt.to_bytes())?;
                        prune(&ckpt_dir, cfg.run.keep_checkpoints)?;
                    }
                    // Envs mid-episode (steps_per_fit not a multiple of num_envs × episode
                    // length): an exact checkpoint cannot be taken; the run goes on.
                    Err(e) => eprintln!("warning: no checkpoint after fit {}: {e}", fit + 1),
                }
            }
            if interrupted {
                return Err(TrainError::Interrupted {
                    dir: dir.to_path_buf(),
                    fit: fit + 1,
                });
            }
        }
    }

    write_summary((&cfg.run.name, cfg.run.seed, cfg.method), dir)?;
    Ok(())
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
const EVAL_SEED: u64 = 1_000_000;

/// A deterministic policy from agent observations to agent actions.
type Policy = Box<dyn Fn(&[f64]) -> Vec<f64>>;

/// The run's env behind its composer, and its deterministic policy: a_H = μ_θ(s) from the last
/// checkpoint (ignored by the `prior` method, whose env action is the prior's optimum).
fn eval_setup(dir: &Path) -> Result<(RunConfig, Composed<TrainEnv>, Policy), TrainError> {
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
    let (_, ckpt) = newest_intact_checkpoint(dir)?
        .ok_or_else(|| build(format!("{} has no checkpoint to evaluate", dir.display())))?;
    // A one-env learner with the run's shapes, to load the networks into.
    let mut ppo_cfg = cfg.ppo.clone();
    ppo_cfg.num_envs = 1;
    ppo_cfg.steps_per_fit = 1;
    let probe = Composed::new(new_env()?, cfg.method, p.clone(), seed);
    let mut ppo = Ppo::new(vec![probe], ppo_cfg, seed)?;
    ppo.restore(&ckpt)?;
    let mean = ppo.actor().mean.to_plain();
    let env = Composed::new(new_env()?, cfg.method, p, seed);
    let policy = move |obs: &[f64]| {
        let x: Vec<f32> = obs.iter().map(|&v| v as f32).collect();
        mean.forward(&x, 1).iter().map(|&v| v as f64).collect()
    };
    Ok((cfg, env, Box::new(policy)))
}

/// Evaluates the run in `dir` with its last checkpoint: `episodes` episodes (seeds
/// 1 000 000 + k, apart from training's) of the deterministic policy a_H = μ_θ(s) through the
/// run's composer (the prior's optimum for `prior` runs).
pub fn evaluate(dir: &Path, episodes: usize) -> Result<rl::EvalMetrics, TrainError> {
    let (_, mut env, policy) = eval_setup(dir)?;
    Ok(roll_out(&mut env, policy, episodes, EVAL_SEED).metrics)
}

/// Draws the first evaluation episode of the run in `dir` (the one [`evaluate`] starts with)
/// from above into the PNG `out`: table, rims, target, end-effector and puck paths, table
/// contacts. Returns that episode's metrics.
pub fn render_episode(dir: &Path, out: &Path) -> Result<rl::EvalMetrics, TrainError> {
    use env::obs_index::{EE_POS, PUCK_POS, TARGET};
    let (cfg, mut env, policy) = eval_setup(dir)?;
    let puck_hit = cfg.puck_hit_env().ok_or_else(|| {
        TrainError::Build(format!(
            "--render draws PuckHit episodes; this run's env is `{}`",
            cfg.env_name()
        ))
    })?;
    let r = roll_out(&mut env, policy, 1, EVAL_SEED);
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

/// The prior's optimum as a policy (PuckHit's observations are always finite).
/// The prior's optimum as a policy; `fallbacks` counts the decisions that fell back.
fn prior_policy<'a>(
    prior: &'a dyn Prior,
    seed: u64,
    fallbacks: &'a std::cell::Cell<u64>,
) -> impl Fn(&[f64]) -> Vec<f64> + 'a {
    move |obs| {
        let d = prior.optimum(obs, seed).expect("finite observation");
        fallbacks.set(fallbacks.get() + u64::from(d.fallback));
        d.action.to_vec()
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
