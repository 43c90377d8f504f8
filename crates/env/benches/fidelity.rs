//! How faithfully PuckHit's iiwa follows its Cartesian velocity commands, next to the paper-style
//! PyBullet arm under the same commands (`crates/env/benches/anchors/bullet_iiwa_fidelity.py`).
//! `cargo bench -p env --bench fidelity [-- KEY=VALUE ...]`, KEY an `[env.iiwa]` key (e.g.
//! `max_joint_acceleration=100`), to measure another setting.
//!
//! Both arms start at rest at (-0.6, 0, 0.10), striker vertical, and get a command every 1/240 s:
//! - steps: 0.5 m/s along ±x, ±y, ±z and the xy diagonal for 100 steps; the fraction of the
//!   command realised (the striker's displacement over the step, along the command, over
//!   0.5 m/s) after 5, 10, 20 and 50 steps, the largest tool tilt, and the joint closest to its
//!   speed limit at step 50 (the one that binds);
//! - white noise: N(0, σ²) per axis per step, σ = 0.1, 0.3, 1 m/s, seeds 0–4 (the anchor's
//!   numpy draws, replayed from the files it writes), with a zero mean and with the anchor's
//!   slow mean towards a point ahead; the slope of the realised on the commanded x-velocity,
//!   the tilt, table contacts of the striker;
//! - over everything: the largest joint speed and angle as a fraction of KUKA's limits.
//!
//! Without the anchor's virtualenv (`/tmp/anchors/venv` or `$ANCHORS_VENV`, made by
//! `crates/env/benches/anchors/setup.sh`) the noise comes from our own seeded RNG and the PyBullet column
//! stays empty.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use env::Env;
use env::puck_hit::{EnvConfig, PuckHit, iiwa};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

const START: [f64; 3] = [-0.6, 0.0, 0.10];
const NOISE_STEPS: usize = 1400;
const SIGMAS: [f64; 3] = [0.1, 0.3, 1.0];
const SEEDS: u64 = 5;
const STEPS: [(&str, [f64; 3]); 7] = [
    ("px", [1.0, 0.0, 0.0]),
    ("mx", [-1.0, 0.0, 0.0]),
    ("py", [0.0, 1.0, 0.0]),
    ("my", [0.0, -1.0, 0.0]),
    ("pz", [0.0, 0.0, 1.0]),
    ("mz", [0.0, 0.0, -1.0]),
    (
        "diag",
        [
            std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::FRAC_1_SQRT_2,
            0.0,
        ],
    ),
];

/// What one step of a drive records.
struct Row {
    command: [f64; 3],
    realised: [f64; 3],
    tilt: f64,
    contact: bool,
}

/// The largest joint speed and angle seen, as fractions of KUKA's limits, and which joint.
#[derive(Default)]
struct Extremes {
    speed: (f64, usize),
    angle: (f64, usize),
}

impl Extremes {
    fn see(&mut self, env: &PuckHit) {
        let (qd, q) = (
            env.joint_velocities().unwrap(),
            env.joint_positions().unwrap(),
        );
        let (vl, pl) = (iiwa::velocity_limits(), iiwa::position_limits());
        for i in 0..iiwa::DOF {
            let (s, a) = (qd[i].abs() / vl[i], q[i].abs() / pl[i]);
            if s > self.speed.0 {
                self.speed = (s, i);
            }
            if a > self.angle.0 {
                self.angle = (a, i);
            }
        }
    }
}

fn tilt(env: &PuckHit) -> f64 {
    let (_, r) = env.link_poses().unwrap()[7];
    let r = UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[0], r[1], r[2]));
    (r * Vector3::z()).angle(&-Vector3::z())
}

/// The anchor's slow mean: towards a point 0.15 m ahead of the start at 5 cm, at most 0.2 m/s.
fn slow_mean(pos: [f64; 3]) -> [f64; 3] {
    let e = Vector3::new(START[0] + 0.15 - pos[0], START[1] - pos[1], 0.05 - pos[2]);
    let n = e.norm();
    (e * if n > 0.2 { 0.2 / n } else { 1.0 }).into()
}

fn drive(
    cfg: &EnvConfig,
    n: usize,
    extremes: &mut Extremes,
    mut command: impl FnMut(usize, [f64; 3]) -> [f64; 3],
) -> Vec<Row> {
    let mut env = PuckHit::new(cfg.clone(), 0).unwrap();
    env.reset(Some(0));
    env.set_puck([0.6, 0.4], [0.0, 0.0]);
    env.set_ee(START);
    let dt = cfg.ctrl_dt;
    let mut prev = env.ee_position();
    (0..n)
        .map(|k| {
            let c = command(k, prev).map(|c| c.clamp(-2.0, 2.0));
            let step = env.step(&c).unwrap();
            let pos = env.ee_position();
            extremes.see(&env);
            let realised = [0, 1, 2].map(|i| (pos[i] - prev[i]) / dt);
            prev = pos;
            Row {
                command: c,
                realised,
                tilt: tilt(&env),
                contact: step.info.striker_contact,
            }
        })
        .collect()
}

fn slope(rows: &[Row]) -> f64 {
    let n = rows.len() as f64;
    let (mc, mv) = (
        rows.iter().map(|r| r.command[0]).sum::<f64>() / n,
        rows.iter().map(|r| r.realised[0]).sum::<f64>() / n,
    );
    let cov: f64 = rows
        .iter()
        .map(|r| (r.command[0] - mc) * (r.realised[0] - mv))
        .sum();
    let var: f64 = rows.iter().map(|r| (r.command[0] - mc).powi(2)).sum();
    cov / var
}

fn max_tilt(rows: &[Row]) -> f64 {
    rows.iter().map(|r| r.tilt).fold(0.0, f64::max)
}

/// The anchor's figures by key, and the folder holding its noise files; `None` if it cannot run.
fn anchor(robot: &str) -> Option<(BTreeMap<String, String>, PathBuf)> {
    let venv = std::env::var("ANCHORS_VENV").unwrap_or_else(|_| "/tmp/anchors/venv".into());
    let python = format!("{venv}/bin/python");
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/benches/anchors/bullet_iiwa_fidelity.py"
    );
    if !Path::new(&python).exists() || !Path::new(script).exists() {
        println!("PyBullet anchor skipped: no {python} or no {script}; noise from our RNG\n");
        return None;
    }
    let out = std::env::temp_dir().join("cep_rl_fidelity");
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let mut figures = BTreeMap::new();
    for mode in ["a", "b"] {
        let run = Command::new(&python)
            .args([script, mode, robot, "vel100"])
            .current_dir(root)
            .env("OUT", &out)
            .output()
            .ok()?;
        if !run.status.success() {
            println!(
                "PyBullet anchor failed: {}",
                String::from_utf8_lossy(&run.stderr)
            );
            return None;
        }
        for line in String::from_utf8_lossy(&run.stdout).lines() {
            // "<tag> step px: realised ..." and "<tag> noise mean=zero sigma=0.1 seed=0: ..."
            if let Some((key, rest)) = line.split_once(": ") {
                let key = key.split_once(' ').map_or(key, |(_, k)| k);
                figures.insert(key.to_string(), rest.to_string());
            }
        }
    }
    Some((figures, out))
}

/// A figure of the anchor's line: the number after `word`.
fn pick(figures: &BTreeMap<String, String>, key: &str, word: &str, nth: usize) -> Option<f64> {
    let line = figures.get(key)?;
    let rest = line.split_once(word)?.1;
    rest.split([' ', '/', ','])
        .filter(|s| !s.is_empty())
        .nth(nth)?
        .parse()
        .ok()
}

fn noise(dir: Option<&Path>, seed: u64) -> Vec<[f64; 3]> {
    if let Some(dir) = dir {
        let text = std::fs::read_to_string(dir.join(format!("noise_seed{seed}.txt")))
            .expect("the anchor wrote its noise");
        return text
            .lines()
            .map(|l| {
                let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
                [v[0], v[1], v[2]]
            })
            .collect();
    }
    let mut rng = StdRng::seed_from_u64(seed);
    (0..NOISE_STEPS)
        .map(|_| [0; 3].map(|_| StandardNormal.sample(&mut rng)))
        .collect()
}

fn configured() -> EnvConfig {
    let mut cfg = EnvConfig::default();
    let mut table = toml::Table::try_from(&cfg.iiwa).unwrap();
    for arg in std::env::args().skip(1).filter(|a| a.contains('=')) {
        let (key, value) = arg.split_once('=').unwrap();
        let value: toml::Value = toml::from_str(&format!("v = {value}"))
            .map(|t: toml::Table| t["v"].clone())
            .unwrap_or_else(|e| panic!("{arg}: not a TOML value: {e}"));
        assert!(
            table.contains_key(key),
            "{key}: not an [env.iiwa] key (one of {:?})",
            table.keys().collect::<Vec<_>>()
        );
        table.insert(key.to_string(), value);
        println!("env.iiwa.{key} = {}", table[key]);
    }
    cfg.iiwa = table
        .try_into()
        .expect("[env.iiwa] overrides of the right types");
    cfg.validate().expect("a valid env config");
    cfg
}

fn main() {
    let cfg = configured();
    let robot = std::env::var("FIDELITY_ROBOT").unwrap_or_else(|_| "iiwa14".into());
    let pb = anchor(&robot);
    let figures = pb.as_ref().map(|(f, _)| f.clone()).unwrap_or_default();
    let noise_dir = pb.as_ref().map(|(_, d)| d.as_path());
    let cell = |x: Option<f64>| x.map_or("—".to_string(), |x| format!("{x:.2}"));
    let mut all = Extremes::default();

    println!(
        "0.5 m/s steps from {START:?}, 100 steps; PyBullet: {robot}.urdf, IK each step, velocity \
         control at the URDF's torques (vel100)\n"
    );
    println!(
        "| command | ours: realised after 5 / 10 / 20 / 50 steps | ours: max tilt [rad] | ours: joint nearest its speed limit | PyBullet: realised after 5 / 10 / 20 / 50 steps | PyBullet: max tilt [rad] |"
    );
    println!("|---|---|---|---|---|---|");
    for (name, dir) in STEPS {
        let mut ext = Extremes::default();
        let rows = drive(&cfg, 100, &mut ext, |_, _| dir.map(|d| 0.5 * d));
        let along = |k: usize| {
            let r = &rows[k - 1].realised;
            (r[0] * dir[0] + r[1] * dir[1] + r[2] * dir[2]) / 0.5
        };
        let key = format!("step {name}");
        let theirs: Vec<String> = (0..4)
            .map(|i| cell(pick(&figures, &key, "realised", i)))
            .collect();
        // The joint closest to its speed limit at step 50.
        let mut env_ext = Extremes::default();
        let _ = drive(&cfg, 50, &mut env_ext, |_, _| dir.map(|d| 0.5 * d));
        println!(
            "| {name} | {:.2} / {:.2} / {:.2} / {:.2} | {:.3} | A{} ({:.2}×) | {} | {} |",
            along(5),
            along(10),
            along(20),
            along(50),
            max_tilt(&rows),
            env_ext.speed.1 + 1,
            env_ext.speed.0,
            theirs.join(" / "),
            pick(&figures, &key, "tilt", 0).map_or("—".into(), |t| format!("{t:.3}")),
        );
        all.see_from(&ext);
    }

    println!(
        "\nwhite noise N(0, σ²) per axis per step, {NOISE_STEPS} steps, seeds 0–{}: slope of \
         realised on commanded x-velocity (mean over seeds), max tilt, striker contacts\n",
        SEEDS - 1
    );
    println!(
        "| mean | σ [m/s] | ours: slope | ours: max tilt [rad] | ours: striker contacts | PyBullet: slope | PyBullet: max tilt [rad] |"
    );
    println!("|---|---|---|---|---|---|---|");
    let mut tilts_low = Vec::new();
    for mean in ["zero", "slow"] {
        for sigma in SIGMAS {
            let (mut ours, mut theirs, mut tilt_max, mut contacts) = (0.0, Vec::new(), 0.0, 0);
            let mut their_tilt = 0.0f64;
            for seed in 0..SEEDS {
                let w = noise(noise_dir, seed);
                let rows = drive(&cfg, NOISE_STEPS, &mut all, |k, pos| {
                    let m = if mean == "slow" {
                        slow_mean(pos)
                    } else {
                        [0.0; 3]
                    };
                    [0, 1, 2].map(|i| m[i] + sigma * w[k][i])
                });
                ours += slope(&rows) / SEEDS as f64;
                tilt_max = rows.iter().map(|r| r.tilt).fold(tilt_max, f64::max);
                contacts += rows.iter().filter(|r| r.contact).count();
                if sigma <= 0.3 {
                    tilts_low.extend(rows.iter().map(|r| r.tilt));
                }
                let key = format!("noise mean={mean} sigma={sigma:?} seed={seed}");
                if let Some(s) = pick(&figures, &key, "slope", 0) {
                    theirs.push(s);
                }
                if let Some(t) = pick(&figures, &key, "tilt", 0) {
                    their_tilt = their_tilt.max(t);
                }
            }
            let theirs =
                (!theirs.is_empty()).then(|| theirs.iter().sum::<f64>() / theirs.len() as f64);
            println!(
                "| {mean} | {sigma} | {ours:.2} | {tilt_max:.3} | {contacts} | {} | {} |",
                cell(theirs),
                if theirs.is_some() {
                    format!("{their_tilt:.3}")
                } else {
                    "—".into()
                }
            );
        }
    }
    tilts_low.sort_by(f64::total_cmp);
    let p99 = tilts_low[(0.99 * (tilts_low.len() - 1) as f64) as usize];
    println!(
        "\nover everything above (targets: tilt ≤ 0.02 rad at the 99th percentile, ≤ 0.05 at most; \
         joints within their limits, ≤ 1)\n"
    );
    println!(
        "| tilt p99, noise σ ≤ 0.3 [rad] | tilt max, noise σ ≤ 0.3 [rad] | largest joint speed / its limit | largest joint angle / its limit |"
    );
    println!("|---|---|---|---|");
    println!(
        "| {p99:.4} | {:.4} | A{} {:.3}× | A{} {:.3}× |",
        tilts_low.last().unwrap(),
        all.speed.1 + 1,
        all.speed.0,
        all.angle.1 + 1,
        all.angle.0
    );
}

impl Extremes {
    fn see_from(&mut self, other: &Extremes) {
        if other.speed.0 > self.speed.0 {
            self.speed = other.speed;
        }
        if other.angle.0 > self.angle.0 {
            self.angle = other.angle;
        }
    }
}
