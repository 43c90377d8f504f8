//! Priors declared as data (`[prior] kind = "experts"` with `[[prior.expert]]` entries in a run
//! config): each expert reads entries of the observation, builds one energy over (a selection
//! of) the action, and the prior is the energy tree of their weighted sum (paper eq.
//! cep_generic), optimised like the coded priors. A user changes a margin, adds a half-space or a
//! second Go-To without writing Rust.
//!
//! The decision is every prior's procedure ([`decide`](crate::decide)): the search starts from
//! the closed-form product of the Gaussian experts (the high-level Gaussian included), and when
//! no sample is feasible the fallback is that product's mean projected onto each active
//! half-space in turn and clipped to each box.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::approach_limit::ApproachLimit;
use crate::custom_expert::{BuildEnergy, CustomExpert, ExpertEnergy, ExpertRole};
use crate::energy::{BoxBounds, Energy, Gaussian, HalfSpace};
use crate::energy_tree::EnergyTree;
use crate::error::{CepError, check_finite, check_range};
use crate::go_to::go_to_velocity;
use crate::optimizer::{Optimizer, OptimizerConfig};
use crate::prior::{
    Prior, PriorAction, SearchStart, StrikeGoal, decide, gaussian_product, project,
};
use crate::task_map::TaskMap;

/// A prior declared expert by expert.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExpertsPriorConfig {
    /// Dimension of the action (default: 3, PuckHit's end-effector velocity).
    pub action_dim: usize,
    /// Initial search std relative to the std of the Gaussian experts' product (default: 1.0).
    pub init_std_scale: f64,
    /// The optimiser (default: as the PuckHit prior's).
    pub optimizer: OptimizerConfig,
    /// The experts, in the order their energies are summed (`[[prior.expert]]`).
    pub expert: Vec<ExpertConfig>,
}

impl Default for ExpertsPriorConfig {
    fn default() -> Self {
        // As the coded PuckHit prior's (crates/env/tests/puck_hit_declared_prior.rs tests that they agree): one core per
        // decision, the noise drawn once per decision.
        Self {
            action_dim: 3,
            init_std_scale: 1.0,
            optimizer: OptimizerConfig {
                reuse_noise: true,
                parallel: false,
                ..OptimizerConfig::default()
            },
            expert: Vec::new(),
        }
    }
}

fn one() -> f64 {
    1.0
}

/// One `[[prior.expert]]` entry. Every kind has `beta` (its weight β_k, default 1; 0 switches it
/// off) and `action` (the action entries it is defined on, default all, in order).
///
/// A kind a crate registered ([`register_expert`](crate::register_expert)) is a
/// [`ExpertConfig::Custom`] entry, read and written with its own keys.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ExpertConfig {
    /// Go-To at velocity level (paper, "Go To a target"): N(-K (x - x*), (α ‖x - x*‖² + floor) I)
    /// over the action, with x the observation entries `position`.
    GoTo(GoToExpert),
    /// A Gaussian N(mean + obs\[mean_obs\], diag(variance)).
    Gaussian(GaussianExpert),
    /// A hard half-space normal · a <= offset.
    HalfSpace(HalfSpaceExpert),
    /// A hard box low <= a <= high.
    Box(BoxExpert),
    /// The paper's approach limit to a plane {x : normal · x = surface}, for a point at the
    /// observation entries `position` with `clearance` (a radius) around it.
    ApproachLimit(ApproachLimitExpert),
    /// An expert of a registered kind.
    #[serde(untagged)]
    Custom(CustomExpert),
}

/// The built-in kinds, read by serde's tagged enum (its errors name the key or the kind).
#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
enum BuiltinExpert {
    GoTo(GoToExpert),
    Gaussian(GaussianExpert),
    HalfSpace(HalfSpaceExpert),
    Box(BoxExpert),
    ApproachLimit(ApproachLimitExpert),
}

impl<'de> Deserialize<'de> for ExpertConfig {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let table = toml::Table::deserialize(d)?;
        let kind = table
            .get("kind")
            .and_then(toml::Value::as_str)
            .map(str::to_string);
        let kind = kind.as_deref();
        if let Some(kind) = kind
            && crate::is_registered_expert(kind)
        {
            let mut expert: CustomExpert = toml::Value::Table(table)
                .try_into()
                .map_err(|e: toml::de::Error| D::Error::custom(e.to_string().trim()))?;
            // Written back whole (the kind's defaults too); keys its type refuses are kept as
            // given, for the prior's build to name under the expert's index.
            if let Ok(keys) = crate::custom_expert::complete_keys(kind, &expert.keys) {
                expert.keys = keys;
            }
            return Ok(Self::Custom(expert));
        }
        if let Some(kind) = kind
            && !crate::BUILTIN_EXPERTS.contains(&kind)
        {
            return Err(D::Error::custom(CepError::UnknownExpert {
                kind: kind.to_string(),
                accepted: crate::expert_kinds().join(", "),
            }));
        }
        let builtin = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| D::Error::custom(e.to_string().trim()))?;
        Ok(match builtin {
            BuiltinExpert::GoTo(e) => Self::GoTo(e),
            BuiltinExpert::Gaussian(e) => Self::Gaussian(e),
            BuiltinExpert::HalfSpace(e) => Self::HalfSpace(e),
            BuiltinExpert::Box(e) => Self::Box(e),
            BuiltinExpert::ApproachLimit(e) => Self::ApproachLimit(e),
        })
    }
}

/// See [`ExpertConfig::GoTo`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoToExpert {
    /// Weight β.
    #[serde(default = "one")]
    pub beta: f64,
    /// Action entries the expert is defined on (default: all).
    #[serde(default)]
    pub action: Vec<usize>,
    /// Observation entries of the position x (as many as the expert's action entries).
    pub position: Vec<usize>,
    /// The goal x*.
    pub goal: Goal,
    /// Gain K, 1/s.
    pub gain: f64,
    /// Variance growth α.
    pub alpha: f64,
    /// Variance floor.
    pub variance_floor: f64,
}

/// Where a Go-To's goal comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Goal {
    /// A fixed point.
    Fixed {
        /// x*.
        point: Vec<f64>,
    },
    /// Observation entries (a target that moves per episode).
    Obs {
        /// Observation entries of x*.
        index: Vec<usize>,
    },
    /// PuckHit's strike waypoints (3-D): behind the puck, down, through it towards the target.
    PuckStrike(StrikeGoal),
}

/// See [`ExpertConfig::Gaussian`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaussianExpert {
    /// Weight β.
    #[serde(default = "one")]
    pub beta: f64,
    /// Action entries the expert is defined on (default: all).
    #[serde(default)]
    pub action: Vec<usize>,
    /// The mean, or its offset from `mean_obs`.
    pub mean: Vec<f64>,
    /// Observation entries added to `mean` (default: none, a fixed mean).
    #[serde(default)]
    pub mean_obs: Vec<usize>,
    /// Diagonal of the covariance (each > 0).
    pub variance: Vec<f64>,
}

/// See [`ExpertConfig::HalfSpace`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HalfSpaceExpert {
    /// Weight β (a hard constraint: any β > 0 forbids the same actions).
    #[serde(default = "one")]
    pub beta: f64,
    /// Action entries the expert is defined on (default: all).
    #[serde(default)]
    pub action: Vec<usize>,
    /// n.
    pub normal: Vec<f64>,
    /// c of n · a <= c.
    pub offset: f64,
}

/// See [`ExpertConfig::Box`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxExpert {
    /// Weight β (a hard constraint).
    #[serde(default = "one")]
    pub beta: f64,
    /// Action entries the expert is defined on (default: all).
    #[serde(default)]
    pub action: Vec<usize>,
    /// Lower bounds.
    pub low: Vec<f64>,
    /// Upper bounds.
    pub high: Vec<f64>,
}

/// See [`ExpertConfig::ApproachLimit`]. The gap is d = normal · x - clearance - surface; within
/// γ of the plane the rule forbids approaching it faster than α d - margin (velocity level) or
/// accelerating towards it beyond -α ẋ_n - margin (acceleration level, needs `velocity`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ApproachLimitExpert {
    /// Weight β (a hard constraint).
    #[serde(default = "one")]
    pub beta: f64,
    /// Action entries the expert is defined on (default: all).
    #[serde(default)]
    pub action: Vec<usize>,
    /// Observation entries of the point x.
    pub position: Vec<usize>,
    /// Observation entries of its velocity: given, the rule is the paper's acceleration-level
    /// one; left out, the velocity-level one (default).
    #[serde(default)]
    pub velocity: Vec<usize>,
    /// Unit normal of the plane, pointing to the free side.
    pub normal: Vec<f64>,
    /// normal · x of the plane's points.
    pub surface: f64,
    /// Distance kept from the plane by x (the radius of the body at x).
    #[serde(default)]
    pub clearance: f64,
    /// Activation gap γ.
    pub gamma: f64,
    /// Gain α.
    pub alpha: f64,
    /// Margin (the paper's β of the rule).
    pub margin: f64,
}

/// A prior built from an [`ExpertsPriorConfig`].
#[derive(Debug, Clone)]
pub struct ExpertsPrior {
    cfg: ExpertsPriorConfig,
    obs_dim: usize,
    optimizer: Optimizer,
    /// Each registered expert's role and energy builder, its keys typed once (`None` for a
    /// built-in expert), by position.
    custom: Vec<Option<BoundExpert>>,
}

/// A registered expert's role and energy builder.
#[derive(Clone)]
struct BoundExpert(ExpertRole, Arc<BuildEnergy>);

impl std::fmt::Debug for BoundExpert {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "BoundExpert({:?})", self.0)
    }
}

/// Wraps an error of expert `index`.
fn in_expert(index: usize) -> impl Fn(CepError) -> CepError {
    move |e| CepError::Expert {
        index,
        source: Box::new(e),
    }
}

fn check_indices(what: &'static str, indices: &[usize], len: usize) -> Result<(), CepError> {
    match indices.iter().find(|&&i| i >= len) {
        Some(&index) => Err(CepError::Index { what, index, len }),
        None => Ok(()),
    }
}

fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), CepError> {
    if expected == got {
        Ok(())
    } else {
        Err(CepError::DimensionMismatch {
            what,
            expected,
            got,
        })
    }
}

fn gather(obs: &[f64], indices: &[usize]) -> Vec<f64> {
    indices.iter().map(|&i| obs[i]).collect()
}

/// A built energy and what the decision needs of it besides the tree.
enum Built {
    Gaussian(Gaussian),
    HalfSpace(HalfSpace),
    Box(BoxBounds, Vec<f64>, Vec<f64>),
    Other(Box<dyn Energy>),
    Inactive,
}

impl From<ExpertEnergy> for Built {
    fn from(e: ExpertEnergy) -> Self {
        match e {
            ExpertEnergy::Gaussian(g) => Self::Gaussian(g),
            ExpertEnergy::HalfSpace(h) => Self::HalfSpace(h),
            ExpertEnergy::Box(b) => {
                let (low, high) = b
                    .box_bounds()
                    .map(|(l, h)| (l.to_vec(), h.to_vec()))
                    .unwrap_or_default();
                Self::Box(b, low, high)
            }
            ExpertEnergy::Other(e) => Self::Other(e),
            ExpertEnergy::Inactive => Self::Inactive,
        }
    }
}

impl ExpertConfig {
    fn common(&self) -> (f64, &[usize]) {
        match self {
            Self::GoTo(e) => (e.beta, &e.action),
            Self::Gaussian(e) => (e.beta, &e.action),
            Self::HalfSpace(e) => (e.beta, &e.action),
            Self::Box(e) => (e.beta, &e.action),
            Self::ApproachLimit(e) => (e.beta, &e.action),
            Self::Custom(e) => (e.beta, &e.action),
        }
    }

    fn is_gaussian(&self, custom: Option<&BoundExpert>) -> bool {
        matches!(self, Self::GoTo(_) | Self::Gaussian(_))
            || custom.is_some_and(|c| c.0 == ExpertRole::Gaussian)
    }

    /// Sizes, indices and parameters, against an action of `d` and an observation of `obs_dim`
    /// entries; `k` is the number of action entries the expert is defined on.
    fn validate(&self, k: usize, obs_dim: usize) -> Result<(), CepError> {
        let obs = |what, ix: &[usize]| check_indices(what, ix, obs_dim);
        match self {
            Self::GoTo(e) => {
                obs("position", &e.position)?;
                check_len("position", k, e.position.len())?;
                match &e.goal {
                    Goal::Fixed { point } => {
                        check_len("goal.point", k, point.len())?;
                        check_finite("goal.point", point)?;
                    }
                    Goal::Obs { index } => {
                        obs("goal.index", index)?;
                        check_len("goal.index", k, index.len())?;
                    }
                    Goal::PuckStrike(strike) => {
                        check_len("position (puck_strike is 3-D)", 3, k)?;
                        obs("goal.puck", &strike.puck)?;
                        obs("goal.target", &strike.target)?;
                        strike.validate()?;
                    }
                }
                check_range("gain", e.gain, e.gain >= 0.0, "a finite number >= 0")?;
                check_range("alpha", e.alpha, e.alpha >= 0.0, "a finite number >= 0")?;
                check_range(
                    "variance_floor",
                    e.variance_floor,
                    e.variance_floor > 0.0,
                    "a finite number > 0",
                )?;
            }
            Self::Gaussian(e) => {
                check_len("mean", k, e.mean.len())?;
                check_finite("mean", &e.mean)?;
                if !e.mean_obs.is_empty() {
                    obs("mean_obs", &e.mean_obs)?;
                    check_len("mean_obs", k, e.mean_obs.len())?;
                }
                check_len("variance", k, e.variance.len())?;
                if let Some(&v) = e.variance.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                    check_range("variance", v, false, "finite numbers > 0")?;
                }
            }
            Self::HalfSpace(e) => {
                check_len("normal", k, e.normal.len())?;
                HalfSpace::new(&e.normal, e.offset)?;
            }
            Self::Box(e) => {
                check_len("low", k, e.low.len())?;
                check_len("high", k, e.high.len())?;
                BoxBounds::new(&e.low, &e.high)?;
            }
            Self::ApproachLimit(e) => {
                obs("position", &e.position)?;
                check_len("position", k, e.position.len())?;
                if !e.velocity.is_empty() {
                    obs("velocity", &e.velocity)?;
                    check_len("velocity", k, e.velocity.len())?;
                }
                check_len("normal", k, e.normal.len())?;
                check_finite("surface", &[e.surface])?;
                check_range(
                    "clearance",
                    e.clearance,
                    e.clearance >= 0.0,
                    "a finite number >= 0",
                )?;
                check_range("margin", e.margin, e.margin >= 0.0, "a finite number >= 0")?;
                let rule = e.rule();
                rule.velocity(&e.direction(), 1.0)?;
            }
            // Its keys were typed when it was bound; its sizes are checked where it is built.
            Self::Custom(_) => {}
        }
        Ok(())
    }

    /// The expert's energy for observation `obs` (checked); `custom` is a registered expert's
    /// builder.
    fn build(&self, obs: &[f64], custom: Option<&BoundExpert>) -> Result<Built, CepError> {
        Ok(match self {
            Self::Custom(e) => {
                let BoundExpert(role, build) =
                    custom.expect("a registered expert is bound with its prior");
                let built = Built::from(build(obs)?);
                if *role == ExpertRole::Gaussian && !matches!(built, Built::Gaussian(_)) {
                    return Err(CepError::ExpertKeys {
                        kind: e.kind.clone(),
                        reason: "registered as a Gaussian expert (ExpertRole::Gaussian) but \
                                 built another energy"
                            .into(),
                    });
                }
                built
            }
            Self::GoTo(e) => {
                let x = gather(obs, &e.position);
                let goal = match &e.goal {
                    Goal::Fixed { point } => point.clone(),
                    Goal::Obs { index } => gather(obs, index),
                    Goal::PuckStrike(strike) => strike.goal(&[x[0], x[1], x[2]], obs).to_vec(),
                };
                Built::Gaussian(go_to_velocity(
                    &x,
                    &goal,
                    e.gain,
                    e.alpha,
                    e.variance_floor,
                )?)
            }
            Self::Gaussian(e) => {
                let mean: Vec<f64> = if e.mean_obs.is_empty() {
                    e.mean.clone()
                } else {
                    e.mean
                        .iter()
                        .zip(&e.mean_obs)
                        .map(|(m, &i)| m + obs[i])
                        .collect()
                };
                Built::Gaussian(Gaussian::diagonal(&mean, &e.variance)?)
            }
            Self::HalfSpace(e) => Built::HalfSpace(HalfSpace::new(&e.normal, e.offset)?),
            Self::Box(e) => Built::Box(
                BoxBounds::new(&e.low, &e.high)?,
                e.low.clone(),
                e.high.clone(),
            ),
            Self::ApproachLimit(e) => {
                let x = gather(obs, &e.position);
                let along: f64 = e.normal.iter().zip(&x).map(|(n, v)| n * v).sum();
                let gap = along - e.clearance - e.surface;
                let rule = e.rule();
                let h = if e.velocity.is_empty() {
                    rule.velocity(&e.direction(), gap)?
                } else {
                    rule.acceleration(&e.direction(), gap, &gather(obs, &e.velocity))?
                };
                h.map_or(Built::Inactive, Built::HalfSpace)
            }
        })
    }
}

impl ApproachLimitExpert {
    fn rule(&self) -> ApproachLimit {
        ApproachLimit {
            gamma: self.gamma,
            alpha: self.alpha,
            beta: self.margin,
        }
    }

    /// From the point towards the plane.
    fn direction(&self) -> Vec<f64> {
        self.normal.iter().map(|n| 0.0 - n).collect()
    }
}

impl ExpertsPrior {
    /// A prior over `cfg.action_dim`-D actions for observations of `obs_dim` entries. Errors of
    /// an expert come as [`CepError::Expert`] with its index.
    pub fn new(cfg: ExpertsPriorConfig, obs_dim: usize) -> Result<Self, CepError> {
        let d = cfg.action_dim;
        if d == 0 {
            return Err(CepError::OutOfRange {
                name: "action_dim",
                value: 0.0,
                allowed: "an action dimension >= 1",
            });
        }
        check_range(
            "init_std_scale",
            cfg.init_std_scale,
            cfg.init_std_scale > 0.0,
            "a finite number > 0",
        )?;
        let mut covered = vec![false; d];
        let mut custom = Vec::with_capacity(cfg.expert.len());
        for (index, e) in cfg.expert.iter().enumerate() {
            let (beta, action) = e.common();
            let wrap = in_expert(index);
            let bound = match e {
                ExpertConfig::Custom(c) => {
                    let (role, build) = c.bind().map_err(&wrap)?;
                    Some(BoundExpert(role, build))
                }
                _ => None,
            };
            check_range("beta", beta, beta >= 0.0, "a finite number >= 0").map_err(&wrap)?;
            check_indices("action", action, d).map_err(&wrap)?;
            let mut seen = vec![false; d];
            if let Some(&i) = action
                .iter()
                .find(|&&i| std::mem::replace(&mut seen[i], true))
            {
                return Err(wrap(CepError::OutOfRange {
                    name: "action",
                    value: i as f64,
                    allowed: "distinct action entries",
                }));
            }
            let k = if action.is_empty() { d } else { action.len() };
            e.validate(k, obs_dim).map_err(&wrap)?;
            if e.is_gaussian(bound.as_ref()) && beta > 0.0 {
                if action.is_empty() {
                    covered.fill(true);
                } else {
                    action.iter().for_each(|&i| covered[i] = true);
                }
            }
            custom.push(bound);
        }
        if let Some(i) = covered.iter().position(|c| !c) {
            return Err(CepError::Uncovered { action: i });
        }
        let optimizer = Optimizer::new(cfg.optimizer.clone())?;
        Ok(Self {
            cfg,
            obs_dim,
            optimizer,
            custom,
        })
    }

    /// Its config.
    pub fn config(&self) -> &ExpertsPriorConfig {
        &self.cfg
    }
}

/// The product of the Gaussian experts in the action space: [`gaussian_product`] when all are
/// over the whole action, else their precisions scattered into the action's entries (the
/// validated coverage makes the sum invertible).
fn product(gaussians: &[(f64, Gaussian, &[usize])], d: usize) -> (Vec<f64>, DMatrix<f64>) {
    if gaussians.iter().all(|(_, _, a)| a.is_empty()) {
        let refs: Vec<(f64, &Gaussian)> = gaussians.iter().map(|(b, g, _)| (*b, g)).collect();
        return gaussian_product(&refs);
    }
    let mut precision = DMatrix::<f64>::zeros(d, d);
    let mut eta = DVector::<f64>::zeros(d);
    for (beta, g, action) in gaussians {
        let p = g
            .covariance()
            .try_inverse()
            .expect("a Gaussian's covariance is invertible")
            * *beta;
        let pm = &p * DVector::from_column_slice(g.mean());
        let at = |k: usize| if action.is_empty() { k } else { action[k] };
        for r in 0..g.dim() {
            eta[at(r)] += pm[r];
            for c in 0..g.dim() {
                precision[(at(r), at(c))] += p[(r, c)];
            }
        }
    }
    let cov = precision
        .try_inverse()
        .expect("Gaussians covering every action entry have an invertible precision");
    let mean = (&cov * eta).as_slice().to_vec();
    (mean, cov)
}

/// The energy tree of one observation, with what the search's start and fallback need: the
/// Gaussians (β, expert, action entries), and the active half-spaces and boxes lifted to the
/// action by their entries.
struct Assembled<'a> {
    tree: EnergyTree,
    gaussians: Vec<(f64, Gaussian, &'a [usize])>,
    half_spaces: Vec<HalfSpace>,
    boxes: Vec<(Vec<f64>, Vec<f64>, &'a [usize])>,
}

impl ExpertsPrior {
    /// π_q(a | s) as an energy tree over the action for this observation, times
    /// N(a | μ_H, Σ_H) when given: what [`Prior::decide`] maximises.
    pub fn tree(&self, obs: &[f64], high_level: Option<&Gaussian>) -> Result<EnergyTree, CepError> {
        Ok(self.assemble(obs, high_level)?.tree)
    }

    fn assemble(
        &self,
        obs: &[f64],
        high_level: Option<&Gaussian>,
    ) -> Result<Assembled<'_>, CepError> {
        check_len("observation", self.obs_dim, obs.len())?;
        check_finite("observation", obs)?;
        let d = self.cfg.action_dim;
        let mut out = Assembled {
            tree: EnergyTree::new(d),
            gaussians: Vec::new(),
            half_spaces: Vec::new(),
            boxes: Vec::new(),
        };
        for (index, e) in self.cfg.expert.iter().enumerate() {
            let (beta, action) = e.common();
            let map = if action.is_empty() {
                TaskMap::Identity
            } else {
                TaskMap::selection(action, d)?
            };
            let built = e
                .build(obs, self.custom[index].as_ref())
                .map_err(in_expert(index))?;
            if beta == 0.0 {
                continue;
            }
            match built {
                Built::Gaussian(g) => {
                    out.tree
                        .push(beta, map, g.clone())
                        .map_err(in_expert(index))?;
                    out.gaussians.push((beta, g, action));
                }
                Built::HalfSpace(h) => {
                    out.tree
                        .push(beta, map, h.clone())
                        .map_err(in_expert(index))?;
                    out.half_spaces.push(if action.is_empty() {
                        h
                    } else {
                        let mut n = vec![0.0; d];
                        action.iter().zip(h.normal()).for_each(|(&i, v)| n[i] = *v);
                        HalfSpace::new(&n, h.offset())?
                    });
                }
                Built::Box(b, low, high) => {
                    out.tree.push(beta, map, b).map_err(in_expert(index))?;
                    out.boxes.push((low, high, action));
                }
                Built::Other(e) => {
                    out.tree
                        .push_boxed(beta, map, e)
                        .map_err(in_expert(index))?;
                }
                Built::Inactive => {}
            }
        }
        if let Some(h) = high_level {
            check_len("high-level Gaussian", d, h.dim())?;
            out.tree.push(1.0, TaskMap::Identity, h.clone())?;
            out.gaussians.push((1.0, h.clone(), &[]));
        }
        Ok(out)
    }
}

impl Prior for ExpertsPrior {
    fn decide(
        &self,
        obs: &[f64],
        high_level: Option<&Gaussian>,
        seed: u64,
    ) -> Result<PriorAction, CepError> {
        let Assembled {
            tree,
            gaussians,
            half_spaces,
            boxes,
        } = self.assemble(obs, high_level)?;
        let start = SearchStart {
            product: Some(product(&gaussians, self.cfg.action_dim)),
            std_scale: self.cfg.init_std_scale,
            broad: None,
        };
        decide(&self.optimizer, &tree, start, seed, |mut a| {
            for h in &half_spaces {
                project(&mut a, h);
            }
            for (low, high, action) in &boxes {
                for k in 0..low.len() {
                    let i = if action.is_empty() { k } else { action[k] };
                    a[i] = a[i].clamp(low[k], high[k]);
                }
            }
            Ok(a)
        })
    }

    fn obs_dim(&self) -> Option<usize> {
        Some(self.obs_dim)
    }

    /// The tree's moments ([`crate::tree_moments`]); where no draw is feasible, the decision's
    /// action (its fallback) with variance 0.
    fn moments(
        &self,
        obs: &[f64],
        samples: usize,
        seed: u64,
    ) -> Result<Option<crate::Moments>, CepError> {
        let tree = self.tree(obs, None)?;
        Ok(Some(match crate::tree_moments(&tree, samples, seed) {
            Some(m) => m,
            None => crate::Moments {
                mean: self.decide(obs, None, seed)?.action,
                variance: vec![0.0; self.cfg.action_dim],
            },
        }))
    }
}
