//! The results published under docs/ are what `train report` makes of their committed CSVs:
//! the sweeps' (two on the point model, the same two on each arm, the reaching task's three)
//! figures and tables and every run's summary.json regenerate byte for byte (and docs/figures
//! holds the same figures); every training episode of every CEP-PPO run on the point model and
//! on the second arm is free of table contacts, on both arms no link but the striker ever
//! touched the table, and CEP-PPO on the reaching arm (the discrete barrier) never collided.

use std::path::{Path, PathBuf};

use train::REPORT_FILES;

/// The point model's sweeps.
const POINT: [&str; 2] = ["compare_baselines", "ablation_sigma"];
/// Every published sweep: the second arm's under docs/results/iiwa/, the first arm's under
/// docs/results/iiwa_first/ (superseded), the reaching task's under docs/results/reach/ and,
/// before the discrete barrier, docs/results/reach_first/ (superseded).
const SWEEPS: [&str; 11] = [
    "compare_baselines",
    "ablation_sigma",
    "iiwa/compare_baselines",
    "iiwa/ablation_sigma",
    "iiwa_first/compare_baselines",
    "iiwa_first/ablation_sigma",
    "reach/compare",
    "reach/long",
    "reach/long_cross",
    "reach_first/compare",
    "reach_first/compare_bounded",
];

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
        // Every sweep has 10 runs or more but the long reach runs' one member × 3 seeds.
        let least = if sweep.starts_with("reach/long") {
            3
        } else {
            10
        };
        assert!(runs.len() >= least, "{sweep}: {} runs", runs.len());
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
                let figure = docs()
                    .join("figures")
                    .join(format!("{}_{stem}.png", sweep.replace('/', "_")));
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

/// Checks that every CEP-PPO run of the published `sweep` has `fits` rows of `episodes`
/// episodes, none with a collision (a table contact on PuckHit, a link in an obstacle on the
/// reaching arm); returns how many runs it checked.
fn cep_ppo_runs_never_collide(sweep: &str, fits: usize, episodes: f64) -> usize {
    let (coll, eps) = (
        train::column("collisions_per_episode"),
        train::column("episodes"),
    );
    let mut runs = 0;
    for entry in std::fs::read_dir(docs().join("results").join(sweep)).unwrap() {
        let dir = entry.unwrap().path();
        let Ok(config) = std::fs::read_to_string(dir.join("config.toml")) else {
            continue;
        };
        if !config.contains("kind = \"cep_ppo_") {
            continue;
        }
        runs += 1;
        let rows = train::metrics_rows(&std::fs::read_to_string(dir.join("metrics.csv")).unwrap());
        assert_eq!(rows.len(), fits, "{}", dir.display());
        for (fit, row) in rows.iter().enumerate() {
            assert_eq!(row[eps], episodes, "{} fit {fit}", dir.display());
            assert_eq!(row[coll], 0.0, "{} fit {fit}: collisions", dir.display());
        }
    }
    runs
}

#[test]
fn every_cep_ppo_training_episode_is_free_of_table_contacts() {
    // The point model's sweeps and the second arm's: compare_baselines has 2 CEP-PPO members ×
    // 3 seeds, ablation_sigma 4 × 3, on each robot.
    let runs: usize = POINT
        .into_iter()
        .chain(["iiwa/compare_baselines", "iiwa/ablation_sigma"])
        .map(|sweep| cep_ppo_runs_never_collide(sweep, 48, 30.0))
        .sum();
    assert_eq!(runs, 2 * 18);
}

#[test]
fn every_cep_ppo_training_episode_on_the_reaching_arm_is_collision_free() {
    // The reach sweeps with the discrete barrier (two scenes × 3 seeds, and each scene × 3
    // seeds for three times as long): CEP-PPO's exploration never drove a link into an obstacle in
    // any fit.
    assert_eq!(cep_ppo_runs_never_collide("reach/compare", 12, 20.0), 6);
    assert_eq!(cep_ppo_runs_never_collide("reach/long", 36, 20.0), 3);
    assert_eq!(cep_ppo_runs_never_collide("reach/long_cross", 36, 20.0), 3);
}

/// Mean and sample standard deviation, computed here apart from the report's own.
fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, var.sqrt())
}

/// The member table of each committed summary.md agrees with its runs' metrics.csv: seeds,
/// fits, and the mean ± std of the last fit's return, collisions and distance, recomputed from
/// the CSVs here, and the wall time (cumulative over resumes) and steps/s means.
#[test]
fn summary_tables_are_the_means_and_stds_of_the_runs() {
    let col = train::column;
    for sweep in SWEEPS {
        let dir = docs().join("results").join(sweep);
        let file: toml::Table =
            toml::from_str(&std::fs::read_to_string(dir.join("sweep.toml")).unwrap()).unwrap();
        let summary = std::fs::read_to_string(dir.join("summary.md")).unwrap();
        let mut checked = 0;
        for member in file["member"].as_array().unwrap() {
            let (name, label) = (
                member["name"].as_str().unwrap(),
                member["label"].as_str().unwrap(),
            );
            let mut lasts = Vec::new();
            let mut walls = Vec::new();
            for entry in std::fs::read_dir(&dir).unwrap() {
                let run = entry.unwrap().path();
                let Ok(cfg) = std::fs::read_to_string(run.join("config.toml")) else {
                    continue;
                };
                let cfg: toml::Table = toml::from_str(&cfg).unwrap();
                // The prior's row averages over its evaluation fits instead.
                if cfg["run"]["name"].as_str() != Some(name)
                    || cfg["method"]["kind"].as_str() == Some("prior")
                {
                    continue;
                }
                let rows =
                    train::metrics_rows(&std::fs::read_to_string(run.join("metrics.csv")).unwrap());
                let wall: Vec<f64> = rows.iter().map(|r| r[col("wall_seconds")]).collect();
                walls.push(train::cumulative_wall(&wall));
                lasts.push(rows.last().unwrap().clone());
            }
            let row = summary
                .lines()
                .find(|l| l.starts_with(&format!("| {label} |")))
                .unwrap_or_else(|| panic!("{sweep}: no summary row for {label}"));
            let cells: Vec<&str> = row.split('|').map(str::trim).collect();
            if lasts.is_empty() {
                continue;
            }
            let stat = |name: &str, digits: usize| {
                let (m, s) = mean_std(&lasts.iter().map(|r| r[col(name)]).collect::<Vec<_>>());
                format!("{m:.digits$} ± {s:.digits$}")
            };
            assert_eq!(cells[3], lasts.len().to_string(), "{sweep} {label}: seeds");
            assert_eq!(
                cells[6],
                stat("episodic_return", 1),
                "{sweep} {label}: return"
            );
            assert_eq!(
                cells[7],
                stat("collisions_per_episode", 3),
                "{sweep} {label}"
            );
            assert_eq!(
                cells[8],
                stat("final_distance", 3),
                "{sweep} {label}: distance"
            );
            let wall = mean_std(&walls).0;
            assert_eq!(
                cells[10],
                format!("{wall:.0}"),
                "{sweep} {label}: wall time"
            );
            let steps = lasts[0][col("env_steps")];
            let sps = mean_std(&walls.iter().map(|w| steps / w).collect::<Vec<_>>()).0;
            assert_eq!(cells[11], format!("{sps:.0}"), "{sweep} {label}: steps/s");
            checked += 1;
        }
        // Every sweep has 4 members or more but the long reach runs' one.
        let least = if sweep.starts_with("reach/long") {
            1
        } else {
            4
        };
        assert!(checked >= least, "{sweep}: {checked} members checked");
    }
}

/// The published reactive tables' results.csv is the aggregate of their episodes.csv: per
/// method and environment the number of starts, successes and collisions, and the mean errors
/// and decision time, recomputed here.
#[test]
fn reactive_results_aggregate_their_episodes() {
    let table = |path: PathBuf| -> Vec<Vec<String>> {
        std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect()
    };
    let header = |path: PathBuf| -> Vec<String> {
        let text = std::fs::read_to_string(path).unwrap();
        text.lines()
            .next()
            .unwrap()
            .split(',')
            .map(str::to_string)
            .collect()
    };
    // The paper's three methods, CEP with the exact argmax and CEP + slow approach, on the hard
    // and the calibrated scenes.
    for (task, methods) in [
        ("3d", 5),
        ("6d", 5),
        ("calibrated_3d", 5),
        ("calibrated_6d", 5),
    ] {
        let dir = docs().join("reactive").join(task);
        let episodes = table(dir.join("episodes.csv"));
        let columns = header(dir.join("episodes.csv"));
        let col = |name: &str| columns.iter().position(|c| c == name).unwrap();
        let results = table(dir.join("results.csv"));
        assert_eq!(
            results.len(),
            6 * methods,
            "{task}: {methods} methods × 6 environments"
        );
        for r in &results {
            let eps: Vec<&Vec<String>> = episodes
                .iter()
                .filter(|e| e[0] == r[0] && e[1] == r[1])
                .collect();
            let num = |e: &Vec<String>, i: usize| e[i].parse::<f64>().unwrap();
            let sum = |i: usize| eps.iter().map(|e| num(e, i)).sum::<f64>();
            let n = eps.len() as f64;
            let what = format!("{task} {} {}", r[0], r[1]);
            assert_eq!(r[2].parse::<f64>().unwrap(), n, "{what}: starts");
            assert_eq!(
                r[3].parse::<f64>().unwrap(),
                sum(col("success")),
                "{what}: successes"
            );
            assert_eq!(
                r[4].parse::<f64>().unwrap(),
                sum(col("collided")),
                "{what}: collisions"
            );
            for (col, ep_col) in [
                (5, col("position_error")),
                (6, col("orientation_error")),
                (7, col("decision_us")),
            ] {
                let (got, want) = (r[col].parse::<f64>().unwrap(), sum(ep_col) / n);
                assert!(
                    (got - want).abs() <= 1e-9 * want.abs().max(1e-12),
                    "{what}: column {col} {got} vs {want}"
                );
            }
        }
        // failures.csv counts the episodes' causes; every episode either succeeded or has one.
        let failures = table(dir.join("failures.csv"));
        let causes = header(dir.join("failures.csv"));
        assert_eq!(failures.len(), 6 * methods, "{task}: failures.csv rows");
        for f in &failures {
            let eps: Vec<&Vec<String>> = episodes
                .iter()
                .filter(|e| e[0] == f[0] && e[1] == f[1])
                .collect();
            let what = format!("{task} {} {}", f[0], f[1]);
            let failed = eps.iter().filter(|e| !e[col("cause")].is_empty()).count();
            let succeeded = eps.iter().filter(|e| e[col("success")] == "1").count();
            assert_eq!(failed + succeeded, eps.len(), "{what}: success xor a cause");
            assert_eq!(f[2], failed.to_string(), "{what}: failed");
            for (i, cause) in causes.iter().enumerate().skip(3) {
                let k = eps.iter().filter(|e| &e[col("cause")] == cause).count();
                assert_eq!(f[i], k.to_string(), "{what}: {cause}");
            }
        }
    }
}

/// On both arms, every contact the runs counted is the striker's: the link-contact column of
/// every fit of every run is 0 (docs/results.md, "On the first arm", claim 2).
#[test]
fn on_the_arm_only_the_striker_touched_the_table() {
    let link = train::column("link_collisions_per_episode");
    let mut rows = 0;
    for sweep in [
        "iiwa/compare_baselines",
        "iiwa/ablation_sigma",
        "iiwa_first/compare_baselines",
        "iiwa_first/ablation_sigma",
    ] {
        for entry in std::fs::read_dir(docs().join("results").join(sweep)).unwrap() {
            let dir = entry.unwrap().path();
            let Ok(csv) = std::fs::read_to_string(dir.join("metrics.csv")) else {
                continue;
            };
            for row in train::metrics_rows(&csv) {
                assert_eq!(row[link], 0.0, "{}", dir.display());
                rows += 1;
            }
        }
    }
    // 8 members × 3 seeds (the prior: 10 fits) and 5 × 3, on each arm.
    assert_eq!(rows, 2 * (7 * 3 * 48 + 3 * 10 + 4 * 3 * 48 + 3 * 10));
}
