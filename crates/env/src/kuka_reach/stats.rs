//! What a reaching step reports to the learner: a link in an obstacle is the collision, the
//! flange–target distance the task distance, the episode's success, and a collision step's
//! deepest pair for the run's collision log.

use crate::{CollisionRecord, StepStats};

use crate::kuka_reach::ReachInfo;

impl StepStats for ReachInfo {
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
