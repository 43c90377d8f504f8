//! The run programs' subcommands: `train run`, `train sweep`, `train plan`, `train job`,
//! `train report` and `train eval`, each a thin call into the run and sweep libraries.

use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;

use rl::FitMetrics;

use super::{
    ConfigArgs, bad_input, failed, fit_line, lines_only, load, profile_flag, progress_bar,
};
use crate::EXIT_INTERRUPTED;
use crate::{
    Job, RunConfig, Sweep, TrainError, resolve_config_path, resume, run, run_sweep, timestamp,
};

/// What `train eval` writes beside its line of metrics.
pub(super) struct EvalOutputs<'a> {
    /// `--render OUT_PNG`: the first episode from above.
    pub render: Option<&'a Path>,
    /// `--rerun FILE.rrd`: the evaluated episodes for the rerun viewer.
    pub rerun: Option<&'a Path>,
}

/// `train eval RUN_DIR [--render OUT_PNG] [--rerun FILE.rrd]`.
pub(super) fn eval(run_dir: &Path, episodes: usize, outputs: &EvalOutputs<'_>) -> ExitCode {
    #[cfg(not(feature = "viewer"))]
    if outputs.rerun.is_some() {
        return super::no_viewer("--rerun");
    }
    let print = |what: &str, m: &rl::EvalMetrics| {
        println!(
            "{}: {what}{} episode(s), return {:.1}, collisions/episode {:.2}, final distance {:.3} m",
            run_dir.display(),
            m.episodes,
            m.episodic_return,
            m.collisions_per_episode,
            m.final_distance
        );
    };
    match crate::record_evaluation(run_dir, episodes) {
        Ok(m) => print("", &m),
        Err(e) => return failed(&e),
    }
    if let Some(out) = outputs.render {
        match crate::render_episode(run_dir, out) {
            Ok(m) => {
                print("rendered ", &m);
                eprintln!("picture: {}", out.display());
            }
            Err(e) => return failed(&e),
        }
    }
    #[cfg(feature = "viewer")]
    if let Some(out) = outputs.rerun {
        match crate::viewer::record_eval(run_dir, episodes, out) {
            Ok(r) => eprintln!(
                "recording: {} ({} episode(s), {} steps); open it with `rerun {}` \
                 (pip install rerun-sdk=={})",
                r.path.display(),
                r.episodes.len(),
                r.steps,
                r.path.display(),
                crate::RERUN_VERSION
            ),
            Err(e) => return failed(&e),
        }
    }
    ExitCode::SUCCESS
}

/// What a sweep command starts from.
pub(super) enum SweepFrom<'a> {
    /// `--config SWEEP`.
    Config(&'a Path),
    /// `--resume SWEEP_DIR`.
    Dir(&'a Path),
}

/// `train --config SWEEP` (every member × seed, then the report) or `train --resume SWEEP_DIR`.
pub(super) fn sweep(cli: &ConfigArgs, from: SweepFrom<'_>, stop: &AtomicBool) -> ExitCode {
    let (sweep, resumed) = match from {
        SweepFrom::Config(path) => {
            if cli.seed.is_some() {
                return bad_input(format!(
                    "--seed: a sweep runs the seeds in its `sweep.seeds`; edit them in {}",
                    path.display()
                ));
            }
            match Sweep::load(path, &cli.set, cli.out.as_deref()) {
                Ok(s) => (s, None),
                Err(e) => {
                    return bad_input(format!("invalid sweep {}: {e}", path.display()));
                }
            }
        }
        SweepFrom::Dir(dir) => match crate::open_sweep(dir) {
            Ok((s, stamp)) => (s, Some((dir, stamp))),
            Err(e) => return failed(&e),
        },
    };
    eprintln!(
        "sweep {}: {} runs ({} members × {} seeds), {} at a time",
        sweep.file.sweep.name,
        sweep.jobs.len(),
        sweep.file.members.len(),
        sweep.file.sweep.seeds.len(),
        sweep.workers()
    );
    let quiet = lines_only(cli.quiet);
    let bar = progress_bar(quiet, sweep.total_fits(), "fits", None);
    let on_fit = |job: &Job, m: &FitMetrics| {
        let line = format!(
            "{} seed {} {}",
            job.cfg.run.name,
            job.cfg.run.seed,
            fit_line(m)
        );
        if quiet {
            println!("{line}");
        } else {
            bar.inc(1);
            bar.set_message(format!(
                "| {} seed {}: steps {} return {:.1} collisions {:.2}",
                job.cfg.run.name,
                job.cfg.run.seed,
                m.env_steps,
                m.episodic_return,
                m.collisions_per_episode
            ));
        }
    };
    let result = match &resumed {
        Some((dir, stamp)) => crate::resume_sweep(&sweep, dir, stamp, &on_fit, stop),
        None => run_sweep(&sweep, &timestamp(), &on_fit, stop),
    };
    bar.finish_and_clear();
    match result {
        Ok(dir) => {
            eprintln!(
                "sweep directory: {0} ({1})",
                dir.display(),
                crate::REPORT_FILES.join(", ")
            );
            ExitCode::SUCCESS
        }
        Err(TrainError::SweepInterrupted {
            dir,
            unfinished,
            not_started,
        }) => {
            eprintln!(
                "sweep {} interrupted: {} run(s) checkpointed, {not_started} not started",
                dir.display(),
                unfinished.len()
            );
            eprintln!(
                "resume the whole sweep with: cargo run {}-p train -- --resume {}",
                profile_flag(),
                dir.display()
            );
            for run in unfinished {
                eprintln!(
                    "  (or one run: cargo run {}-p train -- --resume {})",
                    profile_flag(),
                    run.display()
                );
            }
            ExitCode::from(EXIT_INTERRUPTED)
        }
        Err(e) => failed(&e),
    }
}

/// `train plan`: the sweep directory of a job array.
pub(super) fn plan(config: &str, set: &[String], out: Option<&Path>) -> ExitCode {
    let path = resolve_config_path(config, Path::new("configs"));
    let sweep = match Sweep::load(&path, set, out) {
        Ok(s) => s,
        Err(e) => {
            return bad_input(format!("invalid sweep {}: {e}", path.display()));
        }
    };
    match crate::plan_sweep(&sweep, &timestamp()) {
        Ok(dir) => {
            println!("{}", dir.display());
            eprintln!(
                "planned {n} jobs ({m} members × {s} seeds) in {d}: jobs.tsv, jobs/, sbatch.sh\n\
                 submit with: sbatch {d}/sbatch.sh\nthen: cargo run {p}-p train -- report {d}",
                p = profile_flag(),
                n = sweep.jobs.len(),
                m = sweep.file.members.len(),
                s = sweep.file.sweep.seeds.len(),
                d = dir.display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => failed(&e),
    }
}

/// `train job`: one array task.
pub(super) fn job(dir: &Path, index: usize, stop: &AtomicBool) -> ExitCode {
    // One line per fit: a task's output goes to its Slurm log file, not a terminal.
    let on_fit = |m: &FitMetrics| println!("job {index} {}", fit_line(m));
    match crate::run_job(dir, index, &on_fit, stop) {
        Ok(crate::JobOutcome::AlreadyFinished(run)) => {
            eprintln!("job {index}: {} had finished; nothing to do", run.display());
            ExitCode::SUCCESS
        }
        Ok(crate::JobOutcome::Finished(run)) => {
            eprintln!("job {index}: finished {}", run.display());
            ExitCode::SUCCESS
        }
        Err(TrainError::Interrupted { dir, .. }) => {
            eprintln!(
                "job {index}: stopped with a checkpoint in {}; run the job again to resume",
                dir.display()
            );
            ExitCode::from(EXIT_INTERRUPTED)
        }
        Err(e) => failed(&e),
    }
}

/// `train report SWEEP_DIR`.
pub(super) fn report(sweep_dir: &Path) -> ExitCode {
    match crate::report(sweep_dir) {
        Ok(md) => {
            println!("{md}");
            eprintln!(
                "wrote {0}/{{{1}}}",
                sweep_dir.display(),
                crate::REPORT_FILES.join(",")
            );
            ExitCode::SUCCESS
        }
        Err(e) => failed(&e),
    }
}

/// `train run --config RUN_CONFIG` or `train run --resume RUN_DIR`.
pub(super) fn run_one(cli: &ConfigArgs, stop: &AtomicBool) -> ExitCode {
    // The config is parsed once: a new run's here, a resumed run's by `resume` itself.
    if let (Some(dir), Some(fits)) = (&cli.resume, cli.fits)
        && let Err(e) = lifecycle::extend(dir, fits)
    {
        return failed(&e);
    }
    let (fits, label, new_run) = match (&cli.resume, &cli.config) {
        // Read for the label only: `resume` resolves the run (its envs, prior and learner) once.
        (Some(dir), _) => match RunConfig::read(&dir.join("config.toml"), &[]) {
            Ok(c) => (c.run.fits, format!("resuming {}", dir.display()), None),
            Err(e) => {
                return bad_input(format!("{}: {e}", dir.display()));
            }
        },
        (None, Some(arg)) => match load(cli, arg) {
            Ok((_, c)) => (
                c.run.fits,
                format!("{}: {}, seed {}", c.run.name, c.method.kind(), c.run.seed),
                Some(c),
            ),
            Err(e) => {
                return bad_input(e);
            }
        },
        (None, None) => unreachable!("clap requires --config or --resume"),
    };
    let quiet = lines_only(cli.quiet);
    if quiet && !cli.quiet {
        eprintln!("{label}");
    }
    let bar = progress_bar(cli.quiet, fits, "fit", Some(label));
    let on_fit = |m: &FitMetrics| {
        let line = fit_line(m);
        if quiet {
            println!("{line}");
        } else {
            bar.set_position(m.fit as u64 + 1);
            bar.set_message(format!(
                "steps {} | {:.0} steps/s | return {:.1} | collisions {:.2}",
                m.env_steps, m.steps_per_second, m.episodic_return, m.collisions_per_episode
            ));
        }
    };
    let result = match (&cli.resume, new_run) {
        (_, Some(cfg)) => run(&cfg, &timestamp(), on_fit, stop),
        (Some(dir), None) => resume(dir, on_fit, stop).map(|_| dir.clone()),
        (None, None) => unreachable!("clap requires --config or --resume"),
    };
    bar.finish_and_clear();
    match result {
        Ok(dir) => {
            eprintln!("run directory: {}", dir.display());
            ExitCode::SUCCESS
        }
        Err(TrainError::Interrupted { dir, fit }) => {
            eprintln!(
                "interrupted after fit {fit}, checkpoint written; resume with: cargo run {}-p train -- --resume {}",
                profile_flag(),
                dir.display()
            );
            ExitCode::from(EXIT_INTERRUPTED)
        }
        Err(e) => failed(&e),
    }
}
