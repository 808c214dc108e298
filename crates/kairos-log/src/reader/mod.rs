//! [`LogFile`]: reading a finished, indexed run log.
//!
//! The rooms, in the order a read goes through them:
//!
//! - `mod.rs` (this file): [`LogFile`], [`LogFile::open`] / [`LogFile::from_bytes`] (which
//!   check the framing, then every chunk, metadata and attachment index against the data
//!   section, and read the metadata and attachments), and the accessors that cannot fail;
//! - `framing.rs`: the input file, the magic and header record, the footer;
//! - `info.rs`: [`Info`] with its [`ChannelInfo`] and [`AttachmentInfo`], message counts;
//! - `messages.rs`: the stored messages ([`LogMessage`], the [`Messages`] iterator), in file
//!   order, by log time or per topic through the chunk indexes;
//! - `decode.rs`: [`LogFile::read_topic`], JSON and the kairos CDR records into typed values.

mod decode;
mod framing;
mod info;
mod messages;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcap::records::{self, Metadata};
use mcap::{MAGIC, Summary};

use crate::error::OpenError;
use crate::walk::{self, FRAMING};

use framing::{HEADER_PREFIX, check_footer};
pub(crate) use framing::{check_header, read_input};
pub use info::{AttachmentInfo, ChannelInfo, Info};
pub use messages::{LogMessage, Messages};

#[derive(Debug)]
struct StoredAttachment {
    name: String,
    media_type: String,
    data: Vec<u8>,
}

/// A finished, indexed run log, read into memory.
pub struct LogFile {
    path: PathBuf,
    data: Vec<u8>,
    /// Offset of the first record after the header.
    data_start: usize,
    header: records::Header,
    summary: Summary,
    metadata: Vec<Metadata>,
    attachments: Vec<StoredAttachment>,
    /// Messages per channel id, first and last log time.
    counts: (BTreeMap<u16, u64>, u64, u64),
}

impl std::fmt::Debug for LogFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LogFile")
            .field("path", &self.path)
            .field("bytes", &self.data.len())
            .field("channels", &self.summary.channels.len())
            .finish_non_exhaustive()
    }
}

impl LogFile {
    /// Opens and checks a finished log: its summary, metadata and attachments are read now,
    /// so the accessors below cannot fail. A crashed run's `.partial` file is refused with
    /// [`OpenError::NotFinished`]: [`recover`](crate::recover) it first. A FIFO, a device or
    /// a socket is refused unread ([`OpenError::NotRegularFile`]).
    ///
    /// # Errors
    ///
    /// [`OpenError::Io`], [`OpenError::IsDirectory`], [`OpenError::NotRegularFile`] or
    /// [`OpenError::Empty`] when the file cannot be read; then as [`from_bytes`](Self::from_bytes).
    pub fn open(path: &Path) -> Result<LogFile, OpenError> {
        let data = read_input(path)?;
        Self::from_bytes(path, data)
    }

    /// [`open`](Self::open) for a file already in memory; `path` only names it in errors.
    /// Every length and offset the file holds is checked against its size before it sizes a
    /// read or an allocation: a damaged file gives [`OpenError::Corrupt`] with the byte
    /// offset of the damage, never a panic.
    ///
    /// # Errors
    ///
    /// [`OpenError::Empty`], [`OpenError::NotMcap`] (bad magic), [`OpenError::TruncatedHeader`],
    /// [`OpenError::NotFinished`] (no end magic), [`OpenError::NotIndexed`] (no summary), and
    /// [`OpenError::Corrupt`] for a damaged header, footer, summary, index, metadata or
    /// attachment record (or message, when there is no statistics record and it counts them).
    pub fn from_bytes(path: &Path, data: Vec<u8>) -> Result<LogFile, OpenError> {
        if data.is_empty() {
            return Err(OpenError::Empty {
                path: path.to_path_buf(),
            });
        }
        let (header, data_start) = check_header(path, &data)?;
        if data.len() < 2 * MAGIC.len() + HEADER_PREFIX || !data.ends_with(MAGIC) {
            return Err(OpenError::NotFinished {
                path: path.to_path_buf(),
            });
        }
        let summary_start = check_footer(path, &data, data_start)?;
        let summary = match Summary::read(&data) {
            Ok(Some(s)) => s,
            Ok(None) => {
                return Err(OpenError::NotIndexed {
                    path: path.to_path_buf(),
                });
            }
            Err(e) => {
                return Err(OpenError::corrupt(
                    path,
                    summary_start,
                    format!("summary: {}", walk::describe(&e)),
                ));
            }
        };
        let bad_index = |what: String| OpenError::corrupt(path, summary_start, what);
        for (k, c) in summary.chunk_indexes.iter().enumerate() {
            let fits = walk::index_range(summary_start, c.chunk_start_offset, c.chunk_length)
                .filter(|&(s, e)| s >= data_start && e - s >= FRAMING);
            if fits.is_none() {
                return Err(bad_index(format!(
                    "chunk index {k}: a chunk at byte {} of {} bytes lies outside the data section (bytes {data_start}..{summary_start})",
                    c.chunk_start_offset, c.chunk_length
                )));
            }
        }
        let record_at = |offset: u64, length: u64, what: &str| {
            walk::index_range(summary_start, offset, length)
                .filter(|&(s, _)| s >= data_start)
                .map(|(s, _)| s)
                .ok_or_else(|| {
                    bad_index(format!(
                        "{what}: a record at byte {offset} of {length} bytes lies outside the data section (bytes {data_start}..{summary_start})"
                    ))
                })
        };
        let metadata = summary
            .metadata_indexes
            .iter()
            .map(|i| {
                let what = format!("metadata `{}`", i.name);
                let at = record_at(i.offset, i.length, &what)?;
                mcap::read::metadata(&data, i).map_err(|e| {
                    OpenError::corrupt(path, at, format!("{what}: {}", walk::describe(&e)))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let attachments = summary
            .attachment_indexes
            .iter()
            .map(|i| {
                let what = format!("attachment `{}`", i.name);
                let at = record_at(i.offset, i.length, &what)?;
                mcap::read::attachment(&data, i)
                    .map(|a| StoredAttachment {
                        name: a.name,
                        media_type: a.media_type,
                        data: a.data.into_owned(),
                    })
                    .map_err(|e| {
                        OpenError::corrupt(path, at, format!("{what}: {}", walk::describe(&e)))
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut log = LogFile {
            path: path.to_path_buf(),
            data,
            data_start,
            header,
            summary,
            metadata,
            attachments,
            counts: (BTreeMap::new(), 0, 0),
        };
        log.counts = log.count()?;
        Ok(log)
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The raw bytes of the file (e.g. for [`mcap::read::LinearReader`]).
    pub fn data(&self) -> &[u8] {
        &self.data
    }

    /// The parsed summary section.
    pub fn summary(&self) -> &Summary {
        &self.summary
    }

    /// The contents of the first attachment called `name`.
    pub fn attachment(&self, name: &str) -> Option<Vec<u8>> {
        self.attachments
            .iter()
            .find(|a| a.name == name)
            .map(|a| a.data.clone())
    }

    /// The metadata record called `name` (the last one, if repeated).
    pub fn metadata(&self, name: &str) -> Option<BTreeMap<String, String>> {
        self.metadata
            .iter()
            .rev()
            .find(|m| m.name == name)
            .map(|m| m.metadata.clone())
    }
}
