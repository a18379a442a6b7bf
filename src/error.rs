//! Typed errors of the library. The binary maps them to exit codes:
//! input, configuration, file-format and I/O errors are the user's to fix
//! (exit 2); GPU failures are the machine's (exit 1); Ctrl-C at a safe
//! point exits 130.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A command-line value or argument that cannot be used.
    #[error("{0}")]
    Input(String),
    /// A configuration file or preset that does not parse or validate.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// A file the tool reads that is not what it should be (wrong kind,
    /// version, truncated, checksum mismatch).
    #[error("{path}: {msg}")]
    Format { path: PathBuf, msg: String },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// No suitable adapter, or the GPU reported an error.
    #[error("GPU: {0}")]
    Gpu(String),
    /// Stopped by Ctrl-C at a safe point (what was computed is saved).
    #[error("interrupted: {0}")]
    Interrupted(String),
}

impl Error {
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Error {
        Error::Io {
            path: path.into(),
            source,
        }
    }
    pub fn format(path: impl Into<PathBuf>, msg: impl Into<String>) -> Error {
        Error::Format {
            path: path.into(),
            msg: msg.into(),
        }
    }
    /// Exit code the binary returns for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Gpu(_) => 1,
            Error::Interrupted(_) => 130,
            _ => 2,
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;
