//! What the learner reads from an env's step info for its episode statistics.

use env::PuckHitInfo;

use crate::composer::{ComposedInfo, ComposerTotals};

/// A collision step in detail, for a run's collision log (envs that know their contact pairs:
/// the reaching task).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionRecord {
    /// The episode's step.
    pub step: usize,
    /// The link capsule of the deepest pair (`robot::LINKS`, 0 = the base column).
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
    /// The totals of the composer that produced this step, if one did: it keeps its own timings
    /// and σ_H, and the learner reports their change over each fit (none by default).
    fn composer_totals(&self) -> Option<ComposerTotals> {
        None
    }
    /// The step's reward split into named terms that sum to it (PuckHit: distance, table), for
    /// logging; none by default.
    fn reward_terms(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
    /// A collision step's details, where the env reports them (none by default).
    fn collision_record(&self) -> Option<CollisionRecord> {
        None
    }
}

impl StepStats for PuckHitInfo {
    fn collision(&self) -> bool {
        self.table_collision
    }

    fn link_collision(&self) -> bool {
        PuckHitInfo::link_collision(self)
    }

    fn distance(&self) -> Option<f64> {
        Some(self.puck_target_distance)
    }

    fn reward_terms(&self) -> Vec<(&'static str, f64)> {
        PuckHitInfo::reward_terms(self).to_vec()
    }
}

impl StepStats for env::ReachInfo {
    fn collision(&self) -> bool {
        self.collision
    }

    fn distance(&self) -> Option<f64> {
        Some(self.distance)
    }

    fn success(&self) -> Option<bool> {
        Some(self.success)
    }

    fn collision_record(&self) -> Option<CollisionRecord> {
        self.contact.map(|c| CollisionRecord {
            step: c.step,
            capsule: c.capsule,
            obstacle: c.obstacle,
            gaps: c.gaps,
            approach: c.approach,
            fallback: [false; 2],
        })
    }
}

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

    fn composer_totals(&self) -> Option<ComposerTotals> {
        Some(self.totals)
    }

    fn reward_terms(&self) -> Vec<(&'static str, f64)> {
        self.inner.reward_terms()
    }

    fn collision_record(&self) -> Option<CollisionRecord> {
        self.inner.collision_record().map(|r| CollisionRecord {
            fallback: [self.fallback_before, self.fallback],
            ..r
        })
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
