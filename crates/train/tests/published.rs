//! The results published under docs/ are what `train report` makes of their committed CSVs:
//! the sweeps' (two on the point model, the same two on each arm, the reaching task's three)
//! figures and tables and every run's summary.json regenerate byte for byte (and docs/figures
//! holds the same figures); every training episode of every CEP-PPO run on the point model and
//! on the second arm is free of table contacts, on both arms no link but the striker ever
//! touched the table, and CEP-PPO on the reaching arm (the discrete barrier) never collided.

// Tests are exempt from the workspace's 120-line rule (clippy.toml).
#![allow(clippy::too_many_lines)]

use std::path::{Path, PathBuf};

use train::REPORT_FILES;

#[allow(dead_code)]
#[path = "common/tables.rs"]
mod tables;

/// The point model's sweeps.
const POINT: [&str; 2] = ["compare_baselines", "ablation_sigma"];
/// Every published sweep: today's arm's under docs/results/arm/, the arm's on its
/// inverse-dynamics torque guard under docs/results/iiwa/,
/// the second arm's under docs/results/iiwa_guard1/ (its first torque guard, superseded), the first arm's under docs/results/iiwa_first/ (superseded), the reaching
/// task's under docs/results/reach/ and, before the discrete barrier, docs/results/reach_first/
/// (superseded); reach/horizon is the CEP alone at six episode lengths; each guard's five_seeds
/// is compare_baselines' CEP-PPO against residual PPO at std0 = 0.1 over 5 seeds.
const SWEEPS: [&str; 23] = [
    "arm_tuned",
    "arm_tuned_extended",
    "tuning/tune_arm",
    "tuning/tune_arm_std0",
    "arm/ten_seeds",
    "arm/compare_baselines",
    "arm/ablation_sigma",
    "compare_baselines",
    "ablation_sigma",
    "iiwa/compare_baselines",
    "iiwa/ablation_sigma",
    "iiwa/five_seeds",
    "iiwa_guard1/compare_baselines",
    "iiwa_guard1/ablation_sigma",
    "iiwa_guard1/five_seeds",
    "iiwa_first/compare_baselines",
    "iiwa_first/ablation_sigma",
    "reach/compare",
    "reach/long",
    "reach/long_cross",
    "reach/horizon",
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
        // Every sweep has 10 runs or more but the long reach runs' one member × 3 seeds, the
        // tuning's second step (4 settings × 2 seeds) and the arm's extension (2 × 3).
        let least = if sweep.starts_with("reach/long") {
            3
        } else if sweep == "arm_tuned_extended" {
            6
        } else if sweep == "tuning/tune_arm_std0" {
            8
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
        train::column("collisions_per_episode").unwrap(),
        train::column("episodes").unwrap(),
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
    // The point model's sweeps and the arm's on both torque guards: compare_baselines has 2
    // CEP-PPO members × 3 seeds, ablation_sigma 4 × 3, on each; each guard's five_seeds 1 × 5.
    let runs: usize = POINT
        .into_iter()
        .chain([
            "iiwa/compare_baselines",
            "iiwa/ablation_sigma",
            "iiwa/five_seeds",
            "iiwa_guard1/compare_baselines",
            "iiwa_guard1/ablation_sigma",
            "iiwa_guard1/five_seeds",
        ])
        .map(|sweep| cep_ppo_runs_never_collide(sweep, 48, 30.0))
        .sum();
    assert_eq!(runs, 3 * 18 + 2 * 5);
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

/// A run of a published sweep: its seed, its method's kind and its metrics rows.
struct Run {
    seed: u64,
    kind: String,
    rows: Vec<Vec<f64>>,
    /// Its metrics.csv by column names.
    table: train::MetricsTable,
    /// Its summary.json.
    summary: serde_json::Value,
    /// The deterministic return of its evaluation.json, where the sweep wrote one.
    evaluation: Option<f64>,
}

/// The runs of `sweep` named `name`, by seed.
fn runs_of(sweep: &Path, name: &str) -> Vec<Run> {
    let mut runs = Vec::new();
    for entry in std::fs::read_dir(sweep).unwrap() {
        let dir = entry.unwrap().path();
        let Ok(cfg) = std::fs::read_to_string(dir.join("config.toml")) else {
            continue;
        };
        let cfg: toml::Table = toml::from_str(&cfg).unwrap();
        if cfg["run"]["name"].as_str() != Some(name) {
            continue;
        }
        runs.push(Run {
            seed: cfg["run"]["seed"].as_integer().unwrap() as u64,
            kind: cfg["method"]["kind"].as_str().unwrap().to_string(),
            rows: train::metrics_rows(&std::fs::read_to_string(dir.join("metrics.csv")).unwrap()),
            table: train::MetricsTable::read(&dir).unwrap(),
            summary: serde_json::from_str(
                &std::fs::read_to_string(dir.join("summary.json")).unwrap_or("null".into()),
            )
            .unwrap(),
            evaluation: train::read_evaluation(&dir).map(|e| e.0),
        });
    }
    runs.sort_by_key(|r| r.seed);
    runs
}

/// A metrics row's table-contact (or collision) steps: per-episode count × episodes.
fn contact_steps(row: &[f64]) -> f64 {
    row[train::column("collisions_per_episode").unwrap()] * row[train::column("episodes").unwrap()]
}

/// Every cell of each committed summary.md's member and per-run tables, and every estimate of
/// its statistics.csv, recomputed here from the runs' metrics.csv: seeds, fits, env steps; the
/// mean ± std over seeds of the last fit's return, collisions, distance and success rate (the
/// prior's rows: of each seed's mean over its evaluation fits); training collisions and prior
/// fallbacks summed over every fit of every seed; wall time (cumulative over resumes) and
/// steps/s; per run the first, best (the last of equal best fits) and final return, its
/// collisions and the fits with one; the mean and IQM of the three scores with intervals that
/// hold them inside the runs' range, and the probability of improvement.
#[test]
fn summary_tables_are_the_means_and_stds_of_the_runs() {
    let col = |c: &str| train::column(c).unwrap();
    for sweep in SWEEPS {
        let dir = docs().join("results").join(sweep);
        let file: toml::Table =
            toml::from_str(&std::fs::read_to_string(dir.join("sweep.toml")).unwrap()).unwrap();
        let summary = tables::markdown(&std::fs::read_to_string(dir.join("summary.md")).unwrap());
        let (members, per_run) = (&summary[0], &summary[1]);
        let text = std::fs::read_to_string(dir.join("summary.md")).unwrap();
        let named_table = text.split_once("\n## Named scalars\n").map(|(_, rest)| {
            let section = rest.split("\n## ").next().unwrap();
            tables::markdown(section).remove(0)
        });
        let statistics = tables::csv(&std::fs::read_to_string(dir.join("statistics.csv")).unwrap());
        let mut scores: Vec<(String, [Vec<f64>; 4])> = Vec::new();
        let mut checked = 0;
        for member in file["member"].as_array().unwrap() {
            let (name, label) = (
                member["name"].as_str().unwrap(),
                member["label"].as_str().unwrap(),
            );
            let runs = runs_of(&dir, name);
            if runs.is_empty() {
                continue;
            }
            let what = format!("{sweep} {label}");
            let rows = members.rows_where("member", label);
            assert_eq!(rows.len(), 1, "{what}: one member row");
            let row = rows[0];
            let cell = |h: &str| members.cell(row, h);
            let prior = runs[0].kind == "prior";
            // A seed's value of a column: its last fit's, or the prior's mean over its fits.
            let per_seed = |c: &str| -> Vec<f64> {
                runs.iter()
                    .map(|r| {
                        if prior {
                            mean_std(&r.rows.iter().map(|x| x[col(c)]).collect::<Vec<_>>()).0
                        } else {
                            r.rows.last().unwrap()[col(c)]
                        }
                    })
                    .collect()
            };
            let stat = |c: &str, digits: usize| {
                let (m, s) = mean_std(&per_seed(c));
                format!("{m:.digits$} ± {s:.digits$}")
            };
            assert_eq!(cell("seeds"), runs.len().to_string(), "{what}: seeds");
            assert_eq!(cell("fits"), runs[0].rows.len().to_string(), "{what}: fits");
            let steps: Vec<f64> = runs
                .iter()
                .map(|r| r.rows.last().unwrap()[col("env_steps")])
                .collect();
            assert_eq!(
                cell("env steps"),
                format!("{:.0}", mean_std(&steps).0),
                "{what}: env steps"
            );
            assert_eq!(cell("final return"), stat("episodic_return", 1), "{what}");
            assert_eq!(
                cell("final collisions / episode"),
                stat("collisions_per_episode", 3),
                "{what}"
            );
            assert_eq!(
                cell("final distance [m]"),
                stat("final_distance", 3),
                "{what}"
            );
            if members.column("final success rate").is_some() {
                assert_eq!(
                    cell("final success rate"),
                    stat("success_rate", 2),
                    "{what}"
                );
            }
            let all_rows = || runs.iter().flat_map(|r| r.rows.iter());
            let contacts: f64 = all_rows().map(|x| contact_steps(x)).sum();
            assert_eq!(
                cell("training collisions"),
                format!("{contacts:.0}"),
                "{what}: training collisions"
            );
            if members.column("prior fallbacks").is_some() {
                let want = if runs[0].kind == "ppo" {
                    "—".to_string()
                } else {
                    format!(
                        "{:.0}",
                        all_rows().map(|x| x[col("prior_fallbacks")]).sum::<f64>()
                    )
                };
                assert_eq!(cell("prior fallbacks"), want, "{what}: prior fallbacks");
            }
            let walls: Vec<f64> = runs
                .iter()
                .map(|r| {
                    train::cumulative_wall(
                        &r.rows
                            .iter()
                            .map(|x| x[col("wall_seconds")])
                            .collect::<Vec<_>>(),
                    )
                })
                .collect();
            assert_eq!(
                cell("wall time [s]"),
                format!("{:.0}", mean_std(&walls).0),
                "{what}: wall time"
            );
            let sps: Vec<f64> = steps.iter().zip(&walls).map(|(s, w)| s / w).collect();
            assert_eq!(
                cell("steps/s"),
                format!("{:.0}", mean_std(&sps).0),
                "{what}: steps/s"
            );

            // The per-run table.
            for r in &runs {
                let what = format!("{what} seed {}", r.seed);
                let rows: Vec<&Vec<String>> = per_run
                    .rows_where("member", label)
                    .into_iter()
                    .filter(|x| per_run.cell(x, "seed") == r.seed.to_string())
                    .collect();
                assert_eq!(rows.len(), 1, "{what}: one per-run row");
                let cell = |h: &str| per_run.cell(rows[0], h);
                let ret: Vec<f64> = r.rows.iter().map(|x| x[col("episodic_return")]).collect();
                let best = ret.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let at = ret.iter().rposition(|&x| x == best).unwrap();
                let contacts: Vec<f64> = r.rows.iter().map(|x| contact_steps(x)).collect();
                assert_eq!(cell("fits"), r.rows.len().to_string(), "{what}");
                assert_eq!(cell("first-fit return"), format!("{:.1}", ret[0]), "{what}");
                assert_eq!(
                    cell("best-fit return (fit)"),
                    format!("{best:.1} ({at})"),
                    "{what}"
                );
                assert_eq!(
                    cell("final return"),
                    format!("{:.1}", ret.last().unwrap()),
                    "{what}"
                );
                assert_eq!(
                    cell("training collisions"),
                    format!("{:.0}", contacts.iter().sum::<f64>()),
                    "{what}"
                );
                assert_eq!(
                    cell("fits with a collision"),
                    contacts.iter().filter(|&&c| c > 0.0).count().to_string(),
                    "{what}"
                );
            }
            assert_eq!(
                per_run.rows_where("member", label).len(),
                runs.len(),
                "{what}: per-run rows"
            );

            // The named-scalars table (where a run of the sweep logs one) and each run's
            // summary.json: a named column's final value (the prior's mean over its fits).
            for r in &runs {
                let finals = &r.summary["final_scalars"];
                let named: Vec<&str> = r.table.named().collect();
                assert_eq!(
                    finals.as_object().map(|o| o.len()),
                    Some(named.len()),
                    "{what} seed {}: summary.json's final_scalars are the named columns",
                    r.seed
                );
                for n in &named {
                    let last = r.table.last(n).unwrap();
                    assert_eq!(
                        finals[*n].as_f64().unwrap_or(f64::NAN).to_bits(),
                        last.to_bits(),
                        "{what} seed {}: final_scalars.{n}",
                        r.seed
                    );
                }
            }
            if let Some(named) = &named_table {
                let rows = named.rows_where("member", label);
                assert_eq!(rows.len(), 1, "{what}: one named-scalars row");
                for h in &named.header[1..] {
                    let per_seed: Option<Vec<f64>> = runs
                        .iter()
                        .map(|r| {
                            let v = r.table.column(h).ok()?;
                            Some(if prior {
                                mean_std(&v).0
                            } else {
                                *v.last().unwrap()
                            })
                        })
                        .collect();
                    let want = per_seed.map_or("—".to_string(), |v| {
                        let (m, s) = mean_std(&v);
                        format!("{m:.3} ± {s:.3}")
                    });
                    assert_eq!(named.cell(rows[0], h), want, "{what}: {h}");
                }
            }
            let logged: std::collections::BTreeSet<&str> =
                runs.iter().flat_map(|r| r.table.named()).collect();
            for n in logged {
                assert!(
                    named_table.as_ref().is_some_and(|t| t.column(n).is_some()),
                    "{what}: the named column {n} has no column in summary.md's table"
                );
            }

            // The three scores of statistics.csv, per run.
            let score = |f: &dyn Fn(&Run) -> f64| runs.iter().map(f).collect::<Vec<f64>>();
            scores.push((
                label.to_string(),
                [
                    score(&|r| *r.rows.last().unwrap().get(col("episodic_return")).unwrap()),
                    score(&|r| {
                        let k = r.rows.len().div_ceil(4);
                        let tail = &r.rows[r.rows.len() - k..];
                        tail.iter().map(|x| x[col("episodic_return")]).sum::<f64>() / k as f64
                    }),
                    score(&|r| r.rows.iter().map(|x| contact_steps(x)).sum()),
                    score(&|r| r.evaluation.unwrap_or(f64::NAN)),
                ],
            ));
            checked += 1;
        }
        // Every sweep has 4 members or more but the long reach runs' one and the arm's
        // five-seed and extended pairs.
        let least = if sweep.starts_with("reach/long") {
            1
        } else if sweep.ends_with("/five_seeds") || sweep == "arm_tuned_extended" {
            2
        } else {
            4
        };
        assert!(checked >= least, "{sweep}: {checked} members checked");
        assert_eq!(
            members.rows.len(),
            checked,
            "{sweep}: member rows without a run"
        );

        // statistics.csv: every (score, statistic, member[, versus]) row; the deterministic
        // return where the sweep evaluated its runs (evaluation.json), of every run then.
        let names = [
            "final_return",
            "last_quarter_return",
            "training_collisions",
            "deterministic_return",
        ];
        let n = scores.len();
        let evaluated = scores.iter().any(|s| s.1[3].iter().any(|v| !v.is_nan()));
        if evaluated {
            assert!(
                scores.iter().all(|s| s.1[3].iter().all(|v| !v.is_nan())),
                "{sweep}: a run without its evaluation.json"
            );
        }
        let kinds = if evaluated { 4 } else { 3 };
        assert_eq!(
            statistics.rows.len(),
            kinds * (2 * n + n * (n - 1) / 2),
            "{sweep}: statistics.csv rows"
        );
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
        for r in &statistics.rows {
            let get = |h: &str| statistics.cell(r, h);
            let num = |h: &str| get(h).parse::<f64>().unwrap();
            let si = names.iter().position(|&s| s == get("score")).unwrap();
            let of = |label: &str| {
                &scores
                    .iter()
                    .find(|(l, _)| l == label)
                    .unwrap_or_else(|| panic!("{sweep}: statistics.csv names {label}"))
                    .1[si]
            };
            let xs = of(get("member"));
            let what = format!("{sweep} statistics.csv {r:?}");
            let (est, low, high) = (num("estimate"), num("ci_low"), num("ci_high"));
            assert!(
                low <= est && est <= high,
                "{what}: interval around estimate"
            );
            match get("statistic") {
                "mean" | "iqm" => {
                    let mut v = xs.clone();
                    v.sort_by(f64::total_cmp);
                    let cut = if get("statistic") == "iqm" {
                        v.len() / 4
                    } else {
                        0
                    };
                    let kept = &v[cut..v.len() - cut];
                    let want = kept.iter().sum::<f64>() / kept.len() as f64;
                    assert!(close(est, want), "{what}: estimate {want}");
                    assert_eq!(get("runs"), xs.len().to_string(), "{what}");
                    let (lo, hi) = (v[0], v[v.len() - 1]);
                    assert!(
                        low >= lo - 1e-9 * lo.abs().max(1.0)
                            && high <= hi + 1e-9 * hi.abs().max(1.0),
                        "{what}: interval inside the runs' range [{lo}, {hi}]"
                    );
                }
                "probability_of_improvement" => {
                    let ys = of(get("versus"));
                    let higher = si != 2;
                    let mut wins = 0.0;
                    for x in xs {
                        for y in ys {
                            let (a, b) = if higher { (*x, *y) } else { (*y, *x) };
                            wins += if a > b {
                                1.0
                            } else if a == b {
                                0.5
                            } else {
                                0.0
                            };
                        }
                    }
                    let want = wins / (xs.len() * ys.len()) as f64;
                    assert!(close(est, want), "{what}: P = {want}");
                    assert!((0.0..=1.0).contains(&low) && high <= 1.0, "{what}");
                }
                other => panic!("{what}: statistic {other}"),
            }
        }
    }
}

/// The published reactive tables' results.csv is the aggregate of their episodes.csv: per
/// method and environment the number of starts, successes and collisions, and the mean errors
/// and decision time, recomputed here; failures.csv counts the episodes' causes; results.md
/// shows both, cell for cell.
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
    // and the calibrated scenes; CEP + discrete barrier on the calibrated 3-D ones.
    for (task, methods) in [
        ("3d", 5),
        ("6d", 5),
        ("calibrated_3d", 5),
        ("calibrated_6d", 5),
        // CEP + discrete barrier alone, on the calibrated 3-D scenes (its variant row).
        ("barrier_calibrated_3d", 1),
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
        // results.md shows those CSVs: its success / collision table and its failure table.
        let md = tables::markdown(&std::fs::read_to_string(dir.join("results.md")).unwrap());
        let (rates, causes_md) = (&md[0], &md[2]);
        let shown = |key: &str| match key {
            "rmp" => "Riemannian Motion Policies",
            "apf" => "Artificial Potential Fields",
            "cep" => "Composable Energy Policies",
            "cep_exact" => "CEP, exact argmax (ours)",
            "cep_slow_approach" => "CEP + slow approach (ours)",
            "cep_barrier" => "CEP + discrete barrier (ours)",
            other => panic!("{task}: method {other}"),
        };
        assert_eq!(rates.rows.len(), methods, "{task}: results.md rows");
        for r in &results {
            let what = format!("{task} results.md {} {}", r[0], r[1]);
            let row = rates.rows_where("Methods", shown(&r[0]));
            assert_eq!(row.len(), 1, "{what}");
            for (h, i) in [("Success", 3), ("Collide", 4)] {
                assert_eq!(
                    rates.cell(row[0], &format!("{} {h}", r[1])),
                    format!("{}/{}", r[i], r[2]),
                    "{what}: {h}"
                );
            }
        }
        assert_eq!(causes_md.rows.len(), 6 * methods, "{task}: failure rows");
        for f in &failures {
            let what = format!("{task} results.md failures {} {}", f[0], f[1]);
            let row: Vec<&Vec<String>> = causes_md
                .rows_where("Method", shown(&f[0]))
                .into_iter()
                .filter(|x| causes_md.cell(x, "Environment") == f[1])
                .collect();
            assert_eq!(row.len(), 1, "{what}");
            for (i, cause) in causes.iter().enumerate().skip(2) {
                assert_eq!(causes_md.cell(row[0], cause), f[i], "{what}: {cause}");
            }
        }
    }
}

/// The run directories of a published folder with their metrics.csv rows (entries without a
/// metrics.csv, the sweep's own files, left out).
fn published_runs(folder: &str) -> Vec<(PathBuf, Vec<Vec<f64>>)> {
    let mut runs = Vec::new();
    for entry in std::fs::read_dir(docs().join("results").join(folder)).unwrap() {
        let dir = entry.unwrap().path();
        if let Ok(csv) = std::fs::read_to_string(dir.join("metrics.csv")) {
            let rows = train::metrics_rows(&csv);
            runs.push((dir, rows));
        }
    }
    runs
}

/// On both arms, every contact the runs counted is the striker's: the link-contact column of
/// every fit of every run is 0 (docs/archive.md, "On the first arm", claim 2).
#[test]
fn on_the_arm_only_the_striker_touched_the_table() {
    let link = train::column("link_collisions_per_episode").unwrap();
    let mut rows = 0;
    for sweep in [
        "iiwa/compare_baselines",
        "iiwa/ablation_sigma",
        "iiwa_guard1/compare_baselines",
        "iiwa_guard1/ablation_sigma",
        "iiwa_first/compare_baselines",
        "iiwa_first/ablation_sigma",
    ] {
        for (dir, fits) in published_runs(sweep) {
            for row in fits {
                assert_eq!(row[link], 0.0, "{}", dir.display());
                rows += 1;
            }
        }
    }
    // 8 members × 3 seeds (the prior: 10 fits) and 5 × 3, on the two superseded arms and on
    // the inverse-dynamics guard.
    assert_eq!(rows, 3 * (7 * 3 * 48 + 3 * 10 + 4 * 3 * 48 + 3 * 10));
}

/// The runs of a published folder that logged the arm's joints (metrics.csv's
/// `max_joint_speed_ratio` and `max_joint_angle_ratio`, read after every physics step; runs from
/// before the columns have none): each with its rows of (speed ratio, angle ratio, table
/// collisions per episode).
fn runs_with_joint_columns(folder: &str) -> Vec<(PathBuf, Vec<[f64; 3]>)> {
    let (speed, angle, contacts) = (
        train::column("max_joint_speed_ratio").unwrap(),
        train::column("max_joint_angle_ratio").unwrap(),
        train::column("collisions_per_episode").unwrap(),
    );
    let mut runs = Vec::new();
    for (dir, rows) in published_runs(folder) {
        let logged: Vec<[f64; 3]> = rows
            .iter()
            .filter_map(|r| Some([*r.get(speed)?, *r.get(angle)?, r[contacts]]))
            .collect();
        if !logged.is_empty() {
            assert_eq!(logged.len(), rows.len(), "{}: every fit", dir.display());
            runs.push((dir, logged));
        }
    }
    runs
}

/// The joints in training on the arm (docs/archive.md, "The joints in training"): no fit of any
/// published run that logged them passed a joint's position or speed limit, the fits with table
/// contacts included (before the mallet had its own material against the table, `b103cda`,
/// three fits of residual PPO at std0 = 0.1 passed a speed limit by up to 2.2 %; those runs were
/// re-run).
#[test]
fn in_training_on_the_arm_no_joint_passed_its_limits() {
    let (mut runs, mut contact_fits, mut fastest) = (0, 0, 0.0_f64);
    for folder in [
        "iiwa/compare_baselines",
        "iiwa/five_seeds",
        "iiwa/joint_check",
    ] {
        for (dir, rows) in runs_with_joint_columns(folder) {
            let name = dir.file_name().unwrap().to_str().unwrap();
            for [s, a, contacts] in rows {
                assert!(a > 0.0 && a <= 1.0, "{name}: angle {a}");
                assert!(
                    s > 0.0 && s <= 1.0,
                    "{name}: speed {s} ({contacts} contacts per episode)"
                );
                contact_fits += usize::from(contacts > 0.0);
                fastest = fastest.max(s);
            }
            runs += 1;
        }
    }
    // compare_baselines' 10 re-runs (its runs with table contacts); the five-seed folder's 7
    // (CEP-PPO's seeds 3 and 4, residual PPO's five, seeds 0-2 of them compare_baselines'
    // re-runs again): 20 distinct runs; seed 0 of the six other members of both arm sweeps.
    assert_eq!(runs, 10 + 7 + 6);
    assert!(contact_fits > 50, "{contact_fits} fits with table contacts");
    assert!(
        fastest > 0.9,
        "the fastest joint reached only {fastest}× its speed limit"
    );
}

/// Today's arm (docs/arm.md, docs/ablation.md, README's results): over the ten-seed sweep's 20
/// CEP-PPO runs (learned Σ_H and σ_H = 3), and the CEP-PPO runs of the three-seed
/// compare_baselines and ablation, no training episode touched the table; in all their runs
/// only the striker ever did; and every run logs the joints, none of whose fits passed a joint's
/// speed or position limit, the baselines' fits with table contacts included.
#[test]
fn on_todays_arm_cep_ppo_never_touched_the_table_and_no_joint_passed_its_limits() {
    // (sweep, its CEP-PPO runs, all its runs, fits with table contacts at least)
    for (sweep, cep_runs, all_runs, min_contact_fits) in [
        ("arm/ten_seeds", 20, 40, 50),
        ("arm/compare_baselines", 6, 24, 20),
        ("arm/ablation_sigma", 12, 15, 0),
    ] {
        assert_eq!(
            cep_ppo_runs_never_collide(sweep, 48, 30.0),
            cep_runs,
            "{sweep}"
        );
        let link = train::column("link_collisions_per_episode").unwrap();
        let runs = published_runs(sweep);
        assert_eq!(runs.len(), all_runs, "{sweep}");
        for (dir, fits) in &runs {
            assert!(fits.iter().all(|r| r[link] == 0.0), "{}", dir.display());
        }
        let logged = runs_with_joint_columns(sweep);
        assert_eq!(logged.len(), all_runs, "{sweep}: every run logs the joints");
        let (mut contact_fits, mut fastest) = (0, 0.0_f64);
        for (dir, rows) in logged {
            for [speed, angle, contacts] in rows {
                assert!(
                    speed > 0.0 && speed <= 1.0,
                    "{}: speed {speed}",
                    dir.display()
                );
                assert!(
                    angle > 0.0 && angle <= 1.0,
                    "{}: angle {angle}",
                    dir.display()
                );
                contact_fits += usize::from(contacts > 0.0);
                fastest = fastest.max(speed);
            }
        }
        assert!(
            contact_fits >= min_contact_fits,
            "{sweep}: {contact_fits} fits with table contacts"
        );
        assert!(
            fastest > 0.9,
            "{sweep}: the fastest joint reached only {fastest}× its limit"
        );
    }
}

/// When the runs before `b103cda` (the mallet's own material against the table, a contact hook
/// that changes nothing unless the mallet presses on the table) were trained: their directory
/// names' time.
const BEFORE_THE_MALLETS_MATERIAL: &str = "20261218T0149";

/// The published arm runs trained before `b103cda` and kept (every CEP-PPO run, the prior, and
/// the baselines' runs without a contact) never touched the table with the mallet, in any fit:
/// the material it changed acts only on the mallet's contacts with the table, so they are the
/// runs the code since then trains. Every run with a contact was re-run after it.
#[test]
fn the_arm_runs_kept_from_before_the_mallets_material_never_touched_the_table() {
    let contacts = train::column("collisions_per_episode").unwrap();
    let (mut kept, mut rerun) = (0, 0);
    for folder in [
        "iiwa/compare_baselines",
        "iiwa/ablation_sigma",
        "iiwa/five_seeds",
        "iiwa/joint_check",
    ] {
        for (dir, rows) in published_runs(folder) {
            let name = dir.file_name().unwrap().to_str().unwrap().to_string();
            let time = name.rsplit("__").next().unwrap();
            if time > BEFORE_THE_MALLETS_MATERIAL {
                rerun += 1;
                continue;
            }
            for row in rows {
                assert_eq!(row[contacts], 0.0, "{folder}/{name}");
            }
            kept += 1;
        }
    }
    // compare_baselines 14 + 10, ablation_sigma 15, five_seeds 5 + 5 (CEP-PPO's kept, residual
    // PPO's re-run), joint_check 6.
    assert_eq!((kept, rerun), (14 + 15 + 5 + 6, 10 + 5));
}

/// The joint-check runs re-ran seed 0 of the arm sweeps' members with the joint columns: every
/// other column that does not time the run is the published run's, value for value, so the
/// columns changed nothing and measure the published training.
#[test]
fn the_joint_check_runs_are_the_published_runs() {
    let runs = runs_with_joint_columns("iiwa/joint_check");
    for (dir, _) in &runs {
        let name = dir.file_name().unwrap().to_str().unwrap();
        let (member, rest) = name.split_once("__").unwrap();
        let prefix = format!("{member}__{}__", rest.split("__").next().unwrap());
        let published: Vec<PathBuf> = ["iiwa/compare_baselines", "iiwa/ablation_sigma"]
            .iter()
            .flat_map(|s| runs_named(s, &prefix))
            .collect();
        assert!(!published.is_empty(), "{name}: no published run");
        for p in published {
            assert_same_learning(dir, &p, &learning_columns());
        }
    }
    assert_eq!(runs.len(), 6);
}

/// The metrics.csv columns that do not time the run, up to the joint columns (which earlier
/// runs lack).
fn learning_columns() -> Vec<usize> {
    (0..train::column("max_joint_speed_ratio").unwrap())
        .filter(|&i| !train::TIMING_COLUMNS.contains(&train::CSV_COLUMNS[i]))
        .collect()
}

/// The run directories of published folder `folder` whose names start with `prefix`.
fn runs_named(folder: &str, prefix: &str) -> Vec<PathBuf> {
    std::fs::read_dir(docs().join("results").join(folder))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(prefix))
        })
        .collect()
}

/// Two runs' metrics.csv agree, fit by fit, in the columns `learning` (NaN equal to NaN).
fn assert_same_learning(ours: &Path, theirs: &Path, learning: &[usize]) {
    let rows =
        |d: &Path| train::metrics_rows(&std::fs::read_to_string(d.join("metrics.csv")).unwrap());
    let (a, b) = (rows(ours), rows(theirs));
    assert_eq!(
        a.len(),
        b.len(),
        "{} vs {}",
        ours.display(),
        theirs.display()
    );
    for (x, y) in a.iter().zip(&b) {
        for &i in learning {
            let same = x[i] == y[i] || (x[i].is_nan() && y[i].is_nan());
            let what = train::CSV_COLUMNS[i];
            assert!(same, "{} vs {}: {what}", ours.display(), theirs.display());
        }
    }
}

/// The tuned comparison's residual PPO (std0 = 0.1, the tuning's choice) re-ran the published
/// ten-seed sweep's runs of that setting rather than reuse them: each of its ten runs repeats the
/// published run of its seed in every column that does not time the run, so those runs' bits
/// still hold (docs/tuning.md, "What is reported").
#[test]
fn the_tuned_sweeps_residual_runs_repeat_the_ten_seed_sweeps() {
    let run = |folder: &str, member: &str, seed: usize| {
        let found = runs_named(folder, &format!("{member}__seed{seed}__"));
        assert_eq!(found.len(), 1, "{folder}: {member} seed {seed}: {found:?}");
        found[0].clone()
    };
    for seed in 0..10 {
        assert_same_learning(
            &run("arm_tuned", "residual_ppo", seed),
            &run("arm/ten_seeds", "residual_ppo_std0_0_1", seed),
            &learning_columns(),
        );
    }
}

/// The calibration's calibration.md shows its candidates.csv: per candidate the baselines'
/// successes of its starts, the distance to the paper's rates, and the chosen one in bold.
#[test]
fn the_calibration_table_is_its_candidates() {
    let dir = docs().join("reactive/calibration");
    let csv = tables::csv(&std::fs::read_to_string(dir.join("candidates.csv")).unwrap());
    let md = tables::markdown(&std::fs::read_to_string(dir.join("calibration.md")).unwrap());
    let md = &md[0];
    assert_eq!(md.rows.len(), csv.rows.len(), "one row per candidate");
    for (c, m) in csv.rows.iter().zip(&md.rows) {
        let get = |h: &str| csv.cell(c, h);
        let chosen = get("chosen") == "1";
        let bold = |s: &str| {
            if chosen {
                format!("**{s}**")
            } else {
                s.to_string()
            }
        };
        let what = format!("{} {}", get("environment"), get("parameters"));
        assert_eq!(
            md.cell(m, "Environment"),
            bold(get("environment")),
            "{what}"
        );
        assert_eq!(md.cell(m, "Candidate"), bold(get("parameters")), "{what}");
        if get("starts") == "0" {
            assert_eq!(md.cell(m, "RMP success"), "no start clears it", "{what}");
            continue;
        }
        for (h, k) in [
            ("RMP success", "rmp_success"),
            ("APF success", "apf_success"),
        ] {
            assert_eq!(
                md.cell(m, h),
                format!("{}/{}", get(k), get("starts")),
                "{what}: {h}"
            );
        }
        let distance: f64 = get("distance").parse().unwrap();
        assert_eq!(
            md.cell(m, "distance [pp]"),
            bold(&format!("{distance:.1}")),
            "{what}: distance"
        );
    }
}

/// The first reach sweeps' CEP-PPO and residual PPO runs carry the collision log of their
/// re-run (docs/results/reach_first/relog.sh, which checks the re-run's metrics against these):
/// one row per collision step that metrics.csv counts, fit by fit, each a pair inside its
/// obstacle after the step.
#[test]
fn the_first_reach_runs_collision_logs_are_their_collisions() {
    let mut runs = 0;
    for sweep in ["reach_first/compare", "reach_first/compare_bounded"] {
        for entry in std::fs::read_dir(docs().join("results").join(sweep)).unwrap() {
            let dir = entry.unwrap().path();
            let Ok(config) = std::fs::read_to_string(dir.join("config.toml")) else {
                continue;
            };
            if !(config.contains("kind = \"cep_ppo_learned\"")
                || config.contains("kind = \"residual_ppo\""))
            {
                continue;
            }
            let what = dir.display().to_string();
            let log = tables::csv(
                &std::fs::read_to_string(dir.join(train::COLLISIONS_CSV))
                    .unwrap_or_else(|e| panic!("{what}: {e}")),
            );
            assert_eq!(log.header, train::COLLISION_COLUMNS, "{what}");
            let rows =
                train::metrics_rows(&std::fs::read_to_string(dir.join("metrics.csv")).unwrap());
            for (fit, row) in rows.iter().enumerate() {
                let logged = log.rows_where("fit", &fit.to_string()).len();
                assert_eq!(logged as f64, contact_steps(row), "{what} fit {fit}");
            }
            assert_eq!(
                log.rows.len() as f64,
                rows.iter().map(|r| contact_steps(r)).sum::<f64>(),
                "{what}: rows outside the fits"
            );
            for r in &log.rows {
                assert!(
                    log.cell(r, "gap_after").parse::<f64>().unwrap() < 0.0,
                    "{what}"
                );
            }
            runs += 1;
        }
    }
    assert_eq!(runs, 24, "6 CEP-PPO and 6 residual runs in each sweep");
}

/// A `[[sweep.score]]` scores a named metrics.csv column by each run's last fit, after the
/// report's own scores (which it leaves as they were); a column no run logs is refused naming
/// the key and the columns the runs have, and nothing is written.
#[test]
fn a_declared_score_is_the_named_columns_final_value_and_a_missing_one_is_named() {
    let committed = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../docs/results/arm_tuned_extended");
    let tmp = std::env::temp_dir().join(format!("cep-rl-declared-score-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    copy_dir(&committed, &tmp);
    let with_score = |column: &str| {
        let mut file: toml::Table =
            toml::from_str(&std::fs::read_to_string(committed.join("sweep.toml")).unwrap())
                .unwrap();
        let mut score = toml::Table::new();
        score.insert("column".into(), column.into());
        score.insert("better".into(), "lower".into());
        file["sweep"]
            .as_table_mut()
            .unwrap()
            .insert("score".into(), toml::Value::Array(vec![score.into()]));
        std::fs::write(tmp.join("sweep.toml"), toml::to_string(&file).unwrap()).unwrap();
    };

    with_score("mean_puck_target_distance");
    let md = train::report(&tmp).unwrap();
    assert!(md.contains("### final-fit `mean_puck_target_distance` (sweep.score)"));
    let csv = std::fs::read_to_string(tmp.join("statistics.csv")).unwrap();
    let before = std::fs::read_to_string(committed.join("statistics.csv")).unwrap();
    assert!(
        csv.starts_with(&before),
        "the report's own scores are unchanged"
    );
    let added: Vec<&str> = csv[before.len()..].lines().collect();
    assert!(!added.is_empty());
    assert!(
        added
            .iter()
            .all(|l| l.starts_with("final_mean_puck_target_distance,"))
    );
    // Each member's mean is the mean of its runs' last-fit values.
    let mut checked = 0;
    for entry in std::fs::read_dir(&tmp).unwrap() {
        let dir = entry.unwrap().path();
        let Ok(cfg) = std::fs::read_to_string(dir.join("config.toml")) else {
            continue;
        };
        let cfg: toml::Table = toml::from_str(&cfg).unwrap();
        let name = cfg["run"]["name"].as_str().unwrap();
        let finals: Vec<f64> = std::fs::read_dir(&tmp)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|d| {
                std::fs::read_to_string(d.join("config.toml")).is_ok_and(|c| {
                    toml::from_str::<toml::Table>(&c).unwrap()["run"]["name"].as_str() == Some(name)
                })
            })
            .map(|d| {
                train::MetricsTable::read(&d)
                    .unwrap()
                    .last("mean_puck_target_distance")
                    .unwrap()
            })
            .collect();
        let label = committed_label(&tmp, name);
        let row = added
            .iter()
            .find(|l| l.contains(",mean,") && l.contains(&format!("\"{label}\"")))
            .unwrap_or_else(|| panic!("no mean row for {label}"));
        let estimate: f64 = row.rsplit(',').nth(2).unwrap().parse().unwrap();
        let want = finals.iter().sum::<f64>() / finals.len() as f64;
        assert!(
            (estimate - want).abs() < 1e-12,
            "{label}: {estimate} vs {want}"
        );
        checked += 1;
    }
    assert!(checked >= 6, "{checked} runs checked");

    with_score("mean_puck_trget_distance");
    std::fs::remove_file(tmp.join("summary.md")).unwrap();
    let a_run = std::fs::read_dir(&tmp)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|d| d.join("summary.json").is_file())
        .unwrap();
    std::fs::remove_file(a_run.join("summary.json")).unwrap();
    let e = train::report(&tmp).unwrap_err().to_string();
    assert!(
        e.contains("sweep.score[0].column")
            && e.contains("`mean_puck_trget_distance`")
            && e.contains("mean_puck_target_distance"),
        "{e}"
    );
    assert!(!tmp.join("summary.md").exists(), "nothing written");
    assert!(
        !a_run.join("summary.json").exists(),
        "no run's summary written"
    );
    std::fs::remove_dir_all(&tmp).unwrap();
}

/// The label sweep.toml gives member `name`.
fn committed_label(dir: &std::path::Path, name: &str) -> String {
    let file: toml::Table =
        toml::from_str(&std::fs::read_to_string(dir.join("sweep.toml")).unwrap()).unwrap();
    file["member"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"].as_str() == Some(name))
        .unwrap()["label"]
        .as_str()
        .unwrap()
        .to_string()
}
