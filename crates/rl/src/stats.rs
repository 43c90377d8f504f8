//! What the learner reads from an env's step info for its episode statistics.

use env::PuckHitInfo;

use crate::composer::{ComposedInfo, ComposerTotals};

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
