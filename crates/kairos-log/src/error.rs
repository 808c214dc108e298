//! One error type per operation: [`CreateError`] ([`RunLog::create`](crate::RunLog::create)),
//! [`WriteError`] (writing records and [`RunLog::finish`](crate::RunLog::finish)),
//! [`OpenError`] ([`LogFile::open`](crate::LogFile::open) and reading) and [`RecoverError`]
//! ([`recover`](crate::recover)). Every variant names the file and says why, in words a user
//! can act on; the OS's and the MCAP library's errors are kept as sources ([`IoFailure`],
//! [`McapFailure`]).

use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The operating system refused an operation on a file.
#[derive(Debug, thiserror::Error)]
#[error("{}: {op}: {}", path.display(), kairos_files::errno::describe(source))]
pub struct IoFailure {
    /// The file.
    pub path: PathBuf,
    /// What was being done (e.g. "create", "read", "rename to the final path").
    pub op: &'static str,
    /// The OS error.
    #[source]
    pub source: std::io::Error,
}

impl IoFailure {
    pub(crate) fn new(path: &Path, op: &'static str, source: std::io::Error) -> Self {
        Self {
            path: path.to_path_buf(),
            op,
            source,
        }
    }
}

/// The MCAP library refused an operation on a file (an I/O failure names the OS error too).
#[derive(Debug, thiserror::Error)]
#[error("{}: {op}: {}", path.display(), mcap_text(source))]
pub struct McapFailure {
    /// The file.
    pub path: PathBuf,
    /// What was being done.
    pub op: &'static str,
    /// The library's error.
    #[source]
    pub source: mcap::McapError,
}

impl McapFailure {
    pub(crate) fn new(path: &Path, op: &'static str, source: mcap::McapError) -> Self {
        Self {
            path: path.to_path_buf(),
            op,
            source,
        }
    }
}

/// The library's message, with the OS error when it is an I/O failure (the library's own text
/// says only "I/O error from writing, or reading a compression stream").
fn mcap_text(e: &mcap::McapError) -> String {
    match e {
        mcap::McapError::Io(io) => format!("{e}: {}", kairos_files::errno::describe(io)),
        _ => e.to_string(),
    }
}

/// Why [`RunLog::create`](crate::RunLog::create) could not start a log. Nothing is left
/// behind: the `.partial` file is removed again.
#[derive(Debug, thiserror::Error)]
pub enum CreateError {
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
    /// The log path ends in `..` or is a root: it names no file.
    #[error("{}: the log path names no file", path.display())]
    NoFileName {
        /// The path.
        path: PathBuf,
    },
    /// The log path is a directory.
    #[error("{}: is a directory, not an MCAP file", path.display())]
    IsDirectory {
        /// The path.
        path: PathBuf,
    },
    /// An arm name cannot be part of a topic.
    #[error(
        "{}: arm {index} name {name:?}: must be non-empty, without '/' or control characters (it is part of the topics)",
        path.display()
    )]
    BadArmName {
        /// The log file.
        path: PathBuf,
        /// The arm's index.
        index: usize,
        /// Its name.
        name: String,
    },
    /// Two arms have the same name (and so the same topics).
    #[error("{}: arm name {name:?} is used twice", path.display())]
    DuplicateArm {
        /// The log file.
        path: PathBuf,
        /// The name.
        name: String,
    },
    /// The scene's arms are not the logged arms.
    #[error(
        "{}: scene arms {scene:?} must be the logged arms {arms:?}, in order (or none)",
        path.display()
    )]
    SceneArms {
        /// The log file.
        path: PathBuf,
        /// The scene's arm names.
        scene: Vec<String>,
        /// The logged arm names.
        arms: Vec<String>,
    },
    /// A number of the scene (a link length, an obstacle, ...) is NaN or infinite.
    #[error("{}: {field} = {value}: must be finite", path.display())]
    NonFiniteScene {
        /// The log file.
        path: PathBuf,
        /// The field.
        field: String,
        /// Its value.
        value: f64,
    },
    /// The operating system refused creating the directory, the file or the writer thread.
    #[error(transparent)]
    Io(#[from] IoFailure),
    /// The MCAP library refused writing the header, metadata, attachments, schemas or channels.
    #[error(transparent)]
    Mcap(#[from] McapFailure),
}

impl CreateError {
    /// Whether the operating system refused it (a disk, a permission, a quota): the
    /// environment's failure, not the run's or its options'.
    pub fn is_io(&self) -> bool {
        match self {
            Self::Io(_) => true,
            Self::Mcap(e) => matches!(e.source, mcap::McapError::Io(_)),
            _ => false,
        }
    }

    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::InvalidOption { path, .. }
            | Self::NoFileName { path }
            | Self::IsDirectory { path }
            | Self::BadArmName { path, .. }
            | Self::DuplicateArm { path, .. }
            | Self::SceneArms { path, .. }
            | Self::NonFiniteScene { path, .. } => path,
            Self::Io(e) => &e.path,
            Self::Mcap(e) => &e.path,
        }
    }
}

/// Why a record could not be written to a running log, or the log not finished. A refused
/// record (the variants up to [`Encode`](Self::Encode)) leaves the log usable; a failed
/// write stops it (see [`RunLog`](crate::RunLog)).
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The arm index is not one of the log's arms.
    #[error("{}: arm index {arm} out of range: the log has {arms} arms", path.display())]
    UnknownArm {
        /// The log file.
        path: PathBuf,
        /// The index given.
        arm: usize,
        /// How many arms the log has.
        arms: usize,
    },
    /// The record's time cannot be a log time.
    #[error(
        "{}: {topic}: time t = {t} s: must be finite, ≥ 0 and below 584 years",
        path.display()
    )]
    BadTime {
        /// The log file.
        path: PathBuf,
        /// The topic of the refused message.
        topic: String,
        /// The time given, s.
        t: f64,
    },
    /// The record does not fit its arm or the encoding (a joint count that changed, a task
    /// index too large for CDR, a NUL in a string, a scene that does not match the arms, ...).
    #[error("{}: {reason}", path.display())]
    InvalidRecord {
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
    /// The writer thread stopped at this error (returned by the first call after it; later
    /// calls return [`Stopped`](Self::Stopped)).
    #[error(transparent)]
    Thread(Arc<WriteError>),
    /// The log stopped at an earlier write error, already returned once: its `.partial`
    /// file holds everything up to the last flush ([`recover`](crate::recover) it).
    #[error("{}: the log stopped at an earlier write error: {first}", path.display())]
    Stopped {
        /// The `.partial` file.
        path: PathBuf,
        /// The error that stopped it.
        #[source]
        first: Arc<WriteError>,
    },
    /// The log was already finished.
    #[error("{}: the log is already finished", path.display())]
    Finished {
        /// The log file.
        path: PathBuf,
    },
    /// The writer thread is gone without an error (a bug of this crate).
    #[error("{}: {what}", path.display())]
    Lost {
        /// The `.partial` file.
        path: PathBuf,
        /// What happened to it.
        what: &'static str,
    },
    /// The writer thread panicked.
    #[error("{}: write (the writer thread panicked): {message}", path.display())]
    Panicked {
        /// The `.partial` file.
        path: PathBuf,
        /// The panic's message.
        message: String,
    },
    /// The operating system refused flushing, syncing or renaming the file.
    #[error(transparent)]
    Io(#[from] IoFailure),
    /// The MCAP library refused writing a message, a flush, metadata `results` or the summary.
    #[error(transparent)]
    Mcap(#[from] McapFailure),
}

impl WriteError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::UnknownArm { path, .. }
            | Self::BadTime { path, .. }
            | Self::InvalidRecord { path, .. }
            | Self::NonFinite { path, .. }
            | Self::Encode { path, .. }
            | Self::Stopped { path, .. }
            | Self::Finished { path }
            | Self::Lost { path, .. }
            | Self::Panicked { path, .. } => path,
            Self::Thread(e) => e.path(),
            Self::Io(e) => &e.path,
            Self::Mcap(e) => &e.path,
        }
    }

    /// Whether the operating system refused it (a disk, a permission, a quota), looking
    /// through the writer thread and a stopped log: the environment's failure, not a
    /// record the log refused (a NaN sample, a bad time).
    pub fn is_io(&self) -> bool {
        match self.cause() {
            Self::Io(_) => true,
            Self::Mcap(e) => matches!(e.source, mcap::McapError::Io(_)),
            Self::Stopped { first, .. } => first.is_io(),
            _ => false,
        }
    }

    /// The error itself, looking through [`Thread`](Self::Thread).
    pub fn cause(&self) -> &WriteError {
        match self {
            Self::Thread(e) => e.cause(),
            e => e,
        }
    }

    pub(crate) fn invalid(path: &Path, reason: impl Into<String>) -> Self {
        Self::InvalidRecord {
            path: path.to_path_buf(),
            reason: reason.into(),
        }
    }
}

/// Why a log could not be opened or read.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// The operating system refused opening or reading the file (e.g. it does not exist).
    #[error(transparent)]
    Io(#[from] IoFailure),
    /// The path is a directory.
    #[error("{}: is a directory, not an MCAP file", path.display())]
    IsDirectory {
        /// The path.
        path: PathBuf,
    },
    /// The path is a FIFO, a device or a socket: reading it could block forever or never end.
    #[error("{}: not a regular file ({kind}), not an MCAP file", path.display())]
    NotRegularFile {
        /// The path.
        path: PathBuf,
        /// What it is instead.
        kind: &'static str,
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
    #[error("{}: unfinished: no summary/footer ({}); `kairos log recover` makes a valid log of what it holds", path.display(), if kairos_files::in_use(path) { "a run is still writing it" } else { "its writer stopped before finishing it" })]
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
    #[error("{}: corrupt MCAP at byte {offset}: {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// Where: the offset of the damaged record (or of the record holding it).
        offset: u64,
        /// What is damaged.
        reason: String,
    },
    /// The log has no such topic.
    #[error("{}: no topic {topic:?}; topics: {topics}", path.display())]
    UnknownTopic {
        /// The log file.
        path: PathBuf,
        /// The topic asked for.
        topic: String,
        /// The topics there are, comma-separated.
        topics: String,
    },
    /// The topic's encoding is not one this reader decodes (json, and cdr with a kairos
    /// schema).
    #[error("{}: {reason}", path.display())]
    Unsupported {
        /// The log file.
        path: PathBuf,
        /// The topic, its encoding and schema.
        reason: String,
    },
    /// A message could not be decoded as the requested type (JSON messages are parsed
    /// into it, CDR ones first decoded into their record, see [`LogFile::read_topic`]).
    ///
    /// [`LogFile::read_topic`]: crate::LogFile::read_topic
    #[error("{}: {topic} message {index}: cannot decode as the requested type: {}", path.display(), crate::walk::one_line(&source.to_string()))]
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
}

impl OpenError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::Io(e) => &e.path,
            Self::IsDirectory { path }
            | Self::NotRegularFile { path, .. }
            | Self::Empty { path }
            | Self::NotMcap { path, .. }
            | Self::TruncatedHeader { path, .. }
            | Self::NotFinished { path }
            | Self::NotIndexed { path }
            | Self::Corrupt { path, .. }
            | Self::UnknownTopic { path, .. }
            | Self::Unsupported { path, .. }
            | Self::Decode { path, .. } => path,
        }
    }

    /// Names from the file in `reason` keep the error on one line (see [`unsupported`]).
    ///
    /// [`unsupported`]: Self::unsupported
    pub(crate) fn corrupt(path: &Path, offset: usize, reason: impl Into<String>) -> Self {
        Self::Corrupt {
            path: path.to_path_buf(),
            offset: offset as u64,
            reason: crate::walk::one_line(&reason.into()),
        }
    }

    /// A reason that quotes names from the file: their control characters are escaped.
    pub(crate) fn unsupported(path: &Path, reason: &str) -> Self {
        Self::Unsupported {
            path: path.to_path_buf(),
            reason: crate::walk::one_line(reason),
        }
    }
}

/// Why [`recover`](crate::recover) failed; on any error nothing is created at the output.
/// [`is_input_error`](Self::is_input_error) tells a bad input or bad paths from an output
/// that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecoverError {
    /// The input cannot be read, or is not an MCAP file.
    #[error(transparent)]
    Input(#[from] OpenError),
    /// The output path ends in `..` or is a root: it names no file.
    #[error("{}: the output path names no file", path.display())]
    NoOutputFile {
        /// The output path.
        path: PathBuf,
    },
    /// The output path is a directory.
    #[error("{}: is a directory, not an MCAP file", path.display())]
    OutputIsDirectory {
        /// The output path.
        path: PathBuf,
    },
    /// The output is the input file itself.
    #[error("{}: the recovery output is the input file itself; choose another output path", path.display())]
    SameFile {
        /// The file.
        path: PathBuf,
    },
    /// The operating system refused writing the output (creating its directory or file,
    /// flushing, syncing, renaming).
    #[error(transparent)]
    Write(#[from] IoFailure),
    /// The MCAP library refused writing the output.
    #[error(transparent)]
    WriteMcap(#[from] McapFailure),
}

impl RecoverError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::Input(e) => e.path(),
            Self::NoOutputFile { path }
            | Self::OutputIsDirectory { path }
            | Self::SameFile { path } => path,
            Self::Write(e) => &e.path,
            Self::WriteMcap(e) => &e.path,
        }
    }

    /// Whether the input or the paths given are at fault (a bad input file, an output path
    /// that is a directory or the input itself), rather than writing the output failing.
    pub fn is_input_error(&self) -> bool {
        match self {
            Self::Input(_)
            | Self::NoOutputFile { .. }
            | Self::OutputIsDirectory { .. }
            | Self::SameFile { .. } => true,
            Self::Write(_) | Self::WriteMcap(_) => false,
        }
    }
}
