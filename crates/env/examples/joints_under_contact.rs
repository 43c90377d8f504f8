//! Which joint the table's contacts push past its speed limit: the torque guard's inverse
//! dynamics knows no contacts (docs/archive.md, "The joints in training"). Under the harshest
//! protocol the tests use, ±2 m/s random steps held for 20 control steps (1/12 s), 10 000 steps
//! from each seed, this prints per joint the largest |q̇_i| / its speed limit over the steps
//! within 0.1 s (24 control steps) after a striker–table contact and over all other steps, and
//! the steps past a limit in each; then the same with every step's vertical command −2 m/s,
//! the mallet pressed down while it slides along the table, as residual PPO strikes.
//!
//! `cargo run --release -p env --example joints_under_contact [FIRST_SEED LAST_SEED]
//! [KEY=VALUE ...]` (default seeds 3–39; KEY one of `ee_table_friction`,
//! `ee_table_restitution`, `ee_friction`, `ee_restitution`;
//! docs/results/arm2/joints_under_contact.txt)

use env::Env;
use env::puck_hit::{EnvConfig, PuckHit, iiwa};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// Control steps after a contact that still count as "near" it (0.1 s at 240 Hz).
const NEAR: usize = 24;

/// Largest speed ratio per joint and steps past a limit, near a contact and away from one.
#[derive(Default)]
struct Tally {
    near: [f64; iiwa::DOF],
    away: [f64; iiwa::DOF],
    over_near: usize,
    over_away: usize,
    steps_near: usize,
    steps_away: usize,
}

fn run(cfg: &EnvConfig, seed: u64, pressed: bool, tally: &mut Tally) {
    let cfg = cfg.clone();
    let bound = cfg.ee_max_speed;
    let mut env = PuckHit::new(cfg, seed).unwrap();
    let mut rng = StdRng::seed_from_u64(seed + 8);
    let limits = iiwa::velocity_limits();
    let (mut action, mut since) = ([0.0; 3], usize::MAX);
    for k in 0..10_000 {
        if k % 20 == 0 {
            action = [0; 3].map(|_| rng.random_range(-bound..bound));
            if pressed {
                action[2] = -bound;
            }
        }
        let step = env.step(&action).unwrap();
        since = if step.info.striker_contact {
            0
        } else {
            since.saturating_add(1)
        };
        let qd = env.joint_velocities().unwrap();
        let near = since < NEAR;
        let (worst, over, steps) = if near {
            (&mut tally.near, &mut tally.over_near, &mut tally.steps_near)
        } else {
            (&mut tally.away, &mut tally.over_away, &mut tally.steps_away)
        };
        let mut past = false;
        for i in 0..iiwa::DOF {
            let r = qd[i].abs() / limits[i];
            worst[i] = worst[i].max(r);
            past |= r > 1.0;
        }
        *over += usize::from(past);
        *steps += 1;
        if step.done() {
            env.reset(None);
            since = usize::MAX;
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (sets, seeds): (Vec<&String>, Vec<&String>) = args.iter().partition(|a| a.contains('='));
    let seed =
        |k: usize, default: u64| seeds.get(k).map_or(default, |s| s.parse().expect("a seed"));
    let (first, last) = (seed(0, 3), seed(1, 39));
    let mut cfg = EnvConfig::default();
    for set in &sets {
        let (key, value) = set.split_once('=').expect("KEY=VALUE");
        let value: f64 = value.parse().expect("a number");
        match key {
            "ee_table_friction" => cfg.ee_table_friction = value,
            "ee_table_restitution" => cfg.ee_table_restitution = value,
            "ee_friction" => cfg.ee_friction = value,
            "ee_restitution" => cfg.ee_restitution = value,
            _ => panic!(
                "unknown key {key}: ee_table_friction, ee_table_restitution, ee_friction or ee_restitution"
            ),
        }
    }
    let setting = if sets.is_empty() {
        "default config".to_string()
    } else {
        let sets: Vec<&str> = sets.iter().map(|s| s.as_str()).collect();
        format!("default config but {}", sets.join(", "))
    };
    let joints: Vec<String> = (1..=iiwa::DOF).map(|i| format!("A{i}")).collect();
    println!(
        "±2 m/s random steps every 20 control steps, 10 000 steps from each of the seeds \
         {first}–{last}, {setting}; near = within {NEAR} control steps after a striker–table \
         contact; pressed = every vertical command −2 m/s"
    );
    println!();
    println!(
        "| commands | steps | count | past a limit | {} |",
        joints.join(" | ")
    );
    println!("|---|---|---|---|{}", "---|".repeat(iiwa::DOF));
    for (protocol, pressed) in [("random", false), ("pressed", true)] {
        let mut tally = Tally::default();
        for seed in first..=last {
            run(&cfg, seed, pressed, &mut tally);
        }
        for (name, worst, over, steps) in [
            (
                "near a contact",
                tally.near,
                tally.over_near,
                tally.steps_near,
            ),
            (
                "away from contacts",
                tally.away,
                tally.over_away,
                tally.steps_away,
            ),
        ] {
            let cells: Vec<String> = worst.iter().map(|r| format!("{r:.3}")).collect();
            println!(
                "| {protocol} | {name} | {steps} | {over} | {} |",
                cells.join(" | ")
            );
        }
    }
}
