//! Running a sweep's jobs: a new sweep, or the rest of an interrupted one.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rl::FitMetrics;

use super::report::report;
use super::{Job, Sweep};
use lifecycle::TrainError;
use lifecycle::{resume, run, write_atomic};

/// Runs every job of `sweep` into `<out_dir>/<name>__<stamp>/`, each into its own run
/// directory there, then writes the report ([`report`]). `on_fit` sees each fit of each job.
/// When `stop` becomes true (Ctrl-C), running jobs end after their current fit with a
/// checkpoint, no new job starts, and the error lists the runs to resume.
pub fn run_sweep(
    sweep: &Sweep,
    stamp: &str,
    on_fit: &(dyn Fn(&Job, &FitMetrics) + Sync),
    stop: &AtomicBool,
) -> Result<PathBuf, TrainError> {
    let out = &sweep.file.sweep.out_dir;
    let dir = out.join(format!("{}__{stamp}", sweep.file.sweep.name));
    fs::create_dir_all(out).map_err(|source| TrainError::Io {
        path: out.clone(),
        source,
    })?;
    if dir.exists() {
        return Err(TrainError::Clash(dir));
    }
    fs::create_dir(&dir).map_err(|source| TrainError::Io {
        path: dir.clone(),
        source,
    })?;
    let text = toml::to_string_pretty(&sweep.file).expect("the sweep serialises");
    write_atomic(&dir.join("sweep.toml"), text.as_bytes())?;
    resume_sweep(sweep, &dir, stamp, on_fit, stop)
}

/// The sweep of a sweep directory and its time stamp, read back from its sweep.toml (which
/// names the member configs by path: open it from the folder the sweep was started in).
pub fn open_sweep(dir: &Path) -> Result<(Sweep, String), TrainError> {
    let path = dir.join("sweep.toml");
    let text = fs::read_to_string(&path).map_err(|source| TrainError::Io {
        path: path.clone(),
        source,
    })?;
    let stamp = sweep_stamp(dir)?;
    let sweep =
        Sweep::from_toml(&text, "sweep", Path::new("."), &[], Some(dir)).map_err(|source| {
            TrainError::Config {
                path: path.to_path_buf(),
                source,
            }
        })?;
    Ok((sweep, stamp))
}

/// The time stamp of a sweep directory `<sweep>__<time>`.
pub(crate) fn sweep_stamp(dir: &Path) -> Result<String, TrainError> {
    dir.file_name()
        .and_then(|n| n.to_str())
        .and_then(|n| n.rsplit_once("__"))
        .map(|(_, stamp)| stamp.to_string())
        .ok_or_else(|| {
            TrainError::Build(format!(
                "{} is not a sweep directory (<sweep>__<time>)",
                dir.display()
            ))
        })
}

/// One job of a sweep in its directory `dir`: a finished run (with summary.json) is kept, an
/// interrupted one resumes from its last checkpoint, a run never started starts. The local
/// runner and `train job` (a Slurm array task) both go through here, so they write the same
/// run directory for the same config and seed. A finished run without an evaluation.json is
/// evaluated on `eval_episodes` episodes (none for 0). Returns the run directory and whether the
/// run had finished before.
pub(crate) fn run_or_resume(
    cfg: &lifecycle::RunConfig,
    dir: &Path,
    stamp: &str,
    eval_episodes: usize,
    on_fit: &dyn Fn(&FitMetrics),
    stop: &AtomicBool,
) -> Result<(PathBuf, bool), TrainError> {
    let mut cfg = cfg.clone();
    cfg.run.out_dir = dir.to_path_buf();
    let run_dir = dir.join(format!("{}__seed{}__{stamp}", cfg.run.name, cfg.run.seed));
    let done = if run_dir.join("summary.json").is_file() {
        (run_dir, true)
    } else if run_dir.is_dir() {
        resume(&run_dir, on_fit, stop).map(|_| (run_dir, false))?
    } else {
        run(&cfg.resolve()?, stamp, on_fit, stop).map(|d| (d, false))?
    };
    if eval_episodes > 0 && lifecycle::read_evaluation(&done.0).is_none() {
        lifecycle::record_evaluation(&done.0, eval_episodes)?;
    }
    Ok(done)
}

/// Runs or continues every job of `sweep` (from [`open_sweep`], or a new one) in its directory
/// `dir`: finished runs (with summary.json) are kept, interrupted ones resume from their last
/// checkpoint, runs never started start; then the report is written. Stops on request like
/// [`run_sweep`].
pub fn resume_sweep(
    sweep: &Sweep,
    dir: &Path,
    stamp: &str,
    on_fit: &(dyn Fn(&Job, &FitMetrics) + Sync),
    stop: &AtomicBool,
) -> Result<PathBuf, TrainError> {
    let dir = dir.to_path_buf();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, Result<PathBuf, TrainError>)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..sweep.workers() {
            s.spawn(|| {
                loop {
                    if stop.load(Ordering::SeqCst) {
                        return;
                    }
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(job) = sweep.jobs.get(k) else { return };
                    let episodes = sweep.file.sweep.eval_episodes;
                    let r =
                        run_or_resume(&job.cfg, &dir, stamp, episodes, &|m| on_fit(job, m), stop)
                            .map(|(run_dir, _)| run_dir);
                    if let Err(e) = &r
                        && !matches!(e, TrainError::Interrupted { .. })
                    {
                        // A failed member stops the sweep; the others checkpoint and end.
                        stop.store(true, Ordering::SeqCst);
                    }
                    results.lock().expect("no worker panicked").push((k, r));
                }
            });
        }
    });
    let mut results = results.into_inner().expect("no worker panicked");
    results.sort_by_key(|r| r.0);
    let mut unfinished = Vec::new();
    let mut failure = None;
    for (_, r) in results {
        match r {
            Ok(_) => {}
            Err(TrainError::Interrupted { dir, .. }) => unfinished.push(dir),
            Err(e) => {
                failure.get_or_insert(e);
            }
        }
    }
    if let Some(e) = failure {
        return Err(e);
    }
    let started = next.load(Ordering::SeqCst).min(sweep.jobs.len());
    if !unfinished.is_empty() || started < sweep.jobs.len() {
        return Err(TrainError::SweepInterrupted {
            dir,
            unfinished,
            not_started: sweep.jobs.len() - started,
        });
    }
    report(&dir)?;
    Ok(dir)
}
