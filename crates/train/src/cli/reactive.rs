//! The reactive benchmark's subcommands: `train reactive` and `train calibrate`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[cfg(feature = "viewer")]
use super::failed;
use super::{ConfigArgs, bad_input, lines_only, progress_bar};
use crate::timestamp;

/// `train --config reactive_3d.toml`: the reactive-motion benchmark, and with `--rerun DIR`
/// its recordings.
pub(super) fn reactive(cli: &ConfigArgs, path: &Path, recordings: Option<&Path>) -> ExitCode {
    use ::reactive::benchmark::bench::{Bench, run_bench};
    #[cfg(not(feature = "viewer"))]
    if recordings.is_some() {
        return super::no_viewer("--rerun");
    }
    if cli.seed.is_some() {
        return bad_input("--seed: set the benchmark's seed with --set reactive.seed=K");
    }
    let bench = match Bench::load(path, &cli.set, cli.out.as_deref()) {
        Ok(b) => b,
        Err(e) => {
            return bad_input(format!("invalid benchmark {}: {e}", path.display()));
        }
    };
    let r = &bench.cfg.reactive;
    let total = r.methods.len() * bench.environments.len() * r.starts;
    eprintln!(
        "reactive benchmark {}: {} methods × {} environments × {} starts, {} s at {} Hz each",
        r.name,
        r.methods.len(),
        bench.environments.len(),
        r.starts,
        r.duration_s,
        r.rate_hz
    );
    let bar = progress_bar(cli.quiet, total, "episodes", None);
    let quiet = lines_only(cli.quiet);
    let on_episode = |ep: &::reactive::benchmark::scene::EpisodeOutcome| {
        let line = format!(
            "{} {} start {}: success {} collided {} error {:.3} m decision {:.0} µs",
            ep.method.key(),
            bench.environments[ep.environment].name,
            ep.start,
            ep.success,
            ep.collided,
            ep.position_error,
            ep.decision_seconds * 1e6
        );
        if quiet {
            println!("{line}");
        } else {
            bar.inc(1);
            bar.set_message(line);
        }
    };
    let result = run_bench(&bench, &timestamp(), &on_episode);
    bar.finish_and_clear();
    let ran = result.is_ok();
    let code = report_run_dir(
        result,
        "results.md",
        "results.md, results.csv, failures.csv, episodes.csv, pictures/",
    );
    #[cfg(feature = "viewer")]
    if ran && let Some(dir) = recordings {
        return record(&bench, dir);
    }
    #[cfg(not(feature = "viewer"))]
    let _ = (ran, recordings);
    code
}

/// `train reactive --rerun DIR`: the benchmark's first start of each method × environment.
#[cfg(feature = "viewer")]
fn record(bench: &::reactive::benchmark::bench::Bench, dir: &Path) -> ExitCode {
    match crate::viewer::record_bench(bench, dir) {
        Ok(files) => {
            eprintln!(
                "recordings: {} file(s) in {}; open one with `rerun {}/<method>__<environment>.rrd` \
                 (pip install rerun-sdk=={})",
                files.len(),
                dir.display(),
                dir.display(),
                crate::RERUN_VERSION
            );
            ExitCode::SUCCESS
        }
        Err(e) => failed(&e),
    }
}

/// Prints a finished benchmark or calibration directory's `table` and where it is, or the
/// error (exit 1).
fn report_run_dir(
    result: Result<PathBuf, ::reactive::benchmark::bench::BenchError>,
    table: &str,
    contents: &str,
) -> ExitCode {
    match result {
        Ok(dir) => {
            match std::fs::read_to_string(dir.join(table)) {
                Ok(md) => println!("{md}"),
                Err(e) => eprintln!("warning: {e}"),
            }
            eprintln!("run directory: {} ({contents})", dir.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(crate::EXIT_FAILED)
        }
    }
}

/// `train --config reactive_calibration.toml`: the scenes' calibration on the baselines.
pub(super) fn calibrate(cli: &ConfigArgs, path: &Path) -> ExitCode {
    use ::reactive::benchmark::calibrate::{CALIBRATION_METHODS, Calibration};
    if cli.seed.is_some() {
        return bad_input("--seed: set the calibration's seed with --set calibration.seed=K");
    }
    let cal = match Calibration::load(path, &cli.set, cli.out.as_deref()) {
        Ok(c) => c,
        Err(e) => {
            return bad_input(format!("invalid calibration {}: {e}", path.display()));
        }
    };
    let members: usize = cal.candidates.iter().map(Vec::len).sum();
    let starts = cal.cfg.calibration.starts;
    eprintln!(
        "calibration {}: {members} candidate scenes × {} baselines × {starts} starts",
        cal.cfg.calibration.name,
        CALIBRATION_METHODS.len()
    );
    let bar = progress_bar(
        cli.quiet,
        members * CALIBRATION_METHODS.len() * starts,
        "episodes",
        None,
    );
    let result = cal.run_into(&timestamp(), &|| bar.inc(1));
    bar.finish_and_clear();
    report_run_dir(
        result,
        "calibration.md",
        "calibration.md, candidates.csv, scenes/",
    )
}
