//! Error types. Input errors exit with code 2, runtime failures with 1.

use std::path::{Path, PathBuf};

/// Everything that can stop a flocdem command.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: a scene, particle file or flag the user can fix. The message is one line
    /// naming the file, the key or line, and what is allowed.
    #[error("{}", escape_control(.0))]
    Input(String),
    /// The simulation or analysis failed at run time (blow-up, non-finite state).
    #[error("{}", escape_control(.0))]
    Runtime(String),
    /// Reading or writing a file failed.
    #[error("{}", escape_control(&format!("{}: {}", .path.display(), .source)))]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// A control character (C0, DEL, C1) or a bidirectional mark, embedding, override or isolate:
/// what acts on a terminal or reorders the text shown, rather than showing itself.
pub fn is_control_or_bidi(c: char) -> bool {
    c.is_control() || matches!(c, '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// `text` with every control character (C0, DEL, C1: ANSI escapes, NUL, newlines) and every
/// bidirectional-override character written as a `\u{..}` escape, so that a message shows what
/// a file or path held without acting on the terminal, and stays one line.
pub fn escape_control(text: &str) -> String {
    let hostile = is_control_or_bidi;
    if !text.chars().any(hostile) {
        return text.to_string();
    }
    text.chars().map(|c| if hostile(c) { c.escape_unicode().to_string() } else { c.to_string() }).collect()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_in_messages_are_escaped() {
        let e = Error::Input("key `\u{1b}[31mred\u{0}` \u{202e}x\nline".into());
        assert_eq!(e.to_string(), "key `\\u{1b}[31mred\\u{0}` \\u{202e}x\\u{a}line");
        let io = Error::io("a\u{7}.toml", std::io::Error::other("gone"));
        assert_eq!(io.to_string(), "a\\u{7}.toml: gone");
        assert_eq!(escape_control("plain: Ä é µm"), "plain: Ä é µm");
    }
}
