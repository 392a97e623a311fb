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

/// The file a write to `path` lands on: `path` itself, or where its chain of symlinks ends (a
/// symlink is written through to its target, never replaced by the rename), also when the
/// target does not exist yet.
fn symlink_target(path: &Path) -> PathBuf {
    let mut current = path.to_path_buf();
    // 40 links, as the kernel's own limit.
    for _ in 0..40 {
        let is_link = std::fs::symlink_metadata(&current).is_ok_and(|m| m.file_type().is_symlink());
        if !is_link {
            return current;
        }
        if let Ok(resolved) = std::fs::canonicalize(&current) {
            return resolved;
        }
        match std::fs::read_link(&current) {
            Ok(target) => {
                let dir = current.parent().map(Path::to_path_buf).unwrap_or_default();
                current = dir.join(target);
            }
            Err(_) => return current,
        }
    }
    current
}

/// Where a write to `path` would land, for comparing paths: symlinks followed and the folder
/// made canonical (the file itself need not exist yet). Two paths that land on one file give
/// the same value.
pub fn landing_path(path: &Path) -> PathBuf {
    let target = symlink_target(path);
    if let Ok(p) = std::fs::canonicalize(&target) {
        return p;
    }
    let absolute = std::path::absolute(&target).unwrap_or(target);
    match (absolute.parent(), absolute.file_name()) {
        (Some(dir), Some(name)) => std::fs::canonicalize(dir).map(|d| d.join(name)).unwrap_or(absolute.clone()),
        _ => absolute,
    }
}

/// Refuses (bad input, before anything is written) an output of one command that would land on
/// one of its inputs, or on another of its outputs. `outputs` are (option, path) pairs.
pub fn check_outputs(inputs: &[&Path], outputs: &[(&str, &Path)]) -> Result<()> {
    let inputs: Vec<(&Path, PathBuf)> = inputs.iter().map(|p| (*p, landing_path(p))).collect();
    let mut seen: Vec<(&str, PathBuf)> = Vec::new();
    for &(option, path) in outputs {
        let landing = landing_path(path);
        if let Some((input, _)) = inputs.iter().find(|(_, l)| *l == landing) {
            return Err(Error::Input(format!(
                "{option} {}: is the input file {}: give another path (an output never replaces an input)",
                path.display(),
                input.display()
            )));
        }
        if let Some((other, _)) = seen.iter().find(|(_, l)| *l == landing) {
            return Err(Error::Input(format!(
                "{option} {}: is also the path given to {other}: give each output its own path",
                path.display()
            )));
        }
        seen.push((option, landing));
    }
    Ok(())
}

/// Writes `path` through `fill`, atomically: on any error the target is left as it was and the
/// temporary file is removed. A symlink is written through to its target; a target that is not
/// a regular file (a device, a pipe: `-o /dev/stdout`) is written into directly.
pub fn write_atomically_with(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    // Followed by the kernel: `/dev/stdout` names a pipe or a terminal through /proc links that
    // are not paths.
    let special = std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir());
    if special {
        let outcome = (|| {
            let mut writer = BufWriter::new(std::fs::OpenOptions::new().write(true).open(path)?);
            fill(&mut writer)?;
            writer.flush()
        })();
        return outcome.map_err(|source| Error::io(path, source));
    }
    let target = symlink_target(path);
    let path = target.as_path();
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

    #[cfg(unix)]
    #[test]
    fn a_write_onto_a_symlink_writes_its_target_and_keeps_the_link() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("target.csv");
        let link = dir.path().join("link.csv");
        std::fs::write(&target, "old").unwrap();
        std::os::unix::fs::symlink("target.csv", &link).unwrap();
        write_atomically(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link was replaced");
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        // A dangling link: its target is created, the link kept.
        let dangling = dir.path().join("dangling.csv");
        std::os::unix::fs::symlink("made.csv", &dangling).unwrap();
        write_atomically(&dangling, b"made").unwrap();
        assert!(std::fs::symlink_metadata(&dangling).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read(dir.path().join("made.csv")).unwrap(), b"made");
        assert_eq!(landing_path(&link), landing_path(&target));
    }

    #[test]
    fn an_output_on_an_input_or_on_another_output_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.csv");
        std::fs::write(&input, "x").unwrap();
        let same = dir.path().join(".").join("in.csv");
        let e = check_outputs(&[&input], &[("-o", &same)]).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("is the input file"), "{e}");
        let t = dir.path().join("t.csv");
        let e = check_outputs(&[&input], &[("-o", &t), ("--summary", &t)]).unwrap_err().to_string();
        assert!(e.starts_with("--summary ") && e.contains("also the path given to -o"), "{e}");
        assert!(check_outputs(&[&input], &[("-o", &t), ("--summary", &dir.path().join("s.json"))]).is_ok());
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
