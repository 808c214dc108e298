//! [`recover`]: a crashed run's `.partial` file → a valid, indexed MCAP.

use std::borrow::Cow;
use std::collections::{BTreeMap, BTreeSet};
use std::fs::{self, File};
use std::io::{BufWriter, Cursor, Seek, Write};
use std::path::{Path, PathBuf};

use mcap::records::{self, Metadata, Record, op};
use mcap::{Attachment, Compression, McapError, WriteOptions, Writer};
use serde::Serialize;

use crate::RECOVERY_METADATA;
use crate::error::{IoFailure, McapFailure, RecoverError};
use crate::reader::{check_header, read_input};
use crate::sink::finish_synced;
use crate::walk::{self, Framed, Walk};

/// A chunk [`recover`] could not decode, and so left out: a gap in the recovered log.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct DroppedChunk {
    /// Offset of the chunk record in the input.
    pub offset: u64,
    /// Log time of its first and last message, ns, from its header (`None` when the record
    /// is too short to hold them).
    pub log_time_ns: Option<[u64; 2]>,
    /// Messages it held, from the message index records its writer put after it (`None`
    /// when there are none).
    pub messages: Option<u64>,
    /// Why it could not be decoded.
    pub reason: String,
}

impl std::fmt::Display for DroppedChunk {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "chunk at byte {}", self.offset)?;
        if let Some([a, b]) = self.log_time_ns {
            write!(
                f,
                ", log time {:.3}..{:.3} s",
                a as f64 * 1e-9,
                b as f64 * 1e-9
            )?;
        }
        match self.messages {
            Some(n) => write!(f, ", {n} message(s)")?,
            None => write!(f, ", an unknown number of messages")?,
        }
        write!(f, " ({})", self.reason)
    }
}

/// What [`recover`] kept and dropped.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct RecoverReport {
    /// The input file.
    pub input: PathBuf,
    /// The recovered file.
    pub output: PathBuf,
    /// Messages kept.
    pub messages: u64,
    /// Attachments kept.
    pub attachments: u64,
    /// Metadata records kept.
    pub metadata: u64,
    /// Schemas kept.
    pub schemas: u64,
    /// Channels kept.
    pub channels: u64,
    /// Complete chunks copied.
    pub chunks: u64,
    /// Chunks skipped as unreadable (bad CRC, bad compression): `dropped.len()`.
    pub dropped_chunks: u64,
    /// Each chunk skipped, in file order.
    pub dropped: Vec<DroppedChunk>,
    /// Records skipped (unreadable, or a message of an unknown channel, ...).
    pub dropped_records: u64,
    /// Bytes after the last complete record: the truncated tail (e.g. the open chunk).
    pub dropped_bytes: u64,
    /// The input was a finished file (it reached its data-end record).
    pub finished: bool,
    /// Something may be missing: the input was not finished (whatever its writer had not
    /// flushed, and its `results` metadata, are gone) or something was dropped.
    pub lossy: bool,
}

/// Turns a log that its writer never finished (a killed run's `.partial` file: no summary,
/// no footer, the last chunk cut short) into a valid indexed MCAP at `output` holding the
/// messages of every complete chunk, the schemas and channels, and the metadata and
/// attachments found. A finished file is copied whole.
///
/// The input is validated first (a directory, an empty file, not MCAP, cut inside the
/// header: an error naming it). The result is written to a temporary file next to `output`
/// and renamed on success, so on any error nothing is created at `output`. `output` must
/// not be the input.
///
/// # Errors
///
/// [`RecoverError::Input`] when the input cannot be read or is not MCAP (its header);
/// [`RecoverError::NoOutputFile`], [`RecoverError::OutputIsDirectory`] or
/// [`RecoverError::SameFile`] for a bad output path; [`RecoverError::Write`] or
/// [`RecoverError::WriteMcap`] when writing the output fails.
pub fn recover(input: &Path, output: &Path) -> Result<RecoverReport, RecoverError> {
    let data = read_input(input)?;
    let (header, start) = check_header(input, &data)?;
    check_output(input, output)?;

    let dir = match output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    fs::create_dir_all(&dir).map_err(|e| IoFailure::new(&dir, "create directory", e))?;
    let name = output
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.recover-{}.tmp", std::process::id()));
    let result = recover_to_file(&data, start, &header, &tmp, output).and_then(|mut report| {
        fs::rename(&tmp, output)
            .map_err(|e| IoFailure::new(output, "rename the recovered file to", e))?;
        report.input = input.to_path_buf();
        report.output = output.to_path_buf();
        Ok(report)
    });
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// [`recover`] in memory: `data` is the input file's bytes (`input` only names it in errors
/// and the report), the result is the recovered file's bytes. Writes no file.
///
/// # Errors
///
/// [`RecoverError::Input`] for an empty input or one that is not MCAP (its header);
/// [`RecoverError::WriteMcap`] when the MCAP writer refuses the output.
pub fn recover_bytes(input: &Path, data: &[u8]) -> Result<(Vec<u8>, RecoverReport), RecoverError> {
    if data.is_empty() {
        return Err(crate::OpenError::Empty {
            path: input.to_path_buf(),
        }
        .into());
    }
    let (header, start) = check_header(input, data)?;
    let w = writer(&header, Cursor::new(Vec::new()), input)?;
    let (mut report, mut w) = copy_records(data, start, w, input)?;
    w.finish()
        .map_err(|e| McapFailure::new(input, "finish the recovered MCAP", e))?;
    report.input = input.to_path_buf();
    Ok((w.into_inner().into_inner(), report))
}

fn recover_to_file(
    data: &[u8],
    start: usize,
    header: &records::Header,
    tmp: &Path,
    output: &Path,
) -> Result<RecoverReport, RecoverError> {
    let file = File::create(tmp).map_err(|e| IoFailure::new(tmp, "create", e))?;
    let w = writer(header, BufWriter::with_capacity(1 << 20, file), tmp)?;
    let (report, w) = copy_records(data, start, w, output)?;
    finish_synced::<RecoverError>(w, output, "finish the recovered MCAP", tmp)?;
    Ok(report)
}

fn writer<W: Write + Seek>(
    header: &records::Header,
    sink: W,
    path: &Path,
) -> Result<Writer<W>, RecoverError> {
    Ok(WriteOptions::new()
        .compression(Some(Compression::Zstd))
        .compression_threads(0)
        .profile(header.profile.clone())
        .library(header.library.clone())
        .create(sink)
        .map_err(|e| McapFailure::new(path, "start MCAP", e))?)
}

fn check_output(input: &Path, output: &Path) -> Result<(), RecoverError> {
    let Some(name) = output.file_name() else {
        return Err(RecoverError::NoOutputFile {
            path: output.to_path_buf(),
        });
    };
    if output.is_dir() {
        return Err(RecoverError::OutputIsDirectory {
            path: output.to_path_buf(),
        });
    }
    let canonical_out = output.canonicalize().ok().or_else(|| {
        let parent = match output.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        parent.canonicalize().ok().map(|p| p.join(name))
    });
    if let (Ok(a), Some(b)) = (input.canonicalize(), canonical_out)
        && a == b
    {
        return Err(RecoverError::SameFile {
            path: input.to_path_buf(),
        });
    }
    Ok(())
}

/// Whether a writer error comes from the input's content (skip the record) rather than from
/// writing (give up).
fn is_content_error(e: &McapError) -> bool {
    matches!(
        e,
        McapError::ConflictingSchemas(_)
            | McapError::ConflictingChannels(_)
            | McapError::UnknownSchema(..)
            | McapError::UnknownChannel(..)
            | McapError::InvalidSchemaId
    )
}

struct Copier<W: Write + Seek> {
    w: Writer<W>,
    report: RecoverReport,
    schemas: BTreeSet<u16>,
    channels: BTreeSet<u16>,
    output: PathBuf,
}

impl<W: Write + Seek> Copier<W> {
    fn check(&mut self, r: Result<(), McapError>, op: &'static str) -> Result<(), RecoverError> {
        match r {
            Ok(()) => Ok(()),
            Err(e) if is_content_error(&e) => {
                self.report.dropped_records += 1;
                Ok(())
            }
            Err(e) => Err(McapFailure::new(&self.output, op, e).into()),
        }
    }

    /// Copies a schema, channel, message, metadata or attachment record.
    fn record(&mut self, rec: Record<'_>) -> Result<(), RecoverError> {
        match rec {
            Record::Schema { header, data } => {
                let r = self
                    .w
                    .add_schema_with_id(header.id, &header.name, &header.encoding, &data)
                    .map(|_| ());
                if r.is_ok() && self.schemas.insert(header.id) {
                    self.report.schemas += 1;
                }
                self.check(r, "write schema")
            }
            Record::Channel(c) => {
                let r = self
                    .w
                    .add_channel_with_id(
                        c.id,
                        c.schema_id,
                        &c.topic,
                        &c.message_encoding,
                        &c.metadata,
                    )
                    .map(|_| ());
                if r.is_ok() && self.channels.insert(c.id) {
                    self.report.channels += 1;
                }
                self.check(r, "write channel")
            }
            Record::Message { header, data } => {
                if !self.channels.contains(&header.channel_id) {
                    self.report.dropped_records += 1;
                    return Ok(());
                }
                let r = self.w.write_to_known_channel(&header, &data);
                if r.is_ok() {
                    self.report.messages += 1;
                }
                self.check(r, "write message")
            }
            Record::Metadata(m) => {
                let r = self.w.write_metadata(&m);
                if r.is_ok() {
                    self.report.metadata += 1;
                }
                self.check(r, "write metadata")
            }
            Record::Attachment { header, data, .. } => {
                let r = self.w.attach(&Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data: Cow::Borrowed(&data),
                });
                if r.is_ok() {
                    self.report.attachments += 1;
                }
                self.check(r, "write attachment")
            }
            // Indexes and statistics are rebuilt by the writer; private records are dropped.
            _ => Ok(()),
        }
    }

    /// Copies a chunk's records if the whole chunk decodes; else records it as dropped.
    fn chunk(
        &mut self,
        rec: &Framed<'_>,
        parsed: Option<(records::ChunkHeader, &[u8])>,
    ) -> Result<(), RecoverError> {
        // Decode the whole chunk before copying any of it: a chunk counts only when complete.
        let failure = match parsed {
            None => walk::parse(rec).err().unwrap_or_default(),
            Some((header, data)) => match walk::chunk_records(header, data) {
                Ok(records) => {
                    for r in records {
                        self.record(r)?;
                    }
                    self.report.chunks += 1;
                    return Ok(());
                }
                Err((reason, _)) => reason,
            },
        };
        let time = |at: usize| {
            rec.body.get(at..at + 8).map(|b| {
                let mut w = [0u8; 8];
                w.copy_from_slice(b);
                u64::from_le_bytes(w)
            })
        };
        self.report.dropped.push(DroppedChunk {
            offset: rec.offset as u64,
            log_time_ns: time(0).zip(time(8)).map(|(a, b)| [a, b]),
            messages: None,
            reason: failure,
        });
        self.report.dropped_chunks += 1;
        Ok(())
    }

    /// Writes metadata `recovery`, naming what was dropped.
    fn note_losses(&mut self) -> Result<(), RecoverError> {
        let r = &self.report;
        let mut m = BTreeMap::new();
        m.insert("finished".to_string(), r.finished.to_string());
        m.insert("dropped_chunks".to_string(), r.dropped_chunks.to_string());
        m.insert("dropped_records".to_string(), r.dropped_records.to_string());
        m.insert("dropped_bytes".to_string(), r.dropped_bytes.to_string());
        let gaps: Vec<String> = r.dropped.iter().map(ToString::to_string).collect();
        m.insert("dropped".to_string(), gaps.join("; "));
        self.w
            .write_metadata(&Metadata {
                name: RECOVERY_METADATA.to_string(),
                metadata: m,
            })
            .map_err(|e| McapFailure::new(&self.output, "write metadata `recovery`", e).into())
    }
}

fn copy_records<W: Write + Seek>(
    data: &[u8],
    start: usize,
    w: Writer<W>,
    output: &Path,
) -> Result<(RecoverReport, Writer<W>), RecoverError> {
    let mut c = Copier {
        w,
        report: RecoverReport {
            input: PathBuf::new(),
            output: PathBuf::new(),
            messages: 0,
            attachments: 0,
            metadata: 0,
            schemas: 0,
            channels: 0,
            chunks: 0,
            dropped_chunks: 0,
            dropped: Vec::new(),
            dropped_records: 0,
            dropped_bytes: 0,
            finished: false,
            lossy: false,
        },
        schemas: BTreeSet::new(),
        channels: BTreeSet::new(),
        output: output.to_path_buf(),
    };

    // Walk the top-level records by their framing (opcode, u64 length, body): a record
    // whose length runs past the end (e.g. an open chunk's placeholder length) ends the walk.
    // The message indexes right after a dropped chunk count its messages.
    let mut walker = Walk::new(data, start);
    let mut counting: Option<usize> = None;
    for rec in walker.by_ref() {
        let Ok(rec) = rec else { break };
        if let Some(k) = counting {
            if let Some(n) = walk::index_entries(&rec) {
                let m = &mut c.report.dropped[k].messages;
                *m = Some(m.unwrap_or(0).saturating_add(n));
                continue;
            }
            counting = None;
        }
        if rec.opcode == op::CHUNK {
            let before = c.report.dropped.len();
            match walk::parse(&rec) {
                Ok(Record::Chunk { header, data }) => c.chunk(&rec, Some((header, &data)))?,
                _ => c.chunk(&rec, None)?,
            }
            if c.report.dropped.len() > before {
                counting = Some(before);
            }
            continue;
        }
        let Ok(parsed) = walk::parse(&rec) else {
            c.report.dropped_records += 1;
            continue;
        };
        match parsed {
            Record::DataEnd(_) => {
                c.report.finished = true;
                break;
            }
            Record::Footer(_) => break,
            other => c.record(other)?,
        }
    }
    if !c.report.finished {
        c.report.dropped_bytes = (data.len() - walker.pos()) as u64;
    }
    let r = &mut c.report;
    r.lossy = !r.finished || r.dropped_chunks > 0 || r.dropped_records > 0 || r.dropped_bytes > 0;
    if r.lossy {
        c.note_losses()?;
    }
    Ok((c.report, c.w))
}
