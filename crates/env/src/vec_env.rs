//! Steps N environments in parallel on worker threads of its own, resetting finished ones.
//!
//! Auto-reset follows Stable-Baselines3's `VecEnv` ("same-step" reset): when env i's episode
//! ends on a step, that step's `obs[i]` is already the first observation of the next episode
//! (drawn from env i's own RNG), its `reward[i]`, `terminated[i]`, `truncated[i]` and `info[i]`
//! are those of the final transition, and the final observation is kept in `final_obs[i]` so that
//! a learner can bootstrap from it on truncation.
//!
//! Each env sits in a slot of its own. The envs are split into one contiguous home chunk per
//! thread; on each step a thread claims the next unstepped env of its home chunk, and once that is
//! empty it takes the unstepped envs of the other chunks. Each env is stepped once per step, by
//! whichever thread claimed it, and the results are gathered in env order, so the numbers are the
//! same bits for any thread count and any timing.
//!
//! The calling thread steps envs itself; the other threads are workers that spin briefly for the
//! next step before they park. A PuckHit step takes ~7 µs on the point model, so waking a parked
//! thread (tens of µs on this VM) on every step would eat the gain. Claiming envs one at a time
//! is what keeps a slow thread from holding the batch up: when another process holds a worker's
//! core, the caller steps the worker's envs instead of waiting for them, and it parks (rather than
//! spins) while the last envs in flight finish. Where even that loses, because the caller then
//! waits for the scheduler to give the worker its env back, the runner steps on the calling
//! thread alone: it times both ways and takes the faster ([`pacer`]).
//!
//! Why not rayon: a rayon pool of the same threads with the same pacer (work stealing down to
//! single envs; commit 2e7492d) was measured against this runner on the arm, composed and bare,
//! idle and with the other core busy (`bash crates/env/benches/vecenv_ab.sh`, output in
//! `docs/benchmarks/2026-12-24-vecenv.txt`, two passes). On the composed rollout, what training
//! steps, its 2 threads ran at 1.47× and 1.47× of one thread idle (this runner 1.87× and 1.87×)
//! and at 0.83× and 0.92× with the other core busy (this runner 0.95× and 0.96×); on the bare
//! arm with the other core busy at 0.97× and 0.98× (this runner 1.01× and 0.99×); idle, on the
//! bare arm and the point model, the two were within each other's spread. Rayon's calling thread
//! sleeps while the pool steps and is woken at the end; here it steps envs itself until none is
//! left.
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::Thread;
use std::time::{Duration, Instant};

use crate::environment::Env;
use crate::error::ActionError;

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
    shared: Arc<Shared<E>>,
    workers: Vec<Worker>,
    pacer: Pacer,
    num_envs: usize,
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

struct Shared<E: Env> {
    slots: Vec<Mutex<Slot<E>>>,
    /// Thread k's home chunk of slots: the caller's is chunk 0, worker k's chunk k.
    chunks: Vec<Range<usize>>,
    /// The next unclaimed slot of each chunk on the step in flight (past its end: none left).
    cursors: Vec<AtomicUsize>,
    /// Envs of the step in flight not stepped yet.
    remaining: AtomicUsize,
    /// Bumped by the caller to publish a step to every worker.
    generation: AtomicU64,
    shutdown: AtomicBool,
    /// The thread that called `step`, and whether it is parked waiting for the last envs.
    caller: Mutex<Option<Thread>>,
    caller_parked: AtomicBool,
}

impl<E: Env> Shared<E> {
    /// Steps unclaimed envs, thread `home`'s chunk first, then the others', until none is left.
    fn claim_and_step(&self, home: usize) {
        let n = self.chunks.len();
        for c in (0..n).map(|k| (home + k) % n) {
            let end = self.chunks[c].end;
            loop {
                let i = self.cursors[c].fetch_add(1, Ordering::AcqRel);
                if i >= end {
                    break;
                }
                lock(&self.slots[i]).step();
                if self.remaining.fetch_sub(1, Ordering::SeqCst) == 1
                    && self.caller_parked.load(Ordering::SeqCst)
                    && let Some(caller) = lock(&self.caller).as_ref()
                {
                    caller.unpark();
                }
            }
        }
    }
}

struct Worker {
    parked: Arc<AtomicBool>,
    handle: Option<std::thread::JoinHandle<()>>,
}

/// How long a worker spins for the next step before it parks.
const SPIN: Duration = Duration::from_micros(200);
/// How long the caller spins for the envs still in flight before it parks: longer than an arm
/// step with the prior's composition, so that on idle cores it rarely parks, and short against
/// the scheduler's slice, so that a worker taken off its core does not hold the caller's too.
const WAIT_SPIN: Duration = Duration::from_micros(200);
/// How often a parked caller looks whether a worker died.
const WAIT_PARK: Duration = Duration::from_millis(1);

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A poisoned slot means an env panicked on its worker; the panic is re-raised in `step`.
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

fn work<E: Env>(shared: &Shared<E>, k: usize, parked: &AtomicBool) {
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
        shared.claim_and_step(k);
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
        let chunks: Vec<Range<usize>> = (0..num_envs)
            .step_by(per_chunk)
            .map(|start| start..(start + per_chunk).min(num_envs))
            .collect();
        let slots = envs
            .into_iter()
            .map(|env| {
                Mutex::new(Slot {
                    env,
                    action: vec![0.0; act_dim],
                    outcome: None,
                })
            })
            .collect();
        let shared = Arc::new(Shared {
            slots,
            // Past every end: nothing to claim until the first step.
            cursors: chunks.iter().map(|_| AtomicUsize::new(num_envs)).collect(),
            chunks,
            remaining: AtomicUsize::new(0),
            generation: AtomicU64::new(0),
            shutdown: AtomicBool::new(false),
            caller: Mutex::new(None),
            caller_parked: AtomicBool::new(false),
        });
        let mut out = Self {
            shared,
            workers: Vec::new(),
            pacer: Pacer::new(),
            num_envs,
            obs_dim,
            act_dim,
        };
        for k in 1..out.shared.chunks.len() {
            let parked = Arc::new(AtomicBool::new(false));
            let (s, p) = (out.shared.clone(), parked.clone());
            // On a failed spawn `out` is dropped, which stops and joins the workers so far.
            let handle = std::thread::Builder::new()
                .name(format!("vec-env-{k}"))
                .spawn(move || work(&s, k, &p))?;
            out.workers.push(Worker {
                parked,
                handle: Some(handle),
            });
        }
        Ok(out)
    }

    /// Runs `f` on env `i`.
    ///
    /// # Panics
    /// If `i >= num_envs()`.
    pub fn with_env<R>(&self, i: usize, f: impl FnOnce(&E) -> R) -> R {
        assert!(i < self.num_envs, "env {i} of {}", self.num_envs);
        f(&lock(&self.shared.slots[i]).env)
    }

    /// Runs `f` on env `i`, mutably (between steps: to restore its state).
    ///
    /// # Panics
    /// If `i >= num_envs()`.
    pub fn with_env_mut<R>(&mut self, i: usize, f: impl FnOnce(&mut E) -> R) -> R {
        assert!(i < self.num_envs, "env {i} of {}", self.num_envs);
        f(&mut lock(&self.shared.slots[i]).env)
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
    ///
    /// The envs reset in parallel, one scoped thread per chunk of the workers' (the calling thread
    /// takes the first, and any chunk whose thread fails to spawn); env i's observation depends
    /// only on its seed, whichever thread resets it.
    pub fn reset(&mut self, seed: u64) -> Vec<f64> {
        let slots = &self.shared.slots;
        let reset_chunk = |chunk: &Range<usize>| -> Vec<f64> {
            chunk
                .clone()
                .flat_map(|i| lock(&slots[i]).env.reset(Some(seed.wrapping_add(i as u64))))
                .collect()
        };
        let chunks = &self.shared.chunks;
        let parts: Vec<Vec<f64>> = std::thread::scope(|scope| {
            let handles: Vec<_> = chunks[1..]
                .iter()
                .map(|chunk| {
                    std::thread::Builder::new()
                        .name("vec-env-reset".into())
                        .spawn_scoped(scope, move || reset_chunk(chunk))
                        .map_err(|_| chunk)
                })
                .collect();
            let mut parts = vec![reset_chunk(&chunks[0])];
            for handle in handles {
                parts.push(match handle {
                    Ok(h) => h
                        .join()
                        .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
                    Err(chunk) => reset_chunk(chunk),
                });
            }
            parts
        });
        parts.concat()
    }

    /// Steps env i with `actions[i * act_dim .. (i + 1) * act_dim]`, resetting those whose episode
    /// ends (see the module docs). Every action is checked first; on error nothing is stepped.
    ///
    /// # Panics
    /// If an env panicked while stepping on a worker thread. After a panic in `step`, on any
    /// thread, the runner may be left mid-step: drop it rather than step or reset it again.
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
        let shared = &*self.shared;
        // An action is handed to its slot once checked; a refusal further on leaves the slots
        // unstepped, and the next step hands every slot its action again.
        for (env, (slot, action)) in shared.slots.iter().zip(actions.chunks_exact(a)).enumerate() {
            let mut slot = lock(slot);
            slot.env
                .action_space()
                .check(action)
                .map_err(|source| VecStepError::Action { env, source })?;
            slot.action.copy_from_slice(action);
        }

        let mode = if self.workers.is_empty() {
            Mode::Alone
        } else {
            self.pacer.next()
        };
        let start = Instant::now();
        // Every env of the last step is done, so no thread is stepping; a worker still looking
        // for work may claim from the new cursors, which is a claim of this step.
        shared.remaining.store(n, Ordering::SeqCst);
        *lock(&shared.caller) = Some(std::thread::current());
        for (cursor, chunk) in shared.cursors.iter().zip(&shared.chunks) {
            cursor.store(chunk.start, Ordering::Release);
        }
        if mode == Mode::All {
            shared.generation.fetch_add(1, Ordering::SeqCst);
            for worker in &self.workers {
                if worker.parked.load(Ordering::SeqCst)
                    && let Some(handle) = &worker.handle
                {
                    handle.thread().unpark();
                }
            }
        }
        shared.claim_and_step(0);
        self.wait_for_workers();
        self.pacer
            .record(mode, start.elapsed().as_secs_f64() / n as f64);

        let mut out = VecStep::with_capacity(n, self.obs_dim);
        for (env, slot) in shared.slots.iter().enumerate() {
            // Only `NeedsReset` can occur after the checks above, and auto-reset rules it out
            // unless an env was handed over with its episode already finished, or never reset
            // (a composer) and stepped before the runner's first `reset`.
            let stepped = lock(slot)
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

    /// Waits until the envs other threads claimed are stepped: spins for [`WAIT_SPIN`], then
    /// parks, woken by the thread that steps the last one.
    fn wait_for_workers(&self) {
        let shared = &*self.shared;
        let start = Instant::now();
        while shared.remaining.load(Ordering::Acquire) != 0 {
            let died = self
                .workers
                .iter()
                .any(|w| w.handle.as_ref().is_none_or(|h| h.is_finished()));
            assert!(
                !died,
                "a VecEnv worker thread panicked while stepping its envs"
            );
            if start.elapsed() < WAIT_SPIN {
                std::hint::spin_loop();
                continue;
            }
            shared.caller_parked.store(true, Ordering::SeqCst);
            if shared.remaining.load(Ordering::SeqCst) != 0 {
                std::thread::park_timeout(WAIT_PARK);
            }
            shared.caller_parked.store(false, Ordering::SeqCst);
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::environment::Step;
    use crate::space::BoxSpace;
    use std::thread::ThreadId;

    /// An env that reports the thread that stepped it. A step takes 1 ms, except that env `slow`
    /// stalls for 100 ms whenever a thread other than `caller` steps it, as a worker does that
    /// the scheduler took off its core.
    struct Probe {
        index: usize,
        slow: usize,
        caller: ThreadId,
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
            let me = std::thread::current().id();
            let stall = self.index == self.slow && me != self.caller;
            std::thread::sleep(Duration::from_millis(if stall { 100 } else { 1 }));
            Ok(Step {
                obs: vec![self.index as f64],
                reward: 0.0,
                terminated: false,
                truncated: false,
                info: me,
            })
        }
    }

    #[test]
    fn the_caller_steps_the_envs_of_a_stalled_worker_instead_of_waiting_for_them() {
        let caller = std::thread::current().id();
        // Two threads: the caller's chunk is envs 0..4, the worker's 4..8; env 4 stalls.
        let envs = (0..8)
            .map(|index| Probe {
                index,
                slow: 4,
                caller,
                space: BoxSpace::symmetric(1, 1.0),
            })
            .collect();
        let mut venv = VecEnv::new(envs, 2).unwrap();
        let mut stalled = 0;
        for _ in 0..10 {
            let step = venv.step(&[0.0; 8]).unwrap();
            assert_eq!(step.obs, (0..8).map(f64::from).collect::<Vec<_>>());
            if step.infos[4] != caller {
                // The worker claimed env 4 and stalled on it: the caller took all the rest.
                stalled += 1;
                assert!(step.infos[..4].iter().all(|&t| t == caller));
                assert!(step.infos[5..].iter().all(|&t| t == caller));
            }
        }
        assert!(stalled > 0, "the worker never claimed its first env");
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
            lock(&self.threads).push(std::thread::current().id());
            vec![seed.unwrap() as f64]
        }
        fn step(&mut self, _action: &[f64]) -> Result<Step<()>, ActionError> {
            unreachable!("the test only resets")
        }
    }

    #[test]
    fn reset_runs_each_env_once_on_every_threads_chunk_and_keeps_env_order() {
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
        let mut seen = lock(&threads).clone();
        assert_eq!(seen.len(), 7, "one reset per env");
        seen.sort_by_key(|t| format!("{t:?}"));
        seen.dedup();
        assert_eq!(seen.len(), 3, "the three chunks reset on three threads");
    }
}
