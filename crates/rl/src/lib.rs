//! PPO on burn and the action composers of the paper's comparison (filled by the rl issue).
