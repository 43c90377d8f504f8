//! A user task through `train` (README, "Writing your own environment"): reach_2d, a point driven
//! in velocity to a goal drawn per episode under a wall it must not cross (a collision);
//! observation (x, y, goal_x, goal_y). Its prior is declared in custom_task.toml.

use env::{ActionError, BoxSpace, Env, Step};
use rand::{RngExt, SeedableRng, rngs::StdRng};
use serde::{Deserialize, Serialize};

/// `[env]`: steps per episode and the speed bound (m/s); the period is 0.05 s, the wall y = 0.8.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct Reach2dConfig {
    episode_steps: usize,
    max_speed: f64,
}

impl Default for Reach2dConfig {
    fn default() -> Self {
        Self {
            episode_steps: 100,
            max_speed: 1.0,
        }
    }
}

/// What `train` counts of a step (collisions, final distance, and on an episode's last step its
/// closest approach to the wall), through `env::StepStats`.
#[derive(Debug, Clone)]
pub(crate) struct Reach2dInfo(bool, f64, Option<f64>);

impl env::StepStats for Reach2dInfo {
    fn collision(&self) -> bool {
        self.0
    }
    fn distance(&self) -> Option<f64> {
        Some(self.1)
    }
    /// A per-episode metric: logged as the metrics.csv column `closest_wall_gap`.
    fn episode_scalars(&self) -> Vec<(&'static str, f64)> {
        self.2
            .map(|gap| vec![("closest_wall_gap", gap)])
            .unwrap_or_default()
    }
}

pub(crate) struct Reach2d {
    cfg: Reach2dConfig,
    s: [f64; 4],
    t: usize,
    /// The smallest 0.8 − y of the episode so far.
    closest: f64,
    rng: StdRng,
    spaces: [BoxSpace; 2],
}

impl Reach2d {
    pub(crate) fn new(cfg: &Reach2dConfig, seed: u64) -> Result<Self, String> {
        if cfg.episode_steps == 0 || cfg.max_speed.is_nan() || cfg.max_speed <= 0.0 {
            return Err("needs episode_steps >= 1 and max_speed > 0".into());
        }
        let spaces = [
            BoxSpace::symmetric(4, f64::INFINITY),
            BoxSpace::symmetric(2, cfg.max_speed),
        ];
        let rng = StdRng::seed_from_u64(seed);
        Ok(Self {
            cfg: cfg.clone(),
            s: [0.0; 4],
            t: 0,
            closest: f64::INFINITY,
            rng,
            spaces,
        })
    }
}

impl Env for Reach2d {
    type Info = Reach2dInfo;
    fn observation_space(&self) -> &BoxSpace {
        &self.spaces[0]
    }
    fn action_space(&self) -> &BoxSpace {
        &self.spaces[1]
    }
    fn spec(&self) -> env::EnvSpec {
        env::EnvSpec {
            control_period: Some(0.05),
            max_episode_steps: Some(self.cfg.episode_steps),
        }
    }
    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        if let Some(seed) = seed {
            self.rng = StdRng::seed_from_u64(seed);
        }
        // Start low, the goal near the wall, some beyond it: get close without crossing.
        let mut u = |lo: f64, hi: f64| self.rng.random_range(lo..hi);
        self.s = [u(-1.0, 1.0), u(-1.0, 0.0), u(-1.0, 1.0), u(0.7, 1.0)];
        self.t = 0;
        self.closest = 0.8 - self.s[1];
        self.s.to_vec()
    }
    fn step(&mut self, action: &[f64]) -> Result<Step<Reach2dInfo>, ActionError> {
        self.spaces[1].check(action)?;
        if self.t >= self.cfg.episode_steps {
            return Err(ActionError::NeedsReset);
        }
        for (i, a) in action.iter().enumerate() {
            self.s[i] += 0.05 * self.spaces[1].clip(i, *a);
        }
        self.t += 1;
        let distance = (self.s[0] - self.s[2]).hypot(self.s[1] - self.s[3]);
        let crossed = self.s[1] > 0.8;
        self.closest = self.closest.min(0.8 - self.s[1]);
        let truncated = self.t == self.cfg.episode_steps;
        Ok(Step {
            obs: self.s.to_vec(),
            reward: -distance * distance - f64::from(u8::from(crossed)),
            terminated: false,
            truncated,
            info: Reach2dInfo(crossed, distance, truncated.then_some(self.closest)),
        })
    }
}

/// Registers `reach_2d` with `train`.
pub fn register() {
    train::register_env("reach_2d", Reach2d::new);
}

#[allow(dead_code)] // the test includes this file for `register` only
fn main() -> std::process::ExitCode {
    register();
    train::cli_main()
}
