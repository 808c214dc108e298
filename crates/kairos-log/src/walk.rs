//! The bounds a hostile file meets before the `mcap` crate parses any of it: top-level record
//! framing, chunk sizes and the byte ranges an index names, each checked against the file,
//! every failure located at a byte offset.
//!
//! The `mcap` crate (vendored under `vendor/mcap`, see its `PATCHES.md`) checks the lengths
//! *inside* a record; this module checks the lengths that decide which bytes a record is and
//! how much memory decoding it may take.

use mcap::McapError;
use mcap::records::{self, ChunkHeader, Record, op};

/// A chunk may claim at most this many uncompressed bytes per compressed byte (plus
/// [`MIN_CHUNK_ALLOWANCE`]). kairos logs compress 2–5× (JSON and CDR floats under zstd); a
/// claim far beyond that is corruption, and believing it would size memory by a number from
/// the file rather than by the file.
pub(crate) const MAX_CHUNK_RATIO: u64 = 1024;

/// Uncompressed bytes any chunk may claim whatever its compressed size.
pub(crate) const MIN_CHUNK_ALLOWANCE: u64 = 1 << 20;

/// Bytes of a record's opcode and length.
pub(crate) const FRAMING: usize = 1 + 8;

/// One top-level record, framed but not parsed.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Framed<'a> {
    /// Offset of its opcode in the file.
    pub offset: usize,
    pub opcode: u8,
    pub body: &'a [u8],
}

/// A record whose length runs past the end of the file.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PastEnd {
    /// Offset of its opcode.
    pub offset: usize,
    pub opcode: u8,
    /// Its length field, or `None` when the file ends inside the framing itself.
    pub len: Option<u64>,
}

impl PastEnd {
    /// The reason, for a located error.
    pub fn describe(&self, file_len: usize) -> String {
        match self.len {
            Some(len) => format!(
                "record of opcode {:#04x} and length {len} runs past the end of the file ({file_len} bytes)",
                self.opcode
            ),
            None => format!("the file ({file_len} bytes) ends inside a record's opcode and length"),
        }
    }
}

/// Walks top-level records from `pos` by their framing (opcode, u64 length, body). Yields
/// each record whose body lies inside `data`; the first that does not ends the walk as
/// `Err(PastEnd)`. Ends quietly at the end of `data`.
pub(crate) struct Walk<'a> {
    data: &'a [u8],
    pos: usize,
    done: bool,
}

impl<'a> Walk<'a> {
    pub fn new(data: &'a [u8], pos: usize) -> Self {
        Walk {
            data,
            pos,
            done: false,
        }
    }

    /// Offset of the next record (after the walk: of the first byte not walked).
    pub fn pos(&self) -> usize {
        self.pos
    }
}

impl<'a> Iterator for Walk<'a> {
    type Item = Result<Framed<'a>, PastEnd>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done || self.pos >= self.data.len() {
            return None;
        }
        let offset = self.pos;
        let rest = &self.data[offset..];
        let (&[opcode], tail) = rest.split_first_chunk::<1>()?;
        let Some((len, _)) = tail.split_first_chunk::<8>() else {
            self.done = true;
            return Some(Err(PastEnd {
                offset,
                opcode,
                len: None,
            }));
        };
        let len = u64::from_le_bytes(*len);
        let end = usize::try_from(len)
            .ok()
            .and_then(|l| l.checked_add(offset + FRAMING))
            .filter(|&end| end <= self.data.len());
        let Some(end) = end else {
            self.done = true;
            return Some(Err(PastEnd {
                offset,
                opcode,
                len: Some(len),
            }));
        };
        self.pos = end;
        Some(Ok(Framed {
            offset,
            opcode,
            body: &self.data[offset + FRAMING..end],
        }))
    }
}

/// The byte range `offset .. offset + length` an index names, if it lies inside a file of
/// `file_len` bytes.
pub(crate) fn index_range(file_len: usize, offset: u64, length: u64) -> Option<(usize, usize)> {
    let start = usize::try_from(offset).ok()?;
    let end = start.checked_add(usize::try_from(length).ok()?)?;
    (end <= file_len).then_some((start, end))
}

/// Checks that a chunk's uncompressed size is one its compressed bytes can plausibly hold
/// (see [`MAX_CHUNK_RATIO`]).
pub(crate) fn check_chunk_size(header: &ChunkHeader) -> Result<(), String> {
    let allowed = if header.compression.is_empty() {
        header.compressed_size
    } else {
        header
            .compressed_size
            .saturating_mul(MAX_CHUNK_RATIO)
            .saturating_add(MIN_CHUNK_ALLOWANCE)
    };
    if header.uncompressed_size > allowed {
        return Err(format!(
            "chunk claims {} uncompressed bytes from {} {} bytes (at most {allowed} believable)",
            header.uncompressed_size,
            header.compressed_size,
            if header.compression.is_empty() {
                "uncompressed"
            } else {
                header.compression.as_str()
            }
        ));
    }
    Ok(())
}

/// Decodes a whole chunk (size-checked first); the records inside it, owned, or why not.
/// `Err` carries the reason and the messages decoded before the failure.
pub(crate) fn chunk_records(
    header: ChunkHeader,
    data: &[u8],
) -> Result<Vec<Record<'static>>, (String, u64)> {
    check_chunk_size(&header).map_err(|e| (e, 0))?;
    let mut out = Vec::new();
    let reader = mcap::read::ChunkReader::new(header, data).map_err(|e| (describe(&e), 0))?;
    for rec in reader {
        match rec {
            Ok(r) => out.push(r.into_owned()),
            Err(e) => {
                let seen = out
                    .iter()
                    .filter(|r| matches!(r, Record::Message { .. }))
                    .count() as u64;
                return Err((describe(&e), seen));
            }
        }
    }
    Ok(out)
}

/// An `mcap` error in words (its own `Display`, with CRC failures spelled out), on one line.
pub(crate) fn describe(e: &McapError) -> String {
    match e {
        McapError::BadChunkCrc { saved, calculated } => {
            format!("bad chunk CRC (stored {saved:#010x}, computed {calculated:#010x})")
        }
        e => one_line(&e.to_string()),
    }
}

/// `text` (a name from the file, or a message quoting one) with its control characters
/// escaped (`\n`, `\u{1b}`), so an error stays one line whatever the file holds.
pub(crate) fn one_line(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// A top-level record parsed, or the parse error in words.
pub(crate) fn parse<'a>(rec: &Framed<'a>) -> Result<Record<'a>, String> {
    mcap::parse_record(rec.opcode, rec.body)
        .map_err(|e| format!("record of opcode {:#04x}: {}", rec.opcode, describe(&e)))
}

/// The message-index entries of a top-level message index record (for counting the messages
/// of a chunk that could not be decoded).
pub(crate) fn index_entries(rec: &Framed<'_>) -> Option<u64> {
    if rec.opcode != op::MESSAGE_INDEX {
        return None;
    }
    match mcap::parse_record(rec.opcode, rec.body) {
        Ok(Record::MessageIndex(records::MessageIndex { records, .. })) => {
            Some(records.len() as u64)
        }
        _ => None,
    }
}
