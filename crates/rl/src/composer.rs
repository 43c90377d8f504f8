//! Action composers between the agent's action a_H and the env's action a (paper: "Prior Based
//! Policies for RL"). From the learner's side a composer is part of the environment: PPO's
//! likelihood ratio is always over a_H, and [`Composed`] is an [`Env`] whose action is a_H.

use std::time::Instant;

use std::sync::Arc;

use cep::{CepError, Gaussian, Prior};
use env::{ActionError, BoxSpace, CollisionRecord, Env, Step, StepStats};
use serde::{Deserialize, Serialize};

/// How the agent's action becomes the env's action.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Method {
    /// a = a_H (no prior).
    Ppo,
    /// a = argmax π_q(a | s) · N(a | μ_H, Σ_H), Σ_H = σ_H² I fixed; a_H = μ_H (3-D).
    CepPpoFixed {
        /// σ_H in m/s (small: trust the agent; large: trust the prior).
        sigma_h: f64,
    },
    /// The same with a learned Σ_H as a second head of the policy (the first reading of the
    /// paper's eq. hrl_policy): a_H = (μ_H, log σ_H) (6-D), both drawn from PPO's Gaussian over
    /// the net's 6 outputs, and Σ_H = diag(σ_H²) with σ_H = `sigma_h0` · exp(a_H's last half).
    CepPpoLearned {
        /// σ_H where the head's output is 0, as it is at the start (default: 1 m/s; left out of
        /// a written config at its default, as the runs before the key were written).
        #[serde(default = "one", skip_serializing_if = "is_one")]
        sigma_h0: f64,
    },
    /// Σ_H is the PPO policy's own diagonal variance (the second reading: the paper's table gives
    /// one net, 18-128-128-3, for every method): the net outputs μ_θ(s) (3-D), a_H ~ N(μ_θ(s),
    /// diag σ²) with σ PPO's state-independent std (starting at `ppo.std0`), and a =
    /// argmax π_q(a | s) · N(a | a_H, diag σ²). The learner hands σ to the composer: the env's
    /// action is a_H followed by log σ (|a| = 6; [`Method::policy_std_in_action`]).
    CepPpoPolicySigma,
    /// [`Method::CepPpoPolicySigma`] with σ frozen at `ppo.std0`: the same reading with Σ_H
    /// fixed, from the same start as the learned one.
    CepPpoPolicySigmaFixed,
    /// a = a* + a_H, a* = argmax π_q(a | s); the residual mean head starts at zero.
    ResidualPpo,
    /// a = a_H after behavioural cloning of the prior.
    BcPpo,
    /// a = a*: the prior alone, evaluation only.
    Prior,
}

/// A step a method takes before it learns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pretraining {
    /// Behavioural cloning: the actor's mean fitted to the prior's actions on its roll-outs.
    BehaviourCloning,
}

fn one() -> f64 {
    1.0
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

/// Every method's `kind`, as configs write it (`[method] kind = "…"`).
pub const METHOD_KINDS: [&str; 8] = [
    "ppo",
    "cep_ppo_fixed",
    "cep_ppo_learned",
    "cep_ppo_policy_sigma",
    "cep_ppo_policy_sigma_fixed",
    "residual_ppo",
    "bc_ppo",
    "prior",
];

impl Method {
    /// CEP-PPO with a learned Σ_H head from σ_H = 1, the default method.
    pub const CEP_PPO_LEARNED: Method = Method::CepPpoLearned { sigma_h0: 1.0 };

    /// The method's one spelling: its `[method] kind` (one of [`METHOD_KINDS`]), which the
    /// CLI, the examples and the Python package take too.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Ppo => "ppo",
            Self::CepPpoFixed { .. } => "cep_ppo_fixed",
            Self::CepPpoLearned { .. } => "cep_ppo_learned",
            Self::CepPpoPolicySigma => "cep_ppo_policy_sigma",
            Self::CepPpoPolicySigmaFixed => "cep_ppo_policy_sigma_fixed",
            Self::ResidualPpo => "residual_ppo",
            Self::BcPpo => "bc_ppo",
            Self::Prior => "prior",
        }
    }

    /// The method of `kind`, with `sigma_h` for the Σ_H-head composers: the fixed σ_H of
    /// `cep_ppo_fixed` (required there), the start σ_H of `cep_ppo_learned` (default 1).
    ///
    /// ```
    /// use rl::Method;
    /// assert_eq!(
    ///     Method::from_kind("cep_ppo_learned", None),
    ///     Ok(Method::CepPpoLearned { sigma_h0: 1.0 })
    /// );
    /// assert_eq!(
    ///     Method::from_kind("cep_ppo_fixed", Some(0.3)),
    ///     Ok(Method::CepPpoFixed { sigma_h: 0.3 })
    /// );
    /// assert!(Method::from_kind("cep", None).unwrap_err().contains("cep_ppo_learned"));
    /// ```
    ///
    /// # Errors
    /// An unknown kind, a fixed Σ_H without `sigma_h` or `sigma_h` given to another method,
    /// naming what is accepted.
    pub fn from_kind(kind: &str, sigma_h: Option<f64>) -> Result<Self, String> {
        let method = match kind {
            "ppo" => Self::Ppo,
            "cep_ppo_fixed" => Self::CepPpoFixed {
                sigma_h: sigma_h.ok_or("method `cep_ppo_fixed` needs sigma_h (m/s, > 0)")?,
            },
            "cep_ppo_learned" => Self::CepPpoLearned {
                sigma_h0: sigma_h.unwrap_or(1.0),
            },
            "cep_ppo_policy_sigma" => Self::CepPpoPolicySigma,
            "cep_ppo_policy_sigma_fixed" => Self::CepPpoPolicySigmaFixed,
            "residual_ppo" => Self::ResidualPpo,
            "bc_ppo" => Self::BcPpo,
            "prior" => Self::Prior,
            other => {
                return Err(format!(
                    "method `{other}`: accepted: {}",
                    METHOD_KINDS.join(", ")
                ));
            }
        };
        if sigma_h.is_some()
            && !matches!(
                method,
                Self::CepPpoFixed { .. } | Self::CepPpoLearned { .. }
            )
        {
            return Err(format!(
                "method `{kind}` takes no sigma_h (only cep_ppo_fixed and cep_ppo_learned do; \
                 the policy-σ kinds start at ppo.std0)"
            ));
        }
        Ok(method)
    }

    /// How the method reads in tables and figures ("CEP-PPO, learned Σ_H").
    pub fn label(&self) -> String {
        match self {
            Self::Ppo => "PPO".into(),
            Self::CepPpoFixed { sigma_h } => format!("CEP-PPO, fixed σ_H = {sigma_h}"),
            Self::CepPpoLearned { sigma_h0 } if *sigma_h0 == 1.0 => "CEP-PPO, learned Σ_H".into(),
            Self::CepPpoLearned { sigma_h0 } => format!("CEP-PPO, learned Σ_H from {sigma_h0}"),
            Self::CepPpoPolicySigma => "CEP-PPO, Σ_H the policy's learned σ".into(),
            Self::CepPpoPolicySigmaFixed => "CEP-PPO, Σ_H the policy's fixed σ".into(),
            Self::ResidualPpo => "residual PPO".into(),
            Self::BcPpo => "BC + PPO".into(),
            Self::Prior => "prior a* (no learning)".into(),
        }
    }

    /// Dimension of the agent's action a_H for an env action of dimension `env_dim`: what
    /// the composed env takes (for the policy-σ kinds, a_H and then log σ).
    pub fn agent_dim(&self, env_dim: usize) -> usize {
        match self {
            Self::CepPpoLearned { .. } | Self::CepPpoPolicySigma | Self::CepPpoPolicySigmaFixed => {
                2 * env_dim
            }
            _ => env_dim,
        }
    }

    /// The agent's action space a_H over an env whose action box is `env`, for a Gaussian over
    /// a high-level space of `high_level_dim` entries (the env's action dimension unless the
    /// prior says otherwise): bounded by what the composer accepts, so that a learner that draws
    /// from the space (Stable-Baselines3's PPO among them) reaches every action the composer can
    /// give. The composed env and the Python composers both declare it.
    ///
    /// - PPO, BC + PPO, the prior (which does not read a_H): the env's box.
    /// - Residual PPO: a = a* + a_H with a* in the box, so a_H in [low − high, high − low] reaches
    ///   every action of the box from every a*.
    /// - CEP with a fixed Σ_H: μ_H in the env's box where the Gaussian is over the action; over a
    ///   task space of its own (KukaReach's flange acceleration), each entry within the box's
    ///   largest bound.
    /// - The learned head and the policy-σ kinds: (μ_H, log σ_H), log σ_H within
    ///   [`LOG_SIGMA_H_RANGE`] (the head's output, log σ_H − log σ_H0, within that range shifted
    ///   by − log σ_H0).
    ///
    /// ```
    /// use env::BoxSpace;
    /// use rl::Method;
    /// let box_ = BoxSpace::symmetric(2, 1.5);
    /// assert_eq!(Method::ResidualPpo.agent_space(&box_, 2), BoxSpace::symmetric(2, 3.0));
    /// let head = Method::CEP_PPO_LEARNED.agent_space(&box_, 3);
    /// assert_eq!((head.dim(), head.high[0], head.low[3]), (6, 1.5, rl::LOG_SIGMA_H_RANGE.0));
    /// ```
    pub fn agent_space(&self, env: &BoxSpace, high_level_dim: usize) -> BoxSpace {
        let (low, high) = (&env.low, &env.high);
        match self {
            Self::Ppo | Self::BcPpo | Self::Prior => env.clone(),
            Self::ResidualPpo => BoxSpace::new(
                low.iter().zip(high).map(|(l, h)| l - h).collect(),
                low.iter().zip(high).map(|(l, h)| h - l).collect(),
            ),
            _ => {
                let (mut lo, mut hi) = if high_level_dim == low.len() {
                    (low.clone(), high.clone())
                } else {
                    let b = low.iter().chain(high).fold(0.0_f64, |b, v| b.max(v.abs()));
                    (vec![-b; high_level_dim], vec![b; high_level_dim])
                };
                if self.agent_dim(1) == 2 {
                    // The learned head's output is log σ_H less log σ_H0.
                    let offset = log_sigma_h0(*self);
                    let (l, h) = LOG_SIGMA_H_RANGE;
                    lo.extend(std::iter::repeat_n(l - offset, high_level_dim));
                    hi.extend(std::iter::repeat_n(h - offset, high_level_dim));
                }
                BoxSpace::new(lo, hi)
            }
        }
    }

    /// The composed env's action is the policy's sample followed by the policy's own log σ
    /// (the policy-σ kinds): a learner samples only the first half and appends its log-std.
    pub fn policy_std_in_action(&self) -> bool {
        matches!(self, Self::CepPpoPolicySigma | Self::CepPpoPolicySigmaFixed)
    }

    /// The policy's σ stays at its start (`cep_ppo_policy_sigma_fixed`).
    pub fn frozen_policy_std(&self) -> bool {
        matches!(self, Self::CepPpoPolicySigmaFixed)
    }

    /// σ_H of each action dimension that the composed action `a_h` carries in its last half
    /// (the learned head's, or the policy's own σ); `None` for the methods whose a_H has no σ.
    ///
    /// ```
    /// use rl::Method;
    /// let head = Method::CepPpoLearned { sigma_h0: 3.0 };
    /// let sigma = head.sigma_h(&[0.0, 0.0]).unwrap();
    /// assert!((sigma[0] - 3.0).abs() < 1e-12);
    /// assert_eq!(Method::CepPpoPolicySigma.sigma_h(&[0.5, 0.0]), Some(vec![1.0]));
    /// assert_eq!(Method::Ppo.sigma_h(&[0.5]), None);
    /// ```
    pub fn sigma_h(&self, a_h: &[f64]) -> Option<Vec<f64>> {
        (self.agent_dim(1) == 2).then(|| {
            log_sigma_h(*self, &a_h[a_h.len() / 2..])
                .map(f64::exp)
                .collect()
        })
    }

    /// Sets what PPO must know of this method's composer ([`crate::PpoConfig`]'s derived fields): σ
    /// handed to the env and frozen or learned (the policy-σ kinds), the σ_H head's start (the
    /// learned head). Every run config goes through it; a learner built by hand should too.
    pub fn configure(&self, ppo: &mut crate::PpoConfig) {
        ppo.std_in_action = self.policy_std_in_action();
        ppo.learn_std = !self.frozen_policy_std();
        ppo.sigma_head0 = match self {
            Method::CepPpoLearned { sigma_h0 } => Some(*sigma_h0),
            _ => None,
        };
    }

    /// Whether the agent's Gaussian N(μ_H, Σ_H) is multiplied with the prior.
    pub fn composes_gaussian(&self) -> bool {
        matches!(
            self,
            Self::CepPpoFixed { .. }
                | Self::CepPpoLearned { .. }
                | Self::CepPpoPolicySigma
                | Self::CepPpoPolicySigmaFixed
        )
    }

    /// Whether the method uses the prior.
    pub fn uses_prior(&self) -> bool {
        !matches!(self.composer(), Self::Ppo)
    }

    /// The composer alone, without the pretraining: BC + PPO composes as PPO (a = a_H).
    pub fn composer(&self) -> Self {
        match self {
            Self::BcPpo => Self::Ppo,
            other => *other,
        }
    }

    /// The step before learning, if the method has one: BC + PPO is PPO with behavioural
    /// cloning of the prior first.
    ///
    /// ```
    /// use rl::{Method, Pretraining};
    /// assert_eq!(Method::BcPpo.pretraining(), Some(Pretraining::BehaviourCloning));
    /// assert_eq!(Method::BcPpo.composer(), Method::Ppo);
    /// assert_eq!(Method::CEP_PPO_LEARNED.pretraining(), None);
    /// ```
    pub fn pretraining(&self) -> Option<Pretraining> {
        match self {
            Self::BcPpo => Some(Pretraining::BehaviourCloning),
            _ => None,
        }
    }
}

/// Why a composer could not turn a_H into an env action.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ComposeError {
    /// The method composes with a prior and none was given.
    #[error("{0:?} composes with a prior, and none was given")]
    MissingPrior(Method),
    /// The prior failed (a non-finite observation or a_H, or an invalid Σ_H).
    #[error(transparent)]
    Prior(#[from] CepError),
}

/// Bounds on log σ_H of [`Method::CepPpoLearned`]: σ_H ∈ [1e-3, 1e2] m/s keeps Σ_H invertible.
pub const LOG_SIGMA_H_RANGE: (f64, f64) = (-6.907_755_278_982_137, 4.605_170_185_988_092);

/// log σ_H of each action dimension from the last half of the composed action `log_part`:
/// for a learned head, the head's output plus log `sigma_h0`; for the policy-σ kinds, the
/// policy's log σ as the learner handed it; clamped to [`LOG_SIGMA_H_RANGE`].
fn log_sigma_h(method: Method, log_part: &[f64]) -> impl Iterator<Item = f64> + '_ {
    let offset = log_sigma_h0(method);
    let (lo, hi) = LOG_SIGMA_H_RANGE;
    log_part.iter().map(move |l| (l + offset).clamp(lo, hi))
}

/// What the composer adds to the last half of a_H to get log σ_H: log σ_H0 for a learned head,
/// 0 for the policy-σ kinds.
fn log_sigma_h0(method: Method) -> f64 {
    match method {
        // ln 1 = 0 exactly, so the default start keeps the published runs' bits.
        Method::CepPpoLearned { sigma_h0 } => sigma_h0.ln(),
        _ => 0.0,
    }
}

/// The env action for agent action `a_h` at observation `obs`.
///
/// # Errors
/// [`ComposeError::MissingPrior`] when the method composes with a prior and `prior` is `None`;
/// [`ComposeError::Prior`] when the prior fails (a non-finite input).
pub fn compose(
    method: Method,
    prior: Option<&dyn Prior>,
    obs: &[f64],
    a_h: &[f64],
    seed: u64,
) -> Result<Vec<f64>, ComposeError> {
    Ok(compose_with_fallback(method, prior, obs, a_h, seed)?.0)
}

/// [`compose`], with whether the prior's decision fell back (no feasible action found): what
/// [`Composed`] steps with, and the Python package's composer wrappers.
pub fn compose_with_fallback(
    method: Method,
    prior: Option<&dyn Prior>,
    obs: &[f64],
    a_h: &[f64],
    seed: u64,
) -> Result<(Vec<f64>, bool), ComposeError> {
    let prior = || prior.ok_or(ComposeError::MissingPrior(method));
    Ok(match method.composer() {
        Method::Ppo | Method::BcPpo => (a_h.to_vec(), false),
        Method::Prior => {
            let p = prior()?.optimum(obs, seed)?;
            (p.action.to_vec(), p.fallback)
        }
        Method::ResidualPpo => {
            let p = prior()?.optimum(obs, seed)?;
            let a = p.action.iter().zip(a_h).map(|(a, r)| a + r).collect();
            (a, p.fallback)
        }
        Method::CepPpoFixed { sigma_h } => {
            let high = Gaussian::isotropic(a_h, sigma_h * sigma_h)?;
            let p = prior()?.compose(obs, &high, seed)?;
            (p.action.to_vec(), p.fallback)
        }
        Method::CepPpoLearned { .. }
        | Method::CepPpoPolicySigma
        | Method::CepPpoPolicySigmaFixed => {
            let d = a_h.len() / 2;
            let var: Vec<f64> = log_sigma_h(method, &a_h[d..])
                .map(|l| (2.0 * l).exp())
                .collect();
            let high = Gaussian::diagonal(&a_h[..d], &var)?;
            let p = prior()?.compose(obs, &high, seed)?;
            (p.action.to_vec(), p.fallback)
        }
    })
}

/// What a composer has measured since it was built: the learner reads the difference between
/// two of these (the end of a fit and the end of the one before) instead of adding up steps.
/// A composed step reports them as its [`StepStats::counters`], under [`COMPOSER_COUNTERS`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ComposerTotals {
    /// Steps composed.
    pub steps: u64,
    /// CPU seconds spent composing.
    pub compose_seconds: f64,
    /// CPU seconds spent stepping the inner env.
    pub physics_seconds: f64,
    /// Sum over steps of the mean σ_H over the action dimensions (learned Σ_H only).
    pub sigma_h_sum: f64,
    /// Steps that had a σ_H (learned Σ_H only).
    pub sigma_h_steps: u64,
    /// Steps on which the prior found no feasible action and took its fallback.
    pub fallbacks: u64,
}

impl ComposerTotals {
    /// What was measured after `earlier` (totals of the same composer).
    pub fn since(&self, earlier: &Self) -> Self {
        Self {
            steps: self.steps - earlier.steps,
            compose_seconds: self.compose_seconds - earlier.compose_seconds,
            physics_seconds: self.physics_seconds - earlier.physics_seconds,
            sigma_h_sum: self.sigma_h_sum - earlier.sigma_h_sum,
            sigma_h_steps: self.sigma_h_steps - earlier.sigma_h_steps,
            fallbacks: self.fallbacks - earlier.fallbacks,
        }
    }

    /// The sum of two composers' totals.
    pub fn plus(&self, other: &Self) -> Self {
        Self {
            steps: self.steps + other.steps,
            compose_seconds: self.compose_seconds + other.compose_seconds,
            physics_seconds: self.physics_seconds + other.physics_seconds,
            sigma_h_sum: self.sigma_h_sum + other.sigma_h_sum,
            sigma_h_steps: self.sigma_h_steps + other.sigma_h_steps,
            fallbacks: self.fallbacks + other.fallbacks,
        }
    }
}

/// The counters' names of [`ComposerTotals`], in its fields' order.
pub const COMPOSER_COUNTERS: [&str; 6] = [
    "composer_steps",
    "compose_seconds",
    "physics_seconds",
    "sigma_h_sum",
    "sigma_h_steps",
    "prior_fallbacks",
];

impl ComposerTotals {
    /// The totals as named counters ([`COMPOSER_COUNTERS`]); the counts are exact in f64.
    pub fn counters(&self) -> Vec<(&'static str, f64)> {
        let values = [
            self.steps as f64,
            self.compose_seconds,
            self.physics_seconds,
            self.sigma_h_sum,
            self.sigma_h_steps as f64,
            self.fallbacks as f64,
        ];
        COMPOSER_COUNTERS.into_iter().zip(values).collect()
    }

    /// The totals a step's counters carry, `None` when they are not a composer's.
    pub fn from_counters(counters: &[(&'static str, f64)]) -> Option<Self> {
        let get = |name: &str| counters.iter().find(|c| c.0 == name).map(|c| c.1);
        Some(Self {
            steps: get(COMPOSER_COUNTERS[0])? as u64,
            compose_seconds: get(COMPOSER_COUNTERS[1])?,
            physics_seconds: get(COMPOSER_COUNTERS[2])?,
            sigma_h_sum: get(COMPOSER_COUNTERS[3])?,
            sigma_h_steps: get(COMPOSER_COUNTERS[4])? as u64,
            fallbacks: get(COMPOSER_COUNTERS[5])? as u64,
        })
    }
}

/// What a composed step adds to the inner env's info.
#[derive(Debug, Clone, PartialEq)]
pub struct ComposedInfo<I> {
    /// The inner env's info.
    pub inner: I,
    /// The env action the composer chose.
    pub env_action: Vec<f64>,
    /// Mean σ_H over the action dimensions on this step, for learned Σ_H.
    pub sigma_h: Option<f64>,
    /// The prior found no feasible action on this step and took its fallback.
    pub fallback: bool,
    /// The same on the episode's step before (false on its first).
    pub fallback_before: bool,
    /// The composer's totals after this step.
    pub totals: ComposerTotals,
}

/// An env seen through a composer: its action is a_H.
pub struct Composed<E: Env> {
    inner: E,
    method: Method,
    prior: Option<Arc<dyn Prior>>,
    seed: u64,
    act_space: BoxSpace,
    /// The last observation; `None` before the first reset.
    obs: Option<Vec<f64>>,
    totals: ComposerTotals,
    /// The last step fell back (false after a reset).
    fell_back: bool,
}

impl<E: Env> Composed<E> {
    /// Wraps `inner`. `prior` is required by the methods that use one; `seed` fixes the CEP
    /// optimiser's noise for the whole run (the composed action is a deterministic function of
    /// observation and a_H).
    ///
    /// # Panics
    /// If the method needs a prior and none is given (a programmer error).
    pub fn new(inner: E, method: Method, prior: Option<Arc<dyn Prior>>, seed: u64) -> Self {
        assert!(
            !method.uses_prior() || prior.is_some(),
            "{method:?} needs a prior"
        );
        let d = inner.action_space().dim();
        // A prior whose agent Gaussian lives in a task space of its own sets its size.
        let high = if method.composes_gaussian() {
            prior.as_ref().and_then(|p| p.high_level_dim()).unwrap_or(d)
        } else {
            d
        };
        let act_space = method.agent_space(inner.action_space(), high);
        Self {
            inner,
            method,
            prior,
            seed,
            act_space,
            // Set by the first reset: the env is not reset here (Gymnasium's order, reset before
            // the first step), so a VecEnv's reset is each env's only one.
            obs: None,
            totals: ComposerTotals::default(),
            fell_back: false,
        }
    }

    /// What the composer has measured since it was built.
    pub fn totals(&self) -> ComposerTotals {
        self.totals
    }

    /// The env it composes for, to read its state (a viewer's poses).
    pub fn inner(&self) -> &E {
        &self.inner
    }
}

impl<E: Env> Env for Composed<E> {
    type Info = ComposedInfo<E::Info>;

    fn observation_space(&self) -> &BoxSpace {
        self.inner.observation_space()
    }

    fn action_space(&self) -> &BoxSpace {
        &self.act_space
    }

    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        let obs = self.inner.reset(seed);
        self.obs = Some(obs.clone());
        self.fell_back = false;
        obs
    }

    fn bodies(&self) -> Vec<env::Body> {
        self.inner.bodies()
    }

    fn spec(&self) -> env::EnvSpec {
        self.inner.spec()
    }

    /// The composer's totals ([`COMPOSER_COUNTERS`]) as a checkpoint recorded them; the inner
    /// env's own, if any, are its.
    fn restore_counters(&mut self, counters: &[(&'static str, f64)]) {
        if let Some(totals) = ComposerTotals::from_counters(counters) {
            self.totals = totals;
        }
        self.inner.restore_counters(counters);
    }

    fn step(&mut self, action: &[f64]) -> Result<Step<Self::Info>, ActionError> {
        self.act_space.check(action)?;
        let Some(obs) = &self.obs else {
            return Err(ActionError::NeedsReset);
        };
        let start = Instant::now();
        let (env_action, fallback) =
            compose_with_fallback(self.method, self.prior.as_deref(), obs, action, self.seed)
                .map_err(|e| ActionError::Composer(e.to_string()))?;
        let composed = Instant::now();
        let sigma_h = self
            .method
            .sigma_h(action)
            .map(|s| s.iter().sum::<f64>() / s.len() as f64);
        let step = self.inner.step(&env_action)?;
        let t = &mut self.totals;
        t.steps += 1;
        t.compose_seconds += (composed - start).as_secs_f64();
        t.physics_seconds += composed.elapsed().as_secs_f64();
        if let Some(s) = sigma_h {
            t.sigma_h_sum += s;
            t.sigma_h_steps += 1;
        }
        t.fallbacks += u64::from(fallback);
        let fallback_before = std::mem::replace(&mut self.fell_back, fallback);
        self.obs = Some(step.obs.clone());
        Ok(Step {
            obs: step.obs,
            reward: step.reward,
            terminated: step.terminated,
            truncated: step.truncated,
            info: ComposedInfo {
                inner: step.info,
                env_action,
                sigma_h,
                fallback,
                fallback_before,
                totals: self.totals,
            },
        })
    }
}

/// A composed step reports its inner env's statistics and the composer's own totals.
impl<I: StepStats> StepStats for ComposedInfo<I> {
    fn collision(&self) -> bool {
        self.inner.collision()
    }

    fn link_collision(&self) -> bool {
        self.inner.link_collision()
    }

    fn distance(&self) -> Option<f64> {
        self.inner.distance()
    }

    fn success(&self) -> Option<bool> {
        self.inner.success()
    }

    fn untouched_reward(&self) -> Option<f64> {
        self.inner.untouched_reward()
    }

    fn counters(&self) -> Vec<(&'static str, f64)> {
        self.totals.counters()
    }

    fn reward_terms(&self) -> Vec<(&'static str, f64)> {
        self.inner.reward_terms()
    }

    fn scalars(&self) -> Vec<(&'static str, f64)> {
        self.inner.scalars()
    }

    fn episode_scalars(&self) -> Vec<(&'static str, f64)> {
        self.inner.episode_scalars()
    }

    fn collision_record(&self) -> Option<CollisionRecord> {
        self.inner.collision_record().map(|r| CollisionRecord {
            fallback: [self.fallback_before, self.fallback],
            ..r
        })
    }

    fn joint_limit_ratios(&self) -> Option<[f64; 2]> {
        self.inner.joint_limit_ratios()
    }
}
