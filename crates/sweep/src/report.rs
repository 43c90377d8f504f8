//! A sweep's report: figures and summary.md from its runs' metrics.csv.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use rl::Method;

use plotters::chart::SeriesLabelPosition;

use super::group::column;
use super::group::{Group, RunRows, contacts};
use super::{ColumnScore, SweepFile};
use lifecycle::TrainError;
use lifecycle::plot::{Curve, Reference, curves_png};
use lifecycle::{CSV_COLUMNS, cumulative_wall, metrics_rows, write_atomic, write_summary};

/// Mean and sample standard deviation (n − 1; 0 for one value).
fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, 0.0);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// What a report needs of a run's config.toml: its name, seed and method. Read alone, so that
/// runs of earlier versions (whose `[env]` keys changed) still report.
#[derive(Debug, serde::Deserialize)]
struct RunIdentity {
    run: RunIdentitySection,
    method: Method,
}

#[derive(Debug, serde::Deserialize)]
struct RunIdentitySection {
    name: String,
    seed: u64,
    #[serde(default)]
    fits: usize,
}

fn read_run(dir: &Path) -> Result<Option<(RunIdentity, RunRows)>, TrainError> {
    let (cfg_path, csv_path) = (dir.join("config.toml"), dir.join("metrics.csv"));
    if !cfg_path.is_file() || !csv_path.is_file() {
        return Ok(None);
    }
    let text = fs::read_to_string(&cfg_path).map_err(|source| TrainError::Io {
        path: cfg_path.clone(),
        source,
    })?;
    let cfg: RunIdentity = toml::from_str(&text)
        .map_err(|e| TrainError::Build(format!("{}: {e}", cfg_path.display())))?;
    let text = fs::read_to_string(&csv_path).map_err(|source| TrainError::Io {
        path: csv_path.clone(),
        source,
    })?;
    // Earlier versions wrote a prefix of today's columns; the ones they lack read as NaN. The
    // named scalars' columns follow the fixed ones.
    let header: Vec<&str> = text.lines().next().unwrap_or("").split(',').collect();
    let fixed = header
        .iter()
        .zip(CSV_COLUMNS)
        .take_while(|(a, b)| *a == b)
        .count();
    if fixed == 0 || (fixed < CSV_COLUMNS.len() && fixed < header.len()) {
        return Err(TrainError::Build(format!(
            "{}: the header is not this version's metrics.csv columns (or a prefix of them, or \
             them and named columns after them)",
            csv_path.display()
        )));
    }
    let rows = metrics_rows(&text)
        .into_iter()
        .enumerate()
        .map(|(i, mut row)| {
            if row.len() == header.len() {
                if fixed < CSV_COLUMNS.len() {
                    row.resize(CSV_COLUMNS.len(), f64::NAN);
                }
                Ok(row)
            } else {
                Err(TrainError::Build(format!(
                    "{}: row {} has {} values, expected {}",
                    csv_path.display(),
                    i + 1,
                    row.len(),
                    header.len()
                )))
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    let named = header[fixed..].iter().map(|c| c.to_string()).collect();
    let (seed, fits) = (cfg.run.seed, cfg.run.fits);
    let evaluation = lifecycle::read_evaluation(dir).map(|e| e.0);
    Ok(Some((
        cfg,
        RunRows {
            seed,
            rows,
            named,
            fits,
            evaluation,
        },
    )))
}

/// A sweep directory as the report reads it.
struct Read {
    name: String,
    groups: Vec<Group>,
    missing: Vec<String>,
    declared: Vec<ColumnScore>,
    /// The finished runs (name, seed, method, directory), whose summary.json it rewrites.
    finished: Vec<(String, u64, Method, PathBuf)>,
}

/// The sweep's name, its members with their runs, in sweep.toml's order (runs of other names
/// after them, by name), a line for each member × seed of its sweep.toml whose run is missing or
/// has fewer fits than its config asks for, its declared scores and its finished runs.
fn groups(dir: &Path) -> Result<Read, TrainError> {
    let sweep_path = dir.join("sweep.toml");
    let file: Option<SweepFile> = match fs::read_to_string(&sweep_path) {
        Ok(text) => Some(
            toml::from_str(&text)
                .map_err(|e| TrainError::Build(format!("{}: {e}", sweep_path.display())))?,
        ),
        Err(_) => None,
    };
    let mut entries: Vec<PathBuf> = fs::read_dir(dir)
        .map_err(|source| TrainError::Io {
            path: dir.to_path_buf(),
            source,
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    entries.sort();
    let mut by_name: BTreeMap<String, Group> = BTreeMap::new();
    let mut finished = Vec::new();
    for entry in entries {
        if let Some((cfg, rows)) = read_run(&entry)? {
            // Each finished run's summary.json is regenerated from its metrics.csv with the
            // rest. An unfinished one gets none: a summary marks a run finished, and its
            // sweep or array task would then not resume it.
            if rows.rows.len() >= rows.fits {
                finished.push((
                    cfg.run.name.clone(),
                    cfg.run.seed,
                    cfg.method,
                    entry.clone(),
                ));
            }
            by_name
                .entry(cfg.run.name.clone())
                .or_insert_with(|| Group {
                    label: cfg.run.name.clone(),
                    method: cfg.method,
                    runs: Vec::new(),
                })
                .runs
                .push(rows);
        }
    }
    let mut missing = Vec::new();
    if let Some(f) = &file {
        for seed in &f.sweep.seeds {
            for m in &f.members {
                let run = by_name
                    .get(&m.name)
                    .and_then(|g| g.runs.iter().find(|r| r.seed == *seed));
                match run {
                    None => missing.push(format!("{} seed {seed}: missing", m.name)),
                    Some(r) if r.rows.len() < r.fits => missing.push(format!(
                        "{} seed {seed}: unfinished, {} of {} fits",
                        m.name,
                        r.rows.len(),
                        r.fits
                    )),
                    Some(_) => {}
                }
            }
        }
    }
    let mut out = Vec::new();
    let name = match &file {
        Some(f) => {
            for m in &f.members {
                if let Some(mut g) = by_name.remove(&m.name) {
                    g.label = m.label.clone();
                    out.push(g);
                }
            }
            f.sweep.name.clone()
        }
        None => dir
            .file_name()
            .map_or("sweep".into(), |n| n.to_string_lossy().into_owned()),
    };
    out.extend(by_name.into_values());
    for g in &mut out {
        g.runs.sort_by_key(|r| r.seed);
    }
    if out.is_empty() {
        return Err(TrainError::Build(format!(
            "{} holds no run directories (config.toml + metrics.csv) to report",
            dir.display()
        )));
    }
    let declared = file.map(|f| f.sweep.score).unwrap_or_default();
    Ok(Read {
        name,
        groups: out,
        missing,
        declared,
        finished,
    })
}

/// A column's curve over the fits every seed of the group has reached.
fn curve(g: &Group, name: &str) -> Curve {
    let n = g.runs.iter().map(|r| r.rows.len()).min().unwrap_or(0);
    let (steps, col) = (column("env_steps"), column(name));
    let mut c = Curve {
        label: g.label.clone(),
        x: Vec::with_capacity(n),
        mean: Vec::with_capacity(n),
        std: Vec::with_capacity(n),
    };
    for i in 0..n {
        let v: Vec<f64> = g.runs.iter().map(|r| r.rows[i][col]).collect();
        let (m, s) = mean_std(&v);
        c.x.push(g.runs[0].rows[i][steps]);
        c.mean.push(m);
        c.std.push(s);
    }
    c
}

/// The prior's level of a column: its mean over every fit of every seed.
fn level(g: &Group, name: &str) -> f64 {
    let col = column(name);
    let v: Vec<f64> = g
        .runs
        .iter()
        .flat_map(|r| r.rows.iter().map(move |row| row[col]))
        .collect();
    mean_std(&v).0
}

/// What [`report`] writes into a sweep directory.
pub const REPORT_FILES: [&str; 6] = [
    "returns.png",
    "returns_zoom.png",
    "collisions.png",
    "profiles.png",
    "statistics.csv",
    "summary.md",
];

/// Writes returns.png, returns_zoom.png (the y axis fitted to the curves' last quarter),
/// collisions.png, profiles.png, statistics.csv and summary.md (with its statistics section,
/// [`lifecycle::stats`]) into the sweep directory `dir`, and each run's summary.json into
/// its run directory, from the metrics.csv of its runs (and the labels in its sweep.toml);
/// returns summary.md's text.
pub fn report(dir: &Path) -> Result<String, TrainError> {
    let Read {
        name,
        groups,
        missing,
        declared,
        finished,
    } = groups(dir)?;
    // A declared score is checked before anything is written.
    let scores = super::statistics::scores(&groups, &declared)?;
    for (run, seed, method, run_dir) in &finished {
        write_summary((run, *seed, *method), run_dir)?;
    }
    figures(dir, &name, &groups)?;
    let mut md = String::new();
    let seeds: Vec<String> = groups
        .iter()
        .flat_map(|g| g.runs.iter().map(|r| r.seed))
        .collect::<std::collections::BTreeSet<_>>()
        .iter()
        .map(u64::to_string)
        .collect();
    let _ = writeln!(md, "# Sweep `{name}`\n");
    let _ = writeln!(
        md,
        "{} members × seeds {{{}}}. \"Final\" is the last fit's training episodes, mean ± std \
         (n − 1) over seeds; training collisions count table contacts over every training \
         episode of every seed; the prior's row averages all its evaluation episodes. \
         Regenerate with `cargo run --release -p train -- report SWEEP_DIR`.\n",
        groups.len(),
        seeds.join(", "),
    );
    if !missing.is_empty() {
        let _ = writeln!(
            md,
            "**Incomplete: {} of the sweep's runs are missing or unfinished** (finish them with \
             `train job SWEEP_DIR K`, `sbatch SWEEP_DIR/sbatch.sh` or `train --resume \
             SWEEP_DIR`):\n",
            missing.len()
        );
        for line in &missing {
            let _ = writeln!(md, "- {line}");
        }
        let _ = writeln!(md);
    }
    member_table(&mut md, &groups);
    per_run_table(&mut md, &groups);
    named_table(&mut md, &groups);
    md.push_str(&super::statistics::statistics(
        dir, &name, &groups, &scores,
    )?);
    write_atomic(&dir.join("summary.md"), md.as_bytes())?;
    Ok(md)
}

/// returns.png, returns_zoom.png and collisions.png: the learners' curves, mean ± std over
/// seeds, with the prior's level as a reference line.
fn figures(dir: &Path, name: &str, groups: &[Group]) -> Result<(), TrainError> {
    let (learners, priors): (Vec<&Group>, Vec<&Group>) =
        groups.iter().partition(|g| g.method != Method::Prior);
    let prior = priors.first();
    // Returns rise and collisions fall as agents learn: each legend sits where the curves end
    // least often.
    for (file, title, y_label, col, legend, late) in [
        (
            "returns.png",
            "Episodic return",
            "return per episode",
            "episodic_return",
            SeriesLabelPosition::LowerRight,
            false,
        ),
        (
            "returns_zoom.png",
            "Episodic return, zoom on the last quarter",
            "return per episode (points outside on the frame)",
            "episodic_return",
            SeriesLabelPosition::LowerRight,
            true,
        ),
        (
            "collisions.png",
            "Table collisions",
            "table collisions per episode",
            "collisions_per_episode",
            SeriesLabelPosition::UpperRight,
            false,
        ),
    ] {
        let curves: Vec<Curve> = learners.iter().map(|g| curve(g, col)).collect();
        let reference = prior.map(|g| Reference {
            label: g.label.clone(),
            value: level(g, col),
        });
        let title = format!("{name}: {title} (mean ± std over seeds)");
        curves_png(
            &dir.join(file),
            &title,
            y_label,
            &curves,
            reference.as_ref(),
            legend,
            late,
        )?;
    }
    Ok(())
}

/// Whether every run of the sweep logs `name` (its last fit has a finite value): the columns
/// added after some published runs (the untouched return, the prior's fallbacks) and the ones
/// only some envs have (the success rate) appear only then.
fn every_run(groups: &[Group], name: &str) -> bool {
    groups.iter().flat_map(|g| &g.runs).all(|r| {
        r.rows
            .last()
            .and_then(|row| row.get(column(name)))
            .is_some_and(|v| v.is_finite())
    })
}

/// The member table's header: the untouched-return, success and fallback columns appear where
/// every run logs them (PuckHit's untouched puck; the reaching arm's success rate; the prior's
/// fallbacks since the discrete barrier).
fn member_header(md: &mut String, groups: &[Group]) -> (bool, bool, bool) {
    let with_untouched = every_run(groups, "untouched_return");
    let (with_success, with_fallbacks) = (
        every_run(groups, "success_rate"),
        every_run(groups, "prior_fallbacks"),
    );
    let _ = writeln!(
        md,
        "| member | method | seeds | fits | env steps | final return |{} final collisions / episode | final distance [m] |{} training collisions |{} wall time [s] | steps/s |",
        if with_untouched {
            " untouched return |"
        } else {
            ""
        },
        if with_success {
            " final success rate |"
        } else {
            ""
        },
        if with_fallbacks {
            " prior fallbacks |"
        } else {
            ""
        },
    );
    let _ = writeln!(
        md,
        "|---|---|---|---|---|---|{}---|---|---|{}{}---|---|",
        if with_untouched { "---|" } else { "" },
        if with_success { "---|" } else { "" },
        if with_fallbacks { "---|" } else { "" },
    );
    (with_untouched, with_success, with_fallbacks)
}

/// summary.md's member table: per member the seeds, fits, env steps, the final fit's mean ±
/// std over seeds (the prior's: of each seed's mean over its evaluation fits), the training
/// collisions, and where every run logs them the untouched return of the same episodes, the
/// success rate and the prior's fallbacks.
fn member_table(md: &mut String, groups: &[Group]) {
    let (with_untouched, with_success, with_fallbacks) = member_header(md, groups);
    let pm = |v: &[f64], digits: usize| {
        let (m, s) = mean_std(v);
        format!("{m:.digits$} ± {s:.digits$}")
    };
    for g in groups {
        let last = |name: &str| -> Vec<f64> {
            g.runs
                .iter()
                .filter_map(|r| r.rows.last().map(|row| row[column(name)]))
                .collect()
        };
        let is_prior = g.method == Method::Prior;
        let pick = |name: &str| {
            if is_prior {
                g.runs
                    .iter()
                    .map(|r| {
                        mean_std(
                            &r.rows
                                .iter()
                                .map(|row| row[column(name)])
                                .collect::<Vec<_>>(),
                        )
                        .0
                    })
                    .collect()
            } else {
                last(name)
            }
        };
        let fits: Vec<usize> = g.runs.iter().map(|r| r.rows.len()).collect();
        let (fmin, fmax) = (
            fits.iter().min().copied().unwrap_or(0),
            fits.iter().max().copied().unwrap_or(0),
        );
        let fits = if fmin == fmax {
            fmin.to_string()
        } else {
            format!("{fmin}–{fmax}")
        };
        let collisions: f64 = g
            .runs
            .iter()
            .flat_map(|r| r.rows.iter())
            .map(|row| contacts(row))
            .sum();
        let steps = last("env_steps");
        let walls: Vec<f64> = g
            .runs
            .iter()
            .map(|r| {
                let column = column("wall_seconds");
                cumulative_wall(&r.rows.iter().map(|row| row[column]).collect::<Vec<_>>())
            })
            .collect();
        let sps: Vec<f64> = steps.iter().zip(&walls).map(|(s, w)| s / w).collect();
        let untouched = if with_untouched {
            format!(" {} |", pm(&pick("untouched_return"), 1))
        } else {
            String::new()
        };
        let success = if with_success {
            format!(" {} |", pm(&pick("success_rate"), 2))
        } else {
            String::new()
        };
        // Fallbacks over every fit of every seed; a method without a prior has none to count.
        let fallbacks = match (with_fallbacks, g.method) {
            (false, _) => String::new(),
            (true, Method::Ppo) => " — |".into(),
            (true, _) => {
                let col = column("prior_fallbacks");
                let n: f64 = g
                    .runs
                    .iter()
                    .flat_map(|r| r.rows.iter())
                    .map(|row| row[col])
                    .sum();
                format!(" {n:.0} |")
            }
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.0} | {} |{untouched} {} | {} |{success} {:.0} |{fallbacks} {:.0} | {:.0} |",
            g.label,
            g.method.label(),
            g.runs.len(),
            fits,
            mean_std(&steps).0,
            pm(&pick("episodic_return"), 1),
            pm(&pick("collisions_per_episode"), 3),
            pm(&pick("final_distance"), 3),
            collisions.round(),
            mean_std(&walls).0,
            mean_std(&sps).0,
        );
    }
}

/// summary.md's per-run table: first, best and final return, where every run logs it the
/// untouched return of the final fit's episodes, collisions and fits with one.
fn per_run_table(md: &mut String, groups: &[Group]) {
    let with_untouched = every_run(groups, "untouched_return");
    let _ = writeln!(
        md,
        "\n## Per run\n\nReturns are the mean over each fit's training episodes (the prior's: \
         its evaluation episodes); \"best\" is the best fit, with its index;{} collisions count \
         table contacts over every training episode of the run.\n",
        if with_untouched {
            " the untouched return is the return of the final fit's own episodes had the task \
             been left as it started (PuckHit: the puck at rest, the table untouched);"
        } else {
            ""
        }
    );
    let _ = writeln!(
        md,
        "| member | seed | fits | first-fit return | best-fit return (fit) | final return |{} training collisions | fits with a collision |",
        if with_untouched {
            " final-fit untouched return |"
        } else {
            ""
        }
    );
    let _ = writeln!(
        md,
        "|---|---|---|---|---|---|{}---|---|",
        if with_untouched { "---|" } else { "" }
    );
    for g in groups {
        for r in &g.runs {
            let ret: Vec<f64> = r
                .rows
                .iter()
                .map(|row| row[column("episodic_return")])
                .collect();
            let (best_fit, best) = ret
                .iter()
                .copied()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((0, f64::NAN));
            let per_fit: Vec<f64> = r.rows.iter().map(|row| contacts(row)).collect();
            let untouched = match (with_untouched, r.rows.last()) {
                (true, Some(row)) => format!(" {:.1} |", row[column("untouched_return")]),
                _ => String::new(),
            };
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.1} | {:.1} ({}) | {:.1} |{untouched} {:.0} | {} |",
                g.label,
                r.seed,
                r.rows.len(),
                ret.first().copied().unwrap_or(f64::NAN),
                best,
                best_fit,
                ret.last().copied().unwrap_or(f64::NAN),
                per_fit.iter().sum::<f64>().round(),
                per_fit.iter().filter(|&&c| c > 0.0).count(),
            );
        }
    }
}

/// summary.md's table of named scalars (a task's per-step and per-episode metrics, a
/// learner's own scalars: the metrics.csv columns after the fixed ones), where any run logs
/// one: per member, each one's last-fit value, mean ± std over seeds (the prior's: of each
/// seed's mean over its fits), "—" where a run of the member lacks the column.
fn named_table(md: &mut String, groups: &[Group]) {
    let mut names: Vec<&str> = Vec::new();
    for r in groups.iter().flat_map(|g| &g.runs) {
        for n in &r.named {
            if !names.contains(&n.as_str()) {
                names.push(n);
            }
        }
    }
    if names.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "\n## Named scalars\n\nThe metrics.csv columns after the fixed ones (the task's \
         per-step and per-episode metrics, the learner's own scalars), by name: the final \
         fit's value, mean ± std (n − 1) over seeds (the prior's: of each seed's mean over its \
         fits); — where a run of the member does not log it.\n"
    );
    let _ = writeln!(md, "| member | {} |", names.join(" | "));
    let _ = writeln!(md, "|---|{}", "---|".repeat(names.len()));
    for g in groups {
        let cells: Vec<String> = names
            .iter()
            .map(|n| {
                let per_seed: Option<Vec<f64>> = g
                    .runs
                    .iter()
                    .map(|r| {
                        if g.method == Method::Prior {
                            r.values(n).map(|v| mean_std(&v).0)
                        } else {
                            r.last(n)
                        }
                    })
                    .collect();
                match per_seed {
                    Some(v) if !v.is_empty() => {
                        let (m, s) = mean_std(&v);
                        format!("{m:.3} ± {s:.3}")
                    }
                    _ => "—".into(),
                }
            })
            .collect();
        let _ = writeln!(md, "| {} | {} |", g.label, cells.join(" | "));
    }
}
