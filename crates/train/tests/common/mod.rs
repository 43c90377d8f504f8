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

/// Writes tiny_cep.toml, tiny_ppo.toml, tiny_prior.toml and tiny_sweep.toml (those three
/// members × seeds 4 and 5) into `dir`.
#[allow(dead_code)] // used by the sweep and job-array tests
pub fn write_tiny_sweep(dir: &std::path::Path) {
    std::fs::create_dir_all(dir).unwrap();
    for (file, method) in [
        ("tiny_cep.toml", "kind = \"cep_ppo_fixed\"\nsigma_h = 0.3\n"),
        ("tiny_ppo.toml", "kind = \"ppo\"\n"),
        ("tiny_prior.toml", "kind = \"prior\"\n"),
    ] {
        let text = format!(
            "[run]\nfits = 2\ncheckpoint_every = 1\n\n[method]\n{method}\n{}",
            SMALL_LEARNER
        );
        std::fs::write(dir.join(file), text).unwrap();
    }
    std::fs::write(
        dir.join("tiny_sweep.toml"),
        r#"
[sweep]
seeds = [4, 5]
parallel = 2

[[member]]
name = "cep"
label = "CEP-PPO (σ_H = 0.3)"
config = "tiny_cep"

[[member]]
name = "ppo"
label = "PPO"
config = "tiny_ppo.toml"

[[member]]
name = "prior"
label = "prior"
config = "tiny_prior"
"#,
    )
    .unwrap();
}
