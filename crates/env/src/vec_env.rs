//! Steps N environments in parallel on worker threads of its own, resetting finished ones.
//!
//! Auto-reset follows Stable-Baselines3's `VecEnv` ("same-step" reset): when env i's episode
//! ends on a step, that step's `obs[i]` is already the first observation of the next episode
//! (drawn from env i's own RNG), its `reward[i]`, `terminated[i]`, `truncated[i]` and `info[i]`
//! are those of the final transition, and the final observation is kept in `final_obs[i]` so that
//! a learner can bootstrap from it on truncation.
//!
//! The envs are split into one contiguous chunk per thread, and every env stays in its chunk for
//! the runner's life: each env is stepped by exactly one thread, in order, and results are
//! gathered in env order, so the numbers are the same bits for any thread count.
//!
//! The calling thread steps the first chunk itself; each other chunk lives on a worker thread that
//! spins briefly for the next step before it parks. A PuckHit step takes ~3 µs, so waking a
//! parked thread (tens of µs on this VM) on every step would eat the gain: a rayon scope per step
//! reached 1.2–1.3× on 2 threads, this hand-off reaches the ~1.9× of two independent loops.
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::environment::Env;
use crate::error::ActionError;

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
    shared: Arc<Shared<E>>,
    workers: Vec<Worker>,
    num_envs: usize,
    obs_dim: usize,
    act_dim: usize,
}

/// The envs of one thread, with the actions of the step in flight and the chunk's share of the
/// batch result, assembled by the thread that stepped it.
struct Chunk<E: Env> {
    envs: Vec<E>,
    actions: Vec<f64>,
    out: VecStep<E::Info>,
    /// The first refusal in this chunk, by index within the chunk.
    error: Option<(usize, ActionError)>,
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

    fn clear(&mut self) {
        self.obs.clear();
        self.rewards.clear();
        self.terminated.clear();
        self.truncated.clear();
        self.infos.clear();
        self.final_obs.clear();
    }

    /// Moves `other`'s entries to the end of `self`.
    fn append(&mut self, other: &mut Self) {
        self.obs.extend_from_slice(&other.obs);
        self.rewards.extend_from_slice(&other.rewards);
        self.terminated.extend_from_slice(&other.terminated);
        self.truncated.extend_from_slice(&other.truncated);
        self.infos.append(&mut other.infos);
        self.final_obs.append(&mut other.final_obs);
        other.clear();
    }
}

impl<E: Env> Chunk<E> {
    fn step(&mut self) {
        let act_dim = self.actions.len() / self.envs.len();
        self.out.clear();
        self.error = None;
        let out = &mut self.out;
        for (i, (env, action)) in self
            .envs
            .iter_mut()
            .zip(self.actions.chunks_exact(act_dim))
            .enumerate()
        {
            let step = match env.step(action) {
                Ok(step) => step,
                Err(e) => {
                    self.error.get_or_insert((i, e));
                    continue;
                }
            };
            if step.done() {
                out.obs.extend_from_slice(&env.reset(None));
                out.final_obs.push(Some(step.obs));
            } else {
                out.obs.extend_from_slice(&step.obs);
                out.final_obs.push(None);
            }
            out.rewards.push(step.reward);
            out.terminated.push(step.terminated);
            out.truncated.push(step.truncated);
            out.infos.push(step.info);
        }
    }
}

struct Shared<E: Env> {
    /// Chunk 0 belongs to the calling thread, chunk k >= 1 to worker k - 1.
    chunks: Vec<Mutex<Chunk<E>>>,
    /// Bumped by the caller to publish a step to every worker.
    generation: AtomicU64,
    shutdown: AtomicBool,
}

struct Worker {
    /// The generation this worker finished last.
    done: Arc<AtomicU64>,
    parked: Arc<AtomicBool>,
    handle: Option<std::thread::JoinHandle<()>>,
}

/// How long a thread spins for the next event before it parks or yields.
const SPIN: Duration = Duration::from_micros(200);

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A poisoned chunk means an env panicked on its worker; the panic is re-raised in `step`.
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

fn work<E: Env>(shared: &Shared<E>, k: usize, done: &AtomicU64, parked: &AtomicBool) {
    let mut seen = 0;
    loop {
        let start = Instant::now();
        loop {
            if shared.shutdown.load(Ordering::Acquire) {
                return;
            }
            let generation = shared.generation.load(Ordering::Acquire);
            if generation != seen {
                seen = generation;
                break;
            }
            if start.elapsed() < SPIN {
                std::hint::spin_loop();
                continue;
            }
            parked.store(true, Ordering::SeqCst);
            if shared.generation.load(Ordering::SeqCst) == seen
                && !shared.shutdown.load(Ordering::SeqCst)
            {
                std::thread::park();
            }
            parked.store(false, Ordering::SeqCst);
        }
        lock(&shared.chunks[k]).step();
        done.store(seen, Ordering::Release);
    }
}

impl<E: Env + Send + 'static> VecEnv<E> {
    /// Wraps `envs` (at least one, all with the same spaces) to be stepped on `threads` threads
    /// (0 = the number of cores), the calling thread included; never more threads than envs.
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
        let num_envs = envs.len();
        let threads = match threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            t => t,
        }
        .min(num_envs);
        let per_chunk = num_envs.div_ceil(threads);
        let mut envs = envs.into_iter();
        let chunks = (0..threads)
            .map(|_| envs.by_ref().take(per_chunk).collect::<Vec<E>>())
            .filter(|chunk| !chunk.is_empty())
            .map(|envs| {
                Mutex::new(Chunk {
                    actions: vec![0.0; envs.len() * act_dim],
                    out: VecStep::with_capacity(envs.len(), obs_dim),
                    error: None,
                    envs,
                })
            })
            .collect();
        let shared = Arc::new(Shared {
            chunks,
            generation: AtomicU64::new(0),
            shutdown: AtomicBool::new(false),
        });
        let mut workers = Vec::new();
        for k in 1..shared.chunks.len() {
            let (done, parked) = (
                Arc::new(AtomicU64::new(0)),
                Arc::new(AtomicBool::new(false)),
            );
            let (s, d, p) = (shared.clone(), done.clone(), parked.clone());
            let handle = std::thread::Builder::new()
                .name(format!("vec-env-{k}"))
                .spawn(move || work(&s, k, &d, &p))?;
            workers.push(Worker {
                done,
                parked,
                handle: Some(handle),
            });
        }
        Ok(Self {
            shared,
            workers,
            num_envs,
            obs_dim,
            act_dim,
        })
    }

    /// Runs `f` on env `i`.
    ///
    /// # Panics
    /// If `i >= num_envs()`.
    pub fn with_env<R>(&self, i: usize, f: impl FnOnce(&E) -> R) -> R {
        assert!(i < self.num_envs, "env {i} of {}", self.num_envs);
        let per_chunk = lock(&self.shared.chunks[0]).envs.len();
        f(&lock(&self.shared.chunks[i / per_chunk]).envs[i % per_chunk])
    }

    /// Number of envs.
    pub fn num_envs(&self) -> usize {
        self.num_envs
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
    pub fn reset(&mut self, seed: u64) -> Vec<f64> {
        let mut obs = Vec::with_capacity(self.num_envs * self.obs_dim);
        let mut i = 0u64;
        for chunk in &self.shared.chunks {
            for env in &mut lock(chunk).envs {
                obs.extend(env.reset(Some(seed.wrapping_add(i))));
                i += 1;
            }
        }
        obs
    }

    /// Steps env i with `actions[i * act_dim .. (i + 1) * act_dim]`, resetting those whose episode
    /// ends (see the module docs). Every action is checked first; on error nothing is stepped.
    ///
    /// # Panics
    /// If an env panicked while stepping on a worker thread.
    pub fn step(&mut self, actions: &[f64]) -> Result<VecStep<E::Info>, VecStepError> {
        let (n, a) = (self.num_envs, self.act_dim);
        if actions.len() != n * a {
            return Err(VecStepError::WrongLength {
                expected: n * a,
                num_envs: n,
                act_dim: a,
                got: actions.len(),
            });
        }
        let mut offset = 0;
        for chunk in &self.shared.chunks {
            let mut chunk = lock(chunk);
            for (i, env) in chunk.envs.iter().enumerate() {
                let env_index = offset / a + i;
                let action = &actions[offset + i * a..offset + (i + 1) * a];
                env.action_space()
                    .check(action)
                    .map_err(|source| VecStepError::Action {
                        env: env_index,
                        source,
                    })?;
            }
            let len = chunk.actions.len();
            chunk
                .actions
                .copy_from_slice(&actions[offset..offset + len]);
            offset += len;
        }

        let generation = self.shared.generation.fetch_add(1, Ordering::SeqCst) + 1;
        for worker in &self.workers {
            if worker.parked.load(Ordering::SeqCst)
                && let Some(handle) = &worker.handle
            {
                handle.thread().unpark();
            }
        }
        lock(&self.shared.chunks[0]).step();
        for worker in &self.workers {
            let start = Instant::now();
            while worker.done.load(Ordering::Acquire) != generation {
                let finished = worker.handle.as_ref().is_none_or(|h| h.is_finished());
                assert!(
                    !finished,
                    "a VecEnv worker thread panicked while stepping its envs"
                );
                if start.elapsed() < SPIN {
                    std::hint::spin_loop();
                } else {
                    std::thread::yield_now();
                }
            }
        }

        let mut out = VecStep::with_capacity(n, self.obs_dim);
        let mut first_env = 0;
        for chunk in &self.shared.chunks {
            let mut chunk = lock(chunk);
            // Only `NeedsReset` can occur after the checks above, and auto-reset rules it out
            // unless an env was handed over with its episode already finished.
            if let Some((i, source)) = chunk.error.take() {
                return Err(VecStepError::Action {
                    env: first_env + i,
                    source,
                });
            }
            first_env += chunk.envs.len();
            out.append(&mut chunk.out);
        }
        Ok(out)
    }
}

impl<E: Env + Send + 'static> Drop for VecEnv<E> {
    fn drop(&mut self) {
        self.shared.shutdown.store(true, Ordering::SeqCst);
        for worker in &mut self.workers {
            if let Some(handle) = worker.handle.take() {
                handle.thread().unpark();
                // A worker that panicked has already reported it through `step`.
                let _ = handle.join();
            }
        }
    }
}
