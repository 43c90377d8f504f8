//! What a PuckHit step reports to the learner: a table contact of the striker is the collision,
//! the puck–target distance the task distance, the reward's two terms, and its named scalars.

use crate::StepStats;

use crate::puck_hit::sim::PuckHitInfo;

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

    fn untouched_reward(&self) -> Option<f64> {
        Some(self.untouched_reward)
    }

    fn reward_terms(&self) -> Vec<(&'static str, f64)> {
        PuckHitInfo::reward_terms(self).to_vec()
    }

    fn joint_limit_ratios(&self) -> Option<[f64; 2]> {
        self.joint_limit_ratios
    }

    /// The puck–target distance after every step, m: its fit mean is metrics.csv's
    /// `mean_puck_target_distance`, beside `final_distance` at the episodes' ends.
    fn scalars(&self) -> Vec<(&'static str, f64)> {
        vec![("mean_puck_target_distance", self.puck_target_distance)]
    }
}
