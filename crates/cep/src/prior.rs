//! What every prior shares: the [`Prior`] trait a composer calls, the action it returns, the
//! closed-form product of Gaussian experts that starts each search (appendix eq. mean), and the
//! decision procedure ([`decide`]) every prior runs on the tree it builds. Also the strike goal
//! ([`StrikeGoal`]), a Go-To waypoint for hitting an object towards a target, which the PuckHit
//! prior (`env::puck_hit`) and a declared expert's `goal = { kind = "puck_strike" }` use.

use serde::{Deserialize, Serialize};

use nalgebra::DMatrix;

use crate::energy::{Energy, Gaussian, HalfSpace};
use crate::energy_tree::EnergyTree;
use crate::error::{CepError, check_finite, check_range};
use crate::optimizer::Optimizer;
use crate::search::{Outcome, SearchDistribution};

/// Where the puck strike's Go-To goal goes, relative to the puck and the strike line (see
/// the module docs): fly above the puck to a point `behind_distance` behind it, descend to
/// `strike_height`, then aim `follow_through` past it. Heights are above the table. A task's
/// prior config flattens it into its own keys (`env::puck_hit::PuckHitPriorConfig`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StrikeShape {
    /// End-effector centre height while repositioning.
    pub approach_height: f64,
    /// End-effector centre height while striking.
    pub strike_height: f64,
    /// Striking starts once the centre is below this height.
    pub descend_tolerance: f64,
    /// Distance behind the puck, along -u, where the strike starts.
    pub behind_distance: f64,
    /// Distance past the puck, along u, the strike aims at.
    pub follow_through: f64,
    /// Largest sideways offset from the strike line that still counts as lined up.
    pub lateral_tolerance: f64,
    /// Angle (rad) between the direction the puck is struck in and the puck–target line
    /// (default: 0, straight at the target). Turned towards the target's side of that line's
    /// x axis (+y when the target lies at +y of the puck).
    #[serde(default)]
    pub launch_angle: f64,
    /// Angle (rad) between the striker's path and the strike direction, turned further the
    /// same way (default: 0, a straight strike). With a swing the striker meets the puck
    /// glancing, moving faster along its fast direction than it could along the strike.
    #[serde(default)]
    pub swing_angle: f64,
}

/// The Go-To goal of the puck strike: its [`StrikeShape`] over the observation entries of the
/// puck and the target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrikeGoal {
    /// Observation entries of the puck's position.
    pub puck: [usize; 3],
    /// Observation entries of the target.
    pub target: [usize; 3],
    /// The waypoints' heights, distances and angles, as keys beside these.
    #[serde(flatten)]
    pub shape: StrikeShape,
    /// Height of the table surface.
    pub table_height: f64,
    /// Distance between the striker and puck centres at contact: the two radii (default: 0;
    /// only used with a swing, to aim the striker's path at the contact point).
    #[serde(default)]
    pub contact_distance: f64,
}

impl StrikeGoal {
    /// Checks the distances (>= 0) and the order of the heights.
    pub fn validate(&self) -> Result<(), CepError> {
        for (name, v) in [
            ("behind_distance", self.shape.behind_distance),
            ("follow_through", self.shape.follow_through),
            ("lateral_tolerance", self.shape.lateral_tolerance),
        ] {
            check_range(name, v, v >= 0.0, "a finite number >= 0")?;
        }
        check_finite("table_height", &[self.table_height])?;
        for (name, v) in [
            ("launch_angle", self.shape.launch_angle),
            ("swing_angle", self.shape.swing_angle),
        ] {
            check_range(name, v, v.abs() < 1.5, "an angle in (-1.5, 1.5) rad")?;
        }
        check_range(
            "contact_distance",
            self.contact_distance,
            self.contact_distance >= 0.0,
            "a finite number >= 0",
        )?;
        check_range(
            "strike_height",
            self.shape.strike_height,
            self.shape.strike_height > 0.0,
            "a finite number > 0 (above the table)",
        )?;
        check_range(
            "approach_height",
            self.shape.approach_height,
            self.shape.approach_height > self.shape.strike_height,
            "above strike_height",
        )?;
        check_range(
            "descend_tolerance",
            self.shape.descend_tolerance,
            self.shape.descend_tolerance >= self.shape.strike_height
                && self.shape.descend_tolerance < self.shape.approach_height,
            "in [strike_height, approach_height)",
        )
    }

    /// x* for the end effector at `ee`, the puck and the target read from `obs`.
    pub fn goal(&self, ee: &[f64; 3], obs: &[f64]) -> [f64; 3] {
        let puck = self.puck.map(|i| obs[i]);
        let target = self.target.map(|i| obs[i]);
        let (dx, dy) = (target[0] - puck[0], target[1] - puck[1]);
        let norm = dx.hypot(dy);
        let (mut ux, mut uy) = if norm > 1e-9 {
            (dx / norm, dy / norm)
        } else {
            (1.0, 0.0)
        };
        // The strike line: through the puck along u, or for a glancing swing along d, through
        // the point nearest the puck of the path that meets it at the contact normal n.
        let mut puck = puck;
        if self.shape.launch_angle != 0.0 || self.shape.swing_angle != 0.0 {
            let side = if uy >= 0.0 { 1.0 } else { -1.0 };
            let turn = |(x, y): (f64, f64), a: f64| {
                let (s, c) = (side * a).sin_cos();
                (c * x - s * y, s * x + c * y)
            };
            let n = turn((ux, uy), self.shape.launch_angle);
            let d = turn(n, self.shape.swing_angle);
            let cos = n.0 * d.0 + n.1 * d.1;
            let r = self.contact_distance;
            puck[0] -= r * (n.0 - cos * d.0);
            puck[1] -= r * (n.1 - cos * d.1);
            (ux, uy) = d;
        }
        let (rx, ry) = (ee[0] - puck[0], ee[1] - puck[1]);
        let along = rx * ux + ry * uy;
        let lateral = (rx * uy - ry * ux).abs();
        let lined_up =
            along < -0.25 * self.shape.behind_distance && lateral < self.shape.lateral_tolerance;
        let behind = [
            puck[0] - self.shape.behind_distance * ux,
            puck[1] - self.shape.behind_distance * uy,
        ];
        let strike_z = self.table_height + self.shape.strike_height;
        if lined_up && ee[2] < self.table_height + self.shape.descend_tolerance {
            [
                puck[0] + self.shape.follow_through * ux,
                puck[1] + self.shape.follow_through * uy,
                strike_z,
            ]
        } else if lined_up {
            [behind[0], behind[1], strike_z]
        } else {
            [
                behind[0],
                behind[1],
                self.table_height + self.shape.approach_height,
            ]
        }
    }
}

/// An action chosen by the prior or the composed policy.
#[derive(Debug, Clone, PartialEq)]
pub struct PriorAction {
    /// The action (PuckHit: the end-effector velocity command).
    pub action: Vec<f64>,
    /// The optimiser found no feasible sample and the explicit fallback was used: the Gaussian
    /// product's mean projected onto the table constraint and clipped to the speed bound.
    pub fallback: bool,
}

/// What a composer needs from a prior π_q(a | s) over actions (paper, "CEP for Hierarchical
/// Reinforcement Learning"): its optimum a* (the prior policy, and residual RL's base), and the
/// optimum of its product with the agent's Gaussian N(a | μ_H, Σ_H) (CEP-PPO). A user's prior
/// implements this and plugs into every composer; `env::puck_hit::PuckHitPrior` is the paper's.
///
/// A prior implements [`Prior::decide`]; [`Prior::optimum`] and [`Prior::compose`] follow:
///
/// ```
/// use cep::{CepError, Gaussian, Prior, PriorAction, gaussian_product};
///
/// /// A prior of one's own: a Gaussian around a fixed action, decided in closed form.
/// #[derive(Debug)]
/// struct Around(Vec<f64>);
///
/// impl Prior for Around {
///     fn decide(
///         &self,
///         _obs: &[f64],
///         high_level: Option<&Gaussian>,
///         _seed: u64,
///     ) -> Result<PriorAction, CepError> {
///         let own = Gaussian::isotropic(&self.0, 1.0)?;
///         let action = match high_level {
///             None => self.0.clone(),
///             Some(h) => gaussian_product(&[(1.0, &own), (1.0, h)]).0,
///         };
///         Ok(PriorAction { action, fallback: false })
///     }
/// }
///
/// let prior = Around(vec![0.0, 1.0]);
/// assert_eq!(prior.optimum(&[], 0)?.action, [0.0, 1.0]);
/// // The product of N([0, 1], I) and the agent's N([2, 1], I) peaks halfway.
/// let agent = Gaussian::isotropic(&[2.0, 1.0], 1.0)?;
/// assert_eq!(prior.compose(&[], &agent, 0)?.action, [1.0, 1.0]);
/// # Ok::<(), CepError>(())
/// ```
pub trait Prior: std::fmt::Debug + Send + Sync {
    /// The prior's one decision at the observation `obs`: argmax π_q(a | s), times
    /// N(f(a) | μ_H, Σ_H) when `high_level` is given (f the identity unless the prior says
    /// otherwise, [`Prior::high_level_dim`]); `seed` fixes the optimiser's noise. A prior builds
    /// its tree, its search start and its fallback and hands them to [`decide`].
    fn decide(
        &self,
        obs: &[f64],
        high_level: Option<&Gaussian>,
        seed: u64,
    ) -> Result<PriorAction, CepError>;

    /// a* = argmax π_q(a | s): [`Prior::decide`] without the agent's Gaussian.
    fn optimum(&self, obs: &[f64], seed: u64) -> Result<PriorAction, CepError> {
        self.decide(obs, None, seed)
    }

    /// argmax π_q(a | s) · N(f(a) | μ_H, Σ_H): [`Prior::decide`] with the agent's Gaussian.
    fn compose(
        &self,
        obs: &[f64],
        high_level: &Gaussian,
        seed: u64,
    ) -> Result<PriorAction, CepError> {
        self.decide(obs, Some(high_level), seed)
    }

    /// The dimension of the agent's Gaussian when it lives in a task space of its own (the
    /// reaching prior's: the flange's 3-D acceleration, pulled back through the Jacobian to
    /// the 7 joint accelerations); `None` (the default): the action's.
    fn high_level_dim(&self) -> Option<usize> {
        None
    }

    /// The length of the observation it reads, where it reads a fixed layout (every prior here
    /// does); checked against the env's where a run is built. `None` (the default): not said.
    fn obs_dim(&self) -> Option<usize> {
        None
    }

    /// The mean and the per-dimension variance of π_q(a | s) itself (not its argmax), estimated
    /// from `samples` draws seeded by `seed`: what behavioural cloning by KL(π_q ‖ π_θ) fits.
    /// `None` (the default): the prior does not say.
    fn moments(&self, obs: &[f64], samples: usize, seed: u64) -> Result<Option<Moments>, CepError> {
        let _ = (obs, samples, seed);
        Ok(None)
    }
}

/// The mean and the per-dimension variance of a distribution over actions.
#[derive(Debug, Clone, PartialEq)]
pub struct Moments {
    /// The mean, E(a).
    pub mean: Vec<f64>,
    /// The variance Var(a_j), one entry per action dimension.
    pub variance: Vec<f64>,
}

/// The moments of the tree's normalised density exp(E(a)) / Z, by self-normalised importance
/// sampling from its Gaussian product N(H⁻¹ g, H⁻¹) ([`EnergyTree::gaussian_proposal`]): each
/// draw a weighs exp(E(a) − log q(a)), so a hard constraint (E = −∞) removes the draws it
/// forbids and the estimate is of the truncated product. `None` when the tree has no Gaussian
/// to draw from, or no draw of `samples` is feasible.
pub fn tree_moments(tree: &EnergyTree, samples: usize, seed: u64) -> Option<Moments> {
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    let proposal = tree.gaussian_proposal()?;
    let d = tree.dim();
    let chol = proposal.covariance.clone().cholesky()?;
    let l = chol.l();
    let precision = chol.inverse();
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(seed);
    // Coordinate-major, as the tree evaluates a batch.
    let mut data = vec![0.0; d * samples];
    let mut log_q = vec![0.0; samples];
    for k in 0..samples {
        let z: Vec<f64> = (0..d).map(|_| StandardNormal.sample(&mut rng)).collect();
        for i in 0..d {
            let dev: f64 = (0..=i).map(|j| l[(i, j)] * z[j]).sum();
            data[i * samples + k] = proposal.mean[i] + dev;
        }
        let dev: Vec<f64> = (0..d)
            .map(|i| data[i * samples + k] - proposal.mean[i])
            .collect();
        let quad: f64 = (0..d)
            .map(|i| {
                (0..d)
                    .map(|j| dev[i] * precision[(i, j)] * dev[j])
                    .sum::<f64>()
            })
            .sum();
        log_q[k] = -0.5 * quad;
    }
    let mut energy = vec![0.0; samples];
    tree.evaluate(crate::batch::Batch::new(&data, d, samples), &mut energy);
    let log_w: Vec<f64> = energy.iter().zip(&log_q).map(|(e, q)| e - q).collect();
    let top = log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !top.is_finite() {
        return None;
    }
    let w: Vec<f64> = log_w.iter().map(|l| (l - top).exp()).collect();
    let total: f64 = w.iter().sum();
    let mut mean = vec![0.0; d];
    let mut variance = vec![0.0; d];
    for i in 0..d {
        let xs = &data[i * samples..(i + 1) * samples];
        mean[i] = xs.iter().zip(&w).map(|(x, w)| x * w).sum::<f64>() / total;
        variance[i] = xs
            .iter()
            .zip(&w)
            .map(|(x, w)| w * (x - mean[i]).powi(2))
            .sum::<f64>()
            / total;
    }
    Some(Moments { mean, variance })
}

/// Where a prior's search starts (see [`decide`]).
#[derive(Debug, Clone)]
pub struct SearchStart {
    /// The product of the tree's Gaussian experts, (mean, covariance): the search starts at
    /// N(mean, covariance · `std_scale`²); `None` when the tree has none.
    pub product: Option<(Vec<f64>, DMatrix<f64>)>,
    /// The scale of the product's standard deviations.
    pub std_scale: f64,
    /// A broad distribution: the start when there is no product (or it is degenerate), and a
    /// second search from it when the first finds nothing feasible; `None`: no second search.
    pub broad: Option<SearchDistribution>,
}

/// The decision procedure every prior shares (paper, Algorithm 1 inside a policy step): search
/// the argmax of `tree` from `start`, and when no sample (or the exact solver) finds a feasible
/// action, take the prior's own `fallback`, given the product's mean (empty without a product).
/// A prior only builds its tree, its start and its fallback.
pub fn decide(
    optimizer: &Optimizer,
    tree: &EnergyTree,
    start: SearchStart,
    seed: u64,
    fallback: impl FnOnce(Vec<f64>) -> Result<Vec<f64>, CepError>,
) -> Result<PriorAction, CepError> {
    let s2 = start.std_scale * start.std_scale;
    let (init, mean) = match (start.product, &start.broad) {
        (Some((mean, cov)), None) => (SearchDistribution::new(&mean, cov * s2)?, mean),
        (Some((mean, cov)), Some(broad)) => (
            SearchDistribution::new(&mean, cov * s2).unwrap_or_else(|_| broad.clone()),
            mean,
        ),
        (None, Some(broad)) => (broad.clone(), Vec::new()),
        (None, None) => {
            return Err(CepError::OutOfRange {
                name: "start",
                value: f64::NAN,
                allowed: "a Gaussian product or a broad distribution to start from",
            });
        }
    };
    let mut outcome = optimizer.optimize(tree, &init, seed)?;
    if let (Outcome::Infeasible { .. }, Some(broad)) = (&outcome, &start.broad) {
        // The constraints cut the whole proposal: search again from the broad distribution.
        outcome = optimizer.optimize(tree, broad, seed)?;
    }
    Ok(match outcome {
        Outcome::Feasible(s) => PriorAction {
            action: s.action[..tree.dim()].to_vec(),
            fallback: false,
        },
        Outcome::Infeasible { .. } => PriorAction {
            action: fallback(mean)?,
            fallback: true,
        },
    })
}

/// Euclidean projection of `a` onto the half-space.
pub fn project(a: &mut [f64], h: &HalfSpace) {
    let n = h.normal();
    let excess: f64 = n.iter().zip(a.iter()).map(|(x, y)| x * y).sum::<f64>() - h.offset();
    if excess > 0.0 {
        let nn: f64 = n.iter().map(|x| x * x).sum();
        for (x, ni) in a.iter_mut().zip(n) {
            *x -= excess * ni / nn;
        }
    }
}

/// Mean and covariance of Π_k N(μ_k, Σ_k)^{β_k} (appendix eq. mean): precision-weighted.
pub fn gaussian_product(experts: &[(f64, &Gaussian)]) -> (Vec<f64>, nalgebra::DMatrix<f64>) {
    let d = experts[0].1.dim();
    let mut precision = nalgebra::DMatrix::zeros(d, d);
    let mut eta = nalgebra::DVector::zeros(d);
    for (beta, g) in experts {
        let p = g
            .covariance()
            .try_inverse()
            .expect("a Gaussian's covariance is invertible")
            * *beta;
        eta += &p * nalgebra::DVector::from_column_slice(g.mean());
        precision += p;
    }
    let cov = precision
        .try_inverse()
        .expect("a sum of precisions is invertible");
    let mean = (&cov * eta).as_slice().to_vec();
    (mean, cov)
}
