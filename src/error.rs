//! The crate's one error type.
//!
//! Every error says *where* (a file, a line, a key, a column) and *what was expected*.
//! The binary maps [`Error::Input`] and [`Error::Io`] to exit code 2 (bad input) and
//! [`Error::Failed`] to exit code 1 (a run that started and then failed, e.g. diverged).
//!
//! Messages often quote input files; `Display` writes any control character in them (NUL,
//! ESC, ...) as a visible `\u{..}` escape ([`crate::io::sanitize`]), so a hostile file
//! cannot send raw control sequences to the terminal.

use crate::io::sanitize;
use std::path::{Path, PathBuf};

/// The crate's error type.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: `origin` names the file and line/key/column (e.g. `"my.toml: stages.G1.poles[0]"`,
    /// `"range.csv:12"`), `message` says what was found and what was expected.
    #[error("{}: {}", sanitize(origin), sanitize(message))]
    Input { origin: String, message: String },
    /// A file could not be read or written.
    #[error("{}: {}", sanitize(&path.display().to_string()), sanitize(&err.to_string()))]
    Io {
        path: PathBuf,
        // Not named `source` (thiserror would make it the error's source): the message
        // already carries it, and anyhow's `{:#}` would print it twice.
        err: std::io::Error,
    },
    /// A computation or run that started and could not finish (e.g. a loop that diverged).
    #[error("{}", sanitize(.0))]
    Failed(String),
}

impl Error {
    /// Bad input at `origin` (file, file:line, file: key, ...).
    pub fn input(origin: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Input {
            origin: origin.into(),
            message: message.into(),
        }
    }

    /// An I/O failure on `path`.
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.as_ref().to_path_buf(),
            err: source,
        }
    }

    /// A run or computation that failed after it started.
    pub fn failed(message: impl Into<String>) -> Self {
        Error::Failed(message.into())
    }

    /// The process exit code this error should produce: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input { .. } | Error::Io { .. } => 2,
            Error::Failed(_) => 1,
        }
    }
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
