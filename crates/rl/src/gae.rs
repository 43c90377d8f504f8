//! Generalised advantage estimation (Schulman et al. 2016), with Gymnasium's distinction:
//! a terminated step has no future, a truncated step bootstraps from V(s') of its final state.

/// One env's transitions in time order, as the rollout stores them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// r_t.
    pub reward: f64,
    /// V(s_t).
    pub value: f64,
    /// V(s_{t+1}) of the state the transition reached: the next observation's value, or on
    /// truncation the value of the final observation (before the auto-reset). Ignored when
    /// `terminated`.
    pub next_value: f64,
    /// The MDP ended: no bootstrap.
    pub terminated: bool,
    /// The episode ended here (terminated or truncated): the next transition starts a new one.
    pub episode_end: bool,
}

/// Advantages A_t and value targets R_t = A_t + V(s_t) of one env's trajectory segment:
/// δ_t = r_t + γ (1 - terminated_t) V(s_{t+1}) - V(s_t), A_t = δ_t + γ λ (1 - end_t) A_{t+1}.
/// The last transition of the segment bootstraps from its own `next_value`.
pub fn gae(transitions: &[Transition], gamma: f64, lambda: f64) -> (Vec<f64>, Vec<f64>) {
    let n = transitions.len();
    let mut advantages = vec![0.0; n];
    let mut next_advantage = 0.0;
    for t in (0..n).rev() {
        let tr = &transitions[t];
        let bootstrap = if tr.terminated {
            0.0
        } else {
            gamma * tr.next_value
        };
        let delta = tr.reward + bootstrap - tr.value;
        let carry = if tr.episode_end {
            0.0
        } else {
            gamma * lambda * next_advantage
        };
        advantages[t] = delta + carry;
        next_advantage = advantages[t];
    }
    let returns = advantages
        .iter()
        .zip(transitions)
        .map(|(a, tr)| a + tr.value)
        .collect();
    (advantages, returns)
}
