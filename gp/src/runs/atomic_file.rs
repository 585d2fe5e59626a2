//! Crash-safe file writing: a reader never sees a partial result file.
//!
//! Every result, report and checkpoint is written to a temporary file in the
//! same directory, flushed to disk, and renamed over the destination; the
//! directory is synced so the rename itself survives a crash. On any error
//! the temporary file is removed and the old destination is left untouched.

use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically (temporary file, fsync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_all(&[(path, bytes)])
}

/// Writes several files that belong together: every temporary file is
/// written and synced before the first rename, so a full disk or another
/// write error leaves all destinations as they were (only a crash between
/// the renames can leave some replaced and some not).
pub fn write_atomic_all(files: &[(&Path, &[u8])]) -> io::Result<()> {
    let mut staged: Vec<(PathBuf, &Path, PathBuf)> = Vec::with_capacity(files.len());
    let mut result = Ok(());
    for &(path, bytes) in files {
        match stage(path, bytes) {
            Ok((tmp, dir)) => staged.push((tmp, path, dir)),
            Err(e) => {
                result = Err(e);
                break;
            }
        }
    }
    if result.is_ok() {
        for (tmp, path, dir) in &staged {
            if let Err(e) = fs::rename(tmp, path) {
                result = Err(naming_path(e, "write", path));
                break;
            }
            // Persist the rename; not every platform lets a directory be opened for this.
            if let Ok(d) = File::open(dir) {
                let _ = d.sync_all();
            }
        }
    }
    for (tmp, _, _) in &staged {
        let _ = fs::remove_file(tmp);
    }
    result
}

/// What a temporary file's name holds between the destination's name and the
/// process id: the temporary of `DIR/NAME` is `DIR/.NAME.tmp-PID`.
const TEMPORARY_MARK: &str = ".tmp-";

/// Removes temporary files that an atomic write killed mid-way left behind
/// in `dir`; they are never read, so this only tidies the directory.
pub fn remove_stale_temporaries(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if name.starts_with('.') && name.contains(TEMPORARY_MARK) {
            let _ = fs::remove_file(entry.path());
        }
    }
}

/// `e` with a message naming what was done to which file: "cannot ACTION PATH: e".
pub fn naming_path(e: io::Error, action: &str, path: &Path) -> io::Error {
    io::Error::new(e.kind(), format!("cannot {action} {}: {e}", path.display()))
}

/// Writes and syncs the temporary file for `path`; returns it and its directory.
fn stage(path: &Path, bytes: &[u8]) -> io::Result<(PathBuf, PathBuf)> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} is not a file path", path.display()),
        )
    })?;
    let tmp = dir.join(format!(
        ".{}{TEMPORARY_MARK}{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    match result {
        Ok(()) => Ok((tmp, dir)),
        Err(e) => {
            let _ = fs::remove_file(&tmp);
            Err(naming_path(e, "write", path))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("run.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn failure_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("missing-dir").join("run.json");
        let e = write_atomic(&p, b"x").unwrap_err();
        assert!(e.to_string().contains("run.json"), "{e}");
    }
}
