//! Sweeps as job arrays: `train plan` lays the sweep out (one resolved config per job,
//! jobs.tsv, an sbatch script), `train job DIR K` runs job K exactly as the local runner would
//! (same run directory, bit for bit outside the timings), in any order, leaving finished runs
//! alone, and `train report` lists what is missing.

// Tests are exempt from the workspace's 120-line rule (clippy.toml).
#![allow(clippy::too_many_lines)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;

use train::{Sweep, plan_sweep, run_sweep};

const STAMP: &str = "20260101T000000Z";

fn sweep_in(root: &Path) -> Sweep {
    common::write_tiny_sweep(root);
    Sweep::load(&root.join("tiny_sweep.toml"), &[], Some(&root.join("out"))).unwrap()
}

fn train(args: &[&str], cwd: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_train"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

/// Every file of a run directory that does not record timings, by relative path; checkpoints
/// by name only (burn's records carry parameter ids that differ between processes; the
/// weights they hold show in the losses of metrics.csv, compared in full).
fn deterministic_files(run: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![run.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                stack.push(p);
            } else if !(name == "metrics.csv"
                || name == "summary.json"
                || name.starts_with("events.out.tfevents"))
            {
                let bytes = if name.ends_with(".ckpt") {
                    Vec::new()
                } else {
                    std::fs::read(&p).unwrap()
                };
                out.push((p.strip_prefix(run).unwrap().to_path_buf(), bytes));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn array_jobs_write_the_run_directories_of_the_local_runner() {
    let root = std::env::temp_dir().join(format!("cep-rl-array-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let sweep = sweep_in(&root);
    let dir = root.join("out").join(format!("tiny_sweep__{STAMP}"));

    // The local runner first; its directory is moved aside so the array gets the same path.
    let local = run_sweep(&sweep, STAMP, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(local, dir);
    let aside = root.join("local");
    std::fs::rename(&dir, &aside).unwrap();

    let planned = plan_sweep(&sweep, STAMP).unwrap();
    assert_eq!(planned, dir);
    let tsv = std::fs::read_to_string(dir.join("jobs.tsv")).unwrap();
    let lines: Vec<&str> = tsv.lines().collect();
    assert_eq!(lines[0], "job\tmember\tseed\trun_dir\tconfig");
    assert_eq!(lines.len(), 1 + sweep.jobs.len());
    assert_eq!(
        lines[1],
        format!("0\tcep\t4\tcep__seed4__{STAMP}\tjobs/job_0.toml")
    );
    let script = std::fs::read_to_string(dir.join("sbatch.sh")).unwrap();
    for line in [
        "#SBATCH --array=0-5",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --mem=4G",
        "#SBATCH --time=04:00:00",
        "#SBATCH --requeue",
        "%A_%a.out",
        "%A_%a.err",
        "job ",
        "\"$SLURM_ARRAY_TASK_ID\"",
    ] {
        assert!(script.contains(line), "sbatch.sh lacks `{line}`:\n{script}");
    }
    // Nothing has run yet; the report says so once a job has.
    assert!(!dir.join(format!("cep__seed4__{STAMP}")).exists());

    // A task preempted after its first fit (SIGTERM: the stop flag) leaves a checkpoint; the
    // requeued task resumes from it below.
    let preempted = train::run_job(&dir, 3, &|_| {}, &AtomicBool::new(true));
    assert!(
        matches!(preempted, Err(train::TrainError::Interrupted { .. })),
        "{preempted:?}"
    );
    let name = format!("cep__seed5__{STAMP}");
    assert_eq!(common::rows(&dir.join(&name)).len(), 1);
    assert!(!dir.join(&name).join("summary.json").exists());
    // A report in between lists it and leaves it resumable (no summary.json).
    let md = train::report(&dir).unwrap();
    assert!(md.contains("cep seed 5: unfinished, 1 of 2 fits"), "{md}");
    assert!(!dir.join(&name).join("summary.json").exists());
    // The tasks in another order than the local runner's, one of them twice.
    let d = dir.display().to_string();
    for k in [5, 2, 0, 3] {
        let out = train(&["job", &d, &k.to_string()], &root);
        assert!(
            out.status.success(),
            "job {k}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let md = train::report(&dir).unwrap();
    assert!(
        md.contains("2 of the sweep's runs are missing or unfinished"),
        "{md}"
    );
    assert!(
        md.contains("ppo seed 4: missing") && md.contains("ppo seed 5: missing"),
        "{md}"
    );
    for k in [1, 4] {
        let out = train(&["job", &d, &k.to_string()], &root);
        assert!(
            out.status.success(),
            "job {k}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let again = train(&["job", &d, "2"], &root);
    assert!(again.status.success());
    assert!(
        String::from_utf8_lossy(&again.stderr).contains("had finished; nothing to do"),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );

    for job in &sweep.jobs {
        let name = format!("{}__seed{}__{STAMP}", job.cfg.run.name, job.cfg.run.seed);
        let (a, b) = (dir.join(&name), aside.join(&name));
        assert_eq!(
            common::learning_rows(&a),
            common::learning_rows(&b),
            "{name}: metrics differ"
        );
        let (fa, fb) = (deterministic_files(&a), deterministic_files(&b));
        assert!(fa.iter().any(|(p, _)| p.ends_with("config.toml")));
        assert_eq!(
            fa.iter().map(|f| &f.0).collect::<Vec<_>>(),
            fb.iter().map(|f| &f.0).collect::<Vec<_>>(),
            "{name}: different files"
        );
        for ((p, x), (_, y)) in fa.iter().zip(&fb) {
            assert!(x == y, "{name}/{} differs", p.display());
        }
    }
    let md = train::report(&dir).unwrap();
    assert!(!md.contains("missing or unfinished"), "{md}");

    // A bad newest checkpoint costs that checkpoint, not the run: job 0's run, unfinished again
    // (no summary.json), with its last checkpoint garbled, resumes from the one before with a
    // warning that names the file, and ends with the uninterrupted run's numbers.
    let name = format!("cep__seed4__{STAMP}");
    let run = dir.join(&name);
    let ckpts = |run: &Path| {
        let mut v: Vec<PathBuf> = std::fs::read_dir(run.join("checkpoints"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        v.sort();
        v
    };
    let garble = |path: &Path| {
        let mut bytes = std::fs::read(path).unwrap();
        let mid = bytes.len() / 2;
        bytes[mid] ^= 0x55;
        std::fs::write(path, bytes).unwrap();
    };
    let files = ckpts(&run);
    assert_eq!(files.len(), 2, "{files:?}");
    garble(&files[1]);
    std::fs::remove_file(run.join("summary.json")).unwrap();
    let out = train(&["job", &d, "0"], &root);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("warning") && err.contains(&*files[1].file_name().unwrap().to_string_lossy()),
        "{err}"
    );
    assert_eq!(
        common::learning_rows(&run),
        common::learning_rows(&aside.join(&name))
    );
    // Killed hard before its first checkpoint (rows written, no checkpoint): it starts again
    // from fit 0 and ends the same, instead of failing for good.
    for f in ckpts(&run) {
        std::fs::remove_file(f).unwrap();
    }
    std::fs::remove_file(run.join("summary.json")).unwrap();
    let out = train(&["job", &d, "0"], &root);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("from fit 0"), "{err}");
    assert_eq!(
        common::learning_rows(&run),
        common::learning_rows(&aside.join(&name))
    );
    // Every checkpoint bad: an error that names them, exit 1.
    for f in ckpts(&run) {
        garble(&f);
    }
    std::fs::remove_file(run.join("summary.json")).unwrap();
    let out = train(&["job", &d, "0"], &root);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("no intact checkpoint") && err.contains("checksum"),
        "{err}"
    );
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn bad_plans_and_jobs_fail_cleanly() {
    let root = std::env::temp_dir().join(format!("cep-rl-array-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    common::write_tiny_sweep(&root);
    let text = std::fs::read_to_string(root.join("tiny_sweep.toml")).unwrap();
    std::fs::write(
        root.join("bad.toml"),
        format!("{text}\n[slurm]\ncpus = 4\n"),
    )
    .unwrap();
    let out = train(&["plan", "bad.toml", "--out", "out"], &root);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("slurm.cpus") && err.contains("cpus_per_task"),
        "{err}"
    );
    assert!(
        !root.join("out").exists(),
        "a failed plan wrote {}",
        root.join("out").display()
    );

    let out = train(&["plan", "tiny_sweep.toml", "--out", "out"], &root);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dir = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let out = train(&["job", &dir, "6"], &root);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no job 6") && err.contains("0..5"), "{err}");
    // A directory that is not a plan says so (not "no job 0 (jobs are 0..0)").
    let out = train(&["job", "nowhere", "0"], &root);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not a planned sweep directory"), "{err}");
    // Values the cluster would only reject later are config errors (exit 2), by key, and write
    // nothing.
    for (extra, key) in [
        ("[slurm]\ncpus_per_task = 0\n", "slurm.cpus_per_task"),
        ("[slurm]\ntrain = \"/no/such/train\"\n", "slurm.train"),
    ] {
        std::fs::write(root.join("bad.toml"), format!("{text}\n{extra}")).unwrap();
        let out = train(&["plan", "bad.toml", "--out", "out2"], &root);
        assert_eq!(out.status.code(), Some(2), "{key}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(key), "{err}");
        assert!(!root.join("out2").exists());
    }
    // A requeued task appends to its log files.
    let script = std::fs::read_to_string(root.join(&dir).join("sbatch.sh")).unwrap();
    assert!(script.contains("#SBATCH --open-mode=append"), "{script}");
    std::fs::remove_dir_all(&root).unwrap();
}
