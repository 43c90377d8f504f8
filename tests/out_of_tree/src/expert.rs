//! `push_through`, push_ball's own prior expert: a Go-To at velocity level (cep's
//! `go_to_velocity`) whose goal moves with the ball. While the pusher is not behind the ball on
//! the line to the goal, the goal is a point `behind` m past contact on that line; once it is,
//! the goal is where the pusher stands when the ball sits on the goal, so it pushes through.

use cep::{CepError, ExpertEnergy, ExpertRole, go_to_velocity};
use serde::{Deserialize, Serialize};

use crate::task::{BALL_RADIUS, PUSHER_RADIUS};

/// `[[prior.expert]] kind = "push_through"`'s keys.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushThrough {
    /// Go-To gain K, 1/s.
    pub gain: f64,
    /// Variance growth α with the squared distance to the goal.
    pub alpha: f64,
    /// Variance floor.
    pub variance_floor: f64,
    /// How far behind contact the approach point lies, m.
    pub behind: f64,
    /// The largest sideways offset from the line at which the pusher counts as behind, m.
    pub aligned: f64,
}

impl PushThrough {
    /// The Go-To's goal for a push_ball observation.
    pub fn goal(&self, obs: &[f64]) -> [f64; 2] {
        let (p, b, g) = ([obs[0], obs[1]], [obs[2], obs[3]], [obs[6], obs[7]]);
        let to_goal = [g[0] - b[0], g[1] - b[1]];
        let norm = to_goal[0].hypot(to_goal[1]);
        if norm < 1e-6 {
            return p;
        }
        let d = [to_goal[0] / norm, to_goal[1] / norm];
        let rel = [p[0] - b[0], p[1] - b[1]];
        let along = rel[0] * d[0] + rel[1] * d[1];
        let lateral = (rel[0] - along * d[0]).hypot(rel[1] - along * d[1]);
        let contact = BALL_RADIUS + PUSHER_RADIUS;
        if along < -0.5 * contact && lateral < self.aligned {
            [g[0] - contact * d[0], g[1] - contact * d[1]]
        } else {
            let back = contact + self.behind;
            [b[0] - back * d[0], b[1] - back * d[1]]
        }
    }
}

/// Registers `push_through` as a Gaussian expert of `[[prior.expert]]`.
pub(crate) fn register() {
    cep::register_expert(
        "push_through",
        ExpertRole::Gaussian,
        |e: &PushThrough, obs| {
            if obs.len() != 8 {
                return Err(CepError::DimensionMismatch {
                    what: "push_through's observation (push_ball's)",
                    expected: 8,
                    got: obs.len(),
                });
            }
            let p = [obs[0], obs[1]];
            let gaussian = go_to_velocity(&p, &e.goal(obs), e.gain, e.alpha, e.variance_floor)?;
            Ok(ExpertEnergy::Gaussian(gaussian))
        },
    );
}
