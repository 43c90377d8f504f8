//! Every config in configs/ parses and validates: run configs as run configs, sweeps with every
//! member × seed resolved, reactive benchmarks with their six environment files, the scenes'
//! calibration with its six grids.

use std::path::Path;

use train::{RunConfig, Sweep, is_sweep};

#[test]
fn every_config_in_the_folder_validates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let (mut runs, mut reactive, mut calibrations, mut sweeps) = (0, 0, 0, Vec::new());
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        if reactive::benchmark::calibrate::is_calibration(&text) {
            let cal = reactive::benchmark::calibrate::Calibration::load(&path, &[], None)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(cal.candidates.len(), 6, "{}", path.display());
            calibrations += 1;
        } else if reactive::benchmark::bench::is_reactive(&text) {
            let bench = reactive::benchmark::bench::Bench::load(&path, &[], None)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(bench.environments.len(), 6, "{}", path.display());
            reactive += 1;
        } else if is_sweep(&text) {
            let sweep =
                Sweep::load(&path, &[], None).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(
                sweep.jobs.len(),
                sweep.file.members.len() * sweep.file.sweep.seeds.len()
            );
            sweeps.push(sweep);
        } else {
            RunConfig::load(&path, &[]).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            runs += 1;
        }
    }
    assert!(
        runs >= 6,
        "only {runs} run configs found in {}",
        dir.display()
    );
    assert_eq!(
        reactive, 4,
        "reactive_3d.toml, reactive_6d.toml and their calibrated variants"
    );
    assert_eq!(calibrations, 1, "reactive_calibration.toml");
    let names: Vec<&str> = sweeps.iter().map(|s| s.file.sweep.name.as_str()).collect();
    assert!(
        names.contains(&"compare_baselines") && names.contains(&"ablation_sigma"),
        "{names:?}"
    );
    // The ablation's fixed members differ only in σ_H, spanning more than a factor of 10.
    let ablation = sweeps
        .iter()
        .find(|s| s.file.sweep.name == "ablation_sigma")
        .unwrap();
    let sigmas: Vec<f64> = ablation
        .jobs
        .iter()
        .filter_map(|j| match j.cfg.method {
            rl::Method::CepPpoFixed { sigma_h } => Some(sigma_h),
            _ => None,
        })
        .collect();
    let (lo, hi) = sigmas
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &s| (l.min(s), h.max(s)));
    assert!(hi / lo > 10.0, "σ_H values {sigmas:?}");
}

/// The prior's geometry follows the env's: `--set env.ee_max_speed=1` moves the prior's action
/// box with it, and a prior value that contradicts the env is rejected naming the key.
#[test]
fn the_prior_takes_its_geometry_from_the_env() {
    let cfg = train::RunConfig::from_toml(
        "",
        &["env.ee_max_speed=1".into(), "env.ee_radius=0.025".into()],
    )
    .unwrap();
    let Some(prior) = cfg.puck_hit_prior() else {
        panic!("the default prior is the coded one: {:?}", cfg.prior);
    };
    assert_eq!(prior.max_speed, 1.0);
    assert_eq!(prior.ee_radius, 0.025);
    assert_eq!(prior.table_height, 0.0);
    // The same values given twice agree; a different one is an error.
    train::RunConfig::from_toml(
        "[env]\nee_radius = 0.025\n[prior]\nee_radius = 0.025\n",
        &[],
    )
    .unwrap();
    let err = train::RunConfig::from_toml("[prior]\nmax_speed = 3.0\n", &[]).unwrap_err();
    assert_eq!(err.key, "prior.max_speed");
    assert!(err.reason.contains("env.ee_max_speed = 2"), "{err}");
}
