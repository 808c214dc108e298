//! [`recover`]: a crashed run's `.partial` file → a valid, indexed MCAP.

use std::borrow::Cow;
use std::collections::BTreeSet;
use std::fs::{self, File};
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{self, Record, op};
use mcap::{Attachment, Compression, McapError, WriteOptions};
use serde::Serialize;

use crate::error::{IoFailure, McapFailure, RecoverError};
use crate::reader::{check_header, read_input};
use crate::sink::finish_synced;
use crate::worker::McapWriter;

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
    /// Chunks skipped as unreadable (bad CRC, bad compression).
    pub dropped_chunks: u64,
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
    let result = copy_records(&data, start, &header, &tmp, output).and_then(|mut report| {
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

struct Copier {
    w: McapWriter,
    report: RecoverReport,
    schemas: BTreeSet<u16>,
    channels: BTreeSet<u16>,
    output: PathBuf,
}

impl Copier {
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

    fn chunk(&mut self, header: records::ChunkHeader, data: &[u8]) -> Result<(), RecoverError> {
        // Decode the whole chunk before copying any of it: a chunk counts only when complete.
        let records = mcap::read::ChunkReader::new(header, data)
            .and_then(|r| r.collect::<Result<Vec<_>, _>>());
        match records {
            Ok(records) => {
                for rec in records {
                    self.record(rec)?;
                }
                self.report.chunks += 1;
            }
            Err(_) => self.report.dropped_chunks += 1,
        }
        Ok(())
    }
}

fn copy_records(
    data: &[u8],
    start: usize,
    header: &records::Header,
    tmp: &Path,
    output: &Path,
) -> Result<RecoverReport, RecoverError> {
    let file = File::create(tmp).map_err(|e| IoFailure::new(tmp, "create", e))?;
    let w = WriteOptions::new()
        .compression(Some(Compression::Zstd))
        .compression_threads(0)
        .profile(header.profile.clone())
        .library(header.library.clone())
        .create(BufWriter::with_capacity(1 << 20, file))
        .map_err(|e| McapFailure::new(tmp, "start MCAP", e))?;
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
    let mut pos = start;
    while data.len() - pos >= 9 {
        let opcode = data[pos];
        let mut len = [0u8; 8];
        len.copy_from_slice(&data[pos + 1..pos + 9]);
        let Some(end) = usize::try_from(u64::from_le_bytes(len))
            .ok()
            .and_then(|l| l.checked_add(pos + 9))
            .filter(|&end| end <= data.len())
        else {
            break;
        };
        let body = &data[pos + 9..end];
        pos = end;
        let rec = match mcap::parse_record(opcode, body) {
            Ok(rec) => rec,
            Err(_) => {
                if opcode == op::CHUNK {
                    c.report.dropped_chunks += 1;
                } else {
                    c.report.dropped_records += 1;
                }
                continue;
            }
        };
        match rec {
            Record::DataEnd(_) => {
                c.report.finished = true;
                break;
            }
            Record::Footer(_) => break,
            Record::Chunk { header, data } => c.chunk(header, &data)?,
            other => c.record(other)?,
        }
    }
    if !c.report.finished {
        c.report.dropped_bytes = (data.len() - pos) as u64;
    }
    let r = &mut c.report;
    r.lossy = !r.finished || r.dropped_chunks > 0 || r.dropped_records > 0 || r.dropped_bytes > 0;

    let report = c.report.clone();
    finish_synced::<RecoverError>(c.w, output, "finish the recovered MCAP", tmp)?;
    Ok(report)
}
