//! The env actions `rl::Composed` chooses on PuckHit (point model) for a fixed sequence of agent
//! actions, for each composer of the paper, as CSV: the reference the Python package's composer
//! wrappers are tested against (crates/python/tests/fixtures/composed.csv; `tests/
//! composed_fixture.rs` checks that the committed file is this program's output).
//!
//! `cargo run --release -p rl --example composed_fixture > crates/python/tests/fixtures/composed.csv`

use std::fmt::Write as _;
use std::sync::Arc;

use cep::Prior;
use env::Env;
use env::puck_hit::{EnvConfig, PuckHit, PuckHitPrior, PuckHitPriorConfig, Robot};
use rl::{Composed, Method};

/// (method key, σ_H, the method): every composer that uses the prior.
pub fn methods() -> [(&'static str, f64, Method); 4] {
    [
        ("prior", 0.0, Method::Prior),
        ("residual_ppo", 0.0, Method::ResidualPpo),
        ("cep_ppo_fixed", 0.3, Method::CepPpoFixed { sigma_h: 0.3 }),
        ("cep_ppo_learned", 0.0, Method::CEP_PPO_LEARNED),
    ]
}

/// Agent action `k` of step `t` (a fixed sequence, not random: the file is the whole record).
fn a_h(method: Method, t: usize) -> Vec<f64> {
    let d = method.agent_dim(3);
    (0..d)
        .map(|k| {
            let x = ((t * 7 + k * 3) as f64 * 0.37).sin();
            if matches!(method, Method::CepPpoLearned { .. }) && k >= 3 {
                -1.5 + x // log σ_H
            } else {
                1.5 * x
            }
        })
        .collect()
}

/// The CSV: `method,sigma_h,step,fallback,obs_0..17,a_h_0..,env_action_0..2` with every float
/// written to round-trip.
pub fn fixture() -> String {
    let cfg = EnvConfig {
        robot: Robot::Point,
        ..EnvConfig::default()
    };
    let prior = env::puck_hit::resolve_prior(&cfg, &[], PuckHitPriorConfig::default())
        .expect("the default prior fits the default env");
    let prior: Arc<dyn Prior> = Arc::new(PuckHitPrior::new(prior).expect("a valid prior"));
    let mut out = String::from("method,sigma_h,step,fallback,obs,a_h,env_action\n");
    for (key, sigma_h, method) in methods() {
        let env = PuckHit::new(cfg.clone(), 0).expect("the default env");
        let mut env = Composed::new(env, method, Some(prior.clone()), 7);
        let mut obs = env.reset(Some(11));
        for t in 0..25 {
            let a = a_h(method, t);
            let step = env.step(&a).expect("a finite action");
            let list = |v: &[f64]| {
                v.iter()
                    .map(|x| format!("{x:?}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            let _ = writeln!(
                out,
                "{key},{sigma_h:?},{t},{},{},{},{}",
                u8::from(step.info.fallback),
                list(&obs),
                list(&a),
                list(&step.info.env_action)
            );
            obs = step.obs;
            if step.terminated || step.truncated {
                break;
            }
        }
    }
    out
}

#[allow(dead_code)] // tests/composed_fixture.rs includes this file
fn main() {
    print!("{}", fixture());
}
