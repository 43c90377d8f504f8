//! Residual PPO and BC + PPO through `train::run`: what their run directories record and what
//! they ran.

mod common;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use train::{RunConfig, column, run};

fn tiny(method: &str, tag: &str, overrides: &[&str]) -> (RunConfig, PathBuf) {
    let out = std::env::temp_dir().join(format!("cep-rl-methods-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let text = format!(
        "[run]\nname = \"{tag}\"\nseed = 2\nfits = 2\n\n[method]\nkind = \"{method}\"\n\n[bc]\nepisodes = 2\nepochs = 5\n{}",
        common::SMALL_LEARNER
    );
    let mut o = vec![format!("run.out_dir={:?}", out.display().to_string())];
    o.extend(overrides.iter().map(|s| s.to_string()));
    (RunConfig::from_toml(&text, &o).unwrap(), out)
}

fn written_gain(dir: &Path) -> f64 {
    let text = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    let cfg: toml::Table = toml::from_str(&text).unwrap();
    cfg["ppo"]["actor_out_gain"].as_float().unwrap()
}

#[test]
fn residual_runs_record_their_zero_output_gain_and_learn() {
    let (cfg, out) = tiny("residual_ppo", "residual", &[]);
    assert_eq!(cfg.ppo.actor_out_gain, 0.0);
    let dir = run(&cfg, "20260101T000000Z", |_| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(written_gain(&dir), 0.0);
    let rows = common::rows(&dir);
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert!(r[column("episodic_return")].is_finite());
        assert!(r[column("policy_loss")].is_finite() && r[column("value_loss")] > 0.0);
        assert!(r[column("mean_sigma_h")].is_nan(), "residual has no σ_H");
    }
    // A gain the user sets is what runs and what is written.
    let (cfg, out2) = tiny("residual_ppo", "residual_gain", &["ppo.actor_out_gain=0.5"]);
    let dir = run(&cfg, "20260101T000000Z", |_| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(written_gain(&dir), 0.5);
    // Other methods keep CleanRL's 0.01.
    let (cfg, _) = tiny("ppo", "plain", &[]);
    assert_eq!(cfg.ppo.actor_out_gain, 0.01);
    std::fs::remove_dir_all(&out).unwrap();
    std::fs::remove_dir_all(&out2).unwrap();
}

#[test]
fn bc_ppo_clones_the_prior_before_its_first_fit() {
    let (cfg, out) = tiny("bc_ppo", "bc", &[]);
    let dir = run(&cfg, "20260101T000000Z", |_| {}, &AtomicBool::new(false)).unwrap();
    let text = std::fs::read_to_string(dir.join("bc_loss.csv")).unwrap();
    let losses: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert_eq!(losses.len(), 5, "{text}");
    assert!(losses.iter().all(|l| l.is_finite() && *l >= 0.0));
    assert!(
        losses[4] < losses[0],
        "cloning did not reduce the loss: {losses:?}"
    );
    let rows = common::rows(&dir);
    assert_eq!(rows[0][column("bc_loss")], losses[4]);
    assert!(rows[1][column("bc_loss")].is_nan());
    std::fs::remove_dir_all(&out).unwrap();
}
