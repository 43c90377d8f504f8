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

/// The learning columns of a run's metrics.csv (the timing columns differ between identical
/// runs).
#[allow(dead_code)] // not every test binary that shares this module compares runs
pub fn learning_rows(dir: &std::path::Path) -> Vec<Vec<String>> {
    let keep: Vec<usize> = (0..train::CSV_COLUMNS.len())
        .filter(|&i| !train::TIMING_COLUMNS.contains(&train::CSV_COLUMNS[i]))
        .collect();
    std::fs::read_to_string(dir.join("metrics.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| v[i].to_string()).collect()
        })
        .collect()
}

/// Every metrics.csv row of a run directory as numbers, in [`train::CSV_COLUMNS`] order.
#[allow(dead_code)] // read by the resume and methods tests
pub fn rows(dir: &std::path::Path) -> Vec<Vec<f64>> {
    train::metrics_rows(&std::fs::read_to_string(dir.join("metrics.csv")).unwrap())
}
