//! The composers' step info reports its inner env's statistics and the composer's own totals.

use env::{CollisionRecord, ComposerTotals, StepStats};

use crate::composer::ComposedInfo;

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
