//! What one fit measured, and the running totals of each env's current episode.

use env::StepStats;
use serde::Serialize;

/// What one fit measured (the train crate logs these under CleanRL's names).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct FitMetrics {
    /// Fit index, from 0.
    pub fit: usize,
    /// Env steps so far, this fit included.
    pub env_steps: usize,
    /// Episodes that ended during this fit.
    pub episodes: usize,
    /// Mean undiscounted return of those episodes.
    pub episodic_return: f64,
    /// Mean discounted return (γ of the config).
    pub discounted_return: f64,
    /// Mean untouched return of those episodes' own starts
    /// ([`StepStats::untouched_reward`](crate::StepStats::untouched_reward) summed over each);
    /// NaN when the env has no such reference.
    pub untouched_return: f64,
    /// Mean collisions per episode.
    pub collisions_per_episode: f64,
    /// Mean steps per episode on which a robot link touched the table
    /// ([`StepStats::link_collision`](crate::StepStats::link_collision)).
    pub link_collisions_per_episode: f64,
    /// Mean final task distance (PuckHit: puck to target, m); NaN when the env has none.
    pub final_distance: f64,
    /// Fraction of those episodes that succeeded
    /// ([`StepStats::success`](crate::StepStats::success)); NaN when the env does not say.
    pub success_rate: f64,
    /// Mean clipped-surrogate loss.
    pub policy_loss: f64,
    /// Mean critic loss, mean((V - R)²).
    pub value_loss: f64,
    /// Policy entropy after the update.
    pub entropy: f64,
    /// Mean approximate KL, mean((ρ - 1) - log ρ) (CleanRL).
    pub approx_kl: f64,
    /// Fraction of samples whose ratio was clipped.
    pub clip_fraction: f64,
    /// 1 - Var(R - V) / Var(R) over the fit's data.
    pub explained_variance: f64,
    /// Mean of the policy's σ over action dimensions.
    pub mean_std: f64,
    /// Mean σ_H of the composed actions (learned Σ_H); NaN for the other methods.
    pub mean_sigma_h: f64,
    /// Env steps per second over the whole fit.
    pub steps_per_second: f64,
    /// Wall seconds: stepping the envs (physics and composers, in parallel).
    pub env_seconds: f64,
    /// CPU seconds summed over envs inside composers.
    pub composer_cpu_seconds: f64,
    /// CPU seconds summed over envs inside the physics.
    pub physics_cpu_seconds: f64,
    /// Wall seconds of policy inference during the rollout.
    pub inference_seconds: f64,
    /// Wall seconds of the actor and critic updates, less the next fit's rollout where it was
    /// collected during them (PPO with [`crate::Learner::plan`]): the update's own share.
    pub update_seconds: f64,
    /// Steps of the fit on which the prior found no feasible action and took its fallback
    /// (0 without a prior).
    pub prior_fallbacks: f64,
    /// The largest joint speed over its speed limit on any step of the fit
    /// ([`StepStats::joint_limit_ratios`](crate::StepStats::joint_limit_ratios)); NaN when the
    /// env has no joint limits.
    pub max_joint_speed_ratio: f64,
    /// The largest joint angle over its position limit on any step of the fit; NaN when the
    /// env has no joint limits.
    pub max_joint_angle_ratio: f64,
    /// Each named reward term ([`StepStats::reward_terms`](crate::StepStats::reward_terms))
    /// summed over the fit's steps, per ended episode: they add up to `episodic_return` when
    /// every episode ends inside the fit.
    pub reward_terms: Vec<(&'static str, f64)>,
    /// Named scalars: each [`StepStats::scalars`](crate::StepStats::scalars) entry's mean over
    /// the fit's steps, in the order first reported, then whatever a learner records of its own,
    /// then each [`StepStats::episode_scalars`](crate::StepStats::episode_scalars) entry's mean
    /// over the episodes that ended in the fit. A run logs each one as the metrics.csv column and
    /// TensorBoard tag of its name (and refuses a name that appears twice).
    pub scalars: Vec<(&'static str, f64)>,
}

impl FitMetrics {
    /// Every quantity NaN (the counts zero, no reward terms): where a learner starts its fit's
    /// metrics, filling what it measures (`..FitMetrics::unmeasured()`), so that metrics.csv
    /// leaves the rest empty rather than reading 0.
    pub fn unmeasured() -> Self {
        let nan = f64::NAN;
        Self {
            fit: 0,
            env_steps: 0,
            episodes: 0,
            episodic_return: nan,
            discounted_return: nan,
            untouched_return: nan,
            collisions_per_episode: nan,
            link_collisions_per_episode: nan,
            final_distance: nan,
            success_rate: nan,
            policy_loss: nan,
            value_loss: nan,
            entropy: nan,
            approx_kl: nan,
            clip_fraction: nan,
            explained_variance: nan,
            mean_std: nan,
            mean_sigma_h: nan,
            steps_per_second: nan,
            env_seconds: nan,
            composer_cpu_seconds: nan,
            physics_cpu_seconds: nan,
            inference_seconds: nan,
            update_seconds: nan,
            prior_fallbacks: nan,
            max_joint_speed_ratio: nan,
            max_joint_angle_ratio: nan,
            reward_terms: Vec::new(),
            scalars: Vec::new(),
        }
    }
}

/// Running totals of one env's current episode.
#[derive(Debug, Clone, Copy, PartialEq)]
struct EpisodeTotals {
    ret: f64,
    discounted: f64,
    discount: f64,
    collisions: usize,
    link_collisions: usize,
    /// The untouched return so far, while every step has had one.
    untouched: Option<f64>,
}

impl Default for EpisodeTotals {
    fn default() -> Self {
        Self {
            ret: 0.0,
            discounted: 0.0,
            discount: 1.0,
            collisions: 0,
            link_collisions: 0,
            untouched: Some(0.0),
        }
    }
}

impl EpisodeTotals {
    /// Adds one step's reward (raw), collisions (table, links) and untouched reward.
    pub(crate) fn add(
        &mut self,
        reward: f64,
        [collision, link]: [bool; 2],
        untouched: Option<f64>,
        gamma: f64,
    ) {
        self.untouched = self.untouched.zip(untouched).map(|(sum, r)| sum + r);
        self.ret += reward;
        self.discounted += self.discount * reward;
        self.discount *= gamma;
        self.collisions += usize::from(collision);
        self.link_collisions += usize::from(link);
    }
}

/// Keeps, in `kept`, the larger of each of a step's joint ratios
/// ([`StepStats::joint_limit_ratios`](crate::StepStats::joint_limit_ratios)) and those so far.
pub(crate) fn keep_largest(kept: &mut Option<[f64; 2]>, ratios: Option<[f64; 2]>) {
    if let Some(r) = ratios {
        let k = kept.get_or_insert([0.0; 2]);
        k[0] = k[0].max(r[0]);
        k[1] = k[1].max(r[1]);
    }
}

/// Sums over the episodes that ended during a fit.
#[derive(Debug, Clone, Default, PartialEq)]
struct FitTotals {
    episodes: usize,
    ret: f64,
    discounted: f64,
    untouched: f64,
    untouched_episodes: usize,
    collisions: usize,
    link_collisions: usize,
    distance: f64,
    distances: usize,
    successes: usize,
    judged: usize,
    terms: Vec<(&'static str, f64)>,
    /// Each named scalar's sum over the fit's steps and its count.
    scalars: Vec<(&'static str, f64, usize)>,
    /// Each of the learner's own scalars' sum and count (apart from the task's, so that one of
    /// the same name is reported twice and refused by the run, not averaged in).
    learner_scalars: Vec<(&'static str, f64, usize)>,
    /// Each named episode metric's sum over the ended episodes and its count.
    episode_scalars: Vec<(&'static str, f64, usize)>,
    joint_limit_ratios: Option<[f64; 2]>,
}

impl FitTotals {
    /// Counts an ended episode, its final task distance and its success, where the env has
    /// them.
    pub(crate) fn end(
        &mut self,
        episode: &EpisodeTotals,
        distance: Option<f64>,
        success: Option<bool>,
    ) {
        if let Some(s) = success {
            self.successes += usize::from(s);
            self.judged += 1;
        }
        self.episodes += 1;
        self.ret += episode.ret;
        self.discounted += episode.discounted;
        if let Some(u) = episode.untouched {
            self.untouched += u;
            self.untouched_episodes += 1;
        }
        self.collisions += episode.collisions;
        self.link_collisions += episode.link_collisions;
        if let Some(d) = distance {
            self.distance += d;
            self.distances += 1;
        }
    }

    /// Keeps the largest joint speed and angle ratios of the fit's steps.
    pub(crate) fn add_joint_limits(&mut self, ratios: Option<[f64; 2]>) {
        keep_largest(&mut self.joint_limit_ratios, ratios);
    }

    /// Adds one step's reward terms.
    pub(crate) fn add_terms(&mut self, terms: &[(&'static str, f64)]) {
        for &(name, v) in terms {
            match self.terms.iter_mut().find(|t| t.0 == name) {
                Some(t) => t.1 += v,
                None => self.terms.push((name, v)),
            }
        }
    }

    /// Adds one step's named scalars.
    pub(crate) fn add_scalars(&mut self, scalars: &[(&'static str, f64)]) {
        add_named(&mut self.scalars, scalars);
    }

    /// Adds one of the learner's own scalars.
    pub(crate) fn add_learner_scalar(&mut self, name: &'static str, value: f64) {
        add_named(&mut self.learner_scalars, &[(name, value)]);
    }

    /// Adds an ended episode's named metrics.
    pub(crate) fn add_episode_scalars(&mut self, scalars: &[(&'static str, f64)]) {
        add_named(&mut self.episode_scalars, scalars);
    }

    /// Writes the means into `m` (NaN where nothing was counted).
    pub(crate) fn write(&self, m: &mut FitMetrics) {
        let mean = |sum: f64, n: usize| if n > 0 { sum / n as f64 } else { f64::NAN };
        m.episodes = self.episodes;
        m.episodic_return = mean(self.ret, self.episodes);
        m.discounted_return = mean(self.discounted, self.episodes);
        m.untouched_return = if self.untouched_episodes == self.episodes {
            mean(self.untouched, self.episodes)
        } else {
            f64::NAN
        };
        m.collisions_per_episode = mean(self.collisions as f64, self.episodes);
        m.link_collisions_per_episode = mean(self.link_collisions as f64, self.episodes);
        m.final_distance = mean(self.distance, self.distances);
        m.success_rate = mean(self.successes as f64, self.judged);
        [m.max_joint_speed_ratio, m.max_joint_angle_ratio] =
            self.joint_limit_ratios.unwrap_or([f64::NAN; 2]);
        m.reward_terms = self
            .terms
            .iter()
            .map(|&(name, sum)| (name, mean(sum, self.episodes)))
            .collect();
        m.scalars = self
            .scalars
            .iter()
            .chain(&self.learner_scalars)
            .chain(&self.episode_scalars)
            .map(|&(name, sum, n)| (name, mean(sum, n)))
            .collect();
    }
}

/// Adds each named value to its sum and count in `sums` (a new name at the end).
pub(crate) fn add_named(
    sums: &mut Vec<(&'static str, f64, usize)>,
    values: &[(&'static str, f64)],
) {
    for &(name, v) in values {
        match sums.iter_mut().find(|t| t.0 == name) {
            Some(t) => (t.1, t.2) = (t.1 + v, t.2 + 1),
            None => sums.push((name, v, 1)),
        }
    }
}

/// The episode statistics of a learner's envs, for any learner (Gymnasium's
/// `RecordEpisodeStatistics`, Stable-Baselines3's `Monitor`): fed every env step with its
/// reward and [`StepStats`], it keeps each env's running episode and, per fit, the episodes that
/// ended in it, and [`end_fit`](Self::end_fit) writes the fit's episode metrics (returns,
/// discounted and untouched returns, collisions, final distance, success rate, joint limits,
/// reward terms, the task's per-step [`StepStats::scalars`] and per-episode
/// [`StepStats::episode_scalars`], and the learner's own [`record_scalar`](Self::record_scalar)s)
/// into its [`FitMetrics`]. PPO's rollout uses it; so can a user's learner.
///
/// ```
/// use rl::{EpisodeStatistics, FitMetrics};
///
/// // Two envs; `()` is the step info of an env without collisions or distances.
/// let mut stats = EpisodeStatistics::new(2, 0.5);
/// stats.record(0, 1.0, &(), false);
/// stats.record(1, 3.0, &(), true);
/// stats.record(0, 1.0, &(), true);
/// let mut m = FitMetrics::unmeasured();
/// stats.end_fit(&mut m);
/// assert_eq!((m.episodes, m.episodic_return), (2, 2.5));
/// assert_eq!(m.discounted_return, (1.5 + 3.0) / 2.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeStatistics {
    gamma: f64,
    episodes: Vec<EpisodeTotals>,
    fit: FitTotals,
}

impl EpisodeStatistics {
    /// The statistics of `envs` envs, with discount `gamma` for the discounted return.
    pub fn new(envs: usize, gamma: f64) -> Self {
        Self {
            gamma,
            episodes: vec![EpisodeTotals::default(); envs],
            fit: FitTotals::default(),
        }
    }

    /// Records env `env`'s step: its reward (as the env gave it), its info, and whether its
    /// episode ended with it (terminated or truncated).
    ///
    /// # Panics
    /// If `env` is not below the env count the statistics were made for.
    pub fn record<I: StepStats + ?Sized>(
        &mut self,
        env: usize,
        reward: f64,
        info: &I,
        ended: bool,
    ) {
        self.fit.add_terms(&info.reward_terms());
        self.fit.add_scalars(&info.scalars());
        self.fit.add_joint_limits(info.joint_limit_ratios());
        let ep = &mut self.episodes[env];
        ep.add(
            reward,
            [info.collision(), info.link_collision()],
            info.untouched_reward(),
            self.gamma,
        );
        if ended {
            self.fit.end(ep, info.distance(), info.success());
            self.fit.add_episode_scalars(&info.episode_scalars());
            *ep = EpisodeTotals::default();
        }
    }

    /// Records a learner's own per-step scalar (its mean over the fit is logged under `name`).
    pub fn record_scalar(&mut self, name: &'static str, value: f64) {
        self.fit.add_learner_scalar(name, value);
    }

    /// No env is inside an episode (nothing recorded since each one's last episode ended).
    pub fn at_episode_boundary(&self) -> bool {
        let fresh = EpisodeTotals::default();
        self.episodes.iter().all(|e| *e == fresh)
    }

    /// Writes the fit's episode metrics into `m` (NaN where nothing was counted) and starts the
    /// next fit; the episodes still running carry on into it.
    pub fn end_fit(&mut self, m: &mut FitMetrics) {
        std::mem::take(&mut self.fit).write(m);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(steps: &[(f64, Option<f64>)]) -> EpisodeTotals {
        let mut e = EpisodeTotals::default();
        for &(reward, untouched) in steps {
            e.add(reward, [false, false], untouched, 0.9);
        }
        e
    }

    #[test]
    fn the_untouched_return_is_the_mean_over_ended_episodes_of_their_sums() {
        let mut totals = FitTotals::default();
        totals.end(
            &episode(&[(-1.0, Some(-2.0)), (-1.5, Some(-2.0))]),
            None,
            None,
        );
        totals.end(
            &episode(&[(-3.0, Some(-1.0)), (-3.0, Some(-1.0))]),
            None,
            None,
        );
        let mut m = FitMetrics::default();
        totals.write(&mut m);
        assert_eq!(m.episodic_return, -4.25);
        assert_eq!(m.untouched_return, -3.0);
    }

    /// A step info with a per-step and a per-episode metric.
    struct Info(f64, f64);

    impl StepStats for Info {
        fn collision(&self) -> bool {
            false
        }
        fn distance(&self) -> Option<f64> {
            None
        }
        fn scalars(&self) -> Vec<(&'static str, f64)> {
            vec![("per_step", self.0)]
        }
        fn episode_scalars(&self) -> Vec<(&'static str, f64)> {
            vec![("per_episode", self.1)]
        }
    }

    #[test]
    fn an_episode_metric_is_read_on_its_episodes_last_step_and_averaged_over_episodes() {
        let mut stats = EpisodeStatistics::new(2, 1.0);
        // Env 1: an episode of 1 step (its metric 4); env 0: one of 3 steps (10 on its last);
        // then a step of an episode that does not end in the fit (its 100 is never read).
        stats.record(0, 0.0, &Info(1.0, f64::NAN), false);
        stats.record(1, 0.0, &Info(2.0, 4.0), true);
        stats.record(0, 0.0, &Info(3.0, f64::NAN), false);
        stats.record(0, 0.0, &Info(4.0, 10.0), true);
        stats.record(1, 5.0, &Info(5.0, 100.0), false);
        stats.record_scalar("own", 7.0);
        assert!(!stats.at_episode_boundary());
        let mut m = FitMetrics::unmeasured();
        stats.end_fit(&mut m);
        assert_eq!(m.episodes, 2);
        let expected = [("per_step", 3.0), ("own", 7.0), ("per_episode", 7.0)];
        assert_eq!(m.scalars, expected);
        // The next fit starts afresh; env 1's episode (its reward 5 so far) carries on into it.
        stats.record(1, 1.0, &Info(0.0, 1.0), true);
        stats.end_fit(&mut m);
        assert_eq!(m.scalars, [("per_step", 0.0), ("per_episode", 1.0)]);
        assert_eq!((m.episodes, m.episodic_return), (1, 6.0));
        assert!(stats.at_episode_boundary());
        // A learner's scalar of a task metric's name is kept apart, not averaged into it: the
        // name appears twice, which the run refuses.
        stats.record(0, 0.0, &Info(2.0, 1.0), true);
        stats.record_scalar("per_step", 8.0);
        stats.end_fit(&mut m);
        let expected = [("per_step", 2.0), ("per_step", 8.0), ("per_episode", 1.0)];
        assert_eq!(m.scalars, expected);
    }

    #[test]
    fn an_episode_with_a_step_without_the_reference_makes_it_nan() {
        let mut totals = FitTotals::default();
        totals.end(&episode(&[(-1.0, Some(-2.0))]), None, None);
        totals.end(&episode(&[(-1.0, Some(-2.0)), (-1.0, None)]), None, None);
        let mut m = FitMetrics::default();
        totals.write(&mut m);
        assert!(m.untouched_return.is_nan());
        assert_eq!(m.episodic_return, -1.5);
    }
}
