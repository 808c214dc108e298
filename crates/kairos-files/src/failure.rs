//! A failed write: which file, what was being done, and the OS error by name.

use std::path::{Path, PathBuf};

/// A file operation that failed.
#[derive(Debug)]
pub struct Failure {
    /// The file (or directory) it failed on.
    pub path: PathBuf,
    /// What was being done: `write`, `create`, `rename onto`, …
    pub op: String,
    /// The cause.
    pub source: std::io::Error,
}

impl Failure {
    /// A failure of `op` on `path`.
    pub fn new(path: &Path, op: impl Into<String>, source: std::io::Error) -> Self {
        Self {
            path: path.to_owned(),
            op: op.into(),
            source,
        }
    }

    /// A closure mapping an `io::Error` to this failure (for `map_err`).
    pub fn at<'a>(path: &'a Path, op: &'a str) -> impl FnOnce(std::io::Error) -> Self + 'a {
        move |e| Self::new(path, op, e)
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: cannot {}: {}",
            self.path.display(),
            self.op,
            crate::errno::describe(&self.source)
        )
    }
}

impl std::error::Error for Failure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.source)
    }
}
