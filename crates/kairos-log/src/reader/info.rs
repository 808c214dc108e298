//! What is in a log at a glance: [`Info`] (times, channels with counts and rates,
//! attachments, metadata, chunks and compression), from the summary's statistics or by
//! counting.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

use serde::Serialize;

use super::LogFile;
use crate::error::OpenError;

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

impl LogFile {
    /// Message count per channel id, from the statistics record (or by counting).
    pub(super) fn count(&self) -> Result<(BTreeMap<u16, u64>, u64, u64), OpenError> {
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
}
