//! A short PPO run on PuckHit with a chosen composer, printing each fit's metrics.
//! `cargo run --release -p rl --example ppo_puck -- [method] [fits] [steps_per_fit] [num_envs]`
//! with method one of the configs' kinds but the prior (ppo, cep_ppo_fixed with σ_H = 0.3,
//! cep_ppo_learned, cep_ppo_policy_sigma, cep_ppo_policy_sigma_fixed, residual_ppo, bc_ppo).

use env::puck_hit::{EnvConfig, PuckHit};
use env::puck_hit::{PuckHitPrior, PuckHitPriorConfig};
use rl::{Composed, Method, Ppo, PpoConfig};

fn main() {
    let mut args = std::env::args().skip(1);
    let kind = args.next().unwrap_or_else(|| "cep_ppo_fixed".into());
    let sigma_h = (kind == "cep_ppo_fixed").then_some(0.3);
    let method = match Method::from_kind(&kind, sigma_h) {
        Ok(Method::Prior) | Err(_) => {
            eprintln!(
                "method `{kind}`: accepted: ppo, cep_ppo_fixed, cep_ppo_learned, \
                 cep_ppo_policy_sigma, cep_ppo_policy_sigma_fixed, residual_ppo, bc_ppo"
            );
            std::process::exit(2);
        }
        Ok(m) => m,
    };
    let fits: usize = args.next().map_or(3, |a| a.parse().unwrap());
    let steps: usize = args.next().map_or(4200, |a| a.parse().unwrap());
    let num_envs: usize = args.next().map_or(6, |a| a.parse().unwrap());
    let mut cfg = PpoConfig {
        steps_per_fit: steps,
        num_envs,
        actor_out_gain: if method == Method::ResidualPpo {
            0.0
        } else {
            0.01
        },
        ..PpoConfig::default()
    };
    method.configure(&mut cfg);
    let envs = (0..cfg.num_envs as u64)
        .map(|i| {
            let prior = method.uses_prior().then(|| {
                std::sync::Arc::new(PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap())
                    as std::sync::Arc<dyn cep::Prior>
            });
            Composed::new(
                PuckHit::new(EnvConfig::default(), i).unwrap(),
                method,
                prior,
                0,
            )
        })
        .collect();
    let mut ppo = Ppo::new(envs, cfg, 1).unwrap();
    for _ in 0..fits {
        let m = ppo.fit().unwrap();
        println!(
            "fit {} steps {} eps {} return {:.1} coll/ep {:.2} dist {:.3} pl {:.4} vl {:.1} kl {:.5} clip {:.3} ev {:.3} std {:.3} sps {:.0} env {:.2}s comp {:.2}s phys {:.2}s inf {:.2}s upd {:.2}s",
            m.fit,
            m.env_steps,
            m.episodes,
            m.episodic_return,
            m.collisions_per_episode,
            m.final_distance,
            m.policy_loss,
            m.value_loss,
            m.approx_kl,
            m.clip_fraction,
            m.explained_variance,
            m.mean_std,
            m.steps_per_second,
            m.env_seconds,
            m.composer_cpu_seconds,
            m.physics_cpu_seconds,
            m.inference_seconds,
            m.update_seconds
        );
    }
}
