//! Error types. Input errors exit with code 2, runtime failures with 1.

use std::path::{Path, PathBuf};

/// Everything that can stop a flocdem command.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: a scene, particle file or flag the user can fix. The message is one line
    /// naming the file, the key or line, and what is allowed.
    #[error("{0}")]
    Input(String),
    /// The simulation or analysis failed at run time (blow-up, non-finite state).
    #[error("{0}")]
    Runtime(String),
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl Error {
    /// A bad-input error whose message starts with the file it concerns.
    pub fn input(file: &Path, message: impl std::fmt::Display) -> Self {
        Error::Input(format!("{}: {message}", file.display()))
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }

    /// The process exit code this error maps to: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) => 2,
            Error::Runtime(_) | Error::Io { .. } => 1,
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;
