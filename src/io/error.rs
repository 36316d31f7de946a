use std::fmt;
use std::path::PathBuf;

use thiserror::Error;

/// A place in a file: `file:line:column` (1-based).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Located {
    /// The file as given.
    pub file: PathBuf,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub column: usize,
}

impl fmt::Display for Located {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file.display(), self.line, self.column)
    }
}

/// A problem that did not stop the import (an ignored column, unassigned samples).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Warning {
    /// Where.
    pub at: Located,
    /// What.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: warning: {}", self.at, self.message)
    }
}

/// Why a file could not be read or written.
#[derive(Debug, Error)]
pub enum IoError {
    /// The operating system refused.
    #[error("{}: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// Bad content at a known place.
    #[error("{at}: {message}")]
    Parse {
        /// Where.
        at: Located,
        /// What is wrong.
        message: String,
    },
    /// A project file of another format version.
    #[error("{}: project format version {found}, but this Boresight reads version {supported}{hint}", file.display())]
    Version {
        /// The file.
        file: PathBuf,
        /// The version in the file.
        found: u32,
        /// The version this build reads.
        supported: u32,
        /// What to do.
        hint: &'static str,
    },
    /// The work was cancelled (see [`super::Progress`]); nothing was changed.
    #[error("{}: cancelled", file.display())]
    Cancelled {
        /// The file being read or written.
        file: PathBuf,
    },
}

impl IoError {
    /// A parse error at `file:line:column`.
    pub fn parse(
        file: impl Into<PathBuf>,
        line: usize,
        column: usize,
        message: impl Into<String>,
    ) -> Self {
        Self::Parse {
            at: Located {
                file: file.into(),
                line,
                column,
            },
            message: message.into(),
        }
    }

    /// An OS error on `file`.
    pub fn io(file: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            file: file.into(),
            source,
        }
    }
}
