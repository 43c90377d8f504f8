//! The run lifecycle: one experiment into its run directory. The resolved config is written,
//! the learner (or the prior alone) runs its fits from the first or from a checkpoint, and
//! summary.json closes it. What a fit writes is [`log`]'s (metrics.csv, TensorBoard,
//! collisions.csv, summary.json), the checkpoints [`checkpoints`]', the evaluation of a finished
//! run [`evaluation`]'s.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use cep::Prior;

use rl::{FitMetrics, Learner, Method, RlError, try_roll_out};

use crate::config::RunConfig;
use crate::error::{TrainError, io};
use crate::registry::TrainEnv;
use crate::resolve::Resolved;

mod checkpoints;
mod clock;
mod evaluation;
mod log;

pub use checkpoints::{latest_checkpoint, newest_intact_checkpoint};
use checkpoints::{prune, restore_newest};
pub use clock::timestamp;
pub use evaluation::{
    EVAL_SEED, EVALUATION_JSON, Policy, eval_policy, evaluate, read_evaluation, record_evaluation,
    render_episode,
};
pub use log::write_summary;
pub use log::{
    COLLISION_COLUMNS, COLLISIONS_CSV, CSV_COLUMNS, MetricsTable, Summary, TENSORBOARD_TAGS,
    TIMING_COLUMNS, column, cumulative_wall, metrics_column, metrics_rows,
};
use log::{RunLog, append_collisions};

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so a
/// reader never sees a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), TrainError> {
    Ok(files::atomic::write(path, bytes)?)
}

/// Runs `cfg` into `out_dir/<name>__seed<k>__<timestamp>/` and returns that directory.
/// `on_fit` sees each fit's metrics (the CLI prints progress with it); when `stop` becomes true
/// the run ends after the current fit with a checkpoint ([`TrainError::Interrupted`]).
/// `resolved` is the config resolved once ([`RunConfig::load`]), before the run directory
/// exists, so a config that cannot run leaves nothing behind.
pub fn run(
    resolved: &Resolved,
    stamp: &str,
    on_fit: impl FnMut(&FitMetrics),
    stop: &AtomicBool,
) -> Result<PathBuf, TrainError> {
    let cfg = resolved.config();
    fs::create_dir_all(&cfg.run.out_dir).map_err(io(&cfg.run.out_dir))?;
    let dir = new_run_dir(cfg, stamp)?;
    fs::write(dir.join("config.toml"), cfg.to_toml()).map_err(io(&dir))?;
    let csv_path = dir.join("metrics.csv");
    fs::write(&csv_path, format!("{}\n", CSV_COLUMNS.join(","))).map_err(io(&csv_path))?;
    if cfg.run.log_collisions {
        let path = dir.join(COLLISIONS_CSV);
        fs::write(&path, format!("{}\n", COLLISION_COLUMNS.join(","))).map_err(io(&path))?;
    }
    let ckpt_dir = dir.join("checkpoints");
    fs::create_dir(&ckpt_dir).map_err(io(&ckpt_dir))?;
    execute(resolved, &dir, None, on_fit, stop)?;
    Ok(dir)
}

/// Creates `out_dir/<name>__seed<k>__<stamp>/`, or, where a run of the same config, seed and
/// second has it already, the first free `…__<stamp>_2`, `_3`, … (as SB3 numbers `PPO_1`,
/// `PPO_2`): two runs started in the same second both run, and neither overwrites the other.
fn new_run_dir(cfg: &RunConfig, stamp: &str) -> Result<PathBuf, TrainError> {
    let base = format!("{}__seed{}__{stamp}", cfg.run.name, cfg.run.seed);
    for n in 1..1000 {
        let name = if n == 1 {
            base.clone()
        } else {
            format!("{base}_{n}")
        };
        let dir = cfg.run.out_dir.join(name);
        match fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(io(&dir)(e)),
        }
    }
    Err(TrainError::Clash(cfg.run.out_dir.join(base)))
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
    let resolved = load_resolved(dir)?;
    let cfg = resolved.config();
    let csv_path = dir.join("metrics.csv");
    let text = fs::read_to_string(&csv_path).map_err(io(&csv_path))?;
    let (fits_done, learner) = if cfg.method == Method::Prior {
        (text.lines().count().saturating_sub(1), None)
    } else {
        let mut learner = resolved.learner(false)?;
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
    execute(&resolved, dir, Some((fits_done, learner)), on_fit, stop)?;
    Ok(resolved.config().clone())
}

/// Extends the run in `dir` to `fits` fits: its config.toml is rewritten with `run.fits =
/// fits` (atomically), so that [`resume`] runs the fits after its last checkpoint. No random
/// stream depends on `run.fits`, so the extended run has the bits of one configured that long.
///
/// # Errors
/// `fits` below the run's own `run.fits` (nothing is written), or a config.toml that does not
/// load.
pub fn extend(dir: &Path, fits: usize) -> Result<(), TrainError> {
    let path = dir.join("config.toml");
    let mut cfg = RunConfig::read(&path, &[]).map_err(|source| TrainError::Config {
        path: path.clone(),
        source,
    })?;
    if fits < cfg.run.fits {
        return Err(TrainError::Config {
            path,
            source: files::strict_config::ConfigError::new(
                "--fits",
                format!(
                    "{fits} is fewer than the run's run.fits = {}; give at least that many",
                    cfg.run.fits
                ),
            ),
        });
    }
    cfg.run.fits = fits;
    write_atomic(&path, cfg.to_toml().as_bytes())
}

/// The resolved config.toml of the run in `dir`.
pub(crate) fn load_resolved(dir: &Path) -> Result<Resolved, TrainError> {
    let path = dir.join("config.toml");
    RunConfig::load(&path, &[]).map_err(|source| TrainError::Config { path, source })
}

/// A resumed run's fits done and its learner restored from a checkpoint (`None`: no intact
/// checkpoint, the learner starts afresh).
type ResumeFrom = (usize, Option<Box<dyn Learner>>);

/// The fits of a run from `from` (fits done, learner) to `run.fits`, appending to the run
/// directory's metrics.csv: the prior's evaluation fits, or the learner's (after behavioural
/// cloning for BC + PPO), then summary.json.
fn execute(
    run: &Resolved,
    dir: &Path,
    from: Option<ResumeFrom>,
    on_fit: impl FnMut(&FitMetrics),
    stop: &AtomicBool,
) -> Result<(), TrainError> {
    let mut log = RunLog::open(dir, from.is_some())?;
    let cfg = run.config();
    if cfg.method == Method::Prior {
        prior_fits(run, from.map_or(0, |f| f.0), &mut log, on_fit, stop)?;
    } else {
        learner_fits(run, from, &mut log, on_fit, stop)?;
    }
    write_summary((&cfg.run.name, cfg.run.seed, cfg.method), dir)?;
    Ok(())
}

/// The prior's evaluation fits: each "fit" is num_envs episodes of the prior, seeded by its
/// index.
fn prior_fits(
    run: &Resolved,
    first_fit: usize,
    log: &mut RunLog,
    mut on_fit: impl FnMut(&FitMetrics),
    stop: &AtomicBool,
) -> Result<(), TrainError> {
    let cfg = run.config();
    let seed = cfg.run.seed;
    let mut env = run.make_env(seed)?;
    let prior = run.prior()?;
    // Envs with a time limit (their spec's) count num_envs full episodes per fit, as training
    // does; others the steps taken.
    let horizon = env.spec().max_episode_steps;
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
        let steps = r.obs.len() / run.obs_dim();
        env_steps = match horizon {
            Some(h) => (fit + 1) * cfg.ppo.num_envs * h,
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
        #[cfg(feature = "viewer")]
        if cfg.run.record_every > 0 && (fit + 1) % cfg.run.record_every == 0 {
            // The prior's action ignores a_H.
            let env = run.composed_env(0).map_err(TrainError::Build)?;
            let dim = env::Env::action_space(&env).dim();
            record_fit(run, &log.dir, fit + 1, &move |_: &[f64]| vec![0.0; dim])?;
        }
        if stop.load(Ordering::SeqCst) && fit + 1 < cfg.run.fits {
            return Err(log.interrupted(fit + 1));
        }
    }
    Ok(())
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
    run: &Resolved,
    from: Option<ResumeFrom>,
    log: &mut RunLog,
    mut on_fit: impl FnMut(&FitMetrics),
    stop: &AtomicBool,
) -> Result<(), TrainError> {
    let cfg = run.config();
    let seed = cfg.run.seed;
    let (first_fit, restored) = from.map_or((0, None), |(fits, l)| (fits, l));
    let mut bc_loss = f64::NAN;
    let mut learner = match restored {
        Some(learner) => learner,
        None => {
            let mut learner = run.learner(false)?;
            if cfg.method.pretraining() == Some(rl::Pretraining::BehaviourCloning) {
                let mut env = run.make_env(seed.wrapping_add(10_000))?;
                let prior = run.prior()?;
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
    learner.plan(cfg.run.fits);
    for fit in first_fit..cfg.run.fits {
        let m = learner.fit().map_err(in_env(cfg))?;
        log.row(&m, if fit == 0 { bc_loss } else { f64::NAN })?;
        if cfg.run.log_collisions
            && let Some(records) = learner.collision_log().map(|c| c.take())
        {
            append_collisions(&log.dir, fit, &records, cfg.method.uses_prior())?;
        }
        on_fit(&m);
        #[cfg(feature = "viewer")]
        if cfg.run.record_every > 0 && (fit + 1) % cfg.run.record_every == 0 {
            record_fit(run, &log.dir, fit + 1, &*learner.policy())?;
        }
        let last = fit + 1 == cfg.run.fits;
        let interrupted = stop.load(Ordering::SeqCst) && !last;
        let due = cfg.run.checkpoint_every > 0 && (fit + 1) % cfg.run.checkpoint_every == 0;
        if last || due || interrupted {
            match learner.state() {
                Ok(state) => {
                    let path = ckpt_dir.join(format!("fit_{:06}.ckpt", fit + 1));
                    // Whatever the learner's bytes, the file carries a checksum.
                    write_atomic(&path, &rl::seal(&state))?;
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

/// `run.record_every`: one episode of the learner's policy after fit `fit` into
/// `recordings/fit_<fit>.rrd`.
#[cfg(feature = "viewer")]
fn record_fit(
    run: &Resolved,
    dir: &Path,
    fit: usize,
    policy: &dyn Fn(&[f64]) -> Vec<f64>,
) -> Result<(), TrainError> {
    let folder = dir.join("recordings");
    std::fs::create_dir_all(&folder).map_err(crate::error::io(&folder))?;
    let cfg = run.config();
    let name = format!("{} seed {} after fit {fit}", cfg.run.name, cfg.run.seed);
    let out = folder.join(format!("fit_{fit:06}.rrd"));
    crate::viewer::record_policy(run, policy, 1, EVAL_SEED, &out, &name)?;
    Ok(())
}

/// Behavioural cloning for BC + PPO: the actor fitted to the prior on the states of
/// `bc.episodes` of its roll-outs (by KL to π_q's moments there, or to its actions with
/// `bc.objective = "mse"`), the losses written to bc_loss.csv; returns the last loss.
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
    let (targets, variances) = match cfg.bc.objective {
        rl::BcObjective::Mse => (data.actions.clone(), None),
        rl::BcObjective::Kl => {
            let obs_dim = env::Env::observation_space(env).dim();
            let (mean, var) = prior_moments(cfg, prior, &data.obs, obs_dim, seed)?;
            (mean, Some(var))
        }
    };
    let losses = learner
        .imitation()
        .ok_or_else(|| {
            lacks(
                cfg,
                "method.kind = \"bc_ppo\" pretrains by behavioural cloning",
            )
        })?
        .imitate(&data.obs, &targets, variances.as_deref(), &cfg.bc, seed)?;
    let bc_path = dir.join("bc_loss.csv");
    let text: String = std::iter::once("epoch,loss\n".to_string())
        .chain(losses.iter().enumerate().map(|(e, l)| format!("{e},{l}\n")))
        .collect();
    write_atomic(&bc_path, text.as_bytes())?;
    Ok(*losses.last().unwrap_or(&f64::NAN))
}

/// π_q's mean and per-dimension variance at each of `obs`'s states (row-major), `bc.samples`
/// draws each, the draws of state k seeded from (`seed`, k).
fn prior_moments(
    cfg: &RunConfig,
    prior: &dyn Prior,
    obs: &[f64],
    obs_dim: usize,
    seed: u64,
) -> Result<(Vec<f64>, Vec<f64>), TrainError> {
    let (mut mean, mut var) = (Vec::new(), Vec::new());
    for (k, o) in obs.chunks(obs_dim.max(1)).enumerate() {
        let m = prior
            .moments(
                o,
                cfg.bc.samples,
                seed ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
            )
            .map_err(RlError::from)?
            .ok_or_else(|| {
                TrainError::Build(
                    "bc.objective = \"kl\" fits the prior's moments, and this prior gives none \
                     (cep::Prior::moments); set bc.objective = \"mse\" to fit its actions"
                        .into(),
                )
            })?;
        mean.extend(m.mean);
        var.extend(m.variance);
    }
    Ok((mean, var))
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
