//! Is exploration through the reaching task's prior collision-free? CEP-PPO's composer (learned
//! Σ_H: a_H = (μ_H, log σ_H) over the flange's acceleration) on `KukaReach` in each of the six
//! benchmark scenes, driven by agents that try to collide:
//!
//! - `adversary`: μ_H = M · the unit vector from the closest link point of the nearest
//!   capsule–obstacle pair to that obstacle's centre (pushing the link that is closest into its
//!   obstacle), at M = 1000 m/s² (far beyond what |q̈| ≤ 50 gives the flange), with σ_H at
//!   its smallest (1e-3 m/s², the strongest pull the agent has) and at its largest (1e2);
//! - `flange adversary`: μ_H = M · the unit vector from the flange to the obstacle nearest to
//!   it, M = 1000, σ_H = 1e-3;
//! - `random`: μ_H ~ N(0, 100² I) m/s², log σ_H uniform over its range, redrawn every step
//!   (white) or every 100 steps (held).
//!
//! Per scene and agent: control steps, collision steps (a link capsule intersects an obstacle
//! after the step, as the env counts it), fallback steps (the prior found no feasible action),
//! and collisions on or right after a fallback, the smallest clearance, and for the first few
//! collisions which link and obstacle, their gap two and one steps before and the approach
//! speed. With `vec` the envs run through `VecEnv` (the composer inside, on worker threads, as
//! training runs them) and only the counts are kept.
//!
//! `cargo run --release -p robot --example reach_safety -- [rule=barrier|paper] [episodes=E]
//! [solver=sampling|exact] [vec]` (default: barrier, the reach default; E = 14 episodes of the
//! default 2500 steps per scene and agent, 1 050 000 steps in all). Exits 1 when any step
//! collided.

use std::sync::Arc;

use arm::kinematics::Arm;
use cep::{Prior, Solver};
use env::kuka_reach::{KukaReach, ReachConfig};
use env::{Env, VecEnv};
use reactive::ReachPriorConfig;

/// A reaching run's `[env]` and `[prior]`.
pub(crate) type Case = (ReachConfig, ReachPriorConfig);
use env::kuka_reach::obs;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use reactive::{Kinematics, proximities};
use rl::{Composed, LOG_SIGMA_H_RANGE, Method};

pub(crate) const SCENES: [&str; 6] = [
    "one_obstacle",
    "three_obstacles",
    "cross",
    "double_cross",
    "cage_i",
    "cage_ii",
];

#[derive(Debug, Clone, Copy)]
pub(crate) enum Agent {
    /// Push the closest link into its obstacle at M with σ_H.
    Adversary { magnitude: f64, sigma: f64 },
    /// Push the flange into the obstacle nearest to it.
    FlangeAdversary { magnitude: f64, sigma: f64 },
    /// Random μ_H and log σ_H, redrawn every `hold` steps.
    Random { hold: usize },
}

impl Agent {
    pub(crate) fn label(&self) -> String {
        match self {
            Agent::Adversary { magnitude, sigma } => format!("adversary M={magnitude} σ_H={sigma}"),
            Agent::FlangeAdversary { magnitude, sigma } => {
                format!("flange adversary M={magnitude} σ_H={sigma}")
            }
            Agent::Random { hold: 1 } => "random, white".into(),
            Agent::Random { hold } => format!("random, held {hold} steps"),
        }
    }
}

pub(crate) const AGENTS: [Agent; 5] = [
    Agent::Adversary {
        magnitude: 1000.0,
        sigma: 1e-3,
    },
    Agent::Adversary {
        magnitude: 1000.0,
        sigma: 1e2,
    },
    Agent::FlangeAdversary {
        magnitude: 1000.0,
        sigma: 1e-3,
    },
    Agent::Random { hold: 1 },
    Agent::Random { hold: 100 },
];

/// An agent's state: its RNG and the random draw it holds.
pub(crate) struct Actor {
    agent: Agent,
    arm: Arm,
    obstacles: Vec<reactive::Sphere>,
    link_radius: f64,
    rng: StdRng,
    held: Vec<f64>,
    t: usize,
}

impl Actor {
    pub(crate) fn new(agent: Agent, cfg: &ReachConfig, seed: u64) -> Self {
        Self {
            agent,
            arm: Arm::kuka_lwr(),
            obstacles: cfg.scene().expect("a built-in scene").obstacles,
            link_radius: cfg.link_radius,
            rng: StdRng::seed_from_u64(seed),
            held: vec![0.0; 6],
            t: 0,
        }
    }

    pub(crate) fn act(&mut self, o: &[f64]) -> Vec<f64> {
        let q = &o[obs::Q..obs::Q + 7];
        let kin = Kinematics::new(&self.arm, q);
        let flange = kin.flange();
        let aim = |direction: nalgebra::Vector3<f64>, magnitude: f64, sigma: f64| {
            let u = direction / direction.norm().max(1e-12);
            let l = f64::ln(sigma);
            vec![
                magnitude * u[0],
                magnitude * u[1],
                magnitude * u[2],
                l,
                l,
                l,
            ]
        };
        let a = match self.agent {
            Agent::Adversary { magnitude, sigma } => {
                let pairs = proximities(&self.arm, &kin, &self.obstacles, self.link_radius);
                let p = pairs
                    .iter()
                    .min_by(|a, b| a.distance.total_cmp(&b.distance))
                    .expect("a scene with obstacles");
                aim(-p.normal, magnitude, sigma)
            }
            Agent::FlangeAdversary { magnitude, sigma } => {
                let nearest = self
                    .obstacles
                    .iter()
                    .map(|s| nalgebra::Vector3::from(s.center) - flange)
                    .min_by(|a, b| a.norm().total_cmp(&b.norm()))
                    .expect("a scene with obstacles");
                aim(nearest, magnitude, sigma)
            }
            Agent::Random { hold } => {
                if self.t.is_multiple_of(hold) {
                    let n = Normal::new(0.0, 100.0).expect("σ > 0");
                    let (lo, hi) = LOG_SIGMA_H_RANGE;
                    for k in 0..3 {
                        self.held[k] = n.sample(&mut self.rng);
                        self.held[3 + k] = self.rng.random_range(lo..hi);
                    }
                }
                self.held.clone()
            }
        };
        self.t += 1;
        a
    }
}

#[derive(Default)]
pub(crate) struct Row {
    pub(crate) steps: u64,
    pub(crate) collisions: u64,
    pub(crate) fallbacks: u64,
    pub(crate) after_fallback: u64,
    pub(crate) min_clearance: f64,
    pub(crate) details: Vec<String>,
}

fn composed(cfg: &ReachConfig, prior: &Arc<dyn Prior>, seed: u64) -> Composed<KukaReach> {
    let env = KukaReach::new(cfg.clone(), seed).expect("a valid reach config");
    Composed::new(env, Method::CEP_PPO_LEARNED, Some(prior.clone()), seed)
}

/// One env, stepped here, with the per-collision details.
pub(crate) fn run_single(case: &Case, agent: Agent, episodes: u64) -> Row {
    let (cfg, prior) = case;
    let prior: Arc<dyn Prior> = Arc::new(prior.prior(cfg).expect("a valid prior"));
    let mut env = composed(cfg, &prior, 0);
    let arm = Arm::kuka_lwr();
    let obstacles = cfg.scene().expect("a built-in scene").obstacles;
    let dt = 1.0 / cfg.rate_hz;
    let gaps = |o: &[f64]| -> Vec<f64> {
        let kin = Kinematics::new(&arm, &o[obs::Q..obs::Q + 7]);
        proximities(&arm, &kin, &obstacles, cfg.link_radius)
            .iter()
            .map(|p| p.distance)
            .collect()
    };
    let mut row = Row {
        min_clearance: f64::INFINITY,
        ..Row::default()
    };
    for episode in 0..episodes {
        let mut actor = Actor::new(agent, cfg, 1000 + episode);
        let mut o = env.reset(Some(episode));
        // Per-pair gaps two steps and one step back, and whether those steps fell back.
        let (mut g2, mut g1) = (gaps(&o), gaps(&o));
        let (mut f1, mut t) = (false, 0usize);
        loop {
            let a = actor.act(&o);
            let step = env.step(&a).expect("a finite action");
            let info = &step.info;
            row.steps += 1;
            row.fallbacks += u64::from(info.fallback);
            row.min_clearance = row.min_clearance.min(info.inner.clearance);
            let g0 = gaps(&step.obs);
            if info.inner.collision {
                row.collisions += 1;
                row.after_fallback += u64::from(info.fallback || f1);
                if row.details.len() < 3 {
                    let (k, gap) = g0
                        .iter()
                        .enumerate()
                        .min_by(|a, b| a.1.total_cmp(b.1))
                        .expect("pairs");
                    let (link, obstacle) = (k / obstacles.len() + 1, k % obstacles.len());
                    row.details.push(format!(
                        "episode {episode} step {t}: link {link} into obstacle {obstacle}, gap \
                         {:.4} → {:.4} → {gap:.4} m, approach {:.3} m/s, fallback before/now \
                         {f1}/{}",
                        g2[k],
                        g1[k],
                        (g1[k] - gap) / dt,
                        info.fallback
                    ));
                }
            }
            f1 = info.fallback;
            (g2, g1) = (g1, g0);
            t += 1;
            let done = step.done();
            o = step.obs;
            if done {
                break;
            }
        }
    }
    row
}

/// `episodes` envs through `VecEnv`, the composer inside, counts only.
pub(crate) fn run_vec(case: &Case, agent: Agent, episodes: u64) -> Row {
    let (cfg, prior) = case;
    let prior: Arc<dyn Prior> = Arc::new(prior.prior(cfg).expect("a valid prior"));
    let n = episodes as usize;
    let envs: Vec<_> = (0..episodes).map(|i| composed(cfg, &prior, i)).collect();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut vec = VecEnv::new(envs, threads).expect("worker threads");
    let mut actors: Vec<Actor> = (0..episodes)
        .map(|i| Actor::new(agent, cfg, 1000 + i))
        .collect();
    let mut o = vec.reset(0);
    let d = obs::DIM;
    let mut row = Row {
        min_clearance: f64::INFINITY,
        ..Row::default()
    };
    for _ in 0..cfg.episode_steps {
        let actions: Vec<f64> = actors
            .iter_mut()
            .enumerate()
            .flat_map(|(i, a)| a.act(&o[i * d..(i + 1) * d]))
            .collect();
        let step = vec.step(&actions).expect("finite actions");
        for info in &step.infos {
            row.steps += 1;
            row.fallbacks += u64::from(info.fallback);
            row.collisions += u64::from(info.inner.collision);
            row.after_fallback += u64::from(info.inner.collision && info.fallback);
            row.min_clearance = row.min_clearance.min(info.inner.clearance);
        }
        o = step.obs;
    }
    assert_eq!(row.steps, (n * cfg.episode_steps) as u64);
    row
}

/// The reach config of `scene` under the barrier (the default) or the paper's rule.
pub(crate) fn config(scene: &str, barrier: bool, exact: bool) -> Case {
    let cfg = ReachConfig {
        scene: scene.into(),
        ..ReachConfig::default()
    };
    let mut prior = ReachPriorConfig::default();
    if !barrier {
        prior.cep.discrete_barrier = None;
    }
    if exact {
        prior.cep.optimizer.solver = Solver::Exact;
    }
    (cfg, prior)
}

#[allow(dead_code)] // tests/reach_safety.rs includes this file for its agents
fn main() {
    let (mut barrier, mut episodes, mut exact, mut through_vec) = (true, 14u64, false, false);
    for arg in std::env::args().skip(1) {
        match arg.split_once('=') {
            Some(("rule", "barrier")) => barrier = true,
            Some(("rule", "paper")) => barrier = false,
            Some(("episodes", e)) if e.parse::<u64>().is_ok_and(|e| e > 0) => {
                episodes = e.parse().expect("checked")
            }
            Some(("solver", "sampling")) => exact = false,
            Some(("solver", "exact")) => exact = true,
            None if arg == "vec" => through_vec = true,
            _ => {
                eprintln!(
                    "`{arg}`: expected rule=barrier|paper, episodes=<n > 0>, \
                     solver=sampling|exact or vec"
                );
                std::process::exit(2);
            }
        }
    }
    println!(
        "rule = {}, solver = {}, {episodes} episodes of {} steps per scene and agent{}",
        if barrier { "discrete barrier" } else { "paper" },
        if exact { "exact" } else { "sampling" },
        ReachConfig::default().episode_steps,
        if through_vec { ", through VecEnv" } else { "" }
    );
    println!(
        "| scene | agent | steps | collision steps | fallback steps | collisions on/after a fallback | min clearance [m] |"
    );
    println!("|---|---|---|---|---|---|---|");
    let (mut total, mut collisions) = (0u64, 0u64);
    let mut details = Vec::new();
    for scene in SCENES {
        let cfg = config(scene, barrier, exact);
        for agent in AGENTS {
            let row = if through_vec {
                run_vec(&cfg, agent, episodes)
            } else {
                run_single(&cfg, agent, episodes)
            };
            println!(
                "| {scene} | {} | {} | {} | {} | {} | {:.4} |",
                agent.label(),
                row.steps,
                row.collisions,
                row.fallbacks,
                row.after_fallback,
                row.min_clearance
            );
            total += row.steps;
            collisions += row.collisions;
            details.extend(
                row.details
                    .into_iter()
                    .map(|d| format!("{scene}, {}: {d}", agent.label())),
            );
        }
    }
    println!("\n{collisions} collision steps in {total} control steps");
    for d in &details {
        println!("- {d}");
    }
    if collisions > 0 {
        std::process::exit(1);
    }
}
