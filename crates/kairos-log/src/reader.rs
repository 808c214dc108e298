//! [`LogFile`]: reading a finished, indexed run log.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};

use mcap::records::{self, Metadata, Record, op};
use mcap::{MAGIC, Summary};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::cdr::{CdrError, CdrRecord};
use crate::error::{IoFailure, OpenError};
use crate::records::{ArmCommand, ArmState, TbgState};
use crate::schemas;
use crate::walk::{self, FRAMING, Framed, Walk};

/// How a channel's messages are decoded.
#[derive(Debug, Clone, Copy)]
enum Payload {
    Json,
    ArmState,
    ArmCommand,
    TbgState,
}

/// A record's JSON form (bit-exact: `serde_json` keeps the f64 as it is).
fn json_form(rec: &impl Serialize) -> serde_json::Result<serde_json::Value> {
    serde_json::to_value(rec)
}

/// Bytes of the magic plus a header record's opcode and length.
const HEADER_PREFIX: usize = 8 + 1 + 8;

/// Reads the whole file, refusing a directory, a FIFO, a device or a socket (which could block
/// or never end), and an empty file. Reads no more bytes than the size it had when opened.
pub(crate) fn read_input(path: &Path) -> Result<Vec<u8>, OpenError> {
    let meta = fs::metadata(path).map_err(|e| IoFailure::new(path, "open", e))?;
    if meta.is_dir() {
        return Err(OpenError::IsDirectory {
            path: path.to_path_buf(),
        });
    }
    if !meta.is_file() {
        return Err(OpenError::NotRegularFile {
            path: path.to_path_buf(),
            kind: file_kind(&meta),
        });
    }
    let file = fs::File::open(path).map_err(|e| IoFailure::new(path, "open", e))?;
    let mut data = Vec::new();
    file.take(meta.len())
        .read_to_end(&mut data)
        .map_err(|e| IoFailure::new(path, "read", e))?;
    if data.is_empty() {
        return Err(OpenError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(data)
}

/// What a path that is not a regular file is, in words.
fn file_kind(meta: &fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    let _ = meta;
    "a special file"
}

/// Checks the magic and the header record; returns the header and the offset just past it.
pub(crate) fn check_header(
    path: &Path,
    data: &[u8],
) -> Result<(records::Header, usize), OpenError> {
    let n = data.len().min(MAGIC.len());
    if data[..n] != MAGIC[..n] {
        let found: Vec<String> = data[..n].iter().map(|b| format!("{b:02x}")).collect();
        return Err(OpenError::NotMcap {
            path: path.to_path_buf(),
            found: found.join(" "),
        });
    }
    let truncated = || OpenError::TruncatedHeader {
        path: path.to_path_buf(),
        len: data.len() as u64,
    };
    if data.len() < HEADER_PREFIX {
        return Err(truncated());
    }
    if data[8] != op::HEADER {
        return Err(OpenError::corrupt(
            path,
            MAGIC.len(),
            format!(
                "the magic is followed by a record of opcode {:#04x}, not a header",
                data[8]
            ),
        ));
    }
    let mut len_bytes = [0u8; 8];
    len_bytes.copy_from_slice(&data[9..HEADER_PREFIX]);
    let len = u64::from_le_bytes(len_bytes);
    let end = usize::try_from(len)
        .ok()
        .and_then(|l| l.checked_add(HEADER_PREFIX))
        .filter(|&end| end <= data.len())
        .ok_or_else(truncated)?;
    match mcap::parse_record(op::HEADER, &data[HEADER_PREFIX..end]) {
        Ok(records::Record::Header(h)) => Ok((h, end)),
        Ok(_) => Err(OpenError::corrupt(
            path,
            MAGIC.len(),
            "unreadable header record",
        )),
        Err(e) => Err(OpenError::corrupt(
            path,
            MAGIC.len(),
            format!("header record: {}", walk::describe(&e)),
        )),
    }
}

/// Bytes of a footer record with its framing: summary start, summary offset start, CRC.
const FOOTER_RECORD: usize = FRAMING + 8 + 8 + 4;

/// Checks the footer record before the end magic; returns the offset of the summary section
/// (the footer's own offset when the file has none).
fn check_footer(path: &Path, data: &[u8], data_start: usize) -> Result<usize, OpenError> {
    let Some(at) = data
        .len()
        .checked_sub(MAGIC.len() + FOOTER_RECORD)
        .filter(|&at| at >= data_start)
    else {
        return Err(OpenError::corrupt(
            path,
            data_start,
            "the file is too short for a footer record before its end magic",
        ));
    };
    let word = |from: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&data[from..from + 8]);
        u64::from_le_bytes(b)
    };
    if data[at] != op::FOOTER || word(at + 1) != (FOOTER_RECORD - FRAMING) as u64 {
        return Err(OpenError::corrupt(
            path,
            at,
            "no footer record before the end magic",
        ));
    }
    let (summary, offsets) = (word(at + FRAMING), word(at + FRAMING + 8));
    if summary == 0 {
        return Ok(at);
    }
    let inside = |x: u64, from: usize| usize::try_from(x).is_ok_and(|x| x >= from && x <= at);
    if !inside(summary, data_start) {
        return Err(OpenError::corrupt(
            path,
            at,
            format!("footer: the summary start {summary} lies outside bytes {data_start}..{at}"),
        ));
    }
    let summary = summary as usize;
    if offsets != 0 && !inside(offsets, summary) {
        return Err(OpenError::corrupt(
            path,
            at,
            format!(
                "footer: the summary offset start {offsets} lies outside bytes {summary}..{at}"
            ),
        ));
    }
    Ok(summary)
}

/// One message as stored.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogMessage {
    /// Its channel's topic.
    pub topic: String,
    /// Per-channel sequence number.
    pub sequence: u32,
    /// Log time, ns of simulated time.
    pub log_time: u64,
    /// Publish time, ns (= log time for kairos logs).
    pub publish_time: u64,
    /// The payload: CDR (header `00 01 00 00` first) on the per-arm state, command and TBG
    /// topics, JSON on the others.
    pub data: Vec<u8>,
}

/// What is in a log, for `kairos log info` and reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Info {
    /// The file.
    pub path: PathBuf,
    /// File size.
    pub file_bytes: u64,
    /// MCAP profile (empty for kairos logs).
    pub profile: String,
    /// Library that wrote the file.
    pub library: String,
    /// Earliest log time, ns.
    pub start_time_ns: u64,
    /// Latest log time, ns.
    pub end_time_ns: u64,
    /// `end − start`, s.
    pub duration_s: f64,
    /// Messages in all channels.
    pub messages: u64,
    /// Channels, by id.
    pub channels: Vec<ChannelInfo>,
    /// Attachments, in file order.
    pub attachments: Vec<AttachmentInfo>,
    /// Metadata records by name (a repeated name: the last one).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Number of chunks.
    pub chunks: usize,
    /// Chunk compressions used, e.g. "zstd" ("none" for uncompressed chunks).
    pub compression: String,
    /// Sum of the chunks' compressed sizes.
    pub compressed_bytes: u64,
    /// Sum of the chunks' uncompressed sizes.
    pub uncompressed_bytes: u64,
}

/// One channel of an [`Info`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelInfo {
    /// Channel id.
    pub id: u16,
    /// Topic.
    pub topic: String,
    /// Schema name ("" when schemaless).
    pub schema: String,
    /// Schema encoding (e.g. "jsonschema").
    pub schema_encoding: String,
    /// Message encoding (e.g. "json").
    pub message_encoding: String,
    /// Channel metadata.
    pub metadata: BTreeMap<String, String>,
    /// Messages on the channel.
    pub messages: u64,
    /// `messages / duration`, Hz (0 when the log spans no time).
    pub rate_hz: f64,
}

/// One attachment of an [`Info`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct AttachmentInfo {
    /// Name.
    pub name: String,
    /// Media type.
    pub media_type: String,
    /// Size, bytes.
    pub size: u64,
}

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
    pub fn open(path: &Path) -> Result<LogFile, OpenError> {
        let data = read_input(path)?;
        Self::from_bytes(path, data)
    }

    /// [`open`](Self::open) for a file already in memory; `path` only names it in errors.
    /// Every length and offset the file holds is checked against its size before it sizes a
    /// read or an allocation: a damaged file gives [`OpenError::Corrupt`] with the byte
    /// offset of the damage, never a panic.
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

    /// Message count per channel id, from the statistics record (or by counting).
    fn count(&self) -> Result<(BTreeMap<u16, u64>, u64, u64), OpenError> {
        if let Some(s) = &self.summary.stats {
            return Ok((
                s.channel_message_counts.clone(),
                s.message_start_time,
                s.message_end_time,
            ));
        }
        let mut counts = BTreeMap::new();
        let (mut start, mut end) = (u64::MAX, 0);
        for m in self.messages() {
            let m = m?;
            let id = self
                .summary
                .channels
                .values()
                .find(|c| c.topic == m.topic)
                .map_or(0, |c| c.id);
            let n: &mut u64 = counts.entry(id).or_insert(0);
            *n = n.saturating_add(1);
            start = start.min(m.log_time);
            end = end.max(m.log_time);
        }
        Ok((counts, start.min(end), end))
    }

    /// A summary of the file: times, channels with counts and rates, attachments, metadata,
    /// chunks and compression.
    pub fn info(&self) -> Info {
        let (counts, start, end) = &self.counts;
        let (start, end) = (*start, *end);
        let duration_s = end.saturating_sub(start) as f64 * 1e-9;
        let mut ids: Vec<u16> = self.summary.channels.keys().copied().collect();
        ids.sort_unstable();
        let channels = ids
            .iter()
            .filter_map(|id| self.summary.channels.get(id))
            .map(|c| {
                let messages = counts.get(&c.id).copied().unwrap_or(0);
                ChannelInfo {
                    id: c.id,
                    topic: c.topic.clone(),
                    schema: c.schema.as_ref().map_or(String::new(), |s| s.name.clone()),
                    schema_encoding: c
                        .schema
                        .as_ref()
                        .map_or(String::new(), |s| s.encoding.clone()),
                    message_encoding: c.message_encoding.clone(),
                    metadata: c.metadata.clone(),
                    messages,
                    rate_hz: if duration_s > 0.0 {
                        messages as f64 / duration_s
                    } else {
                        0.0
                    },
                }
            })
            .collect();
        let chunks = &self.summary.chunk_indexes;
        let compression: BTreeSet<&str> = chunks
            .iter()
            .map(|c| {
                if c.compression.is_empty() {
                    "none"
                } else {
                    c.compression.as_str()
                }
            })
            .collect();
        Info {
            path: self.path.clone(),
            file_bytes: self.data.len() as u64,
            profile: self.header.profile.clone(),
            library: self.header.library.clone(),
            start_time_ns: start,
            end_time_ns: end,
            duration_s,
            messages: counts.values().fold(0u64, |a, &n| a.saturating_add(n)),
            channels,
            attachments: self
                .attachments
                .iter()
                .map(|a| AttachmentInfo {
                    name: a.name.clone(),
                    media_type: a.media_type.clone(),
                    size: a.data.len() as u64,
                })
                .collect(),
            metadata: self
                .metadata
                .iter()
                .map(|m| (m.name.clone(), m.metadata.clone()))
                .collect(),
            chunks: chunks.len(),
            compression: compression.into_iter().collect::<Vec<_>>().join(","),
            compressed_bytes: chunks
                .iter()
                .fold(0u64, |a, c| a.saturating_add(c.compressed_size)),
            uncompressed_bytes: chunks
                .iter()
                .fold(0u64, |a, c| a.saturating_add(c.uncompressed_size)),
        }
    }

    /// Every message in **file order** (for kairos logs: call order, so log time is
    /// non-decreasing per topic). For log-time order over all topics use
    /// [`messages_by_log_time`](Self::messages_by_log_time).
    pub fn messages(&self) -> Messages<'_> {
        Messages {
            log: self,
            walk: Walk::new(&self.data, self.data_start),
            pending: VecDeque::new(),
            failed: false,
        }
    }

    /// The messages of the chunk at `offset` (from a chunk index checked at open), with their
    /// channel ids.
    fn chunk_at(&self, offset: usize) -> Result<Vec<(u16, LogMessage)>, OpenError> {
        let corrupt = |reason: String| OpenError::corrupt(&self.path, offset, reason);
        let rec = match Walk::new(&self.data, offset).next() {
            Some(Ok(rec)) => rec,
            Some(Err(past)) => return Err(corrupt(past.describe(self.data.len()))),
            None => {
                return Err(corrupt(
                    "a chunk index points past the end of the file".into(),
                ));
            }
        };
        if rec.opcode != op::CHUNK {
            return Err(corrupt(format!(
                "a chunk index points at a record of opcode {:#04x}, not a chunk",
                rec.opcode
            )));
        }
        self.decoded(&rec)
    }

    /// The messages a top-level record holds: itself if a message, its records if a chunk.
    fn decoded(&self, rec: &Framed<'_>) -> Result<Vec<(u16, LogMessage)>, OpenError> {
        let corrupt = |reason: String| OpenError::corrupt(&self.path, rec.offset, reason);
        let records = match walk::parse(rec).map_err(corrupt)? {
            Record::Chunk { header, data } => walk::chunk_records(header, &data)
                .map_err(|(e, _)| corrupt(format!("chunk: {e}")))?,
            Record::Message { header, data } => vec![Record::Message {
                header,
                data: std::borrow::Cow::Owned(data.into_owned()),
            }],
            _ => Vec::new(),
        };
        records
            .into_iter()
            .filter_map(|r| match r {
                Record::Message { header, data } => Some((header, data)),
                _ => None,
            })
            .map(|(h, data)| {
                let Some(c) = self.summary.channels.get(&h.channel_id) else {
                    return Err(corrupt(format!(
                        "a message of channel {}, which the summary does not list",
                        h.channel_id
                    )));
                };
                Ok((
                    h.channel_id,
                    LogMessage {
                        topic: c.topic.clone(),
                        sequence: h.sequence,
                        log_time: h.log_time,
                        publish_time: h.publish_time,
                        data: data.into_owned(),
                    },
                ))
            })
            .collect()
    }

    /// Every message, sorted by log time (stable: ties keep file order).
    pub fn messages_by_log_time(&self) -> Result<Vec<LogMessage>, OpenError> {
        let mut all = self.messages().collect::<Result<Vec<_>, _>>()?;
        all.sort_by_key(|m| m.log_time);
        Ok(all)
    }

    /// The topics, sorted.
    pub fn topics(&self) -> Vec<String> {
        let set: BTreeSet<&str> = self
            .summary
            .channels
            .values()
            .map(|c| c.topic.as_str())
            .collect();
        set.into_iter().map(String::from).collect()
    }

    /// The messages of one topic, in log-time order (stable); reads only the chunks that hold
    /// the topic. An unknown topic is an error (naming the topics there are).
    pub fn topic_messages(&self, topic: &str) -> Result<Vec<LogMessage>, OpenError> {
        Ok(self
            .channel_messages(topic)?
            .into_iter()
            .map(|(_, _, m)| m)
            .collect())
    }

    /// [`topic_messages`](Self::topic_messages) with each message's channel id and the
    /// offset of the chunk holding it.
    fn channel_messages(&self, topic: &str) -> Result<Vec<(u16, usize, LogMessage)>, OpenError> {
        let ids = self.topic_channels(topic)?;
        let mut chunks: Vec<&records::ChunkIndex> = self
            .summary
            .chunk_indexes
            .iter()
            .filter(|c| {
                c.message_index_offsets.is_empty()
                    || c.message_index_offsets.keys().any(|id| ids.contains(id))
            })
            .collect();
        chunks.sort_by_key(|c| c.chunk_start_offset);
        let mut out = Vec::new();
        for c in chunks {
            // Checked at open: the chunk lies inside the data section.
            let offset = usize::try_from(c.chunk_start_offset).unwrap_or(usize::MAX);
            for (id, m) in self.chunk_at(offset)? {
                if ids.contains(&id) {
                    out.push((id, offset, m));
                }
            }
        }
        out.sort_by_key(|(_, _, m)| m.log_time);
        Ok(out)
    }

    /// The channel ids of `topic`; an unknown topic is an error.
    fn topic_channels(&self, topic: &str) -> Result<BTreeSet<u16>, OpenError> {
        let ids: BTreeSet<u16> = self
            .summary
            .channels
            .values()
            .filter(|c| c.topic == topic)
            .map(|c| c.id)
            .collect();
        if ids.is_empty() {
            return Err(OpenError::UnknownTopic {
                path: self.path.clone(),
                topic: topic.to_string(),
                topics: walk::one_line(&self.topics().join(", ")),
            });
        }
        Ok(ids)
    }

    /// How the messages of channel `id` are decoded.
    fn payload(&self, id: u16) -> Result<Payload, OpenError> {
        let Some(c) = self.summary.channels.get(&id) else {
            return Err(OpenError::unsupported(
                &self.path,
                &format!("no channel {id}"),
            ));
        };
        let schema = c
            .schema
            .as_ref()
            .map(|s| (s.name.as_str(), s.encoding.as_str()));
        match (c.message_encoding.as_str(), schema) {
            (schemas::MESSAGE_ENCODING, _) => Ok(Payload::Json),
            (schemas::CDR_MESSAGE_ENCODING, Some((name, schemas::CDR_SCHEMA_ENCODING))) => {
                match name {
                    schemas::ARM_STATE_NAME => Ok(Payload::ArmState),
                    schemas::ARM_COMMAND_NAME => Ok(Payload::ArmCommand),
                    schemas::TBG_STATE_NAME => Ok(Payload::TbgState),
                    other => Err(OpenError::unsupported(
                        &self.path,
                        &format!("{}: CDR schema {other:?} is not a kairos record", c.topic),
                    )),
                }
            }
            (encoding, schema) => Err(OpenError::unsupported(
                &self.path,
                &format!(
                    "{}: message encoding {encoding:?} with schema {schema:?}: this reader decodes json and kairos cdr",
                    c.topic
                ),
            )),
        }
    }

    /// The messages of one topic decoded as `T`, in log-time order.
    ///
    /// JSON messages are parsed as `T`. CDR messages (`/arm/<name>/state`, `/command`,
    /// `/tbg`) are decoded into their record ([`ArmState`](crate::ArmState),
    /// [`ArmCommand`](crate::ArmCommand), [`TbgState`](crate::TbgState), bit-exact), which is
    /// then converted to `T` through its JSON form: `T` = the record itself, or any type
    /// that deserialises from the record's JSON (e.g. [`serde_json::Value`]).
    pub fn read_topic<T: DeserializeOwned>(&self, topic: &str) -> Result<Vec<T>, OpenError> {
        let msgs = self.channel_messages(topic)?;
        let mut payloads = BTreeMap::new();
        for id in self.topic_channels(topic)? {
            payloads.insert(id, self.payload(id)?);
        }
        msgs.iter()
            .enumerate()
            .map(|(index, (id, offset, m))| {
                let decode_err = |source| OpenError::Decode {
                    path: self.path.clone(),
                    topic: walk::one_line(topic),
                    index,
                    source,
                };
                let cdr_err = |e: CdrError| {
                    OpenError::corrupt(
                        &self.path,
                        *offset,
                        format!("{topic} message {index} (in this chunk): CDR: {e}"),
                    )
                };
                let value = match payloads.get(id).copied().unwrap_or(Payload::Json) {
                    Payload::Json => return serde_json::from_slice(&m.data).map_err(decode_err),
                    Payload::ArmState => json_form(&ArmState::from_cdr(&m.data).map_err(cdr_err)?),
                    Payload::ArmCommand => {
                        json_form(&ArmCommand::from_cdr(&m.data).map_err(cdr_err)?)
                    }
                    Payload::TbgState => json_form(&TbgState::from_cdr(&m.data).map_err(cdr_err)?),
                }
                .map_err(decode_err)?;
                T::deserialize(value).map_err(decode_err)
            })
            .collect()
    }

    /// The messages of one topic as JSON values, in log-time order (CDR records in their
    /// JSON form, as [`read_topic`](Self::read_topic) describes).
    pub fn json_messages(&self, topic: &str) -> Result<Vec<serde_json::Value>, OpenError> {
        self.read_topic(topic)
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

/// Iterator over a log's messages in file order; see [`LogFile::messages`]. Stops after the
/// first error.
pub struct Messages<'a> {
    log: &'a LogFile,
    walk: Walk<'a>,
    /// Decoded messages of the current chunk not yet yielded.
    pending: VecDeque<LogMessage>,
    failed: bool,
}

impl std::fmt::Debug for Messages<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Messages")
            .field("path", &self.log.path)
            .field("offset", &self.walk.pos())
            .finish_non_exhaustive()
    }
}

impl Iterator for Messages<'_> {
    type Item = Result<LogMessage, OpenError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(m) = self.pending.pop_front() {
                return Some(Ok(m));
            }
            if self.failed {
                return None;
            }
            let rec = match self.walk.next() {
                None => return None,
                Some(Ok(rec)) => rec,
                Some(Err(past)) => {
                    self.failed = true;
                    let reason = past.describe(self.log.data.len());
                    return Some(Err(OpenError::corrupt(&self.log.path, past.offset, reason)));
                }
            };
            match rec.opcode {
                op::DATA_END | op::FOOTER => return None,
                op::CHUNK | op::MESSAGE => match self.log.decoded(&rec) {
                    Ok(ms) => self.pending.extend(ms.into_iter().map(|(_, m)| m)),
                    Err(e) => {
                        self.failed = true;
                        return Some(Err(e));
                    }
                },
                _ => {}
            }
        }
    }
}
