//! Files written whole or not at all.

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A file that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {source}")]
pub struct FileError {
    /// The file.
    pub path: PathBuf,
    /// The error.
    pub source: std::io::Error,
}

/// Writes `bytes` to `path` through a temporary sibling and a rename, so that a reader never sees
/// a half-written file (checkpoints, CSVs, tables).
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let tmp = path.with_extension("tmp");
    let err = |p: &Path| {
        let path = p.to_path_buf();
        move |source| FileError { path, source }
    };
    let written = File::create(&tmp)
        .and_then(|mut f| f.write_all(bytes).and_then(|()| f.sync_all()))
        .map_err(err(&tmp));
    if written.is_err() {
        // A full disk leaves no half-written temporary behind (and the old file as it was).
        let _ = fs::remove_file(&tmp);
    }
    written?;
    fs::rename(&tmp, path).map_err(err(path))
}
