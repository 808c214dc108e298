//! The stored messages: every message in file order ([`Messages`]), by log time, or one
//! topic's messages read through the chunk indexes; still undecoded ([`LogMessage`]).

use std::collections::{BTreeSet, VecDeque};

use mcap::records::{self, Record, op};

use super::LogFile;
use crate::error::OpenError;
use crate::walk::{self, Framed, Walk};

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

impl LogFile {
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
    ///
    /// # Errors
    ///
    /// [`OpenError::Corrupt`] at the first damaged record or chunk, or a message of a channel
    /// the summary does not list.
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
    ///
    /// # Errors
    ///
    /// [`OpenError::UnknownTopic`]; [`OpenError::Corrupt`] when a chunk holding the topic is
    /// damaged or is not where its index says.
    pub fn topic_messages(&self, topic: &str) -> Result<Vec<LogMessage>, OpenError> {
        Ok(self
            .channel_messages(topic)?
            .into_iter()
            .map(|(_, _, m)| m)
            .collect())
    }

    /// [`topic_messages`](Self::topic_messages) with each message's channel id and the
    /// offset of the chunk holding it.
    pub(super) fn channel_messages(
        &self,
        topic: &str,
    ) -> Result<Vec<(u16, usize, LogMessage)>, OpenError> {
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
    pub(super) fn topic_channels(&self, topic: &str) -> Result<BTreeSet<u16>, OpenError> {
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
