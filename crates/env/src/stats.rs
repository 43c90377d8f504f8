//! What an env's step reports beyond its reward, for the learner's episode statistics and a
//! run's logs: [`StepStats`], implemented by each task's step info (and by wrappers such as the
//! composers, which add their own running [`StepStats::counters`]).

/// A collision step in detail, for a run's collision log (envs that know their contact pairs:
/// the reaching task).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionRecord {
    /// The episode's step.
    pub step: usize,
    /// The link capsule of the deepest pair (`arm::LINKS`, 0 = the base column).
    pub capsule: usize,
    /// The obstacle of the deepest pair, as the scene lists it.
    pub obstacle: usize,
    /// That pair's gap two steps before, one step before and after the step, m.
    pub gaps: [f64; 3],
    /// How fast it closed over the step, m/s.
    pub approach: f64,
    /// The prior fell back on the step before and on this one (a composer's; false without).
    pub fallback: [bool; 2],
}

/// Per-step quantities the per-fit metrics aggregate.
pub trait StepStats {
    /// The step counts as a collision (PuckHit: the end effector touched the table).
    fn collision(&self) -> bool;
    /// A robot link other than the end effector touched the table (PuckHit's iiwa); counted
    /// apart from [`StepStats::collision`] (none by default).
    fn link_collision(&self) -> bool {
        false
    }
    /// A task distance to report at the end of an episode (PuckHit: puck to target), if the env
    /// has one.
    fn distance(&self) -> Option<f64>;
    /// Whether the episode that ends with this step reached its goal (the reaching task: the
    /// flange within tolerance of the target and no collision in the episode), if the env says;
    /// read on the last step only (none by default).
    fn success(&self) -> Option<bool> {
        None
    }
    /// The step's reward had the agent left the task as its episode started (PuckHit: the puck
    /// at rest where it started, no table contact), if the env has such a reference. Summed over
    /// an episode it is the untouched return of that episode's own start, which the learner
    /// reports beside the return (none by default).
    fn untouched_reward(&self) -> Option<f64> {
        None
    }
    /// Named running totals since the env was built (a wrapper's own counts and timings: the
    /// composers' σ_H, fallbacks and CPU seconds), which a learner that knows the names reads
    /// the change of over each fit; none by default.
    fn counters(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
    /// The step's reward split into named terms that sum to it (PuckHit: distance, table), for
    /// logging; none by default.
    fn reward_terms(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
    /// The step's named scalars, each one a metric of its own (Stable-Baselines3's
    /// `logger.record`): the learner reports each one's mean over the fit's steps, and a run logs
    /// it as the metrics.csv column of that name and the TensorBoard tag `task/<name>`. A new
    /// task metric is one entry here and nothing else (none by default).
    fn scalars(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
    /// The named metrics of the episode that ends with this step, each one a metric of its own
    /// (Gymnasium's `info["episode"]`, SB3's Monitor keywords): read on an episode's last step
    /// only, the learner's episode statistics (`rl::EpisodeStatistics`) report each one's mean over
    /// the episodes that ended in the fit, logged like [`StepStats::scalars`] under its name. A
    /// new per-episode task metric is one entry here and nothing else (none by default; a name
    /// must differ from those of [`StepStats::scalars`] and from metrics.csv's fixed columns, or
    /// the run stops at its first fit naming it).
    fn episode_scalars(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
    /// A collision step's details, where the env reports them (none by default).
    fn collision_record(&self) -> Option<CollisionRecord> {
        None
    }
    /// How close the robot's joints came to their limits during the step, where the env has
    /// joints with limits (PuckHit's iiwa): the largest |q̇_i| / its speed limit and the largest
    /// |q_i| / its position limit over the joints and the step's physics steps; 1 is at the
    /// limit (none by default).
    fn joint_limit_ratios(&self) -> Option<[f64; 2]> {
        None
    }
}

/// Envs without collisions or distances (a user's toy env).
impl StepStats for () {
    fn collision(&self) -> bool {
        false
    }

    fn distance(&self) -> Option<f64> {
        None
    }
}
