//! Sweeps as Slurm job arrays: `train plan` lays a sweep directory out with one resolved config
//! per job (member × seed), `jobs.tsv` and an sbatch script whose array task K runs
//! `train job SWEEP_DIR K`; `train report` reads the directory whatever ran its jobs.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use rl::FitMetrics;
use serde::{Deserialize, Serialize};

use super::Sweep;
use super::runner::{run_or_resume, sweep_stamp};
use lifecycle::TrainError;
use lifecycle::write_atomic;
use lifecycle::{ConfigError, RunConfig};

/// `[slurm]` of a sweep file: the resources each array task asks for (one run per task).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SlurmSection {
    /// `--cpus-per-task`: cores of one run, whose env and learner threads use two (default: 2).
    pub cpus_per_task: usize,
    /// `--mem` (default: "4G"; a PuckHit run peaks well under 1 GiB).
    pub mem: String,
    /// `--time`, the wall-clock limit of one task (default: "04:00:00"; a 2 M-step run takes
    /// 10–30 min on two cores). A task stopped at its limit resumes from its last checkpoint
    /// when run again (`--requeue`).
    pub time: String,
    /// `--partition`; empty for the cluster's default (default: "").
    pub partition: String,
    /// At most this many tasks at once (`--array=0-N%max`); 0 for no limit (default: 0).
    pub max_parallel: usize,
    /// More `#SBATCH` lines, verbatim without the prefix, e.g. `"--account=myproj"` (default:
    /// none).
    pub extra: Vec<String>,
    /// The `train` binary the tasks run; empty for the one that wrote the plan (default: "").
    pub train: String,
}

impl Default for SlurmSection {
    fn default() -> Self {
        Self {
            cpus_per_task: 2,
            mem: "4G".into(),
            time: "04:00:00".into(),
            partition: String::new(),
            max_parallel: 0,
            extra: Vec::new(),
            train: String::new(),
        }
    }
}

impl SlurmSection {
    /// Checks the values `plan` would otherwise write into a script that fails on the cluster,
    /// naming the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.cpus_per_task == 0 {
            return Err(ConfigError::new(
                "slurm.cpus_per_task",
                "0: must be at least 1 (a run's env and learner threads use two)",
            ));
        }
        if !self.train.is_empty() && !Path::new(&self.train).is_file() {
            return Err(ConfigError::new(
                "slurm.train",
                format!(
                    "`{}` is not a file: give the path of a built train binary (e.g. \
                     target/release/train), or leave it empty for the binary that plans",
                    self.train
                ),
            ));
        }
        Ok(())
    }
}

/// The resolved config of job `k` inside a planned sweep directory.
fn job_config(dir: &Path, k: usize) -> PathBuf {
    dir.join("jobs").join(format!("job_{k}.toml"))
}

/// Shell-quotes `s` for the sbatch script.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// Creates the sweep directory `<out_dir>/<name>__<stamp>/` for a Slurm job array: sweep.toml,
/// `jobs/job_<k>.toml` (member × seed, seed-major as the local runner orders them), `jobs.tsv`
/// (job, member, seed, run directory, config) and `sbatch.sh`, and the folder `slurm/` for the
/// tasks' output and error files. Nothing runs. Returns the directory.
pub fn plan_sweep(sweep: &Sweep, stamp: &str) -> Result<PathBuf, TrainError> {
    // (`Sweep::load` has checked `[slurm]`.)
    let slurm = &sweep.file.slurm;
    let out = &sweep.file.sweep.out_dir;
    let dir = out.join(format!("{}__{stamp}", sweep.file.sweep.name));
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| TrainError::Io { path, source }
    };
    fs::create_dir_all(out).map_err(io(out))?;
    if dir.exists() {
        return Err(TrainError::Clash(dir));
    }
    // Written in a sibling folder and renamed at the end: a failed plan leaves nothing behind.
    let tmp = out.join(format!(".{}__{stamp}.planning", sweep.file.sweep.name));
    let _ = fs::remove_dir_all(&tmp);
    let result = (|| {
        fs::create_dir_all(tmp.join("jobs")).map_err(io(&tmp))?;
        fs::create_dir_all(tmp.join("slurm")).map_err(io(&tmp))?;
        let text = toml::to_string_pretty(&sweep.file).expect("the sweep serialises");
        write_atomic(&tmp.join("sweep.toml"), text.as_bytes())?;
        let mut tsv = String::from("job\tmember\tseed\trun_dir\tconfig\n");
        for (k, job) in sweep.jobs.iter().enumerate() {
            let cfg = &job.cfg;
            write_atomic(&job_config(&tmp, k), cfg.to_toml().as_bytes())?;
            let _ = writeln!(
                tsv,
                "{k}\t{}\t{}\t{}__seed{}__{stamp}\tjobs/job_{k}.toml",
                cfg.run.name, cfg.run.seed, cfg.run.name, cfg.run.seed
            );
        }
        write_atomic(&tmp.join("jobs.tsv"), tsv.as_bytes())?;
        let train = if slurm.train.is_empty() {
            std::env::current_exe()
                .map_err(|e| TrainError::Build(format!("cannot find this binary: {e}")))?
                .display()
                .to_string()
        } else {
            slurm.train.clone()
        };
        let cwd = std::env::current_dir().map_err(io(Path::new(".")))?;
        write_atomic(
            &tmp.join("sbatch.sh"),
            sbatch(sweep, &dir, &cwd, &train).as_bytes(),
        )?;
        fs::rename(&tmp, &dir).map_err(io(&dir))
    })();
    if result.is_err() {
        let _ = fs::remove_dir_all(&tmp);
    }
    result.map(|()| dir)
}

/// The job-array script: task K runs `train job DIR K` from the folder the plan was made in (so
/// the run configs name `DIR` as the local runner would).
fn sbatch(sweep: &Sweep, dir: &Path, cwd: &Path, train: &str) -> String {
    let s = &sweep.file.slurm;
    let n = sweep.jobs.len();
    let logs = cwd.join(dir).join("slurm");
    let mut text = String::from("#!/bin/bash\n");
    let _ = writeln!(
        text,
        "# Job array of sweep `{}`: {n} runs ({} members × {} seeds), one per task.\n\
         # Submit with `sbatch {}`; then `train report {}` (any time: it lists what is missing).",
        sweep.file.sweep.name,
        sweep.file.members.len(),
        sweep.file.sweep.seeds.len(),
        dir.join("sbatch.sh").display(),
        dir.display()
    );
    let limit = if s.max_parallel > 0 {
        format!("%{}", s.max_parallel)
    } else {
        String::new()
    };
    let _ = writeln!(text, "#SBATCH --job-name={}", sweep.file.sweep.name);
    let _ = writeln!(text, "#SBATCH --array=0-{}{limit}", n.saturating_sub(1));
    let _ = writeln!(text, "#SBATCH --ntasks=1");
    let _ = writeln!(text, "#SBATCH --cpus-per-task={}", s.cpus_per_task);
    let _ = writeln!(text, "#SBATCH --mem={}", s.mem);
    let _ = writeln!(text, "#SBATCH --time={}", s.time);
    if !s.partition.is_empty() {
        let _ = writeln!(text, "#SBATCH --partition={}", s.partition);
    }
    let _ = writeln!(text, "#SBATCH --output={}/%A_%a.out", logs.display());
    let _ = writeln!(text, "#SBATCH --error={}/%A_%a.err", logs.display());
    // A requeued task appends to its files instead of truncating them (its earlier lines, e.g.
    // the checkpoint it stopped with, stay).
    let _ = writeln!(text, "#SBATCH --open-mode=append");
    // Requeued after preemption or a node failure; a task that finds its run finished exits.
    let _ = writeln!(text, "#SBATCH --requeue");
    // SIGTERM a minute before the time limit, to the batch shell (B:), which `exec` makes the
    // train process itself: the run checkpoints after its current fit.
    let _ = writeln!(text, "#SBATCH --signal=B:TERM@60");
    for line in &s.extra {
        let _ = writeln!(text, "#SBATCH {line}");
    }
    let _ = writeln!(text, "set -eu");
    let _ = writeln!(text, "cd {}", quote(&cwd.display().to_string()));
    let _ = writeln!(
        text,
        "exec {} job {} \"$SLURM_ARRAY_TASK_ID\"",
        quote(train),
        quote(&dir.display().to_string())
    );
    text
}

/// What `train job` found and did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum JobOutcome {
    /// The run had finished before: nothing was done.
    AlreadyFinished(PathBuf),
    /// The run ran (or resumed) to its end.
    Finished(PathBuf),
}

/// `sweep.eval_episodes` of the planned sweep in `dir` (its sweep.toml), 30 where it is not said.
fn eval_episodes(dir: &Path) -> usize {
    fs::read_to_string(dir.join("sweep.toml"))
        .ok()
        .and_then(|t| toml::from_str::<toml::Table>(&t).ok())
        .and_then(|t| t.get("sweep")?.get("eval_episodes")?.as_integer())
        .map_or(super::SweepSection::default().eval_episodes, |n| {
            n.max(0) as usize
        })
}

/// Runs job `k` of the planned sweep directory `dir` into its run directory exactly as the
/// local runner would, resuming from its checkpoint if an earlier attempt was stopped; a
/// finished run is left alone.
pub fn run_job(
    dir: &Path,
    k: usize,
    on_fit: &dyn Fn(&FitMetrics),
    stop: &AtomicBool,
) -> Result<JobOutcome, TrainError> {
    let path = job_config(dir, k);
    if !dir.join("jobs.tsv").is_file() {
        return Err(TrainError::Build(format!(
            "{}: not a planned sweep directory (no jobs.tsv; `train plan` makes one)",
            dir.display()
        )));
    }
    if !path.is_file() {
        let jobs = fs::read_dir(dir.join("jobs")).map_or(0, |d| d.count());
        return Err(TrainError::Build(format!(
            "{}: no job {k} (a planned sweep directory's jobs are 0..{}; `train plan` makes one)",
            dir.display(),
            jobs.saturating_sub(1)
        )));
    }
    // Read, not resolved: `train plan` resolved it, and the run resolves it once where it runs.
    let cfg = RunConfig::read(&path, &[]).map_err(|source| TrainError::Config {
        path: path.clone(),
        source,
    })?;
    let stamp = sweep_stamp(dir)?;
    let (run_dir, before) = run_or_resume(&cfg, dir, &stamp, eval_episodes(dir), on_fit, stop)?;
    Ok(if before {
        JobOutcome::AlreadyFinished(run_dir)
    } else {
        JobOutcome::Finished(run_dir)
    })
}
