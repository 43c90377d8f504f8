//! Steps N environments in parallel on a rayon pool of its own, resetting finished ones.
//!
//! Auto-reset follows Stable-Baselines3's `VecEnv` ("same-step" reset): when env i's episode
//! ends on a step, that step's `obs[i]` is already the first observation of the next episode
//! (drawn from env i's own RNG), its `reward[i]`, `terminated[i]`, `truncated[i]` and `info[i]`
//! are those of the final transition, and the final observation is kept in `final_obs[i]` so that
//! a learner can bootstrap from it on truncation.
//!
//! Each step hands the envs to the pool as one parallel iterator (rayon's work stealing: a thread
//! that the scheduler takes off its core holds up only the env it is stepping, and the other
//! threads take the rest). Each env is stepped once per step, by whichever thread took it, and the
//! results are gathered in env order, so the numbers are the same bits for any thread count and
//! any timing. Where the pool loses to the calling thread alone, because another process holds
//! one of the pool's cores and the batch waits for the env that thread holds, the runner steps on
//! the calling thread alone: it times both ways and takes the faster ([`pacer`]).
use crate::environment::Env;
use crate::error::ActionError;
use rayon::prelude::*;
use std::time::Instant;

mod pacer;
use pacer::{Mode, Pacer};

/// A batch step of [`VecEnv`]: entry i belongs to env i.
#[derive(Debug, Clone, PartialEq)]
pub struct VecStep<I> {
    /// Observations, env-major: `obs[i * obs_dim .. (i + 1) * obs_dim]`; after an auto-reset, the
    /// first observation of the new episode.
    pub obs: Vec<f64>,
    /// Rewards of the transitions just taken.
    pub rewards: Vec<f64>,
    /// Episode reached a terminal state.
    pub terminated: Vec<bool>,
    /// Episode hit the time limit.
    pub truncated: Vec<bool>,
    /// Per-env diagnostics of the transitions just taken.
    pub infos: Vec<I>,
    /// The last observation of an episode that ended on this step; `None` elsewhere.
    pub final_obs: Vec<Option<Vec<f64>>>,
}

/// A batch action was refused; no env was stepped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VecStepError {
    /// The flat action buffer does not hold `num_envs * act_dim` entries.
    #[error("expected {expected} action entries ({num_envs} envs × {act_dim}), got {got}")]
    WrongLength {
        /// `num_envs * act_dim`.
        expected: usize,
        /// Number of envs.
        num_envs: usize,
        /// Action dimension.
        act_dim: usize,
        /// Entries given.
        got: usize,
    },
    /// One env's action is malformed.
    #[error("env {env}: {source}")]
    Action {
        /// Index of the env.
        env: usize,
        /// What is wrong with its action.
        source: ActionError,
    },
}

/// N envs of one type, stepped together.
pub struct VecEnv<E: Env + Send + 'static> {
    slots: Vec<Slot<E>>,
    /// The threads that step the envs; `None` with one thread (the caller steps them).
    pool: Option<rayon::ThreadPool>,
    pacer: Pacer,
    obs_dim: usize,
    act_dim: usize,
}

impl<I> VecStep<I> {
    fn with_capacity(n: usize, obs_dim: usize) -> Self {
        Self {
            obs: Vec::with_capacity(n * obs_dim),
            rewards: Vec::with_capacity(n),
            terminated: Vec::with_capacity(n),
            truncated: Vec::with_capacity(n),
            infos: Vec::with_capacity(n),
            final_obs: Vec::with_capacity(n),
        }
    }
}

/// One env, with its action of the step in flight and what that step gave.
struct Slot<E: Env> {
    env: E,
    action: Vec<f64>,
    outcome: Option<Result<Stepped<E::Info>, ActionError>>,
}

/// One env's share of a [`VecStep`].
struct Stepped<I> {
    obs: Vec<f64>,
    reward: f64,
    terminated: bool,
    truncated: bool,
    info: I,
    final_obs: Option<Vec<f64>>,
}

impl<E: Env> Slot<E> {
    fn step(&mut self) {
        self.outcome = Some(self.env.step(&self.action).map(|step| {
            let (obs, final_obs) = if step.done() {
                (self.env.reset(None), Some(step.obs))
            } else {
                (step.obs, None)
            };
            Stepped {
                obs,
                reward: step.reward,
                terminated: step.terminated,
                truncated: step.truncated,
                info: step.info,
                final_obs,
            }
        }));
    }
}

impl<E: Env + Send + 'static> VecEnv<E> {
    /// Wraps `envs` (at least one, all with the same spaces) to be stepped on `threads` threads
    /// (0 = the number of cores); never more threads than envs.
    ///
    /// # Errors
    /// If the pool's threads cannot be spawned (none is left running).
    ///
    /// # Panics
    /// If `envs` is empty or their spaces differ (programmer errors).
    pub fn new(envs: Vec<E>, threads: usize) -> std::io::Result<Self> {
        assert!(!envs.is_empty(), "VecEnv needs at least one env");
        let obs_dim = envs[0].observation_space().dim();
        let act_dim = envs[0].action_space().dim();
        assert!(
            envs.iter().all(
                |e| e.observation_space().dim() == obs_dim && e.action_space().dim() == act_dim
            ),
            "VecEnv needs envs with identical spaces"
        );
        let threads = match threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            t => t,
        }
        .min(envs.len());
        let pool = if threads > 1 {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .thread_name(|k| format!("vec-env-{k}"))
                .build()
                .map_err(std::io::Error::other)?;
            Some(pool)
        } else {
            None
        };
        let slots = envs
            .into_iter()
            .map(|env| Slot {
                env,
                action: vec![0.0; act_dim],
                outcome: None,
            })
            .collect();
        Ok(Self {
            slots,
            pool,
            pacer: Pacer::new(),
            obs_dim,
            act_dim,
        })
    }

    /// Runs `f` on env `i`.
    ///
    /// # Panics
    /// If `i >= num_envs()`.
    pub fn with_env<R>(&self, i: usize, f: impl FnOnce(&E) -> R) -> R {
        let n = self.slots.len();
        assert!(i < n, "env {i} of {n}");
        f(&self.slots[i].env)
    }

    /// Number of envs.
    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Observation dimension of each env.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action dimension of each env.
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// Resets every env, env i with seed `seed + i` (Gymnasium's vector convention); returns the
    /// observations, env-major.
    ///
    /// The envs reset in parallel on the pool; env i's observation depends only on its seed,
    /// whichever thread resets it.
    pub fn reset(&mut self, seed: u64) -> Vec<f64> {
        let reset =
            |(i, slot): (usize, &mut Slot<E>)| slot.env.reset(Some(seed.wrapping_add(i as u64)));
        let parts: Vec<Vec<f64>> = match &self.pool {
            Some(pool) => {
                let slots = &mut self.slots;
                pool.install(|| {
                    slots
                        .par_iter_mut()
                        .with_max_len(1)
                        .enumerate()
                        .map(reset)
                        .collect()
                })
            }
            None => self.slots.iter_mut().enumerate().map(reset).collect(),
        };
        parts.concat()
    }

    /// Steps env i with `actions[i * act_dim .. (i + 1) * act_dim]`, resetting those whose episode
    /// ends (see the module docs). Every action is checked first; on error nothing is stepped.
    ///
    /// # Panics
    /// If an env panicked while stepping, on any thread (the pool re-raises it here). The runner
    /// may then be left mid-step: drop it rather than step or reset it again.
    pub fn step(&mut self, actions: &[f64]) -> Result<VecStep<E::Info>, VecStepError> {
        let (n, a) = (self.slots.len(), self.act_dim);
        if actions.len() != n * a {
            return Err(VecStepError::WrongLength {
                expected: n * a,
                num_envs: n,
                act_dim: a,
                got: actions.len(),
            });
        }
        // An action is handed to its slot once checked; a refusal further on leaves the slots
        // unstepped, and the next step hands every slot its action again.
        for (env, (slot, action)) in self
            .slots
            .iter_mut()
            .zip(actions.chunks_exact(a))
            .enumerate()
        {
            slot.env
                .action_space()
                .check(action)
                .map_err(|source| VecStepError::Action { env, source })?;
            slot.action.copy_from_slice(action);
        }

        let start = Instant::now();
        match &self.pool {
            None => self.slots.iter_mut().for_each(Slot::step),
            Some(pool) => {
                let mode = self.pacer.next();
                match mode {
                    Mode::Alone => self.slots.iter_mut().for_each(Slot::step),
                    Mode::All => {
                        let slots = &mut self.slots;
                        // Split down to single envs, so that any env not yet started can be
                        // taken by another thread.
                        pool.install(|| slots.par_iter_mut().with_max_len(1).for_each(Slot::step));
                    }
                }
                self.pacer
                    .record(mode, start.elapsed().as_secs_f64() / n as f64);
            }
        }

        let mut out = VecStep::with_capacity(n, self.obs_dim);
        for (env, slot) in self.slots.iter_mut().enumerate() {
            // Only `NeedsReset` can occur after the checks above, and auto-reset rules it out
            // unless an env was handed over with its episode already finished.
            let stepped = slot
                .outcome
                .take()
                .expect("every env was stepped")
                .map_err(|source| VecStepError::Action { env, source })?;
            out.obs.extend_from_slice(&stepped.obs);
            out.rewards.push(stepped.reward);
            out.terminated.push(stepped.terminated);
            out.truncated.push(stepped.truncated);
            out.infos.push(stepped.info);
            out.final_obs.push(stepped.final_obs);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::environment::Step;
    use crate::space::BoxSpace;
    use std::sync::{Arc, Mutex};
    use std::thread::ThreadId;
    use std::time::Duration;

    /// An env that reports the thread that stepped it. A step takes 1 ms, except env `slow`'s,
    /// which takes 30 ms, as a thread that the scheduler took off its core.
    struct Probe {
        index: usize,
        slow: usize,
        space: BoxSpace,
    }

    impl Env for Probe {
        type Info = ThreadId;
        fn observation_space(&self) -> &BoxSpace {
            &self.space
        }
        fn action_space(&self) -> &BoxSpace {
            &self.space
        }
        fn reset(&mut self, _seed: Option<u64>) -> Vec<f64> {
            vec![0.0]
        }
        fn step(&mut self, _action: &[f64]) -> Result<Step<ThreadId>, ActionError> {
            let stall = self.index == self.slow;
            std::thread::sleep(Duration::from_millis(if stall { 30 } else { 1 }));
            Ok(Step {
                obs: vec![self.index as f64],
                reward: 0.0,
                terminated: false,
                truncated: false,
                info: std::thread::current().id(),
            })
        }
    }

    #[test]
    fn the_other_threads_step_every_env_but_the_one_a_stalled_thread_holds() {
        // Two threads, eight envs; env 4 stalls its thread for 30 times an env's step.
        let envs = (0..8)
            .map(|index| Probe {
                index,
                slow: 4,
                space: BoxSpace::symmetric(1, 1.0),
            })
            .collect();
        let mut venv = VecEnv::new(envs, 2).unwrap();
        let mut held = 0;
        for _ in 0..10 {
            let step = venv.step(&[0.0; 8]).unwrap();
            assert_eq!(step.obs, (0..8).map(f64::from).collect::<Vec<_>>());
            let stalled = step.infos[4];
            // A static split would leave env 5 (the rest of env 4's half) to the stalled thread.
            if step.infos.iter().filter(|&&t| t == stalled).count() == 1 {
                held += 1;
            }
        }
        // The pacer probes the calling thread alone now and then (one thread steps all).
        assert!(
            held >= 7,
            "the stalled thread stepped other envs in {} of 10 steps",
            10 - held
        );
    }

    /// An env whose reset returns its seed and records the thread that ran it.
    struct Resets {
        space: BoxSpace,
        threads: Arc<Mutex<Vec<ThreadId>>>,
    }

    impl Env for Resets {
        type Info = ();
        fn observation_space(&self) -> &BoxSpace {
            &self.space
        }
        fn action_space(&self) -> &BoxSpace {
            &self.space
        }
        fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
            self.threads
                .lock()
                .unwrap()
                .push(std::thread::current().id());
            // Long enough that the other threads take envs of their own.
            std::thread::sleep(Duration::from_millis(5));
            vec![seed.unwrap() as f64]
        }
        fn step(&mut self, _action: &[f64]) -> Result<Step<()>, ActionError> {
            unreachable!("the test only resets")
        }
    }

    #[test]
    fn reset_runs_each_env_once_in_parallel_and_keeps_env_order() {
        let threads = Arc::new(Mutex::new(Vec::new()));
        let envs = (0..7)
            .map(|_| Resets {
                space: BoxSpace::symmetric(1, 1.0),
                threads: threads.clone(),
            })
            .collect();
        let mut venv = VecEnv::new(envs, 3).unwrap();
        assert_eq!(
            venv.reset(10),
            (10..17).map(|s| s as f64).collect::<Vec<_>>()
        );
        let mut seen = threads.lock().unwrap().clone();
        assert_eq!(seen.len(), 7, "one reset per env");
        seen.sort_by_key(|t| format!("{t:?}"));
        seen.dedup();
        assert!(seen.len() > 1, "the envs reset on more than one thread");
    }
}
