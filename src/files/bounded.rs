//! Reading an input file with a bound on what it may hold, so that `/dev/zero`, a FIFO that
//! never ends or a huge file is refused instead of read until memory runs out.
//!
//! Every input flocdem reads is text (TOML scenes and sweeps, CSV zeta tables, CSV particle files,
//! LAMMPS text dumps), so the read also stops at the first NUL byte: a binary file or a device is
//! refused after its first block. A regular file longer than the bound is refused before a byte is
//! read. Problems with the path itself (no such file, a folder, a name too long for the file
//! system, no permission) are bad input (exit code 2) naming the file; only a failure while
//! reading an opened file is an I/O error (exit code 1).

use std::io::Read;
use std::path::Path;

use crate::error::Error;

/// Largest scene, sweep file or zeta table read, bytes (16 MiB): the shipped scenes are a few kB,
/// and a zeta table of 100 000 points takes about 3 MB.
pub const MAX_TEXT_INPUT_BYTES: u64 = 16 << 20;

/// Largest particle file read, bytes (4 GiB): flocdem's own snapshot of 1e7 particles (the
/// largest scene) is about 2.5 GB. The file is held in memory while it is parsed.
pub const MAX_PARTICLE_FILE_BYTES: u64 = 4 << 30;

/// Largest table read as a stream (the aggregates table `flocdem fit` and a sweep's combination
/// read), bytes (64 GiB): rows are read one at a time, so the bound stops an endless stream, not
/// memory. The largest run (8e6 particles, ~200 bytes a row, every particle its own aggregate at
/// each of 20 analyses) writes about 32 GB.
pub const MAX_TABLE_BYTES: u64 = 64 << 30;

/// Size of the blocks read (and checked for NUL bytes) at a time.
const BLOCK: usize = 1 << 16;

fn human(bytes: u64) -> String {
    if bytes >= 1 << 30 && bytes.is_multiple_of(1 << 30) {
        format!("{} GiB", bytes >> 30)
    } else if bytes >= 1 << 20 && bytes.is_multiple_of(1 << 20) {
        format!("{} MiB", bytes >> 20)
    } else {
        format!("{bytes} bytes")
    }
}

/// Linux and macOS/BSD values of ENAMETOOLONG (the std kind for it is newer than our Rust 1.86).
fn name_too_long(e: &std::io::Error) -> bool {
    let code = e.raw_os_error();
    (cfg!(target_os = "linux") && code == Some(36)) || (cfg!(target_vendor = "apple") && code == Some(63))
}

/// Reads all of `path`, at most `max_bytes` of it. `expected` says what the file should be, for
/// messages (e.g. "give a scene file (TOML)"). Errors: see the module documentation.
pub fn read_bounded(path: &Path, max_bytes: u64, expected: &str) -> Result<Vec<u8>, Error> {
    read_checked(path, max_bytes, expected, Content::Text)
}

/// [`read_bounded`] for a binary file (a checkpoint), which may hold NUL bytes: instead the file
/// must start with `magic`, checked on its first block, so that a device or a foreign file is
/// refused before more than a block of it is read.
pub fn read_bounded_binary(path: &Path, max_bytes: u64, magic: &[u8], expected: &str) -> Result<Vec<u8>, Error> {
    read_checked(path, max_bytes, expected, Content::Binary { magic })
}

/// What the bytes of a file must be, checked block by block.
#[derive(Clone, Copy)]
enum Content<'a> {
    /// Text: no NUL byte.
    Text,
    /// Anything after this start.
    Binary { magic: &'a [u8] },
}

/// Opens `path` for a read of at most `max_bytes`: the path's problems and a regular file longer
/// than the bound are refused naming the file.
fn open_checked(path: &Path, max_bytes: u64, expected: &str) -> Result<(std::fs::File, std::fs::Metadata), Error> {
    use std::io::ErrorKind;
    let refuse = |what: String| Error::input(path, format!("{what}; {expected}"));
    let file = std::fs::File::open(path).map_err(|e| match e.kind() {
        ErrorKind::NotFound => refuse("no such file".into()),
        ErrorKind::IsADirectory => refuse("is a folder".into()),
        ErrorKind::NotADirectory => refuse("is not a path to a file (a part of it is a file, not a folder)".into()),
        ErrorKind::PermissionDenied => refuse("cannot be read (permission denied)".into()),
        _ if name_too_long(&e) => refuse("the name is too long for the file system".into()),
        _ => Error::io(path, e),
    })?;
    let metadata = file.metadata().map_err(|e| Error::io(path, e))?;
    if metadata.is_dir() {
        return Err(refuse("is a folder".into()));
    }
    if metadata.is_file() && metadata.len() > max_bytes {
        return Err(refuse(format!(
            "holds {} bytes, more than the {} allowed",
            metadata.len(),
            human(max_bytes)
        )));
    }
    Ok((file, metadata))
}

/// A text input read as a stream (a CSV table parsed row by row) rather than whole: the checks
/// of [`read_bounded`] (path, length, NUL bytes, the bound while reading) made as it is read; a
/// failed check is an I/O error of kind `InvalidData` whose message says what was found.
pub struct BoundedReader {
    file: std::io::Take<std::fs::File>,
    read: u64,
    max_bytes: u64,
}

/// Opens `path` as a [`BoundedReader`] of at most `max_bytes`.
pub fn open_bounded(path: &Path, max_bytes: u64, expected: &str) -> Result<BoundedReader, Error> {
    let (file, _) = open_checked(path, max_bytes, expected)?;
    Ok(BoundedReader { file: file.take(max_bytes.saturating_add(1)), read: 0, max_bytes })
}

impl Read for BoundedReader {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.file.read(buf)?;
        let invalid = |what: String| std::io::Error::new(std::io::ErrorKind::InvalidData, what);
        if let Some(at) = buf[..n].iter().position(|&b| b == 0) {
            return Err(invalid(format!("is binary, not UTF-8 text (a NUL byte at byte {})", self.read + at as u64)));
        }
        self.read += n as u64;
        if self.read > self.max_bytes {
            return Err(invalid(format!("holds more than the {} allowed", human(self.max_bytes))));
        }
        Ok(n)
    }
}

fn read_checked(path: &Path, max_bytes: u64, expected: &str, content: Content) -> Result<Vec<u8>, Error> {
    use std::io::ErrorKind;
    let refuse = |what: String| Error::input(path, format!("{what}; {expected}"));
    let (file, metadata) = open_checked(path, max_bytes, expected)?;
    let capacity = if metadata.is_file() { metadata.len() as usize } else { BLOCK };
    let mut bytes = Vec::with_capacity(capacity);
    let mut reader = file.take(max_bytes.saturating_add(1));
    let mut block = vec![0u8; BLOCK];
    loop {
        let n = match reader.read(&mut block) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == ErrorKind::Interrupted => continue,
            Err(e) if e.kind() == ErrorKind::IsADirectory => return Err(refuse("is a folder".into())),
            Err(e) => return Err(Error::io(path, e)),
        };
        if let Content::Text = content
            && let Some(at) = block[..n].iter().position(|&b| b == 0)
        {
            return Err(refuse(format!(
                "is binary, not UTF-8 text (a NUL byte at byte {})",
                bytes.len() + at
            )));
        }
        bytes.extend_from_slice(&block[..n]);
        if let Content::Binary { magic } = content {
            let start = bytes.len().min(magic.len());
            if bytes[..start] != magic[..start] {
                return Err(refuse("does not start as this kind of file does".into()));
            }
        }
        if bytes.len() as u64 > max_bytes {
            return Err(refuse(format!("holds more than the {} allowed", human(max_bytes))));
        }
    }
    Ok(bytes)
}

/// [`read_bounded`], then checks that the bytes are UTF-8 text.
pub fn read_bounded_text(path: &Path, max_bytes: u64, expected: &str) -> Result<String, Error> {
    String::from_utf8(read_bounded(path, max_bytes, expected)?).map_err(|e| {
        Error::input(
            path,
            format!("is not UTF-8 text (byte {}); {expected}", e.utf8_error().valid_up_to()),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_within_the_bound_is_read_whole() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.txt");
        std::fs::write(&path, "x,y,r\n1,2,3\n").unwrap();
        assert_eq!(read_bounded_text(&path, 12, "text").unwrap(), "x,y,r\n1,2,3\n");
        let e = read_bounded_text(&path, 11, "text").unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("12 bytes, more than the 11 bytes allowed"), "{e}");
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_stream_beyond_the_bound_is_refused_after_the_bound() {
        // A pipe has no length to check first: the bound holds while reading.
        let e = read_bounded(Path::new("/dev/zero"), 1 << 20, "text").unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("NUL byte at byte 0"), "{e}");
        let mut child = std::process::Command::new("yes")
            .stdout(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let fd = child.stdout.take().unwrap();
        let path = format!("/proc/self/fd/{}", std::os::fd::AsRawFd::as_raw_fd(&fd));
        let e = read_bounded(Path::new(&path), 1 << 20, "text").unwrap_err();
        child.kill().unwrap();
        child.wait().unwrap();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("more than the 1 MiB allowed"), "{e}");
    }

    #[test]
    fn bad_paths_are_bad_input_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let long = dir.path().join("n".repeat(300));
        for (path, what) in [
            (dir.path().join("missing.toml"), "no such file"),
            (dir.path().to_path_buf(), "is a folder"),
            (long, "too long"),
        ] {
            let e = read_bounded(&path, 100, "give a scene").unwrap_err();
            assert_eq!(e.exit_code(), 2, "{e}");
            let m = e.to_string();
            assert!(m.starts_with(&path.display().to_string()) && m.contains(what), "{m}");
        }
    }
}
