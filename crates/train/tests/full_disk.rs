//! A full disk costs a run nothing it had: a run whose filesystem fills up (a 16 MiB tmpfs,
//! filled from the fit callback) stops with an error naming the file and the cause, keeps its
//! last checkpoint intact and leaves no half-written file, and once space is back `resume`
//! ends it with the uninterrupted run's numbers. Needs root (to mount the tmpfs); elsewhere it
//! prints why it is skipped.

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;

use train::{RunConfig, newest_intact_checkpoint, resume, run};

fn config(root: &Path, out: &Path) -> train::Resolved {
    common::write_tiny_sweep(root);
    RunConfig::load(
        &root.join("tiny_cep.toml"),
        &[
            "run.fits=6".into(),
            format!("run.out_dir={:?}", out.display().to_string()),
        ],
    )
    .unwrap()
}

/// Mounts a tmpfs of `mib` MiB at `dir`; `None` (with the reason) where that is not possible.
fn tmpfs(dir: &Path, mib: usize) -> Option<()> {
    let uid = Command::new("id").arg("-u").output().ok()?;
    if String::from_utf8_lossy(&uid.stdout).trim() != "0" {
        eprintln!("full_disk: skipped, mounting a tmpfs needs root");
        return None;
    }
    std::fs::create_dir_all(dir).ok()?;
    let size = format!("size={mib}m");
    let status = Command::new("mount")
        .args(["-t", "tmpfs", "-o", &size, "tmpfs"])
        .arg(dir)
        .status()
        .ok()?;
    if !status.success() {
        eprintln!("full_disk: skipped, `mount -t tmpfs` failed here ({status})");
        return None;
    }
    Some(())
}

/// Fills the filesystem of `dir` up to its last byte with `dir/filler`.
fn fill(dir: &Path) -> PathBuf {
    let path = dir.join("filler");
    let mut f = std::fs::File::create(&path).unwrap();
    let block = vec![0u8; 4096];
    while f.write_all(&block).is_ok() {}
    while f.write_all(&[0u8]).is_ok() {}
    let _ = f.flush();
    path
}

#[test]
fn a_full_disk_keeps_the_last_checkpoint_and_the_run_resumes() {
    let root = std::env::temp_dir().join(format!("cep-rl-full-disk-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let disk = root.join("disk");
    if tmpfs(&disk, 16).is_none() {
        return;
    }
    let stop = AtomicBool::new(false);
    // The uninterrupted run, on an ordinary disk.
    let whole = run(&config(&root, &root.join("whole")), "W", |_| {}, &stop).unwrap();

    let cfg = config(&root, &disk);
    let mut filler = None;
    let result = run(
        &cfg,
        "F",
        |m| {
            if m.fit == 2 {
                filler = Some(fill(&disk));
            }
        },
        &stop,
    );
    let err = result.unwrap_err().to_string();
    let dir = disk.join(format!("{}__seed{}__F", cfg.run.name, cfg.run.seed));
    let unmount = || {
        let _ = Command::new("umount").arg(&disk).status();
    };
    let outcome = std::panic::catch_unwind(|| {
        assert!(
            err.contains("No space left") && err.contains("fit_000003"),
            "{err}"
        );
        // The checkpoint before is intact, nothing half-written is left.
        let (path, ckpt) = newest_intact_checkpoint(&dir).unwrap().unwrap();
        assert_eq!(ckpt.fit, 2, "{}", path.display());
        let leftovers: Vec<_> = std::fs::read_dir(dir.join("checkpoints"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| !n.ends_with(".ckpt"))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
    });
    if let Err(p) = outcome {
        unmount();
        std::panic::resume_unwind(p);
    }
    // Space back: the run ends as the uninterrupted one did.
    std::fs::remove_file(filler.unwrap()).unwrap();
    let resumed = resume(&dir, |_| {}, &stop);
    let same = resumed
        .as_ref()
        .map(|_| common::learning_rows(&dir) == common::learning_rows(&whole));
    unmount();
    assert!(resumed.is_ok(), "{resumed:?}");
    assert_eq!(same.ok(), Some(true));
    std::fs::remove_dir_all(&root).unwrap();
}
