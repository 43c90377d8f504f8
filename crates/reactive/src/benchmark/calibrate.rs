//! Calibration of the benchmark's scenes on the baselines (docs/reactive.md, "Calibrated
//! scenes"): for each environment, every member of a grid over its [`Family`]'s two parameters
//! is run with RMP and APF (never CEP) from `calibration.starts` starts of a seed of its own, and
//! the member whose two success rates are closest to the paper's 3-D table is chosen. Closest:
//! the least Euclidean distance, in percentage points, between (RMP %, APF %) and the paper's
//! pair; ties go to the member listed first (the grid's keys in alphabetical order, the first
//! varying slowest, each over its values as listed).
//!
//! `train --config reactive_calibration.toml` writes `<out_dir>/<name>__<stamp>/`: config.toml
//! (what ran), candidates.csv (every member's rates and distance), calibration.md, and
//! `scenes/<environment>.toml`, the chosen members as scene files (configs/reactive/calibrated/
//! holds the committed ones). Everything is computed before the directory is created.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use files::atomic;
use files::strict_config::{ConfigError, check_run_name, into_config, parse_config};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::RobotError;
use crate::benchmark::bench::{Bench, BenchError, io_error, new_run_dir, slug};
use crate::benchmark::episode::{run_episode, start_configuration};
use crate::benchmark::scene::{ControllerKind, Scene};
use arm::family::Family;
use arm::kinematics::Arm;

/// The baselines the scenes are calibrated on, in table order; CEP is never run here.
pub const CALIBRATION_METHODS: [ControllerKind; 2] = [ControllerKind::Rmp, ControllerKind::Apf];

/// `[calibration]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CalibrationSection {
    /// Name of the run directory (default: the config file's stem).
    pub name: String,
    /// The benchmark config (relative to this file) whose protocol, start region and baseline
    /// gains the candidates run under; its own environments are not used.
    pub benchmark: String,
    /// Calibration starts per candidate (default: 30).
    pub starts: usize,
    /// Their seed; not the measurement's (default: 1).
    pub seed: u64,
    /// The paper's RMP success rates, %, one per environment (3-D table).
    pub paper_rmp: Vec<f64>,
    /// The paper's APF success rates, %.
    pub paper_apf: Vec<f64>,
    /// One grid per environment, in table order.
    pub environment: Vec<FamilyGrid>,
    /// Parent folder of the run directory (default: "runs").
    pub out_dir: PathBuf,
}

impl Default for CalibrationSection {
    fn default() -> Self {
        Self {
            name: String::new(),
            benchmark: String::new(),
            starts: 30,
            seed: 1,
            paper_rmp: Vec::new(),
            paper_apf: Vec::new(),
            environment: Vec::new(),
            out_dir: PathBuf::from("runs"),
        }
    }
}

/// One environment's family and the values of its parameters to try.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FamilyGrid {
    /// Name in tables ("Cross").
    pub name: String,
    /// Target flange position, m.
    pub target: [f64; 3],
    /// Target orientation for the pose task (roll, pitch, yaw), rad.
    pub target_rpy: [f64; 3],
    /// The family's kind (`one_sphere`, `three_spheres`, `cross`, `double_cross`, `cage_i`,
    /// `cage_ii`).
    pub kind: String,
    /// Each parameter of the family with the values to try (the grid is their product).
    pub grid: BTreeMap<String, Vec<f64>>,
}

/// A calibration config file (`[calibration]` only).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CalibrationConfig {
    /// `[calibration]`.
    pub calibration: CalibrationSection,
}

/// A calibration with its benchmark and every candidate scene built.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The config.
    pub cfg: CalibrationConfig,
    /// The benchmark the candidates run under (starts, seed and methods set from
    /// `[calibration]`).
    pub bench: Bench,
    /// Per environment, its candidate scenes in grid order.
    pub candidates: Vec<Vec<Scene>>,
}

/// One candidate's result.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateResult {
    /// Environment index.
    pub environment: usize,
    /// The candidate's scene.
    pub scene: Scene,
    /// Successes of RMP and APF (in [`CALIBRATION_METHODS`] order) out of `starts`; `None`
    /// when no start clears the member's obstacles (it is never chosen).
    pub successes: Option<[usize; 2]>,
    /// Collisions of RMP and APF.
    pub collisions: [usize; 2],
    /// Distance to the paper's pair, percentage points (+∞ without starts).
    pub distance: f64,
}

/// Whether a config text is a calibration (has a top-level `[calibration]` table).
pub fn is_calibration(text: &str) -> bool {
    files::strict_config::has_table(text, "calibration")
}

/// The family member of `kind` with parameters `values`; an unknown or missing parameter is an
/// error under `key`.
fn family_of(kind: &str, values: &[(String, f64)], key: &str) -> Result<Family, ConfigError> {
    let mut table = toml::Table::new();
    table.insert("kind".into(), toml::Value::String(kind.to_string()));
    for (k, v) in values {
        table.insert(k.clone(), toml::Value::Float(*v));
    }
    toml::Value::Table(table)
        .try_into::<Family>()
        .map_err(|e| ConfigError::new(key, e.message().to_string()))
}

impl Calibration {
    /// Reads a calibration config; the benchmark is read relative to its folder.
    pub fn load(
        path: &Path,
        overrides: &[String],
        out: Option<&Path>,
    ) -> Result<Self, ConfigError> {
        let text = files::strict_config::read_config(path)?;
        let template = toml::Value::try_from(CalibrationConfig::default())
            .expect("the default config serialises");
        let mut cfg: CalibrationConfig =
            into_config(parse_config(&text, overrides, &template)?, "config")?;
        let c = &mut cfg.calibration;
        if c.name.is_empty() {
            c.name = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("calibration")
                .to_string();
        }
        if let Some(out) = out {
            c.out_dir = out.to_path_buf();
        }
        check_run_name("calibration.name", &c.name)?;
        if c.starts == 0 {
            return Err(ConfigError::new("calibration.starts", "must be at least 1"));
        }
        if c.environment.is_empty() {
            return Err(ConfigError::new(
                "calibration.environment",
                "list at least one [[calibration.environment]]",
            ));
        }
        for (key, v) in [
            ("calibration.paper_rmp", &c.paper_rmp),
            ("calibration.paper_apf", &c.paper_apf),
        ] {
            if v.len() != c.environment.len() || v.iter().any(|x| !(0.0..=100.0).contains(x)) {
                return Err(ConfigError::new(
                    key,
                    format!(
                        "needs one success rate in [0, 100] % per environment ({}), got {v:?}",
                        c.environment.len()
                    ),
                ));
            }
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        let sets = vec![
            format!("reactive.starts={}", c.starts),
            format!("reactive.seed={}", c.seed),
            "reactive.methods=[\"rmp\", \"apf\"]".to_string(),
        ];
        let bench = Bench::load(&dir.join(&c.benchmark), &sets, None).map_err(|e| {
            ConfigError::new("calibration.benchmark", format!("{}: {e}", c.benchmark))
        })?;
        let mut candidates = Vec::new();
        for (i, env) in c.environment.iter().enumerate() {
            let key = format!("calibration.environment[{i}]");
            if env.grid.is_empty() || env.grid.values().any(|v| v.is_empty()) {
                return Err(ConfigError::new(
                    format!("{key}.grid"),
                    "give every parameter of the family at least one value",
                ));
            }
            // The product of the grid's values, the first key varying slowest.
            let mut members: Vec<Vec<(String, f64)>> = vec![Vec::new()];
            for (k, values) in &env.grid {
                members = members
                    .into_iter()
                    .flat_map(|m| {
                        values.iter().map(move |v| {
                            let mut m = m.clone();
                            m.push((k.clone(), *v));
                            m
                        })
                    })
                    .collect();
            }
            let scenes = members
                .iter()
                .map(|m| {
                    let family = family_of(&env.kind, m, &format!("{key}.grid"))?;
                    Scene {
                        name: env.name.clone(),
                        target: env.target,
                        target_rpy: env.target_rpy,
                        obstacles: Vec::new(),
                        family: Some(family),
                    }
                    .resolve(&key)
                    .and_then(|s| s.validate(&key).map(|()| s))
                    .map_err(|e| ConfigError::new(e.key, e.reason))
                })
                .collect::<Result<Vec<_>, _>>()?;
            candidates.push(scenes);
        }
        Ok(Self {
            cfg,
            bench,
            candidates,
        })
    }

    /// Every candidate's APF and RMP rates (episodes in parallel over the rayon pool; the
    /// numbers do not depend on the thread count). `on_episode` is called once per episode.
    pub fn run(&self, on_episode: &(dyn Fn() + Sync)) -> Result<Vec<CandidateResult>, BenchError> {
        let cfg = &self.bench.cfg;
        let r = &cfg.reactive;
        let c = &self.cfg.calibration;
        let arm = Arm::kuka_lwr();
        let flat: Vec<(usize, &Scene)> = self
            .candidates
            .iter()
            .enumerate()
            .flat_map(|(e, s)| s.iter().map(move |x| (e, x)))
            .collect();
        let results = flat
            .par_iter()
            .map(|&(e, scene)| {
                let starts = match (0..r.starts)
                    .map(|k| start_configuration(&arm, &cfg.start, scene, r.link_radius, r.seed, k))
                    .collect::<Result<Vec<_>, _>>()
                {
                    Ok(s) => s,
                    // The member leaves no start region: it cannot be chosen.
                    Err(RobotError::NoStart(_)) => {
                        return Ok(CandidateResult {
                            environment: e,
                            scene: scene.clone(),
                            successes: None,
                            collisions: [0; 2],
                            distance: f64::INFINITY,
                        });
                    }
                    Err(e) => return Err(e.into()),
                };
                let mut successes = [0; 2];
                let mut collisions = [0; 2];
                for (m, &method) in CALIBRATION_METHODS.iter().enumerate() {
                    let eps = starts
                        .par_iter()
                        .enumerate()
                        .map(|(k, q0)| {
                            let ep = run_episode(cfg, method, scene, e, k, q0, None);
                            on_episode();
                            ep
                        })
                        .collect::<Result<Vec<_>, _>>()?;
                    successes[m] = eps.iter().filter(|x| x.success).count();
                    collisions[m] = eps.iter().filter(|x| x.collided).count();
                }
                let rate = |k: usize| 100.0 * successes[k] as f64 / r.starts as f64;
                let distance = (rate(0) - c.paper_rmp[e]).hypot(rate(1) - c.paper_apf[e]);
                Ok(CandidateResult {
                    environment: e,
                    scene: scene.clone(),
                    successes: Some(successes),
                    collisions,
                    distance,
                })
            })
            .collect::<Result<Vec<_>, BenchError>>()?;
        Ok(results)
    }

    /// Per environment, the index (into `results`) of the chosen candidate; an environment none
    /// of whose members has starts is an error.
    pub fn choose(&self, results: &[CandidateResult]) -> Result<Vec<usize>, BenchError> {
        (0..self.candidates.len())
            .map(|e| {
                let mut best: Option<usize> = None;
                for (i, x) in results.iter().enumerate() {
                    if x.environment == e
                        && x.successes.is_some()
                        && best.is_none_or(|b| x.distance < results[b].distance)
                    {
                        best = Some(i);
                    }
                }
                best.ok_or_else(|| {
                    BenchError::Robot(RobotError::NoStart(
                        self.cfg.calibration.environment[e].name.clone(),
                    ))
                })
            })
            .collect()
    }

    /// Runs the calibration and writes its directory (see the module docs); returns it.
    pub fn run_into(
        &self,
        stamp: &str,
        on_episode: &(dyn Fn() + Sync),
    ) -> Result<PathBuf, BenchError> {
        let results = self.run(on_episode)?;
        let chosen = self.choose(&results)?;
        let c = &self.cfg.calibration;
        let dir = new_run_dir(&c.out_dir, &c.name, stamp)?;
        let record = format!(
            "{}\n# The benchmark the candidates ran under, as read:\n{}",
            toml::to_string_pretty(&self.cfg).expect("the config serialises"),
            toml::to_string_pretty(&self.bench.cfg)
                .expect("the benchmark serialises")
                .lines()
                .map(|l| format!("# {l}\n"))
                .collect::<String>()
        );
        atomic::write(&dir.join("config.toml"), record.as_bytes())?;
        let (md, csv) = self.tables(&results, &chosen);
        atomic::write(&dir.join("calibration.md"), md.as_bytes())?;
        atomic::write(&dir.join("candidates.csv"), csv.as_bytes())?;
        let scenes = dir.join("scenes");
        fs::create_dir(&scenes).map_err(io_error(&scenes))?;
        for &i in &chosen {
            let x = &results[i];
            let text = scene_file(&x.scene, c, x);
            atomic::write(
                &scenes.join(format!("{}.toml", slug(&x.scene.name))),
                text.as_bytes(),
            )?;
        }
        Ok(dir)
    }

    /// calibration.md and candidates.csv.
    pub fn tables(&self, results: &[CandidateResult], chosen: &[usize]) -> (String, String) {
        let c = &self.cfg.calibration;
        let n = c.starts;
        let mut csv = String::from(
            "environment,kind,candidate,parameters,starts,rmp_success,apf_success,rmp_collide,apf_collide,distance,chosen\n",
        );
        let mut md = format!(
            "# Calibration of the scenes on the baselines\n\n{n} starts per candidate (seed {}), RMP \
             and APF only; chosen per environment: the member whose (RMP, APF) success rates are \
             closest, in Euclidean distance in percentage points, to the paper's 3-D table (ties: \
             the first listed). **Bold**: chosen.\n\n| Environment | Candidate | RMP success | APF \
             success | paper RMP / APF | distance [pp] |\n|---|---|---|---|---|---|\n",
            c.seed
        );
        let mut index = vec![0; self.candidates.len()];
        for (i, x) in results.iter().enumerate() {
            let e = x.environment;
            let family = x.scene.family.expect("candidates are family members");
            let params = family
                .parameters()
                .iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(" ");
            let is = chosen.contains(&i);
            let b = if is { "**" } else { "" };
            let head = format!("{},{},{},{params}", x.scene.name, family.kind(), index[e]);
            let paper = format!("{} / {}", c.paper_rmp[e], c.paper_apf[e]);
            match x.successes {
                Some([rmp, apf]) => {
                    let _ = writeln!(
                        csv,
                        "{head},{n},{rmp},{apf},{},{},{},{}",
                        x.collisions[0],
                        x.collisions[1],
                        x.distance,
                        u8::from(is)
                    );
                    let _ = writeln!(
                        md,
                        "| {b}{}{b} | {b}{params}{b} | {rmp}/{n} | {apf}/{n} | {paper} | {b}{:.1}{b} |",
                        x.scene.name, x.distance
                    );
                }
                None => {
                    let _ = writeln!(csv, "{head},0,,,,,inf,0");
                    let _ = writeln!(
                        md,
                        "| {} | {params} | no start clears it | | {paper} | |",
                        x.scene.name
                    );
                }
            }
            index[e] += 1;
        }
        (md, csv)
    }
}

/// A chosen member as a scene file.
fn scene_file(scene: &Scene, c: &CalibrationSection, x: &CandidateResult) -> String {
    let family = scene.family.expect("candidates are family members");
    let [rmp, apf] = x.successes.expect("a chosen member has starts");
    let mut text = format!(
        "# Reactive-motion environment \"{}\", calibrated on the baselines (docs/reactive.md,\n\
         # \"Calibrated scenes\"): the member of the {} family (crates/arm/src/family.rs) whose RMP\n\
         # and APF success rates on {} calibration starts (seed {}), {}/{} and {}/{}, are closest to the\n\
         # paper's {} % and {} % ({:.1} percentage points). Written by\n\
         #   cargo run --release -p train -- --config reactive_calibration.toml\n\n",
        scene.name,
        family.kind(),
        c.starts,
        c.seed,
        rmp,
        c.starts,
        apf,
        c.starts,
        c.paper_rmp[x.environment],
        c.paper_apf[x.environment],
        x.distance
    );
    let mut body = scene.clone();
    body.obstacles.clear();
    text.push_str(&toml::to_string(&body).expect("a scene serialises"));
    text
}
