//! The composers' limits (paper): Σ_H → 0 gives μ_H when it is feasible, Σ_H → ∞ gives the prior
//! optimum; residual PPO adds a_H to the prior's optimum, and at initialisation returns exactly
//! the prior action.

use cep::Prior;
use env::Env;
use env::puck_hit::{EnvConfig, PuckHit};
use env::puck_hit::{PuckHitPrior, PuckHitPriorConfig};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rl::{Method, Ppo, PpoConfig, compose};

fn states(count: usize) -> Vec<Vec<f64>> {
    let mut env = PuckHit::new(EnvConfig::default(), 0).unwrap();
    let mut rng = StdRng::seed_from_u64(4);
    let mut out = Vec::new();
    for ep in 0..count {
        let mut obs = env.reset(Some(ep as u64));
        for _ in 0..rng.random_range(0..200) {
            let a: [f64; 3] = [0; 3].map(|_| rng.random_range(-1.0..1.0));
            obs = env.step(&a).unwrap().obs;
        }
        out.push(obs);
    }
    out
}

#[test]
fn tiny_sigma_h_gives_mu_h_and_huge_sigma_h_gives_the_prior() {
    let prior = PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap();
    let mut rng = StdRng::seed_from_u64(9);
    let mut checked = 0;
    for obs in states(40) {
        let a_star = prior.optimum(&obs, 1).unwrap().action;
        // μ_H upwards (feasible under the table constraint) and inside the speed box.
        let mu_h = [
            rng.random_range(-1.5..1.5),
            rng.random_range(-1.5..1.5),
            rng.random_range(0.1..1.5),
        ];
        let tight = compose(
            Method::CepPpoFixed { sigma_h: 1e-4 },
            Some(&prior),
            &obs,
            &mu_h,
            1,
        )
        .unwrap();
        for i in 0..3 {
            assert!(
                (tight[i] - mu_h[i]).abs() < 2e-3,
                "Σ_H → 0: {tight:?} vs μ_H {mu_h:?}"
            );
        }
        let loose = compose(
            Method::CepPpoFixed { sigma_h: 1e3 },
            Some(&prior),
            &obs,
            &mu_h,
            1,
        )
        .unwrap();
        for i in 0..3 {
            assert!(
                (loose[i] - a_star[i]).abs() < 2e-2,
                "Σ_H → ∞: {loose:?} vs a* {a_star:?}"
            );
        }
        // The learned-Σ_H form with log σ_H at the same extremes agrees.
        let learned_tight = [
            mu_h[0],
            mu_h[1],
            mu_h[2],
            1e-4f64.ln(),
            1e-4f64.ln(),
            1e-4f64.ln(),
        ];
        let lt = compose(
            Method::CEP_PPO_LEARNED,
            Some(&prior),
            &obs,
            &learned_tight,
            1,
        )
        .unwrap();
        assert!((0..3).all(|i| (lt[i] - mu_h[i]).abs() < 2e-3), "{lt:?}");
        checked += 1;
    }
    assert_eq!(checked, 40);
}

/// a = a* + a_H for any residual a_H, and through the composed env the step the inner env takes
/// is that sum.
#[test]
fn residual_adds_the_agent_action_to_the_prior_optimum() {
    let prior = PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap();
    let mut rng = StdRng::seed_from_u64(9);
    for obs in states(10) {
        let a_h: Vec<f64> = (0..3).map(|_| rng.random_range(-0.5..0.5)).collect();
        let a_star = prior.optimum(&obs, 3).unwrap().action;
        let a = compose(Method::ResidualPpo, Some(&prior), &obs, &a_h, 3).unwrap();
        for j in 0..3 {
            assert_eq!(a[j], a_star[j] + a_h[j]);
            assert!(a_h[j] != 0.0 && a[j] != a_star[j]);
        }
    }
    let mut env = rl::Composed::new(
        PuckHit::new(EnvConfig::default(), 0).unwrap(),
        Method::ResidualPpo,
        Some(std::sync::Arc::new(prior.clone())),
        3,
    );
    let obs = env.reset(Some(5));
    let a_h = [0.3, -0.2, 0.1];
    let step = env.step(&a_h).unwrap();
    let a_star = prior.optimum(&obs, 3).unwrap().action;
    let expected: Vec<f64> = (0..3).map(|j| a_star[j] + a_h[j]).collect();
    assert_eq!(step.info.env_action, expected);
}

/// With the output gain residual runs default to (0), the residual mean is zero and the first
/// actions are the prior's.
#[test]
fn residual_at_initialisation_is_exactly_the_prior() {
    let cfg = PpoConfig {
        num_envs: 2,
        steps_per_fit: 2,
        actor_out_gain: 0.0,
        ..PpoConfig::default()
    };
    let envs = (0..2)
        .map(|i| PuckHit::new(EnvConfig::default(), i).unwrap())
        .collect();
    let ppo = Ppo::new(envs, cfg, 0).unwrap();
    let mean = ppo.actor().mean.to_plain();
    let prior = PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap();
    for obs in states(20) {
        let x: Vec<f32> = obs.iter().map(|&v| v as f32).collect();
        let mu: Vec<f64> = mean.forward(&x, 1).iter().map(|&v| v as f64).collect();
        assert_eq!(mu, vec![0.0; 3]);
        let a = compose(Method::ResidualPpo, Some(&prior), &obs, &mu, 3).unwrap();
        assert_eq!(a, prior.optimum(&obs, 3).unwrap().action.to_vec());
    }
}

/// A method that composes with a prior, asked without one, is an error naming the method.
#[test]
fn composing_without_a_prior_is_an_error() {
    let obs = states(1).remove(0);
    for method in [Method::Prior, Method::ResidualPpo, Method::CEP_PPO_LEARNED] {
        let a_h = vec![0.1; method.agent_dim(3)];
        assert_eq!(
            compose(method, None, &obs, &a_h, 0),
            Err(rl::ComposeError::MissingPrior(method))
        );
    }
    assert_eq!(
        compose(Method::Ppo, None, &obs, &[0.1; 3], 0),
        Ok(vec![0.1; 3])
    );
}

/// A composer keeps its own totals: steps, CPU seconds and σ_H summed since it was built,
/// through resets; the learner reads their change over a fit.
#[test]
fn the_composer_totals_its_own_steps_and_sigma_h() {
    let prior = PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap();
    let mut env = rl::Composed::new(
        PuckHit::new(EnvConfig::default(), 0).unwrap(),
        Method::CEP_PPO_LEARNED,
        Some(std::sync::Arc::new(prior)),
        1,
    );
    env.reset(Some(2));
    let log_half = 0.5f64.ln();
    let a_h = [0.1, 0.0, 0.0, log_half, log_half, log_half];
    for _ in 0..3 {
        env.step(&a_h).unwrap();
    }
    let earlier = env.totals();
    assert_eq!(earlier.steps, 3);
    assert_eq!(earlier.sigma_h_steps, 3);
    assert!((earlier.sigma_h_sum - 1.5).abs() < 1e-12, "{earlier:?}");
    assert!(earlier.compose_seconds > 0.0 && earlier.physics_seconds > 0.0);
    env.reset(Some(3));
    let last = env.step(&a_h).unwrap();
    env.step(&a_h).unwrap();
    assert_eq!(
        last.info.totals.steps, 4,
        "the info carries the totals after its step"
    );
    let fit = env.totals().since(&earlier);
    assert_eq!((fit.steps, fit.sigma_h_steps), (2, 2));
    assert!((fit.sigma_h_sum - 1.0).abs() < 1e-12);
    // Plain PPO has no σ_H.
    let mut plain = rl::Composed::new(
        PuckHit::new(EnvConfig::default(), 0).unwrap(),
        Method::Ppo,
        None,
        1,
    );
    plain.reset(None);
    plain.step(&[0.1, 0.0, 0.0]).unwrap();
    assert_eq!((plain.totals().steps, plain.totals().sigma_h_steps), (1, 0));
}

/// A prior of the user's own: a Gaussian around a fixed action, in closed form.
#[derive(Debug)]
struct Around {
    goal: Vec<f64>,
    variance: f64,
}

impl cep::Prior for Around {
    fn decide(
        &self,
        _obs: &[f64],
        high_level: Option<&cep::Gaussian>,
        _seed: u64,
    ) -> Result<cep::PriorAction, cep::CepError> {
        let action = match high_level {
            None => self.goal.clone(),
            Some(h) => {
                let own = cep::Gaussian::isotropic(&self.goal, self.variance)?;
                cep::gaussian_product(&[(1.0, &own), (1.0, h)]).0
            }
        };
        Ok(cep::PriorAction {
            action,
            fallback: false,
        })
    }
}

#[test]
fn every_composer_takes_a_user_prior() {
    let prior = Around {
        goal: vec![0.0, 1.0, -1.0],
        variance: 1.0,
    };
    let obs = [0.0; 18];
    let a_h = [1.0, 1.0, 1.0];
    let p: Option<&dyn cep::Prior> = Some(&prior);
    assert_eq!(
        compose(Method::Prior, p, &obs, &a_h, 0).unwrap(),
        prior.goal
    );
    assert_eq!(
        compose(Method::ResidualPpo, p, &obs, &a_h, 0).unwrap(),
        [1.0, 2.0, 0.0]
    );
    // Equal variances: the product's mean is halfway between a_H and the prior's goal.
    assert_eq!(
        compose(Method::CepPpoFixed { sigma_h: 1.0 }, p, &obs, &a_h, 0).unwrap(),
        [0.5, 1.0, 0.0]
    );
    // Learned Σ_H, log σ_H = 0 (σ_H = 1): the same.
    let learned = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
    assert_eq!(
        compose(Method::CEP_PPO_LEARNED, p, &obs, &learned, 0).unwrap(),
        [0.5, 1.0, 0.0]
    );
    // And through the env wrapper.
    let mut env = rl::Composed::new(
        PuckHit::new(EnvConfig::default(), 0).unwrap(),
        Method::CepPpoFixed { sigma_h: 1.0 },
        Some(std::sync::Arc::new(prior)),
        0,
    );
    env.reset(None);
    let step = env.step(&a_h).unwrap();
    assert_eq!(step.info.env_action, [0.5, 1.0, 0.0]);
}

/// The learned head's start and the policy-σ reading compose the Gaussians they say: a head at
/// zero from σ_H0 is the fixed σ_H0, and the policy-σ kinds read the last half as log σ itself.
#[test]
fn the_sigma_h_start_and_the_policy_sigma_compose_their_gaussians() {
    let prior = PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap();
    let mut rng = StdRng::seed_from_u64(5);
    for obs in states(10) {
        let mu: [f64; 3] = [0; 3].map(|_| rng.random_range(-1.0..1.0));
        let at_zero = [mu[0], mu[1], mu[2], 0.0, 0.0, 0.0];
        let head = compose(
            Method::CepPpoLearned { sigma_h0: 3.0 },
            Some(&prior),
            &obs,
            &at_zero,
            1,
        );
        let fixed = compose(
            Method::CepPpoFixed { sigma_h: 3.0 },
            Some(&prior),
            &obs,
            &mu,
            1,
        );
        let (head, fixed) = (head.unwrap(), fixed.unwrap());
        for i in 0..3 {
            assert!((head[i] - fixed[i]).abs() < 1e-9, "{head:?} vs {fixed:?}");
        }
        let log_sigma = 0.3f64.ln();
        let a = [mu[0], mu[1], mu[2], log_sigma, log_sigma, log_sigma];
        let policy = compose(Method::CepPpoPolicySigma, Some(&prior), &obs, &a, 1).unwrap();
        let frozen = compose(Method::CepPpoPolicySigmaFixed, Some(&prior), &obs, &a, 1).unwrap();
        let fixed = compose(
            Method::CepPpoFixed { sigma_h: 0.3 },
            Some(&prior),
            &obs,
            &mu,
            1,
        );
        let fixed = fixed.unwrap();
        assert_eq!(policy, frozen);
        for i in 0..3 {
            assert!(
                (policy[i] - fixed[i]).abs() < 1e-9,
                "{policy:?} vs {fixed:?}"
            );
        }
    }
    assert_eq!(Method::CepPpoPolicySigma.agent_dim(3), 6);
    assert!(Method::CepPpoPolicySigmaFixed.frozen_policy_std());
    assert!(!Method::CepPpoPolicySigma.frozen_policy_std());
}

/// A PuckHit that counts its resets.
struct CountingResets {
    env: PuckHit,
    resets: std::sync::Arc<std::sync::atomic::AtomicUsize>,
}

impl Env for CountingResets {
    type Info = <PuckHit as Env>::Info;
    fn observation_space(&self) -> &env::BoxSpace {
        self.env.observation_space()
    }
    fn action_space(&self) -> &env::BoxSpace {
        self.env.action_space()
    }
    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        self.resets
            .fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        self.env.reset(seed)
    }
    fn step(&mut self, action: &[f64]) -> Result<env::Step<Self::Info>, env::ActionError> {
        self.env.step(action)
    }
}

/// The composer leaves the first reset to its user (Gymnasium's order): wrapped in a VecEnv, each
/// env is reset once before its first step, and a composer stepped before any reset refuses.
#[test]
fn a_composed_env_is_reset_only_by_its_user_and_refuses_a_step_before_it() {
    let prior: std::sync::Arc<dyn Prior> =
        std::sync::Arc::new(PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap());
    let resets = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let composed = |seed| {
        rl::Composed::new(
            CountingResets {
                env: PuckHit::new(EnvConfig::default(), seed).unwrap(),
                resets: resets.clone(),
            },
            Method::CEP_PPO_LEARNED,
            Some(prior.clone()),
            seed,
        )
    };
    let a_h = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut alone = composed(0);
    assert_eq!(alone.step(&a_h), Err(env::ActionError::NeedsReset));
    alone.reset(Some(0));
    assert!(alone.step(&a_h).is_ok());
    resets.store(0, std::sync::atomic::Ordering::SeqCst);
    let mut venv = env::VecEnv::new((0..4).map(composed).collect(), 2).unwrap();
    venv.reset(0);
    venv.step(&a_h.repeat(4)).unwrap();
    assert_eq!(resets.load(std::sync::atomic::Ordering::SeqCst), 4);
}

/// A composed env tells its env's time (Gymnasium's `dt` and time limit), as the viewers and the
/// prior's evaluation fits read it.
#[test]
fn a_composed_env_has_its_envs_control_period_and_time_limit() {
    let cfg = EnvConfig {
        ctrl_dt: 1.0 / 60.0,
        sim_dt: 1.0 / 240.0,
        episode_steps: 90,
        ..EnvConfig::default()
    };
    let env = rl::Composed::new(PuckHit::new(cfg, 0).unwrap(), Method::Ppo, None, 0);
    let spec = env.spec();
    assert_eq!(spec.control_period, Some(1.0 / 60.0));
    assert_eq!(spec.max_episode_steps, Some(90));
    assert_eq!(spec.render_fps(), Some(60.0));
    let reach = env::kuka_reach::KukaReach::new(
        env::kuka_reach::ReachConfig {
            rate_hz: 250.0,
            ..Default::default()
        },
        0,
    )
    .unwrap();
    assert_eq!(reach.spec().control_period, Some(1.0 / 250.0));
}

/// The composed env declares the bounded agent space its composer accepts (the one the Python
/// composers declare too): residual PPO's reaches the whole box from any a*, the learned head's
/// bounds log σ_H to the composer's clip range.
#[test]
fn a_composed_env_declares_its_bounded_agent_space() {
    let env = || PuckHit::new(EnvConfig::default(), 0).unwrap();
    let prior: std::sync::Arc<dyn Prior> =
        std::sync::Arc::new(PuckHitPrior::new(PuckHitPriorConfig::default()).unwrap());
    let bound = env().action_space().high[0];
    let residual = rl::Composed::new(env(), Method::ResidualPpo, Some(prior.clone()), 0);
    assert_eq!(
        residual.action_space(),
        &env::BoxSpace::symmetric(3, 2.0 * bound)
    );
    let learned = rl::Composed::new(env(), Method::CEP_PPO_LEARNED, Some(prior), 0);
    let space = learned.action_space();
    assert_eq!(space.dim(), 6);
    assert_eq!(space.high[..3], [bound; 3]);
    assert_eq!(
        (space.low[3], space.high[5]),
        (rl::LOG_SIGMA_H_RANGE.0, rl::LOG_SIGMA_H_RANGE.1)
    );
    // A head that starts at σ_H0 outputs log σ_H − log σ_H0: its bounds move with it, so the
    // σ_H the composer uses at either end is the range's.
    let head = Method::CepPpoLearned { sigma_h0: 3.0 };
    let space = head.agent_space(&env().action_space().clone(), 3);
    for a_h in [&space.low, &space.high] {
        let sigma = head.sigma_h(a_h).unwrap()[0];
        assert!(
            [rl::LOG_SIGMA_H_RANGE.0, rl::LOG_SIGMA_H_RANGE.1]
                .iter()
                .any(|l| (sigma.ln() - l).abs() < 1e-9)
        );
    }
}
