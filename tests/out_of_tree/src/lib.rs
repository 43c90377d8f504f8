//! A user's extension of cep-rl, outside its workspace: `push_ball`, a rapier task (a
//! kinematic pusher drives a ball to a goal on a floor) with a per-step metric
//! (`pusher_ball_gap`) and a per-episode one (`ball_travel`); `push_through`, a prior expert of
//! its own (a Go-To to behind the ball, then through it towards the goal), used from
//! `[[prior.expert]]`; and `hill_climb`, a learner of its own (`[learner] kind = "hill_climb"`).

mod expert;
mod learner;
mod task;

pub use expert::PushThrough;
pub use learner::{HillClimb, HillClimbConfig};
pub use task::{PushBall, PushBallConfig, PushBallInfo};

/// Registers the task, the expert and the learner with `train`.
pub fn register() {
    train::register_env("push_ball", PushBall::new);
    expert::register();
    train::register_learner("hill_climb", HillClimb::build);
}
