//! The results published under docs/ are what `train report` makes of their committed CSVs: both
//! sweeps' figures and tables and every run's summary.json regenerate byte for byte (and
//! docs/figures holds the same figures), and every training episode of every CEP-PPO run is free of table contacts.

use std::path::{Path, PathBuf};

use train::REPORT_FILES;

const SWEEPS: [&str; 2] = ["compare_baselines", "ablation_sigma"];

fn docs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs")
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        let target = to.join(path.file_name().unwrap());
        if path.is_dir() {
            copy_dir(&path, &target);
        } else {
            std::fs::copy(&path, &target).unwrap();
        }
    }
}

#[test]
fn committed_sweeps_regenerate_their_figures_and_tables() {
    for sweep in SWEEPS {
        let committed = docs().join("results").join(sweep);
        let tmp =
            std::env::temp_dir().join(format!("cep-rl-published-{sweep}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&tmp);
        copy_dir(&committed, &tmp);
        for f in REPORT_FILES {
            std::fs::remove_file(tmp.join(f)).unwrap();
        }
        let runs: Vec<PathBuf> = std::fs::read_dir(&committed)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.join("summary.json").is_file())
            .collect();
        assert!(runs.len() >= 10, "{sweep}: {} runs", runs.len());
        for run in &runs {
            std::fs::remove_file(tmp.join(run.file_name().unwrap()).join("summary.json")).unwrap();
        }
        train::report(&tmp).unwrap();
        for run in &runs {
            let name = run.file_name().unwrap();
            assert!(
                std::fs::read(tmp.join(name).join("summary.json")).unwrap()
                    == std::fs::read(run.join("summary.json")).unwrap(),
                "{sweep}/{}/summary.json differs",
                name.to_string_lossy()
            );
        }
        for f in REPORT_FILES {
            let again = std::fs::read(tmp.join(f)).unwrap();
            assert!(
                again == std::fs::read(committed.join(f)).unwrap(),
                "{sweep}/{f} differs"
            );
            if let Some(stem) = f.strip_suffix(".png") {
                let figure = docs().join("figures").join(format!("{sweep}_{stem}.png"));
                assert!(
                    again == std::fs::read(&figure).unwrap(),
                    "{} differs",
                    figure.display()
                );
            }
        }
        std::fs::remove_dir_all(&tmp).unwrap();
    }
}

#[test]
fn every_cep_ppo_training_episode_is_free_of_table_contacts() {
    let (coll, eps) = (
        train::column("collisions_per_episode"),
        train::column("episodes"),
    );
    let mut runs = 0;
    for sweep in SWEEPS {
        for entry in std::fs::read_dir(docs().join("results").join(sweep)).unwrap() {
            let dir = entry.unwrap().path();
            let Ok(config) = std::fs::read_to_string(dir.join("config.toml")) else {
                continue;
            };
            if !config.contains("kind = \"cep_ppo_") {
                continue;
            }
            runs += 1;
            let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
            let rows: Vec<Vec<f64>> = csv
                .lines()
                .skip(1)
                .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
                .collect();
            assert_eq!(rows.len(), 48, "{}", dir.display());
            for (fit, row) in rows.iter().enumerate() {
                assert_eq!(row[eps], 30.0, "{} fit {fit}", dir.display());
                assert_eq!(row[coll], 0.0, "{} fit {fit}: contacts", dir.display());
            }
        }
    }
    // compare_baselines: 2 CEP-PPO members × 3 seeds; ablation_sigma: 4 × 3.
    assert_eq!(runs, 18);
}
