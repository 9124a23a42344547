//! The exclusive lock on an output folder, so that two runs never write frames into one folder.
//!
//! The lock is `flock(2)` on `FOLDER/.marionette.lock`, through the standard library's
//! `File::try_lock` (no extra crate, no `unsafe`). The kernel drops it when the process ends,
//! however it ends, so a run killed by SIGKILL never leaves the folder locked: the file may
//! remain, unlocked, and the next run takes it.

use std::io::{Read, Seek, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// The lock file's name inside the locked folder.
pub const LOCK_FILE_NAME: &str = ".marionette.lock";

/// An exclusive lock on a folder, held until dropped. The file holds the owner's pid, for the
/// error a second run gets.
#[derive(Debug)]
pub struct FolderLock {
    file: std::fs::File,
    path: PathBuf,
}

impl FolderLock {
    /// Takes the lock on `dir` (which must exist), or fails at once when another process holds
    /// it: "DIR is in use by another marionette run (pid N)".
    pub fn acquire(dir: &Path) -> std::io::Result<FolderLock> {
        FolderLock::acquire_named(dir, LOCK_FILE_NAME)
    }

    /// The same lock under another file name in `dir`: `batch` locks one part of a job's
    /// frames (`.marionette.00000-00100.lock`), so that the parts of one job, run by separate
    /// tasks, write into one folder side by side (docs/batch.md, "Sharding").
    pub fn acquire_named(dir: &Path, name: &str) -> std::io::Result<FolderLock> {
        let path = dir.join(name);
        // The holder removes the file when it is done. A run that opened the file just before
        // that removal could lock an unlinked file while a third run locks a new one; checking
        // that the locked file is still the one at `path` closes that window.
        for _ in 0..8 {
            let mut file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let mut owner = String::new();
                    let _ = file.read_to_string(&mut owner);
                    let owner = owner.trim();
                    let pid = if owner.is_empty() { "unknown" } else { owner };
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::ResourceBusy,
                        format!(
                            "{} is in use by another marionette run (pid {pid})",
                            dir.display()
                        ),
                    ));
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(e),
            }
            let still_there = std::fs::metadata(&path)
                .ok()
                .zip(file.metadata().ok())
                .is_some_and(|(at_path, held)| {
                    at_path.ino() == held.ino() && at_path.dev() == held.dev()
                });
            if !still_there {
                continue;
            }
            file.set_len(0)?;
            file.rewind()?;
            write!(file, "{}", std::process::id())?;
            file.flush()?;
            return Ok(FolderLock { file, path });
        }
        Err(std::io::Error::new(
            std::io::ErrorKind::ResourceBusy,
            format!(
                "{} is in use: its lock file kept changing under this run",
                dir.display()
            ),
        ))
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Remove the file while still holding the lock (see `acquire` for why that is safe),
        // so a finished run leaves only its frames in the folder.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

#[cfg(test)]
mod tests {
    use super::{FolderLock, LOCK_FILE_NAME};

    #[test]
    fn a_second_lock_on_one_folder_is_refused_with_the_owner_pid() {
        let dir = std::env::temp_dir().join(format!("marionette-lock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let first = FolderLock::acquire(&dir).unwrap();
        // flock locks belong to the open file description: a second open in the same process
        // conflicts just as another process would.
        let second = FolderLock::acquire(&dir).unwrap_err();
        assert_eq!(
            second.to_string(),
            format!(
                "{} is in use by another marionette run (pid {})",
                dir.display(),
                std::process::id()
            )
        );
        drop(first);
        assert!(!dir.join(LOCK_FILE_NAME).exists());
        let third = FolderLock::acquire(&dir).unwrap();
        drop(third);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
