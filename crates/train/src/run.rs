//! Running one experiment into its run directory: the resolved config, metrics.csv (one row per
//! fit, flushed), checkpoints every k fits (written to a temporary file, then renamed), and
//! summary.json at the end.

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use cep::PuckHitPrior;
use env::{Env, PuckHit};
use rl::{Composed, FitMetrics, Method, Ppo, roll_out};
use serde::Serialize;

use crate::config::RunConfig;

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The run directory exists already (runs never overwrite).
    #[error("run directory {0} already exists; runs never overwrite each other")]
    Clash(PathBuf),
    /// Reading or writing an output failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// The learner stopped.
    #[error(transparent)]
    Rl(#[from] rl::RlError),
    /// The config was rejected when building the run.
    #[error("{0}")]
    Build(String),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> TrainError + '_ {
    move |source| TrainError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The columns of metrics.csv, in order (CleanRL's names for the shared quantities live in the
/// TensorBoard tags; the CSV keeps the field names).
pub const CSV_COLUMNS: [&str; 23] = [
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
];

fn csv_row(m: &FitMetrics, bc_loss: f64, wall: f64) -> String {
    let v = [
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
    ];
    v.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",")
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
    let tmp = path.with_extension("tmp");
    let mut f = File::create(&tmp).map_err(io(&tmp))?;
    f.write_all(bytes).map_err(io(&tmp))?;
    f.sync_all().map_err(io(&tmp))?;
    fs::rename(&tmp, path).map_err(io(path))
}

/// Runs `cfg` into `out_dir/<name>__seed<k>__<timestamp>/` and returns that directory.
/// `on_fit` sees each fit's metrics (the CLI prints progress with it).
pub fn run(
    cfg: &RunConfig,
    stamp: &str,
    mut on_fit: impl FnMut(&FitMetrics),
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
    let mut csv = File::create(&csv_path).map_err(io(&csv_path))?;
    writeln!(csv, "{}", CSV_COLUMNS.join(",")).map_err(io(&csv_path))?;
    let ckpt_dir = dir.join("checkpoints");
    fs::create_dir(&ckpt_dir).map_err(io(&ckpt_dir))?;

    let start = Instant::now();
    let seed = cfg.run.seed;
    let prior =
        || PuckHitPrior::new(cfg.prior.clone()).map_err(|e| TrainError::Build(e.to_string()));
    let make_env = |i: u64| {
        PuckHit::new(cfg.env.clone(), seed.wrapping_add(i))
            .map_err(|e| TrainError::Build(e.to_string()))
    };
    let mut history: Vec<FitMetrics> = Vec::new();

    if cfg.method == Method::Prior {
        // Evaluation only: each "fit" is num_envs episodes of the prior.
        let prior = prior()?;
        let mut env = make_env(0)?;
        let mut steps = 0;
        for fit in 0..cfg.run.fits {
            let t = Instant::now();
            let seed0 = seed
                .wrapping_mul(1_000_003)
                .wrapping_add((fit * cfg.ppo.num_envs) as u64);
            let r = roll_out(
                &mut env,
                |obs| {
                    prior
                        .optimum(obs, seed)
                        .expect("finite observation")
                        .action
                        .to_vec()
                },
                cfg.ppo.num_envs,
                seed0,
            );
            steps += r.obs.len() / env.observation_space().dim();
            let m = FitMetrics {
                fit,
                env_steps: steps,
                episodes: r.metrics.episodes,
                episodic_return: r.metrics.episodic_return,
                collisions_per_episode: r.metrics.collisions_per_episode,
                final_distance: r.metrics.final_distance,
                steps_per_second: (r.obs.len() / 18) as f64 / t.elapsed().as_secs_f64(),
                ..nan_metrics()
            };
            writeln!(
                csv,
                "{}",
                csv_row(&m, f64::NAN, start.elapsed().as_secs_f64())
            )
            .map_err(io(&csv_path))?;
            csv.flush().map_err(io(&csv_path))?;
            on_fit(&m);
            history.push(m);
        }
    } else {
        let mut ppo_cfg = cfg.ppo.clone();
        if cfg.method == Method::ResidualPpo {
            ppo_cfg.actor_out_gain = 0.0; // the residual starts at exactly the prior's action
        }
        let envs = (0..ppo_cfg.num_envs as u64)
            .map(|i| {
                let p = if cfg.method.uses_prior() {
                    Some(prior()?)
                } else {
                    None
                };
                Ok(Composed::new(make_env(i)?, cfg.method, p, seed))
            })
            .collect::<Result<Vec<_>, TrainError>>()?;
        let mut ppo = Ppo::new(envs, ppo_cfg, seed)?;
        let mut bc_loss = f64::NAN;
        if cfg.method == Method::BcPpo {
            let prior = prior()?;
            let mut env = make_env(10_000)?;
            let data = roll_out(
                &mut env,
                |obs| {
                    prior
                        .optimum(obs, seed)
                        .expect("finite observation")
                        .action
                        .to_vec()
                },
                cfg.bc.episodes,
                seed.wrapping_add(20_000),
            );
            let losses = ppo.clone_policy(&data.obs, &data.actions, &cfg.bc, seed)?;
            let bc_path = dir.join("bc_loss.csv");
            let text: String = std::iter::once("epoch,loss\n".to_string())
                .chain(losses.iter().enumerate().map(|(e, l)| format!("{e},{l}\n")))
                .collect();
            fs::write(&bc_path, text).map_err(io(&bc_path))?;
            bc_loss = *losses.last().unwrap_or(&f64::NAN);
        }
        for fit in 0..cfg.run.fits {
            let m = ppo.fit()?;
            writeln!(
                csv,
                "{}",
                csv_row(
                    &m,
                    if fit == 0 { bc_loss } else { f64::NAN },
                    start.elapsed().as_secs_f64()
                )
            )
            .map_err(io(&csv_path))?;
            csv.flush().map_err(io(&csv_path))?;
            on_fit(&m);
            history.push(m);
            let last = fit + 1 == cfg.run.fits;
            let due = cfg.run.checkpoint_every > 0 && (fit + 1) % cfg.run.checkpoint_every == 0;
            if last || due {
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
        }
    }

    let last = history.last().cloned().unwrap_or_default();
    let wall = start.elapsed().as_secs_f64();
    let summary = Summary {
        name: cfg.run.name.clone(),
        seed,
        method: cfg.method,
        fits: history.len(),
        env_steps: last.env_steps,
        final_return: last.episodic_return,
        final_collisions_per_episode: last.collisions_per_episode,
        final_distance: last.final_distance,
        total_collisions: history
            .iter()
            .map(|m| m.collisions_per_episode * m.episodes as f64)
            .sum(),
        wall_seconds: wall,
        steps_per_second: last.env_steps as f64 / wall,
    };
    let json = serde_json::to_string_pretty(&summary).expect("the summary serialises");
    write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    Ok(dir)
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
    let mut files: Vec<PathBuf> = fs::read_dir(dir)
        .map_err(io(dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ckpt"))
        .collect();
    files.sort();
    let excess = files.len().saturating_sub(keep);
    for f in &files[..excess] {
        fs::remove_file(f).map_err(io(f))?;
    }
    Ok(())
}
