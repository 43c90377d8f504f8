//! The small learner both end-to-end tests run: seconds per run, real env, prior and PPO.

/// `[env]`, `[ppo]` and `[prior.optimizer]` of a tiny run; tests add `[run]` and `[method]`.
pub const SMALL_LEARNER: &str = r#"
[env]
episode_steps = 100

[ppo]
steps_per_fit = 200
num_envs = 2
actor_hidden = [16]
critic_hidden = [16]
batch_actor = 64
batch_critic = 64

[prior.optimizer]
samples = 64
iterations = 2
reuse_noise = true
"#;
