//! Advisory file locks between the processes that share one experiment
//! directory (the tasks of a job array, often on several machines).
//!
//! A lock is an exclusive `flock` on a file of the experiment's `.locks/`
//! folder, held as long as the [`Lock`] lives; the system releases it when
//! the process ends in any way, so a killed task never leaves a run locked.
//! The lock files themselves stay (empty) and mean nothing when unlocked.
//! Linux's NFS client carries these locks to the server, so they hold across
//! the machines of a cluster sharing the directory; a file system mounted
//! without lock support is an error that says so.

use std::fs::{File, OpenOptions, TryLockError};
use std::io;
use std::path::{Path, PathBuf};

use crate::runs::atomic_file::naming_path;

/// The folder of an experiment directory that holds its lock files.
pub const LOCKS_DIR: &str = ".locks";

/// An exclusive lock, released when dropped.
#[derive(Debug)]
pub struct Lock {
    _file: File,
}

/// The lock file `NAME.lock` in `root`'s lock folder (created if needed).
fn lock_file(root: &Path, name: &str) -> io::Result<(File, PathBuf)> {
    let dir = root.join(LOCKS_DIR);
    std::fs::create_dir_all(&dir).map_err(|e| naming_path(e, "create", &dir))?;
    let path = dir.join(format!("{name}.lock"));
    let file = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| naming_path(e, "open", &path))?;
    Ok((file, path))
}

fn lock_error(e: io::Error, path: &Path) -> io::Error {
    naming_path(
        io::Error::new(
            e.kind(),
            format!("{e} (the experiment directory must be on a file system with file locks)"),
        ),
        "lock",
        path,
    )
}

/// Waits for and takes the lock `name` of the experiment in `root`.
pub fn lock(root: &Path, name: &str) -> io::Result<Lock> {
    let (file, path) = lock_file(root, name)?;
    file.lock().map_err(|e| lock_error(e, &path))?;
    Ok(Lock { _file: file })
}

/// Takes the lock `name` if no other process holds it; `None` if one does.
pub fn try_lock(root: &Path, name: &str) -> io::Result<Option<Lock>> {
    let (file, path) = lock_file(root, name)?;
    match file.try_lock() {
        Ok(()) => Ok(Some(Lock { _file: file })),
        Err(TryLockError::WouldBlock) => Ok(None),
        Err(TryLockError::Error(e)) => Err(lock_error(e, &path)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_lock_is_refused_until_released() {
        let dir = tempfile::tempdir().unwrap();
        let held = try_lock(dir.path(), "NA02-r000").unwrap().expect("free");
        // A second open file description conflicts, even in the same process.
        assert!(try_lock(dir.path(), "NA02-r000").unwrap().is_none());
        assert!(try_lock(dir.path(), "NA02-r001").unwrap().is_some());
        drop(held);
        assert!(try_lock(dir.path(), "NA02-r000").unwrap().is_some());
        let _blocking = lock(dir.path(), "experiment").unwrap();
        assert!(dir.path().join(LOCKS_DIR).join("experiment.lock").exists());
    }
}
