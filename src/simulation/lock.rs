//! One run per out folder: a run holds an OS advisory lock on `OUT/.flocdem.lock` (holding its
//! pid) from [`super::Simulation::create`] or [`super::Simulation::resume`] to the end of the
//! run. A second run, sweep point or `--resume` into a held folder is refused (exit 2) naming
//! the holder. The OS releases the lock when the process dies, however it dies; a run that ends
//! removes the file, so a finished folder holds only its outputs.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Name of the lock file in a run folder.
pub const LOCK_FILE: &str = ".flocdem.lock";

/// The held lock of one out folder; dropping it removes the file and releases the lock.
#[derive(Debug)]
pub struct OutFolderLock {
    path: PathBuf,
    file: File,
}

/// Whether `file` is still the file `path` names (another run may have removed the file
/// between our open and our lock, and a later run created a new one).
#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_file: &File, path: &Path) -> bool {
    path.is_file()
}

impl OutFolderLock {
    /// Takes the lock of the existing folder `out`, or refuses naming the run that holds it.
    pub fn acquire(out: &Path) -> Result<OutFolderLock> {
        let path = out.join(LOCK_FILE);
        for _ in 0..16 {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| Error::io(&path, e))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let mut holder = String::new();
                    let _ = file.take(64).read_to_string(&mut holder);
                    let holder = holder.trim();
                    let holder = if !holder.is_empty() && holder.bytes().all(|b| b.is_ascii_digit()) {
                        format!("process {holder}")
                    } else {
                        "another process".to_string()
                    };
                    return Err(Error::input(
                        out,
                        format!(
                            "this out folder is in use by another flocdem run ({holder} holds {LOCK_FILE}): \
                             wait for it to end, or give another --out"
                        ),
                    ));
                }
                Err(TryLockError::Error(e)) => return Err(Error::io(&path, e)),
            }
            if !same_file(&file, &path) {
                continue;
            }
            let written = file
                .set_len(0)
                .and_then(|_| file.rewind())
                .and_then(|_| writeln!(file, "{}", std::process::id()))
                .and_then(|_| file.flush());
            written.map_err(|e| Error::io(&path, e))?;
            return Ok(OutFolderLock { path, file });
        }
        Err(Error::Runtime(format!("{}: could not take the lock (the file kept changing)", path.display())))
    }
}

impl Drop for OutFolderLock {
    fn drop(&mut self) {
        // Removed while still held: a run that opened the old file then finds it gone and retries.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_folder_is_refused_naming_the_holder_and_free_again_after_the_drop() {
        let dir = tempfile::tempdir().unwrap();
        let held = OutFolderLock::acquire(dir.path()).unwrap();
        let e = OutFolderLock::acquire(dir.path()).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let message = e.to_string();
        assert!(message.contains(&format!("process {}", std::process::id())), "{message}");
        drop(held);
        assert!(!dir.path().join(LOCK_FILE).exists());
        let again = OutFolderLock::acquire(dir.path()).unwrap();
        drop(again);
    }

    #[test]
    fn a_stale_lock_file_of_a_dead_run_does_not_hold_the_folder() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(LOCK_FILE), "999999999\n").unwrap();
        let lock = OutFolderLock::acquire(dir.path()).unwrap();
        assert_eq!(std::fs::read_to_string(dir.path().join(LOCK_FILE)).unwrap(), format!("{}\n", std::process::id()));
        drop(lock);
    }
}
