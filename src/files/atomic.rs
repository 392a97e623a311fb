//! Whole-or-nothing file output: write to a temporary name in the target's folder, then rename.
//! A rename within one file system is atomic, so a reader (or a crash) never sees half a file.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

/// Distinguishes temporary names of concurrent writers in one process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A hidden name beside `path`, unique per process and call.
fn temporary_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let serial = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let temp_name = format!(".{name}.tmp.{}.{serial}", std::process::id());
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(temp_name),
        _ => PathBuf::from(temp_name),
    }
}

/// Removes the temporary files a killed writer left in `dir` and its subfolders (names as
/// [`temporary_path`] makes them: `.NAME.tmp.PID.SERIAL`), so that a resumed run's folder holds
/// only complete files. Returns how many it removed.
pub fn remove_leftover_temporaries(dir: &Path) -> Result<usize> {
    let mut removed = 0;
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if path.is_dir() {
            removed += remove_leftover_temporaries(&path)?;
        } else if name.starts_with('.') && name.contains(".tmp.") {
            std::fs::remove_file(&path).map_err(|e| Error::io(&path, e))?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// Writes `path` through `fill`, atomically: on any error the target is left as it was and the
/// temporary file is removed.
pub fn write_atomically_with(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let temp = temporary_path(path);
    let outcome = (|| {
        let mut writer = BufWriter::new(File::create(&temp)?);
        fill(&mut writer)?;
        // No fsync: the rename alone keeps a crashed or killed process from leaving half a file
        // under the final name, and fsync per snapshot stalls for seconds on a busy disk.
        writer.flush()?;
        drop(writer);
        std::fs::rename(&temp, path)
    })();
    outcome.map_err(|source| {
        let _ = std::fs::remove_file(&temp);
        Error::io(path, source)
    })
}

/// Writes `contents` to `path` atomically.
pub fn write_atomically(path: &Path, contents: &[u8]) -> Result<()> {
    write_atomically_with(path, |w| w.write_all(contents))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.txt");
        write_atomically(&target, b"old").unwrap();
        let failed = write_atomically_with(&target, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("disk full"))
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 1, "left behind: {names:?}");
    }

    #[test]
    fn leftover_temporaries_are_removed_and_complete_files_kept() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("particles")).unwrap();
        std::fs::write(dir.path().join("particles/000001.csv"), "x\n").unwrap();
        std::fs::write(dir.path().join("particles/.000002.csv.tmp.123.4"), "half").unwrap();
        std::fs::write(dir.path().join(".summary.json.tmp.9.0"), "{").unwrap();
        assert_eq!(remove_leftover_temporaries(dir.path()).unwrap(), 2);
        assert!(dir.path().join("particles/000001.csv").is_file());
        assert_eq!(std::fs::read_dir(dir.path().join("particles")).unwrap().count(), 1);
    }
}
