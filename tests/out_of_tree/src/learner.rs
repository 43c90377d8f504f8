//! `hill_climb`, a learner of this crate's own: a linear policy a_H = W [s; 1], and each fit
//! tries W + σ ε against W on the same episodes (the same reset seeds), keeping the better.
//! Its episode metrics come from `rl::EpisodeStatistics`, as PPO's do.

use env::Env;
use rand::{SeedableRng, rngs::StdRng};
use rand_distr::{Distribution, StandardNormal};
use rl::{Composed, EpisodeStatistics, FitMetrics, Learner, Policy, RlError};
use serde::{Deserialize, Serialize};
use train::{LearnerInputs, TrainEnv};

/// `[learner]`'s keys: episodes per policy and fit, and the perturbation's σ.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HillClimbConfig {
    /// Episodes each of W and W + σ ε is run for, per fit.
    pub episodes: usize,
    /// The perturbation's standard deviation.
    pub sigma: f64,
}

impl Default for HillClimbConfig {
    fn default() -> Self {
        Self {
            episodes: 2,
            sigma: 0.1,
        }
    }
}

/// What the next fit depends on.
#[derive(Default, Serialize, Deserialize)]
struct State {
    fit: usize,
    env_steps: usize,
    w: Vec<f64>,
}

/// The learner over env 0 of the run.
pub struct HillClimb {
    cfg: HillClimbConfig,
    env: Composed<TrainEnv>,
    seed: u64,
    state: State,
}

impl HillClimb {
    /// The learner, W = 0, for `train`'s registry.
    pub fn build(cfg: &HillClimbConfig, run: &LearnerInputs) -> Result<Box<dyn Learner>, String> {
        if cfg.episodes == 0 || cfg.sigma.is_nan() || cfg.sigma <= 0.0 {
            return Err("needs episodes >= 1 and sigma > 0".into());
        }
        Ok(Box::new(Self {
            cfg: cfg.clone(),
            env: (run.make_env)(0)?,
            seed: run.seed,
            state: State::default(),
        }))
    }

    fn act(w: &[f64], obs: &[f64]) -> Vec<f64> {
        w.chunks(obs.len() + 1)
            .map(|row| row[obs.len()] + row.iter().zip(obs).map(|(a, b)| a * b).sum::<f64>())
            .collect()
    }

    /// The mean return of `w` over the fit's episodes, each step recorded in `stats`.
    fn episodes(
        &mut self,
        w: &[f64],
        seed: u64,
        stats: &mut EpisodeStatistics,
    ) -> Result<(f64, usize), RlError> {
        let (mut total, mut steps) = (0.0, 0);
        for k in 0..self.cfg.episodes {
            let mut obs = self.env.reset(Some(seed.wrapping_add(k as u64)));
            loop {
                let step = self.env.step(&Self::act(w, &obs))?;
                total += step.reward;
                steps += 1;
                stats.record(0, step.reward, &step.info, step.done());
                if step.done() {
                    break;
                }
                obs = step.obs;
            }
        }
        Ok((total / self.cfg.episodes as f64, steps))
    }
}

impl Learner for HillClimb {
    fn fit(&mut self) -> Result<FitMetrics, RlError> {
        let start = std::time::Instant::now();
        let seed = self.seed ^ (self.state.fit as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut rng = StdRng::seed_from_u64(seed);
        let width = self.env.observation_space().dim() + 1;
        self.state
            .w
            .resize(self.env.action_space().dim() * width, 0.0);
        let w = self.state.w.clone();
        let tried: Vec<f64> = w
            .iter()
            .map(|x| x + self.cfg.sigma * Distribution::<f64>::sample(&StandardNormal, &mut rng))
            .collect();
        let mut stats = EpisodeStatistics::new(1, 1.0);
        let (kept, a) = self.episodes(&w, seed, &mut stats)?;
        let (better, b) = self.episodes(&tried, seed, &mut stats)?;
        stats.record_scalar("accepted", f64::from(u8::from(better > kept)));
        if better > kept {
            self.state.w = tried;
        }
        self.state.env_steps += a + b;
        self.state.fit += 1;
        let mut m = FitMetrics {
            fit: self.state.fit - 1,
            env_steps: self.state.env_steps,
            steps_per_second: (a + b) as f64 / start.elapsed().as_secs_f64(),
            ..FitMetrics::unmeasured()
        };
        stats.end_fit(&mut m);
        Ok(m)
    }

    fn state(&self) -> Result<Vec<u8>, RlError> {
        serde_json::to_vec(&self.state).map_err(|e| RlError::Checkpoint(e.to_string()))
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<usize, RlError> {
        self.state =
            serde_json::from_slice(bytes).map_err(|e| RlError::Checkpoint(e.to_string()))?;
        Ok(self.state.fit)
    }

    fn policy(&self) -> Policy {
        let w = self.state.w.clone();
        Box::new(move |obs| Self::act(&w, obs))
    }
}
