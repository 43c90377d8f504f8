//! The paper's reactive-motion benchmark (section "Reactive Motion Generation", tables "Results
//! for 3D/6D GoTo + Obstacle Avoidance Task"): for each environment, the same seeded random
//! start configurations are driven by RMP, APF and CEP at a fixed control rate for a fixed
//! time, and each episode is scored for success and collision.
//!
//! The protocol and the episodes are in [`episode`](crate::benchmark::episode); this module reads the
//! configs, runs every episode in parallel and writes the tables, episodes and pictures (the
//! train CLI dispatches `[reactive]` configs here).

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use files::atomic::{self, FileError};
use files::figure::PlotError;
use files::strict_config::{
    ConfigError, check_run_name, into_config, merge, parse_config, read_config,
};
use rayon::prelude::*;

use crate::RobotError;
use crate::benchmark::episode::{BenchConfig, run_episode, start_configuration};
use crate::benchmark::scene::{ControllerKind, EpisodeOutcome, Failure, Scene, Task};
use arm::kinematics::Arm;

/// Why a benchmark run stopped.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The run directory exists already (runs never overwrite).
    #[error("run directory {0} already exists; runs never overwrite each other")]
    Clash(PathBuf),
    /// Writing an output failed.
    #[error(transparent)]
    File(#[from] FileError),
    /// An episode could not run.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// A picture could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Pixel size of the episode pictures.
pub use crate::benchmark::picture::PICTURE_SIZE;

/// A benchmark config with its environments read.
#[derive(Debug, Clone, PartialEq)]
pub struct Bench {
    /// The config.
    pub cfg: BenchConfig,
    /// Its environments, in table order.
    pub environments: Vec<Scene>,
}

/// Whether a config text is a reactive benchmark (has a top-level `[reactive]` table).
pub fn is_reactive(text: &str) -> bool {
    files::strict_config::has_table(text, "reactive")
}

impl Bench {
    /// Parses and validates a benchmark config; environment files are read relative to `dir`,
    /// `stem` names the run unless `reactive.name` does, `overrides` (`--set`) apply first.
    /// A top-level `base = "other.toml"` (relative to `dir`) starts from that config: every
    /// key given here replaces the base's (tables merge key by key, arrays are replaced).
    pub fn from_toml(
        text: &str,
        stem: &str,
        dir: &Path,
        overrides: &[String],
        out_dir: Option<&Path>,
    ) -> Result<Self, ConfigError> {
        let template =
            toml::Value::try_from(BenchConfig::default()).expect("the default config serialises");
        let text = with_base(text, dir, 0)?;
        let mut cfg: BenchConfig =
            into_config(parse_config(&text, overrides, &template)?, "config")?;
        if cfg.reactive.name.is_empty() {
            cfg.reactive.name = stem.to_string();
        }
        if let Some(out) = out_dir {
            cfg.reactive.out_dir = out.to_path_buf();
        }
        validate(&cfg)?;
        let environments = cfg
            .reactive
            .environments
            .iter()
            .enumerate()
            .map(|(i, file)| {
                let key = format!("reactive.environments[{i}]");
                if !file.ends_with(".toml") {
                    return Scene::builtin(file).ok_or_else(|| {
                        ConfigError::new(
                            &key,
                            format!(
                                "`{file}` is not a built-in scene; accepted: {}, or a scene file \
                                 (a path ending in .toml, relative to this config)",
                                crate::benchmark::scene::SCENES.map(|(n, _)| n).join(", ")
                            ),
                        )
                    });
                }
                let path = dir.join(file);
                let text = fs::read_to_string(&path).map_err(|e| {
                    ConfigError::new(&key, format!("cannot read {}: {e}", path.display()))
                })?;
                Scene::parse(&text, &key).map_err(|e| {
                    ConfigError::new(e.key, format!("{}: {}", path.display(), e.reason))
                })
            })
            .collect::<Result<Vec<_>, ConfigError>>()?;
        Ok(Self { cfg, environments })
    }

    /// Reads and validates a benchmark config file.
    pub fn load(
        path: &Path,
        overrides: &[String],
        out_dir: Option<&Path>,
    ) -> Result<Self, ConfigError> {
        let text = read_config(path)?;
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("reactive");
        Self::from_toml(
            &text,
            stem,
            path.parent().unwrap_or(Path::new(".")),
            overrides,
            out_dir,
        )
    }
}

/// The config text with its `base` (if any) merged under it (see [`Bench::from_toml`]).
fn with_base(text: &str, dir: &Path, depth: usize) -> Result<String, ConfigError> {
    let mut doc: toml::Table =
        toml::from_str(text).map_err(|e| ConfigError::new("toml", e.to_string()))?;
    let Some(base) = doc.remove("base") else {
        return Ok(text.to_string());
    };
    let Some(file) = base.as_str() else {
        return Err(ConfigError::new("base", "must be a file name (a string)"));
    };
    if depth >= 4 {
        return Err(ConfigError::new(
            "base",
            format!("{file}: bases nest at most 4 deep (a cycle?)"),
        ));
    }
    let path = dir.join(file);
    let inner = read_config(&path)?;
    let inner = with_base(&inner, path.parent().unwrap_or(dir), depth + 1)
        .map_err(|e| ConfigError::new(format!("base ({file}): {}", e.key), e.reason))?;
    let mut merged: toml::Table =
        toml::from_str(&inner).map_err(|e| ConfigError::new("base", format!("{file}: {e}")))?;
    merge(&mut merged, doc);
    Ok(toml::to_string(&merged).expect("a merged table serialises"))
}

/// Checks every value of a benchmark config, naming the key and the accepted range.
pub fn validate(cfg: &BenchConfig) -> Result<(), ConfigError> {
    let r = &cfg.reactive;
    check_run_name("reactive.name", &r.name)?;
    let positive = |key: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(ConfigError::new(
                key,
                format!("{v} must be a finite number > 0"),
            ))
        }
    };
    if r.starts == 0 {
        return Err(ConfigError::new("reactive.starts", "must be at least 1"));
    }
    if !(r.rate_hz.is_finite() && r.rate_hz >= 500.0) {
        return Err(ConfigError::new(
            "reactive.rate_hz",
            format!(
                "{} must be at least 500 (the paper's control rate)",
                r.rate_hz
            ),
        ));
    }
    positive("reactive.duration_s", r.duration_s)?;
    positive("reactive.position_tolerance", r.position_tolerance)?;
    positive("reactive.orientation_tolerance", r.orientation_tolerance)?;
    positive("reactive.max_acceleration", r.max_acceleration)?;
    positive("reactive.link_radius", r.link_radius)?;
    if r.methods.is_empty() {
        return Err(ConfigError::new(
            "reactive.methods",
            "list at least one of \"rmp\", \"apf\", \"cep\", \"cep_exact\", \"cep_slow_approach\", \"cep_barrier\"",
        ));
    }
    if r.environments.is_empty() {
        return Err(ConfigError::new(
            "reactive.environments",
            "list at least one environment file",
        ));
    }
    let arm = Arm::kuka_lwr();
    for (key, v) in [
        ("start.home", &cfg.start.home),
        ("start.spread", &cfg.start.spread),
    ] {
        if v.len() != arm.dof() || v.iter().any(|x| !x.is_finite()) {
            return Err(ConfigError::new(
                key,
                format!(
                    "needs {} finite values (one per joint), got {v:?}",
                    arm.dof()
                ),
            ));
        }
    }
    if let Err(e) = arm.check_limits(&cfg.start.home) {
        return Err(ConfigError::new("start.home", e.to_string()));
    }
    if cfg.start.spread.iter().any(|s| *s < 0.0) {
        return Err(ConfigError::new("start.spread", "values must be >= 0"));
    }
    positive("slow_approach.rate", cfg.slow_approach.rate)?;
    positive("slow_approach.floor", cfg.slow_approach.floor)?;
    positive("cep.proposal_scale", cfg.cep.proposal_scale)?;
    positive("cep.regulariser_std", cfg.cep.regulariser_std)?;
    cep::Optimizer::new(cfg.cep.optimizer.clone())
        .map_err(|e| ConfigError::new("cep.optimizer", e.to_string()))?;
    Ok(())
}

/// Runs the whole benchmark into `<out_dir>/<name>__<stamp>/` (episodes in parallel over the
/// rayon pool; the results do not depend on the thread count) and returns the directory.
/// `on_episode` sees each finished episode.
pub fn run_bench(
    bench: &Bench,
    stamp: &str,
    on_episode: &(dyn Fn(&EpisodeOutcome) + Sync),
) -> Result<PathBuf, BenchError> {
    let cfg = &bench.cfg;
    let r = &cfg.reactive;
    let arm = Arm::kuka_lwr();
    // Every start first, so a bad environment fails before anything is written.
    let starts: Vec<Vec<Vec<f64>>> = bench
        .environments
        .iter()
        .map(|env| {
            (0..r.starts)
                .map(|k| start_configuration(&arm, &cfg.start, env, r.link_radius, r.seed, k))
                .collect()
        })
        .collect::<Result<_, _>>()?;
    let dir = new_run_dir(&r.out_dir, &r.name, stamp)?;
    let resolved = format!(
        "{}\n# Environments, as read:\n{}",
        toml::to_string_pretty(cfg).expect("the config serialises"),
        bench
            .environments
            .iter()
            .map(|e| {
                let body = toml::to_string_pretty(e).expect("an environment serialises");
                body.lines().map(|l| format!("# {l}\n")).collect::<String>()
            })
            .collect::<Vec<_>>()
            .join("#\n")
    );
    atomic::write(&dir.join("config.toml"), resolved.as_bytes())?;

    let jobs: Vec<(ControllerKind, usize, usize)> = r
        .methods
        .iter()
        .flat_map(|&m| {
            (0..bench.environments.len()).flat_map(move |e| (0..r.starts).map(move |k| (m, e, k)))
        })
        .collect();
    let episodes: Vec<EpisodeOutcome> = jobs
        .par_iter()
        .map(|&(m, e, k)| {
            let ep = run_episode(cfg, m, &bench.environments[e], e, k, &starts[e][k], None)?;
            on_episode(&ep);
            Ok(ep)
        })
        .collect::<Result<_, BenchError>>()?;

    atomic::write(
        &dir.join("episodes.csv"),
        episodes_csv(bench, &episodes).as_bytes(),
    )?;
    let (mut md, results_csv) = tables(bench, &episodes);
    let (failure_md, failure_csv) = failure_tables(bench, &episodes);
    md.push_str(&failure_md);
    atomic::write(&dir.join("results.md"), md.as_bytes())?;
    atomic::write(&dir.join("results.csv"), results_csv.as_bytes())?;
    atomic::write(&dir.join("failures.csv"), failure_csv.as_bytes())?;

    // One picture per environment: the first start under the paper's CEP if it ran, else under
    // the last method of the table.
    let pictures = dir.join("pictures");
    fs::create_dir(&pictures).map_err(io_error(&pictures))?;
    let method = if r.methods.contains(&ControllerKind::Cep) {
        ControllerKind::Cep
    } else {
        *r.methods.last().expect("validated: at least one method")
    };
    bench
        .environments
        .par_iter()
        .enumerate()
        .map(|(e, env)| {
            let mut trace = Vec::new();
            let every = (r.rate_hz / 10.0).round().max(1.0) as usize;
            let ep = run_episode(
                cfg,
                method,
                env,
                e,
                0,
                &starts[e][0],
                Some((&mut trace, every)),
            )?;
            let file = pictures.join(format!("{}.png", slug(&env.name)));
            super::picture::arm_episode_png(
                &file,
                env,
                r.task,
                method,
                &ep,
                &trace,
                r.link_radius,
            )?;
            Ok::<(), BenchError>(())
        })
        .collect::<Result<Vec<()>, BenchError>>()?;
    Ok(dir)
}

/// episodes.csv: one row per method × environment × start.
fn episodes_csv(bench: &Bench, episodes: &[EpisodeOutcome]) -> String {
    let mut csv = String::from(
        "method,environment,start,success,collided,position_error,orientation_error,min_clearance,\
         final_clearance,final_speed,closed,turned,path,cause,decision_us\n",
    );
    for ep in episodes {
        let m = &ep.motion;
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            ep.method.key(),
            bench.environments[ep.environment].name,
            ep.start,
            u8::from(ep.success),
            u8::from(ep.collided),
            ep.position_error,
            ep.orientation_error,
            ep.min_clearance,
            m.clearance,
            m.speed,
            m.closed,
            m.turned,
            m.path,
            ep.cause.map_or("", |c| c.key()),
            ep.decision_seconds * 1e6
        );
    }
    csv
}

/// Creates the run directory `<out_dir>/<name>__<stamp>` (and `out_dir`); an existing one is
/// [`BenchError::Clash`]: runs never overwrite each other.
pub fn new_run_dir(out_dir: &Path, name: &str, stamp: &str) -> Result<PathBuf, BenchError> {
    let dir = out_dir.join(format!("{name}__{stamp}"));
    fs::create_dir_all(out_dir).map_err(io_error(out_dir))?;
    if dir.exists() {
        return Err(BenchError::Clash(dir));
    }
    fs::create_dir(&dir).map_err(io_error(&dir))?;
    Ok(dir)
}

/// An I/O error on `path` as a [`BenchError`].
pub(crate) fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> BenchError + use<> {
    let path = path.to_path_buf();
    move |source| BenchError::File(FileError { path, source })
}

/// A file name from an environment name ("Cage I" → "cage_i").
pub fn slug(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect()
}

/// results.md (the paper's table layout plus errors and decision times) and results.csv.
fn tables(bench: &Bench, episodes: &[EpisodeOutcome]) -> (String, String) {
    let r = &bench.cfg.reactive;
    let envs = &bench.environments;
    let of = |m: ControllerKind, e: usize| {
        episodes
            .iter()
            .filter(move |x| x.method == m && x.environment == e)
    };
    let task = match r.task {
        Task::Position => "3D",
        Task::Pose => "6D",
    };
    let mut md = String::new();
    let _ = writeln!(md, "# Results for {task} GoTo + Obstacle Avoidance Task\n");
    let _ = writeln!(
        md,
        "{} starts per environment (seed {}), {} Hz for {} s; success: no collision and the flange \
         within {} m{} at the end; collide: any link capsule (radius {} m) intersecting an \
         obstacle at any step.\n",
        r.starts,
        r.seed,
        r.rate_hz,
        r.duration_s,
        r.position_tolerance,
        if r.task == Task::Pose {
            format!(" and {} rad", r.orientation_tolerance)
        } else {
            String::new()
        },
        r.link_radius
    );
    let mut header = String::from("| Methods |");
    let mut rule = String::from("|---|");
    for env in envs {
        let _ = write!(header, " {} Success | {} Collide |", env.name, env.name);
        rule.push_str("---|---|");
    }
    let _ = writeln!(md, "{header}\n{rule}");
    let mut csv = String::from(
        "method,environment,starts,success,collide,mean_position_error,mean_orientation_error,mean_decision_us\n",
    );
    let mut detail = String::from(
        "\n| Method | Environment | mean final position error [m] | mean final orientation error [rad] | least clearance [m] | decision [µs] | rate [Hz] |\n|---|---|---|---|---|---|---|\n",
    );
    for &m in &r.methods {
        let _ = write!(md, "| {} |", m.title());
        for (e, env) in envs.iter().enumerate() {
            let eps: Vec<&EpisodeOutcome> = of(m, e).collect();
            let n = eps.len();
            let succ = eps.iter().filter(|x| x.success).count();
            let coll = eps.iter().filter(|x| x.collided).count();
            let mean = |f: &dyn Fn(&EpisodeOutcome) -> f64| {
                eps.iter().map(|x| f(x)).sum::<f64>() / n.max(1) as f64
            };
            let pos = mean(&|x| x.position_error);
            let ori = mean(&|x| x.orientation_error);
            let dec = mean(&|x| x.decision_seconds);
            let least = eps
                .iter()
                .map(|x| x.min_clearance)
                .fold(f64::INFINITY, f64::min);
            let _ = write!(md, " {succ}/{n} | {coll}/{n} |");
            let _ = writeln!(
                csv,
                "{},{},{n},{succ},{coll},{pos},{ori},{}",
                m.key(),
                env.name,
                dec * 1e6
            );
            let _ = writeln!(
                detail,
                "| {} | {} | {pos:.4} | {ori:.4} | {least:.4} | {:.0} | {:.0} |",
                m.title(),
                env.name,
                dec * 1e6,
                1.0 / dec
            );
        }
        md.push('\n');
    }
    md.push_str(&detail);
    (md, csv)
}

/// The failures by cause ([`Failure`]) per method and environment: a markdown section for
/// results.md and failures.csv.
pub fn failure_tables(bench: &Bench, episodes: &[EpisodeOutcome]) -> (String, String) {
    use crate::benchmark::scene::{
        CLOSING_ANGLE, CLOSING_DISTANCE, MOVING_PATH, STALL_SPEED, WINDOW_S,
    };
    let r = &bench.cfg.reactive;
    let mut md = format!(
        "\n## Failures by cause\n\nEvery failed episode, by the first cause that holds: collided; \
         position reached but not the orientation; **stall** — stopped (flange speed < {STALL_SPEED} \
         m/s at the end) with a link axis within the obstacle rule's γ = {} m of an obstacle; \
         **closing** — the position error fell ≥ {CLOSING_DISTANCE} m (or the orientation error \
         ≥ {CLOSING_ANGLE} rad) over the last {WINDOW_S} s; **oscillating** — not closing but \
         moving (flange path ≥ {MOVING_PATH} m over those {WINDOW_S} s); **stopped** elsewhere \
         (not moving, every link beyond γ).\n\n| Method | Environment | failed |",
        bench.cfg.cep.obstacle.gamma
    );
    let mut csv = String::from("method,environment,failed");
    for c in Failure::ALL {
        let _ = write!(md, " {} |", c.key());
        let _ = write!(csv, ",{}", c.key());
    }
    md.push_str("\n|---|---|---|");
    md.push_str(&"---|".repeat(Failure::ALL.len()));
    md.push('\n');
    csv.push('\n');
    for &m in &r.methods {
        for (e, env) in bench.environments.iter().enumerate() {
            let causes: Vec<Failure> = episodes
                .iter()
                .filter(|x| x.method == m && x.environment == e)
                .filter_map(|x| x.cause)
                .collect();
            let _ = write!(md, "| {} | {} | {} |", m.title(), env.name, causes.len());
            let _ = write!(csv, "{},{},{}", m.key(), env.name, causes.len());
            for c in Failure::ALL {
                let k = causes.iter().filter(|x| **x == c).count();
                let _ = write!(md, " {k} |");
                let _ = write!(csv, ",{k}");
            }
            md.push('\n');
            csv.push('\n');
        }
    }
    (md, csv)
}
