//! A learner of one's own through `train`: REINFORCE (Williams 1992) with a linear Gaussian
//! policy a_H ~ N(W [s; 1], σ² I) as `[learner] kind = "reinforce"`, given what PPO gets: any
//! env and composer, metrics.csv, TensorBoard, checkpoints, resume and `train eval`: run it with
//! `--config crates/train/examples/custom_learner.toml`.

use env::Env;
use rand::{SeedableRng, rngs::StdRng};
use rand_distr::{Distribution, StandardNormal};
use rl::{Composed, EpisodeStatistics, FitMetrics, Learner, Policy, RlError};
use serde::{Deserialize, Serialize};
use train::{LearnerInputs, TrainEnv};

/// `[learner]`'s keys: `episodes` per fit, the ascent's step size `lr`, the policy's σ `std`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReinforceConfig {
    episodes: usize,
    lr: f64,
    std: f64,
}

impl Default for ReinforceConfig {
    fn default() -> Self {
        Self {
            episodes: 4,
            lr: 1e-4,
            std: 0.3,
        }
    }
}

/// A checkpoint: all the next fit depends on (its noise is seeded by the fit; W sized at fit 0).
#[derive(Default, Serialize, Deserialize)]
struct State {
    fit: usize,
    env_steps: usize,
    w: Vec<f64>,
}

/// The learner over env 0 of the run.
pub struct Reinforce {
    cfg: ReinforceConfig,
    env: Composed<TrainEnv>,
    seed: u64,
    state: State,
}

impl Reinforce {
    /// The learner, W = 0, for `train`'s registry.
    pub fn build(cfg: &ReinforceConfig, run: &LearnerInputs) -> Result<Box<dyn Learner>, String> {
        Ok(Box::new(Self {
            cfg: cfg.clone(),
            env: (run.make_env)(0)?,
            seed: run.seed,
            state: State::default(),
        }))
    }

    /// μ = W [s; 1].
    fn mean(w: &[f64], obs: &[f64]) -> Vec<f64> {
        w.chunks(obs.len() + 1)
            .map(|row| row[obs.len()] + row.iter().zip(obs).map(|(a, b)| a * b).sum::<f64>())
            .collect()
    }
}

impl Learner for Reinforce {
    fn fit(&mut self) -> Result<FitMetrics, RlError> {
        let start = std::time::Instant::now();
        let fit_seed = self.seed ^ (self.state.fit as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut rng = StdRng::seed_from_u64(fit_seed);
        let act_dim = self.env.action_space().dim();
        self.state
            .w
            .resize(act_dim * (self.env.observation_space().dim() + 1), 0.0);
        let (n, var) = (self.cfg.episodes, self.cfg.std * self.cfg.std);
        let (mut returns, mut visited) = (vec![0.0; n], Vec::new());
        // Returns, collisions, distances and the task's metrics, as PPO reports them.
        let mut stats = EpisodeStatistics::new(1, 1.0);
        for (k, ret) in returns.iter_mut().enumerate() {
            let mut obs = self.env.reset(Some(fit_seed.wrapping_add(k as u64)));
            loop {
                let noise: Vec<f64> = (0..act_dim)
                    .map(|_| self.cfg.std * Distribution::<f64>::sample(&StandardNormal, &mut rng))
                    .collect();
                let mu = Self::mean(&self.state.w, &obs);
                let a: Vec<f64> = mu.iter().zip(&noise).map(|(m, e)| m + e).collect();
                let step = self.env.step(&a)?;
                *ret += step.reward;
                stats.record(0, step.reward, &step.info, step.done());
                let done = step.done();
                visited.push((k, std::mem::replace(&mut obs, step.obs), noise));
                if done {
                    break;
                }
            }
        }
        // W += lr ⟨(G − b) ∇_W log π⟩, ∇_W log π = (a − μ) [s; 1]ᵀ / σ², b the fit's mean return.
        let baseline = returns.iter().sum::<f64>() / n as f64;
        let scale = self.cfg.lr / visited.len() as f64;
        for (k, obs, noise) in &visited {
            let rows = self.state.w.chunks_mut(obs.len() + 1);
            for (row, e) in rows.zip(noise) {
                let g = scale * (returns[*k] - baseline) * e / var;
                row.iter_mut()
                    .zip(obs.iter().chain([&1.0]))
                    .for_each(|(w, x)| *w += g * x);
            }
        }
        self.state.env_steps += visited.len();
        self.state.fit += 1;
        let mut metrics = FitMetrics {
            fit: self.state.fit - 1,
            env_steps: self.state.env_steps,
            mean_std: self.cfg.std,
            steps_per_second: visited.len() as f64 / start.elapsed().as_secs_f64(),
            ..FitMetrics::unmeasured()
        };
        stats.end_fit(&mut metrics);
        Ok(metrics)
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
        Box::new(move |obs| Self::mean(&w, obs))
    }
}

/// Registers `reinforce` with `train`.
pub fn register() {
    train::register_learner("reinforce", Reinforce::build);
}

#[allow(dead_code)] // the test includes this file for `register` only
fn main() -> std::process::ExitCode {
    register();
    train::cli_main()
}
