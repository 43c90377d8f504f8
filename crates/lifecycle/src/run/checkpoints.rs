//! A run's checkpoints: the files, the newest one a learner reads back intact, pruning.

use std::fs;
use std::path::{Path, PathBuf};

use rl::Learner;

use crate::error::{TrainError, io};

/// The `.ckpt` files of a checkpoint folder, oldest first (names sort by fit).
fn checkpoint_files(ckpt_dir: &Path) -> Result<Vec<PathBuf>, TrainError> {
    let mut files: Vec<PathBuf> = fs::read_dir(ckpt_dir)
        .map_err(io(ckpt_dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ckpt"))
        .collect();
    files.sort();
    Ok(files)
}

/// The newest checkpoint of a run directory, if any.
pub fn latest_checkpoint(dir: &Path) -> Result<Option<PathBuf>, TrainError> {
    Ok(checkpoint_files(&dir.join("checkpoints"))?.pop())
}

/// The newest checkpoint of a run directory that reads back intact, with its path. A newer one
/// that does not (truncated or garbled: its checksum fails) is skipped with a warning naming
/// it. `Ok(None)` when the run has no checkpoint at all; an error naming every file when none
/// is intact.
pub fn newest_intact_checkpoint(
    dir: &Path,
) -> Result<Option<(PathBuf, rl::Checkpoint)>, TrainError> {
    newest_read(dir, rl::Checkpoint::from_bytes)
}

/// Restores `learner` from the newest checkpoint of `dir` that it reads back intact, and
/// returns the fits it had done, skipping newer ones as [`newest_intact_checkpoint`] does.
pub(crate) fn restore_newest(
    dir: &Path,
    learner: &mut dyn Learner,
) -> Result<Option<usize>, TrainError> {
    Ok(newest_read(dir, |bytes| learner.restore_state(rl::unseal(bytes)?))?.map(|(_, fits)| fits))
}

/// The newest checkpoint of `dir` that `read` accepts, and what it made of it; each newer one it
/// refuses is skipped with a warning.
fn newest_read<T>(
    dir: &Path,
    mut read: impl FnMut(&[u8]) -> Result<T, rl::RlError>,
) -> Result<Option<(PathBuf, T)>, TrainError> {
    let ckpt_dir = dir.join("checkpoints");
    let files = checkpoint_files(&ckpt_dir)?;
    let mut broken = Vec::new();
    for path in files.iter().rev() {
        let bytes = fs::read(path).map_err(io(path))?;
        match read(&bytes) {
            Ok(value) => return Ok(Some((path.clone(), value))),
            Err(e) => {
                eprintln!(
                    "warning: {}: {e}; falling back to an older checkpoint",
                    path.display()
                );
                broken.push(format!("{}: {e}", path.display()));
            }
        }
    }
    if broken.is_empty() {
        Ok(None)
    } else {
        Err(TrainError::Build(format!(
            "no intact checkpoint in {}: {}",
            ckpt_dir.display(),
            broken.join("; ")
        )))
    }
}

/// Keeps the newest `keep` checkpoints (names sort by fit).
pub(crate) fn prune(dir: &Path, keep: usize) -> Result<(), TrainError> {
    let files = checkpoint_files(dir)?;
    let excess = files.len().saturating_sub(keep);
    for f in &files[..excess] {
        fs::remove_file(f).map_err(io(f))?;
    }
    Ok(())
}
