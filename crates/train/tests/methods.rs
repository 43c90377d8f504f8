//! Residual PPO and BC + PPO through `train::run`: what their run directories record and what
//! they ran.

mod common;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use train::{RunConfig, column, run};

fn tiny(method: &str, tag: &str, overrides: &[&str]) -> (train::Resolved, PathBuf) {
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
        assert!(r[column("episodic_return").unwrap()].is_finite());
        assert!(
            r[column("policy_loss").unwrap()].is_finite() && r[column("value_loss").unwrap()] > 0.0
        );
        assert!(
            r[column("mean_sigma_h").unwrap()].is_nan(),
            "residual has no σ_H"
        );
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
    // The KL's log σ term makes the loss negative once σ is small: finite, not positive.
    assert!(losses.iter().all(|l| l.is_finite()));
    assert!(
        losses[4] < losses[0],
        "cloning did not reduce the loss: {losses:?}"
    );
    let rows = common::rows(&dir);
    assert_eq!(rows[0][column("bc_loss").unwrap()], losses[4]);
    assert!(rows[1][column("bc_loss").unwrap()].is_nan());
    std::fs::remove_dir_all(&out).unwrap();
}

/// BC by KL (the default) fits σ to the prior's spread: the first fit's policy σ is far from
/// std0; by squared error σ stays at std0.
#[test]
fn bc_by_kl_fits_the_policy_sigma_and_by_mse_keeps_std0() {
    // Enough Adam steps on the tiny data set (2 episodes of 100 states) for σ to get there.
    let fit = ["bc.epochs=100", "bc.batch=16", "bc.lr=0.01"];
    let (cfg, out) = tiny(
        "bc_ppo",
        "bc_kl",
        &[&["ppo.std0=2.0", "ppo.lr_actor=1e-12"][..], &fit].concat(),
    );
    assert!(
        cfg.to_toml().contains("objective = \"kl\""),
        "KL is the default"
    );
    let dir = run(&cfg, "20260101T000000Z", |_| {}, &AtomicBool::new(false)).unwrap();
    let kl_std = common::rows(&dir)[0][column("mean_std").unwrap()];
    assert!(kl_std < 1.0, "σ after BC by KL: {kl_std} (std0 = 2)");
    let (cfg, out2) = tiny(
        "bc_ppo",
        "bc_mse",
        &[
            &["ppo.std0=2.0", "ppo.lr_actor=1e-12", "bc.objective=\"mse\""][..],
            &fit,
        ]
        .concat(),
    );
    let dir = run(&cfg, "20260101T000000Z", |_| {}, &AtomicBool::new(false)).unwrap();
    let mse_std = common::rows(&dir)[0][column("mean_std").unwrap()];
    assert!((mse_std - 2.0).abs() < 1e-3, "σ after BC by MSE: {mse_std}");
    std::fs::remove_dir_all(&out).unwrap();
    std::fs::remove_dir_all(&out2).unwrap();
}

/// The named column `policy_sigma_h` of a run.
fn policy_sigma_h(dir: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let i = header.iter().position(|h| *h == "policy_sigma_h").unwrap();
    common::rows(dir).iter().map(|r| r[i]).collect()
}

/// The second reading: Σ_H is the policy's own σ. The composer gets σ with every action, so
/// the σ_H it composes with on fit k is the σ the update of fit k − 1 left; the fixed kind keeps
/// σ at std0 through its updates.
#[test]
fn the_policy_sigma_kinds_compose_with_the_policys_own_sigma() {
    let (cfg, out) = tiny(
        "cep_ppo_policy_sigma",
        "policy_sigma",
        &["ppo.std0=0.5", "ppo.lr_actor=3e-2"],
    );
    assert!(cfg.ppo.std_in_action && cfg.ppo.learn_std);
    let dir = run(&cfg, "20260101T000000Z", |_| {}, &AtomicBool::new(false)).unwrap();
    let rows = common::rows(&dir);
    let (std, sigma_h) = (column("mean_std").unwrap(), column("mean_sigma_h").unwrap());
    assert!(
        (rows[0][sigma_h] - 0.5).abs() < 1e-6,
        "fit 0 composes at std0"
    );
    assert!(
        (rows[1][sigma_h] - rows[0][std]).abs() < 1e-9,
        "fit 1 composes at fit 0's σ"
    );
    assert!(
        (rows[0][std] - 0.5).abs() > 1e-4,
        "σ learns: {}",
        rows[0][std]
    );
    for (p, r) in policy_sigma_h(&dir).iter().zip(&rows) {
        assert!(
            (p - r[sigma_h]).abs() < 1e-12,
            "policy_sigma_h {p} vs {}",
            r[sigma_h]
        );
    }
    let (cfg, out2) = tiny(
        "cep_ppo_policy_sigma_fixed",
        "policy_sigma_fixed",
        &["ppo.std0=0.5", "ppo.lr_actor=3e-2"],
    );
    assert!(cfg.ppo.std_in_action && !cfg.ppo.learn_std);
    let dir = run(&cfg, "20260101T000000Z", |_| {}, &AtomicBool::new(false)).unwrap();
    for r in common::rows(&dir) {
        assert!(
            (r[std] - 0.5).abs() < 1e-6,
            "a frozen σ stays at std0: {}",
            r[std]
        );
        assert!((r[sigma_h] - 0.5).abs() < 1e-6);
        assert!(r[column("policy_loss").unwrap()].is_finite());
    }
    std::fs::remove_dir_all(&out).unwrap();
    std::fs::remove_dir_all(&out2).unwrap();
}

/// The learned head's start: σ_H = sigma_h0 · exp(head), so at the start (head ≈ 0) the
/// deterministic σ_H is sigma_h0, and the sampled one (mean_sigma_h) is larger by PPO's noise
/// on the log.
#[test]
fn the_learned_heads_sigma_starts_at_sigma_h0() {
    let (cfg, out) = tiny("cep_ppo_learned", "head_start", &["method.sigma_h0=3.0"]);
    assert_eq!(cfg.ppo.sigma_head0, Some(3.0));
    let dir = run(&cfg, "20260101T000000Z", |_| {}, &AtomicBool::new(false)).unwrap();
    let first = policy_sigma_h(&dir)[0];
    assert!(
        (first - 3.0).abs() < 0.1,
        "deterministic σ_H at fit 0: {first}"
    );
    let sampled = common::rows(&dir)[0][column("mean_sigma_h").unwrap()];
    assert!(
        sampled > 1.2 * first,
        "sampled σ_H {sampled} vs the head's {first}"
    );
    let err = RunConfig::from_toml(
        "[method]\nkind = \"cep_ppo_learned\"\nsigma_h0 = 0.0\n",
        &[],
    )
    .unwrap_err();
    assert_eq!(err.key, "method.sigma_h0");
    std::fs::remove_dir_all(&out).unwrap();
}
