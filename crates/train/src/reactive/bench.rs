//! The paper's reactive-motion benchmark (section "Reactive Motion Generation", tables "Results
//! for 3D/6D GoTo + Obstacle Avoidance Task"): for each environment, the same seeded random
//! start configurations are driven by RMP, APF and CEP at a fixed control rate for a fixed
//! time, and each episode is scored for success and collision.
//!
//! Protocol (also in docs/reactive.md):
//! - Starts: `reactive.starts` configurations per environment, joint k drawn uniformly in
//!   `start.home[k] ± start.spread[k]` (clamped 0.3 rad inside the limits) from an RNG seeded by
//!   (`reactive.seed`, start index); a draw is redrawn while any capsule is within
//!   `start.min_clearance` of an obstacle or the flange within `start.min_target_distance` of
//!   the target. Every method sees the same starts.
//! - Simulation: q̈ from the controller, saturated at ±`reactive.max_acceleration` for every
//!   method, integrated by semi-implicit Euler at `reactive.rate_hz` for `reactive.duration_s`;
//!   a joint reaching its hard stop is clamped there and its velocity zeroed.
//! - Collision: any link capsule intersects an obstacle at any step. Success: no collision and,
//!   at the last step, the flange within `reactive.position_tolerance` of the target position
//!   (and, for the 6-D task, within `reactive.orientation_tolerance` of its orientation).

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use env::kinematics::Arm;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::scene::{Controller, EpisodeOutcome, Scene, Task};
use super::{Apf, Kinematics, ReactiveCep, Rmp, clearance, goal_errors};
use crate::config::{ConfigError, check_run_name, into_config, parse_config, read_config};
use crate::error::TrainError;
use crate::run::write_atomic;

/// `[reactive]`: the protocol.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReactiveSection {
    /// Name of the run directory (default: the config file's stem).
    pub name: String,
    /// `position` (3-D) or `pose` (6-D) (default: position).
    pub task: Task,
    /// Start configurations per environment (default: 100, the paper's).
    pub starts: usize,
    /// Seed of the start configurations (default: 0).
    pub seed: u64,
    /// Control rate, Hz, at least 500 (default: 500, the paper's minimum).
    pub rate_hz: f64,
    /// Episode length, s (default: 10).
    pub duration_s: f64,
    /// Success radius around the target position, m (default: 0.05).
    pub position_tolerance: f64,
    /// Success angle around the target orientation (pose task), rad (default: 0.1).
    pub orientation_tolerance: f64,
    /// Joint accelerations are saturated at ± this for every method, rad/s² (default: 50).
    pub max_acceleration: f64,
    /// Radius of the link capsules, m (default: 0.06).
    pub link_radius: f64,
    /// Methods, in table order (default: rmp, apf, cep, the paper's order).
    pub methods: Vec<Controller>,
    /// Environment files, relative to this config's folder, in table order.
    pub environments: Vec<String>,
    /// Parent folder of the run directory (default: "runs").
    pub out_dir: PathBuf,
}

impl Default for ReactiveSection {
    fn default() -> Self {
        Self {
            name: String::new(),
            task: Task::Position,
            starts: 100,
            seed: 0,
            rate_hz: 500.0,
            duration_s: 10.0,
            position_tolerance: 0.05,
            orientation_tolerance: 0.1,
            max_acceleration: 50.0,
            link_radius: 0.06,
            methods: vec![Controller::Rmp, Controller::Apf, Controller::Cep],
            environments: Vec::new(),
            out_dir: PathBuf::from("runs"),
        }
    }
}

/// `[start]`: the region the start configurations are drawn from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StartRegion {
    /// Centre configuration, rad (default: the arm folded back on the robot's right).
    pub home: Vec<f64>,
    /// Half-width of the uniform draw per joint, rad (default: 0.4 each).
    pub spread: Vec<f64>,
    /// Least capsule–obstacle gap at the start, m (default: 0.05).
    pub min_clearance: f64,
    /// Least flange–target distance at the start, m (default: 0.4).
    pub min_target_distance: f64,
}

impl Default for StartRegion {
    fn default() -> Self {
        Self {
            home: vec![-0.8, 0.6, 0.0, -1.4, 0.0, 0.6, 0.0],
            spread: vec![0.4; 7],
            min_clearance: 0.05,
            min_target_distance: 0.4,
        }
    }
}

/// A whole benchmark config (reactive_3d.toml, reactive_6d.toml).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BenchConfig {
    /// `[reactive]`.
    pub reactive: ReactiveSection,
    /// `[start]`.
    pub start: StartRegion,
    /// `[cep]`.
    pub cep: ReactiveCep,
    /// `[apf]`.
    pub apf: Apf,
    /// `[rmp]`.
    pub rmp: Rmp,
}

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
    crate::config::has_table(text, "reactive")
}

impl Bench {
    /// Parses and validates a benchmark config; environment files are read relative to `dir`,
    /// `stem` names the run unless `reactive.name` does, `overrides` (`--set`) apply first.
    pub fn from_toml(
        text: &str,
        stem: &str,
        dir: &Path,
        overrides: &[String],
        out_dir: Option<&Path>,
    ) -> Result<Self, ConfigError> {
        let template =
            toml::Value::try_from(BenchConfig::default()).expect("the default config serialises");
        let mut cfg: BenchConfig =
            into_config(parse_config(text, overrides, &template)?, "config")?;
        if cfg.reactive.name.is_empty() {
            cfg.reactive.name = stem.to_string();
        }
        if let Some(out) = out_dir {
            cfg.reactive.out_dir = out.to_path_buf();
        }
        cfg.validate()?;
        let environments = cfg
            .reactive
            .environments
            .iter()
            .enumerate()
            .map(|(i, file)| {
                let key = format!("reactive.environments[{i}]");
                let path = dir.join(file);
                let text = fs::read_to_string(&path).map_err(|e| {
                    ConfigError::new(&key, format!("cannot read {}: {e}", path.display()))
                })?;
                let env: Scene = toml::from_str(&text).map_err(|e| {
                    ConfigError::new(&key, format!("{}: {}", path.display(), e.message()))
                })?;
                env.validate(&key)?;
                Ok(env)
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

impl BenchConfig {
    /// Checks every value, naming the key and the accepted range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let r = &self.reactive;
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
                "list at least one of \"rmp\", \"apf\", \"cep\"",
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
            ("start.home", &self.start.home),
            ("start.spread", &self.start.spread),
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
        if let Err(e) = arm.check_limits(&self.start.home) {
            return Err(ConfigError::new("start.home", e.to_string()));
        }
        if self.start.spread.iter().any(|s| *s < 0.0) {
            return Err(ConfigError::new("start.spread", "values must be >= 0"));
        }
        positive("cep.proposal_scale", self.cep.proposal_scale)?;
        positive("cep.regulariser_std", self.cep.regulariser_std)?;
        cep::Optimizer::new(self.cep.optimizer.clone())
            .map_err(|e| ConfigError::new("cep.optimizer", e.to_string()))?;
        Ok(())
    }
}

/// Start configuration `k` of an environment (see the module docs).
pub fn start_configuration(
    arm: &Arm,
    region: &StartRegion,
    env: &Scene,
    link_radius: f64,
    seed: u64,
    k: usize,
) -> Result<Vec<f64>, TrainError> {
    let mut rng = StdRng::seed_from_u64(seed ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    for _ in 0..10_000 {
        let q: Vec<f64> = (0..arm.dof())
            .map(|i| {
                let lim = arm.joints[i].limit - 0.3;
                let v = region.home[i] + region.spread[i] * rng.random_range(-1.0..=1.0);
                v.clamp(-lim, lim)
            })
            .collect();
        let kin = Kinematics::new(arm, &q);
        let far = (kin.flange() - nalgebra::Vector3::from(env.target)).norm()
            >= region.min_target_distance;
        if far && clearance(arm, &q, &env.obstacles, link_radius) >= region.min_clearance {
            return Ok(q);
        }
    }
    Err(TrainError::Build(format!(
        "environment `{}`: no start in 10 000 draws is clear of the obstacles and far enough \
         from the target; widen [start] or move the obstacles",
        env.name
    )))
}

/// Runs one episode; `trace` receives q every `trace_every` steps (and the last).
#[allow(clippy::too_many_arguments)]
pub fn run_episode(
    cfg: &BenchConfig,
    method: Controller,
    env: &Scene,
    env_index: usize,
    start: usize,
    q0: &[f64],
    mut trace: Option<(&mut Vec<Vec<f64>>, usize)>,
) -> Result<EpisodeOutcome, TrainError> {
    let arm = Arm::kuka_lwr();
    let r = &cfg.reactive;
    let goal = env.goal(r.task);
    let dt = 1.0 / r.rate_hz;
    let steps = (r.duration_s * r.rate_hz).round() as usize;
    let (mut q, mut qd) = (q0.to_vec(), vec![0.0; arm.dof()]);
    let mut collided = false;
    let mut min_clearance = f64::INFINITY;
    let mut decide = 0.0;
    for step in 0..steps {
        if let Some((t, every)) = trace.as_mut()
            && step % *every == 0
        {
            t.push(q.clone());
        }
        let t0 = Instant::now();
        let qdd = match method {
            Controller::Cep => {
                cfg.cep
                    .action(&arm, &q, &qd, &goal, &env.obstacles, r.link_radius, r.seed)?
            }
            Controller::Apf => cfg
                .apf
                .action(&arm, &q, &qd, &goal, &env.obstacles, r.link_radius),
            Controller::Rmp => cfg
                .rmp
                .action(&arm, &q, &qd, &goal, &env.obstacles, r.link_radius),
        };
        decide += t0.elapsed().as_secs_f64();
        for i in 0..arm.dof() {
            let a = if qdd[i].is_finite() { qdd[i] } else { 0.0 };
            qd[i] += a.clamp(-r.max_acceleration, r.max_acceleration) * dt;
            q[i] += qd[i] * dt;
            let limit = arm.joints[i].limit;
            if q[i].abs() > limit {
                q[i] = q[i].clamp(-limit, limit);
                qd[i] = 0.0;
            }
        }
        let c = clearance(&arm, &q, &env.obstacles, r.link_radius);
        min_clearance = min_clearance.min(c);
        collided |= c < 0.0;
    }
    if let Some((t, _)) = trace {
        t.push(q.clone());
    }
    let (position_error, orientation_error) = goal_errors(&Kinematics::new(&arm, &q), &goal);
    let reached = position_error <= r.position_tolerance
        && (r.task == Task::Position || orientation_error <= r.orientation_tolerance);
    Ok(EpisodeOutcome {
        method,
        environment: env_index,
        start,
        success: reached && !collided,
        collided,
        position_error,
        orientation_error,
        min_clearance,
        decision_seconds: decide / steps.max(1) as f64,
    })
}

/// Runs the whole benchmark into `<out_dir>/<name>__<stamp>/` (episodes in parallel over the
/// rayon pool; the results do not depend on the thread count) and returns the directory.
/// `on_episode` sees each finished episode.
pub fn run_bench(
    bench: &Bench,
    stamp: &str,
    on_episode: &(dyn Fn(&EpisodeOutcome) + Sync),
) -> Result<PathBuf, TrainError> {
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
    let dir = r.out_dir.join(format!("{}__{stamp}", r.name));
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| TrainError::Io { path, source }
    };
    fs::create_dir_all(&r.out_dir).map_err(io(&r.out_dir))?;
    if dir.exists() {
        return Err(TrainError::Clash(dir));
    }
    fs::create_dir(&dir).map_err(io(&dir))?;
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
    write_atomic(&dir.join("config.toml"), resolved.as_bytes())?;

    let jobs: Vec<(Controller, usize, usize)> = r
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
        .collect::<Result<_, TrainError>>()?;

    let mut csv = String::from(
        "method,environment,start,success,collided,position_error,orientation_error,min_clearance,decision_us\n",
    );
    for ep in &episodes {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{}",
            ep.method.key(),
            bench.environments[ep.environment].name,
            ep.start,
            u8::from(ep.success),
            u8::from(ep.collided),
            ep.position_error,
            ep.orientation_error,
            ep.min_clearance,
            ep.decision_seconds * 1e6
        );
    }
    write_atomic(&dir.join("episodes.csv"), csv.as_bytes())?;
    let (md, results_csv) = tables(bench, &episodes);
    write_atomic(&dir.join("results.md"), md.as_bytes())?;
    write_atomic(&dir.join("results.csv"), results_csv.as_bytes())?;

    // One picture per environment: the first start under the last method of the table (CEP in
    // the shipped configs).
    let pictures = dir.join("pictures");
    fs::create_dir(&pictures).map_err(io(&pictures))?;
    let method = *r.methods.last().expect("validated: at least one method");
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
            super::picture::episode_png(&file, env, r.task, method, &ep, &trace, r.link_radius)
        })
        .collect::<Result<Vec<()>, TrainError>>()?;
    Ok(dir)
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
    let of = |m: Controller, e: usize| {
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
