//! Env steps per second for full PuckHit episodes with random actions, for both robots (the
//! iiwa, the default, and the point): one env on one thread, and the vectorised runner on 1 and
//! 2 threads, over the same episodes. `cargo bench -p env --bench steps`
//!
//! Then the iiwa's figures again with the other core kept busy: a CPU-bound process (this
//! bench's own binary, spinning) runs beside them, as on a shared machine or a Slurm node that
//! packs tasks onto cores. `BENCH_SKIP=busy` leaves it out.
//!
//! Then, if a Python virtualenv with PyBullet exists at `/tmp/anchors/venv` (or
//! `$ANCHORS_VENV`; `crates/env/benches/anchors/setup.sh` makes one), the anchor right after: the same
//! scene in PyBullet (`crates/env/benches/anchors/bullet_iiwa_puck.py`: pybullet_data's kuka_iiwa, a
//! table, a puck, a Jacobian pseudo-inverse velocity controller at 240 Hz), and the ratio of
//! the iiwa PuckHit's single-thread steps/s to it.

#[path = "shared/busy.rs"]
mod busy;

use std::process::Command;
use std::time::Instant;

use busy::{Spinner, median, spin_if_asked};
use env::puck_hit::{EnvConfig, PuckHit, Robot};
use env::{Env, VecEnv};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

const ENVS: usize = 32;
const EPISODES_PER_ENV: usize = 2;

/// Env i's random actions come from its own RNG, so every variant runs the same episodes.
fn action_rngs() -> Vec<StdRng> {
    (0..ENVS)
        .map(|i| StdRng::seed_from_u64(1000 + i as u64))
        .collect()
}

/// The episodes of env 0..ENVS one after the other, on one env and one thread.
fn single(cfg: &EnvConfig) -> f64 {
    let cfg = cfg.clone();
    let (bound, horizon) = (cfg.ee_max_speed, cfg.episode_steps);
    let mut env = PuckHit::new(cfg, 0).unwrap();
    let mut rngs = action_rngs();
    let start = Instant::now();
    for (i, rng) in rngs.iter_mut().enumerate() {
        env.reset(Some(i as u64));
        for _ in 0..EPISODES_PER_ENV * horizon {
            let action: [f64; 3] = [0; 3].map(|_| rng.random_range(-bound..bound));
            if env.step(&action).unwrap().done() {
                env.reset(None);
            }
        }
    }
    (ENVS * EPISODES_PER_ENV * horizon) as f64 / start.elapsed().as_secs_f64()
}

/// The same episodes, all envs side by side in the vectorised runner.
fn vectorised(cfg: &EnvConfig, threads: usize) -> f64 {
    let cfg = cfg.clone();
    let (bound, horizon) = (cfg.ee_max_speed, cfg.episode_steps);
    let envs = (0..ENVS)
        .map(|_| PuckHit::new(cfg.clone(), 0).unwrap())
        .collect();
    let mut venv = VecEnv::new(envs, threads).unwrap();
    venv.reset(0);
    let mut rngs = action_rngs();
    let mut actions = vec![0.0; ENVS * 3];
    let start = Instant::now();
    for _ in 0..EPISODES_PER_ENV * horizon {
        for (a, rng) in actions.chunks_exact_mut(3).zip(&mut rngs) {
            a.iter_mut()
                .for_each(|x| *x = rng.random_range(-bound..bound));
        }
        venv.step(&actions).unwrap();
    }
    (ENVS * EPISODES_PER_ENV * horizon) as f64 / start.elapsed().as_secs_f64()
}

fn bench(robot: Robot, rounds: usize, beside: &str) -> f64 {
    let cfg = EnvConfig {
        robot,
        ..EnvConfig::default()
    };
    // This VM's speed drifts by tens of percent over seconds, so the variants take turns within
    // each round and each figure is the median over the rounds.
    let (mut one, mut vec1, mut vec2) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..rounds {
        one.push(single(&cfg));
        vec1.push(vectorised(&cfg, 1));
        vec2.push(vectorised(&cfg, 2));
    }
    let ratios: Vec<f64> = vec2.iter().zip(&one).map(|(v, o)| v / o).collect();
    let (one, vec1, vec2) = (median(one), median(vec1), median(vec2));
    println!(
        "PuckHit, robot = {:?} (sim_dt = ctrl_dt = 1/240 s), {ENVS} envs × {EPISODES_PER_ENV} \
         full episodes of random actions per variant, median of {rounds} interleaved rounds{beside}",
        robot
    );
    println!("  single env, 1 thread:        {one:>9.0} env steps/s");
    println!(
        "  VecEnv {ENVS} envs, 1 thread:   {vec1:>9.0} env steps/s ({:.2}× single)",
        vec1 / one
    );
    println!(
        "  VecEnv {ENVS} envs, 2 threads:  {vec2:>9.0} env steps/s ({:.2}× single)",
        vec2 / one
    );
    println!(
        "  2 threads / single, per round: median {:.2}×",
        median(ratios)
    );
    one
}

/// Runs the PyBullet anchor if its virtualenv is there; its steps/s.
fn anchor() -> Option<f64> {
    let venv = std::env::var("ANCHORS_VENV").unwrap_or_else(|_| "/tmp/anchors/venv".into());
    let python = format!("{venv}/bin/python");
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/benches/anchors/bullet_iiwa_puck.py"
    );
    if !std::path::Path::new(&python).exists() || !std::path::Path::new(script).exists() {
        println!("anchor skipped: no {python} or no {script}");
        return None;
    }
    let out = Command::new(&python)
        .arg(script)
        .arg("14000")
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    print!("anchor: {text}");
    if !out.status.success() {
        println!("anchor failed: {}", String::from_utf8_lossy(&out.stderr));
        return None;
    }
    text.split_whitespace()
        .zip(text.split_whitespace().skip(1))
        .find(|(_, unit)| *unit == "env")
        .and_then(|(v, _)| v.parse().ok())
}

fn main() {
    spin_if_asked();
    let skip = std::env::var("BENCH_SKIP").unwrap_or_default();
    let iiwa = bench(Robot::Iiwa, 5, "");
    if !skip.contains("point") {
        bench(Robot::Point, 9, "");
    }
    if !skip.contains("busy") {
        match Spinner::start() {
            Ok(_spinner) => {
                bench(Robot::Iiwa, 5, ", a CPU-bound process beside it");
            }
            Err(e) => println!("busy-core case skipped: cannot start the spinner: {e}"),
        }
    }
    if !skip.contains("anchor")
        && let Some(bullet) = anchor()
    {
        println!(
            "iiwa PuckHit single thread / PyBullet iiwa scene: {:.2}× (target ≥ 3×)",
            iiwa / bullet
        );
    }
}
