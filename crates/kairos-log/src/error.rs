use std::path::{Path, PathBuf};

/// Anything that went wrong writing, reading or recovering a run log. Every variant names the
/// file and says why, in words a user can act on.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The operating system refused an operation on the file.
    #[error("{}: {op}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What was being done (e.g. "create", "read", "rename to the final path").
        op: &'static str,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP library refused an operation (an I/O failure names the OS error too).
    #[error("{}: {op}: {}", path.display(), mcap_text(source))]
    Mcap {
        /// The file.
        path: PathBuf,
        /// What was being done.
        op: &'static str,
        /// The library's error.
        #[source]
        source: mcap::McapError,
    },
    /// A [`LogOptions`](crate::LogOptions) value is out of range.
    #[error("{}: log option {field} = {value}: {reason}", path.display())]
    InvalidOption {
        /// The file that was to be written.
        path: PathBuf,
        /// The option.
        field: &'static str,
        /// Its value, as given.
        value: String,
        /// The rule it breaks.
        reason: &'static str,
    },
    /// The caller passed something the log cannot represent (an unknown arm index, a bad arm
    /// name, a negative time, a scene that does not match the arms, ...).
    #[error("{}: {reason}", path.display())]
    InvalidInput {
        /// The log file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A number to be written is NaN or infinite: JSON cannot hold it, and in the CDR
    /// topics NaN means "absent".
    #[error("{}: {topic}: {field} = {value} at t = {t} s: logged numbers must be finite", path.display())]
    NonFinite {
        /// The log file.
        path: PathBuf,
        /// The topic of the refused message.
        topic: String,
        /// The field (e.g. `q[2]`).
        field: String,
        /// The value.
        value: f64,
        /// Simulated time of the message, s.
        t: f64,
    },
    /// The path is a directory.
    #[error("{}: is a directory, not an MCAP file", path.display())]
    IsDirectory {
        /// The path.
        path: PathBuf,
    },
    /// The file is empty.
    #[error("{}: empty file (0 bytes), not an MCAP file", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// The file does not start with the MCAP magic.
    #[error("{}: not an MCAP file (bad magic: starts with {found})", path.display())]
    NotMcap {
        /// The file.
        path: PathBuf,
        /// Its first bytes, in hex.
        found: String,
    },
    /// The file ends inside the MCAP magic or header record: no data at all.
    #[error("{}: truncated in the MCAP header ({len} bytes): holds no data to read or recover", path.display())]
    TruncatedHeader {
        /// The file.
        path: PathBuf,
        /// Its length in bytes.
        len: u64,
    },
    /// The file has no footer (no end magic): the writer never finished it.
    #[error("{}: not finished (crashed run?): no summary/footer; run `kairos log recover`", path.display())]
    NotFinished {
        /// The file.
        path: PathBuf,
    },
    /// The file is finished but has no summary section, so it cannot be read by index.
    #[error("{}: has no summary section (unindexed MCAP): run `kairos log recover` to index it", path.display())]
    NotIndexed {
        /// The file.
        path: PathBuf,
    },
    /// The file is damaged.
    #[error("{}: corrupt MCAP: {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is damaged.
        reason: String,
    },
    /// A record could not be serialised.
    #[error("{}: {topic}: cannot encode JSON: {source}", path.display())]
    Encode {
        /// The log file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },
    /// A message could not be decoded as the requested type (JSON messages are parsed
    /// into it, CDR ones first decoded into their record, see [`LogFile::read_topic`]).
    ///
    /// [`LogFile::read_topic`]: crate::LogFile::read_topic
    #[error("{}: {topic} message {index}: cannot decode as the requested type: {source}", path.display())]
    Decode {
        /// The log file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Index of the message on its topic, from 0, in log-time order.
        index: usize,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },
    /// `recover` was asked to overwrite its own input.
    #[error("{}: the recovery output is the input file itself; choose another output path", path.display())]
    SameFile {
        /// The file.
        path: PathBuf,
    },
}

/// The library's message, with the OS error when it is an I/O failure (the library's own text
/// says only "I/O error from writing, or reading a compression stream").
fn mcap_text(e: &mcap::McapError) -> String {
    match e {
        mcap::McapError::Io(io) => format!("{e}: {io}"),
        _ => e.to_string(),
    }
}

impl LogError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::Io { path, .. }
            | Self::Mcap { path, .. }
            | Self::InvalidOption { path, .. }
            | Self::InvalidInput { path, .. }
            | Self::NonFinite { path, .. }
            | Self::IsDirectory { path }
            | Self::Empty { path }
            | Self::NotMcap { path, .. }
            | Self::TruncatedHeader { path, .. }
            | Self::NotFinished { path }
            | Self::NotIndexed { path }
            | Self::Corrupt { path, .. }
            | Self::Encode { path, .. }
            | Self::Decode { path, .. }
            | Self::SameFile { path } => path,
        }
    }

    pub(crate) fn io(path: &Path, op: &'static str, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            op,
            source,
        }
    }

    pub(crate) fn mcap(path: &Path, op: &'static str, source: mcap::McapError) -> Self {
        Self::Mcap {
            path: path.to_path_buf(),
            op,
            source,
        }
    }

    pub(crate) fn corrupt(path: &Path, reason: impl Into<String>) -> Self {
        Self::Corrupt {
            path: path.to_path_buf(),
            reason: reason.into(),
        }
    }

    pub(crate) fn invalid(path: &Path, reason: impl Into<String>) -> Self {
        Self::InvalidInput {
            path: path.to_path_buf(),
            reason: reason.into(),
        }
    }
}
