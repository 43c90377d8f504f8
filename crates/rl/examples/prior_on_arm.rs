//! The PuckHit prior on the iiwa, alone and as CEP-PPO's exploration before any learning:
//! EPISODES 1400-step episodes (seeds 0, 1, …) per row, counting striker–table contact steps
//! (rapier's contacts, as r_T counts them) and link contacts, the mallet's tilt from vertical
//! over every step (99th percentile and largest), the lowest mallet centre, the puck's final
//! distance from the target against the untouched-puck distance of the same episodes (the
//! puck's start), the return, how often the optimiser fell back, and the fastest joint speed
//! and the joint angle nearest its limit over every step, as fractions of KUKA's limits.
//!
//! Rows: the prior's optimum a* (`PuckHitPrior`, the declared experts that
//! `configs/cep_ppo_experts.toml` also writes out), and CEP-PPO with a learned Σ_H and with
//! σ_H = 0.3 fixed through that prior, each driven by
//! an untrained agent: the actor as a run initialises it (orthogonal, output gain 0.01, seeded
//! from the episode) and a_H drawn from N(μ_θ(s), std0² I) at the default std0 = 1, so that μ_H
//! and log σ_H are what the first fit explores with.
//!
//! `cargo run --release -p rl --example prior_on_arm [EPISODES]` (default 100)

use std::sync::Arc;

use cep::Prior;
use env::Env;
use env::puck_hit::{EnvConfig, PuckHit, iiwa};
use env::puck_hit::{PuckHitPrior, PuckHitPriorConfig};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rl::{Method, PpoConfig, UntrainedAgent, compose};

fn tilt(env: &PuckHit) -> f64 {
    let (_, r) = env.link_poses().expect("the iiwa")[7];
    let q = UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[0], r[1], r[2]));
    (q * Vector3::z()).angle(&-Vector3::z())
}

#[derive(Default)]
struct Row {
    contacts: usize,
    link_contacts: usize,
    episodes_with: usize,
    tilts: Vec<f64>,
    lowest: f64,
    untouched: f64,
    last: f64,
    ret: f64,
    fallbacks: usize,
    /// The largest |q̇_i| / its limit and |q_i| / its limit over every step.
    speed: f64,
    angle: f64,
}

fn run(episodes: u64, prior: &dyn Prior, method: Method) -> Row {
    let ppo = PpoConfig::default();
    let mut env = PuckHit::new(EnvConfig::default(), 0).expect("a reachable start region");
    let mut row = Row {
        lowest: f64::INFINITY,
        ..Row::default()
    };
    let agent_dim = method.agent_dim(3);
    for episode in 0..episodes {
        let mut rng = StdRng::seed_from_u64(episode);
        let agent = UntrainedAgent::new(18, agent_dim, &ppo, &mut rng);
        let mut obs = env.reset(Some(episode));
        row.untouched += ((obs[3] - obs[15]).powi(2) + (obs[4] - obs[16]).powi(2)).sqrt();
        let before = row.contacts;
        loop {
            let action = if method == Method::Prior {
                let d = prior.optimum(&obs, 0).expect("a finite observation");
                row.fallbacks += usize::from(d.fallback);
                d.action
            } else {
                let a_h = agent.sample(&obs, &mut rng);
                compose(method, Some(prior), &obs, &a_h, 0).expect("a finite a_H")
            };
            let step = env.step(&action).expect("a valid action");
            row.lowest = row.lowest.min(env.ee_position()[2]);
            row.tilts.push(tilt(&env));
            let (q, qd) = (env.joint_positions(), env.joint_velocities());
            let (q, qd) = (q.expect("the iiwa"), qd.expect("the iiwa"));
            let (angles, speeds) = (iiwa::position_limits(), iiwa::velocity_limits());
            for i in 0..iiwa::DOF {
                row.speed = row.speed.max(qd[i].abs() / speeds[i]);
                row.angle = row.angle.max(q[i].abs() / angles[i]);
            }
            row.contacts += usize::from(step.info.striker_contact);
            row.link_contacts += usize::from(step.info.link_collision());
            row.ret += step.reward;
            let done = step.done();
            if done {
                row.last += step.info.puck_target_distance;
                break;
            }
            obs = step.obs;
        }
        row.episodes_with += usize::from(row.contacts > before);
    }
    row
}

fn main() {
    let episodes: u64 = std::env::args()
        .nth(1)
        .map_or(100, |e| e.parse().expect("EPISODES: a count"));
    let cfg = PuckHitPriorConfig::default();
    let prior: Arc<dyn Prior> = Arc::new(PuckHitPrior::new(cfg).expect("default prior"));
    println!(
        "{episodes} episodes per row (seeds 0..{episodes}), default env (iiwa) and prior configs"
    );
    println!(
        "| policy | striker contacts (episodes) | link contacts | tilt p99 / max [rad] | lowest centre [m] | untouched → final distance [m] | return | fallbacks | fastest joint / its speed limit | joint angle / its limit |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let rows: [(&str, Method); 3] = [
        ("prior a*", Method::Prior),
        ("CEP-PPO learned Σ_H, untrained", Method::CEP_PPO_LEARNED),
        (
            "CEP-PPO σ_H = 0.3, untrained",
            Method::CepPpoFixed { sigma_h: 0.3 },
        ),
    ];
    for (name, method) in rows {
        let mut r = run(episodes, prior.as_ref(), method);
        r.tilts.sort_by(f64::total_cmp);
        let n = episodes as f64;
        let p99 = r.tilts[((r.tilts.len() - 1) as f64 * 0.99) as usize];
        println!(
            "| {name} | {} ({}) | {} | {p99:.4} / {:.4} | {:.4} | {:.3} → {:.3} | {:.1} | {} | {:.3}× | {:.3}× |",
            r.contacts,
            r.episodes_with,
            r.link_contacts,
            r.tilts.last().expect("steps"),
            r.lowest,
            r.untouched / n,
            r.last / n,
            r.ret / n,
            r.fallbacks,
            r.speed,
            r.angle
        );
    }
}
