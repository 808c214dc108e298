//! The framing checks a file meets before anything in it is believed: the input is a regular,
//! non-empty file; the magic and header record; the footer record and where it says the
//! summary starts.

use std::fs;
use std::io::Read;
use std::path::Path;

use mcap::MAGIC;
use mcap::records::{self, op};

use crate::error::{IoFailure, OpenError};
use crate::walk::{self, FRAMING};

/// Bytes of the magic plus a header record's opcode and length.
pub(super) const HEADER_PREFIX: usize = 8 + 1 + 8;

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
pub(super) fn check_footer(
    path: &Path,
    data: &[u8],
    data_start: usize,
) -> Result<usize, OpenError> {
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
