//! The report's statistics section (rliable's protocol, [`lifecycle::stats`]): per member the mean
//! and IQM of four per-run scores (and of those the sweep file declares, `[[sweep.score]]`) with
//! 95 % stratified-bootstrap intervals, the probability of improvement between every pair of
//! members with its interval, performance profiles of the final return (`profiles.png`), all of
//! it also in `statistics.csv`.

use std::fmt::Write as _;
use std::path::Path;

use super::group::{Group, RunRows, column, contacts};
use crate::{Better, ColumnScore};
use lifecycle::TrainError;
use lifecycle::plot::profiles_png;
use lifecycle::stats::{self, Interval, RESAMPLES};
use lifecycle::write_atomic;

/// The columns of statistics.csv.
pub const STATISTICS_COLUMNS: [&str; 8] = [
    "score",
    "statistic",
    "member",
    "versus",
    "runs",
    "estimate",
    "ci_low",
    "ci_high",
];

/// A per-run score: its name, how it reads in tables, and whether higher is better.
pub(super) struct Score {
    name: String,
    label: String,
    higher_is_better: bool,
    /// Decimals in summary.md.
    digits: usize,
    /// What "better" reads as in summary.md.
    better: &'static str,
    of: Box<dyn Fn(&RunRows) -> f64>,
}

impl Score {
    fn new(name: &str, label: &str, higher_is_better: bool, of: fn(&RunRows) -> f64) -> Self {
        Self {
            name: name.into(),
            label: label.into(),
            higher_is_better,
            digits: if higher_is_better { 1 } else { 0 },
            better: if higher_is_better { "higher" } else { "fewer" },
            of: Box::new(of),
        }
    }
}

fn final_return_of(run: &RunRows) -> f64 {
    final_return(&run.rows)
}

fn last_quarter_of(run: &RunRows) -> f64 {
    last_quarter_return(&run.rows)
}

fn training_collisions_of(run: &RunRows) -> f64 {
    training_collisions(&run.rows)
}

/// The last checkpoint's deterministic return (evaluation.json), NaN where not evaluated.
fn deterministic_return(run: &RunRows) -> f64 {
    run.evaluation.unwrap_or(f64::NAN)
}

fn final_return(rows: &[Vec<f64>]) -> f64 {
    rows.last()
        .map_or(f64::NAN, |r| r[column("episodic_return")])
}

/// The mean return over the last quarter of the run's fits (at least one).
fn last_quarter_return(rows: &[Vec<f64>]) -> f64 {
    let k = rows.len().div_ceil(4).max(1).min(rows.len());
    let tail: Vec<f64> = rows[rows.len() - k..]
        .iter()
        .map(|r| r[column("episodic_return")])
        .collect();
    stats::mean(&tail)
}

fn training_collisions(rows: &[Vec<f64>]) -> f64 {
    rows.iter().map(|r| contacts(r)).sum()
}

/// The report's own scores, then the sweep file's `[[sweep.score]]` columns (each run's last
/// fit; NaN for a run without the column). A declared column that no run of the sweep has is
/// an error naming it and the columns the runs have.
pub(super) fn scores(groups: &[Group], declared: &[ColumnScore]) -> Result<Vec<Score>, TrainError> {
    let mut out = vec![
        Score::new("final_return", "final-fit return", true, final_return_of),
        Score::new(
            "last_quarter_return",
            "mean return over the last quarter of fits",
            true,
            last_quarter_of,
        ),
        Score::new(
            "training_collisions",
            "training collisions (table-contact steps over all training episodes)",
            false,
            training_collisions_of,
        ),
        Score::new(
            "deterministic_return",
            "deterministic return of the last checkpoint (evaluation.json)",
            true,
            deterministic_return,
        ),
    ];
    let runs = || groups.iter().flat_map(|g| &g.runs);
    for (i, d) in declared.iter().enumerate() {
        let fixed = lifecycle::CSV_COLUMNS.contains(&d.column.as_str());
        if !fixed && !runs().any(|r| r.last(&d.column).is_some()) {
            let mut named: Vec<&str> = runs()
                .flat_map(|r| r.named.iter().map(String::as_str))
                .collect();
            named.sort_unstable();
            named.dedup();
            return Err(TrainError::Build(format!(
                "sweep.score[{i}].column: no run of the sweep has a metrics.csv column `{}`; \
                 a fixed column ({}) or a named one its runs log ({}) is accepted",
                d.column,
                lifecycle::CSV_COLUMNS.join(", "),
                if named.is_empty() {
                    "none".to_string()
                } else {
                    named.join(", ")
                }
            )));
        }
        let col = d.column.clone();
        out.push(Score {
            name: format!("final_{}", d.column),
            label: format!("final-fit `{}` (sweep.score)", d.column),
            higher_is_better: d.better == Better::Higher,
            digits: 3,
            better: match d.better {
                Better::Higher => "higher",
                Better::Lower => "lower",
            },
            of: Box::new(move |r: &RunRows| r.last(&col).unwrap_or(f64::NAN)),
        });
    }
    Ok(out)
}

/// A CSV field as RFC 4180 writes it: quoted (with quotes doubled) where it holds a comma, a
/// quote or a line break, as member labels such as "CEP-PPO, 3 Obstacles" do.
fn csv_field(field: &str) -> std::borrow::Cow<'_, str> {
    if field.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", field.replace('"', "\"\"")).into()
    } else {
        field.into()
    }
}

fn csv_row(out: &mut String, fields: [&str; 5], ci: &Interval) {
    let [a, b, c, d, e] = fields.map(csv_field);
    let _ = writeln!(
        out,
        "{a},{b},{c},{d},{e},{:?},{:?},{:?}",
        ci.estimate, ci.low, ci.high
    );
}

/// n choose k.
fn binomial(n: usize, k: usize) -> u64 {
    (1..=k as u64).fold(1, |acc, i| acc * (n as u64 + 1 - i) / i)
}

/// Writes statistics.csv and profiles.png into `dir` and returns summary.md's section.
pub(super) fn statistics(
    dir: &Path,
    name: &str,
    groups: &[Group],
    scores: &[Score],
) -> Result<String, TrainError> {
    let mut md = String::new();
    let mut csv = STATISTICS_COLUMNS.join(",") + "\n";
    let n = groups.iter().map(|g| g.runs.len()).min().unwrap_or(0);
    let _ = writeln!(
        md,
        "\n## Statistics\n\nAgarwal et al. 2021 (rliable): per member, the mean and the \
         interquartile mean (IQM: the mean after cutting ⌊n/4⌋ runs from each end; with fewer \
         than 4 runs, the mean) of each score over its runs, with 95 % percentile intervals \
         from {RESAMPLES} bootstrap resamples of the runs (seeded; one task, so the stratified \
         bootstrap resamples runs); the probability of improvement P(X better than Y) between \
         members with its interval (both samples resampled); performance profiles of the \
         final-fit return in profiles.png. All of it is in statistics.csv. With {n} runs a \
         member the bootstrap sees only those {n} values: when every run of X beats every run \
         of Y, P = 1 and its interval is [1, 1], yet an exact permutation test of {n} against \
         {n} runs cannot go below p = {:.3} (one-sided); \"separated\" marks a P whose \
         interval excludes 0.5, a statement about these runs' bootstrap, not a test of \
         significance.\n",
        1.0 / binomial(2 * n, n) as f64,
    );
    for (si, score) in scores.iter().enumerate() {
        let samples: Vec<Vec<f64>> = groups
            .iter()
            .map(|g| g.runs.iter().map(|r| (score.of)(r)).collect())
            .collect();
        // A score no run has (no evaluation.json in the sweep) is left out.
        if samples.iter().flatten().all(|v| v.is_nan()) {
            continue;
        }
        let _ = writeln!(
            md,
            "### {}\n\n| member | runs | mean [95 % CI] | IQM [95 % CI] |\n|---|---|---|---|",
            score.label
        );
        let digits = score.digits;
        for (gi, (g, xs)) in groups.iter().zip(&samples).enumerate() {
            let seed = (si * 1000 + gi) as u64;
            let mean = stats::bootstrap(xs, stats::mean, RESAMPLES, seed);
            let iqm = stats::bootstrap(xs, stats::iqm, RESAMPLES, seed + 500);
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} |",
                g.label,
                xs.len(),
                mean.show(digits),
                iqm.show(digits)
            );
            let n = xs.len().to_string();
            csv_row(&mut csv, [&score.name, "mean", &g.label, "", &n], &mean);
            csv_row(&mut csv, [&score.name, "iqm", &g.label, "", &n], &iqm);
        }
        let better = score.better;
        let _ = writeln!(
            md,
            "\nP(X better than Y), better = {better}; 0.5 is a tie, and an interval that holds \
             0.5 does not separate the two:\n\n| X | Y | P(X better than Y) [95 % CI] |\n|---|---|---|"
        );
        for i in 0..groups.len() {
            for j in i + 1..groups.len() {
                let (x, y) = if score.higher_is_better {
                    (samples[i].clone(), samples[j].clone())
                } else {
                    let neg = |v: &[f64]| v.iter().map(|c| -c).collect::<Vec<_>>();
                    (neg(&samples[i]), neg(&samples[j]))
                };
                let seed = (si * 1_000_000 + i * 1000 + j) as u64;
                let p = stats::bootstrap_improvement(&x, &y, RESAMPLES, seed);
                let separated = if p.low > 0.5 || p.high < 0.5 {
                    " (separated)"
                } else {
                    ""
                };
                let _ = writeln!(
                    md,
                    "| {} | {} | {}{separated} |",
                    groups[i].label,
                    groups[j].label,
                    p.show(2)
                );
                let n = format!("{}/{}", x.len(), y.len());
                csv_row(
                    &mut csv,
                    [
                        &score.name,
                        "probability_of_improvement",
                        &groups[i].label,
                        &groups[j].label,
                        &n,
                    ],
                    &p,
                );
            }
        }
        let _ = writeln!(md);
    }
    profiles(dir, name, groups)?;
    write_atomic(&dir.join("statistics.csv"), csv.as_bytes())?;
    Ok(md)
}

/// profiles.png: the performance profiles of the final-fit return, over the range every run's
/// score spans.
fn profiles(dir: &Path, name: &str, groups: &[Group]) -> Result<(), TrainError> {
    let finals: Vec<Vec<f64>> = groups
        .iter()
        .map(|g| g.runs.iter().map(|r| final_return(&r.rows)).collect())
        .collect();
    let all: Vec<f64> = finals
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let range = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    // No run with a finite final return yet (no fits): an empty axis.
    let (lo, hi) = if range.0 > range.1 { (0.0, 1.0) } else { range };
    let pad = 0.02 * (hi - lo).max(1.0);
    let thresholds: Vec<f64> = (0..=200)
        .map(|k| (lo - pad) + (hi - lo + 2.0 * pad) * k as f64 / 200.0)
        .collect();
    let profiles: Vec<(String, Vec<f64>)> = groups
        .iter()
        .zip(&finals)
        .map(|(g, xs)| (g.label.clone(), stats::performance_profile(xs, &thresholds)))
        .collect();
    profiles_png(
        &dir.join("profiles.png"),
        &format!("{name}: performance profiles of the final-fit return"),
        "final-fit return threshold τ",
        &thresholds,
        &profiles,
    )?;
    Ok(())
}
