//! The sink: the caller's side of the writer thread ([`crate::worker`]). [`Sink`] checks
//! times and numbers, encodes each message into the current batch, hands batches over when
//! they are full or a flush is due, and finally closes the MCAP file (metadata `results`,
//! summary, footer, sync, rename).

use std::collections::BTreeMap;
use std::fs::{self, File};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::{Arc, mpsc};

use mcap::records::Metadata;
use mcap::{Compression, WriteOptions};
use serde::Serialize;

use crate::RESULTS_METADATA;
use crate::cdr::CdrRecord;
use crate::decimation::FlushSchedule;
use crate::error::{CreateError, IoFailure, McapFailure, WriteError};
use crate::options::{LogCompression, LogOptions};
use crate::records::CheckFinite;
use crate::worker::{Batch, Entry, McapWriter, Worker};

/// A batch goes to the writer thread when the next message is this much simulated time
/// after its first one, ns (10 ticks at 1 kHz) ...
///
/// Each hand-over costs the caller a few microseconds, mostly waking the writer thread when
/// it waits for work: measured on the 2-core machine with 4 arms, 1 ms batches (one per tick)
/// cost the caller ~1.3 µs per arm-tick in all, 10 ms batches ~0.6 µs, 50 ms batches ~0.4 µs.
/// The batch size changes nothing in the file (chunks and flushes do not depend on it).
const BATCH_NS: u64 = 10_000_000;
/// ... or when it holds this many messages ...
const BATCH_MESSAGES: usize = 1024;
/// ... or this many payload bytes.
const BATCH_BYTES: usize = 64 << 10;
/// Batches that may wait for the writer thread before the caller blocks: with 10 ms batches
/// about 1.3 s of simulated time (of wall time in real-time mode), so only a disk stalling
/// that long blocks the control loop, while at most `QUEUE_BATCHES × BATCH_BYTES` = 8 MiB
/// (plus one message) is in flight. A faster-than-real-time run whose writer cannot keep
/// up waits here: that is the back-pressure.
const QUEUE_BATCHES: usize = 128;

/// Counters of a [`RunLog`](crate::RunLog) so far.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct WriterStats {
    /// Messages accepted (encoded and queued for the writer thread).
    pub messages: u64,
    /// Payload bytes accepted (CDR or JSON, before framing and compression).
    pub payload_bytes: u64,
    /// Flushes requested (closed chunk + data handed to the OS), including the one at
    /// creation; the writer thread does each when it reaches it.
    pub flushes: u64,
    /// Messages before the last flush: once the writer thread has done that flush (see
    /// [`RunLog::wait_written`](crate::RunLog::wait_written)), what a kill would keep.
    pub flushed_messages: u64,
    /// Simulated time of the message that triggered the last flush, s (0 for creation).
    pub last_flush_t: f64,
}

/// A channel of the file and its next sequence number.
#[derive(Debug)]
pub(crate) struct Chan {
    pub(crate) id: u16,
    pub(crate) seq: u32,
    pub(crate) topic: String,
}

/// Where the writer thread stands.
#[derive(Debug)]
enum State {
    Running(Worker),
    /// Stopped at a write error (already returned once).
    Failed(Arc<WriteError>),
    Finished,
}

/// Opens the MCAP writer on the `.partial` file with the options' compression, compressed
/// in the writer thread itself (one zstd pool per run would oversubscribe a sweep).
pub(crate) fn open_writer(
    file: File,
    partial: &Path,
    options: &LogOptions,
) -> Result<McapWriter, CreateError> {
    let (compression, level) = match options.compression {
        LogCompression::Zstd => (
            Some(Compression::Zstd),
            u32::try_from(options.compression_level).unwrap_or(0),
        ),
        // 0: lz4's own default, its fast mode.
        LogCompression::Lz4 => (Some(Compression::Lz4), 0),
        LogCompression::None => (None, 0),
    };
    WriteOptions::new()
        .compression(compression)
        .compression_level(level)
        .compression_threads(0)
        .chunk_size(Some(WriteOptions::DEFAULT_CHUNK_SIZE))
        .profile("")
        .library(format!(
            "kairos-log/{}; {}",
            env!("CARGO_PKG_VERSION"),
            mcap::LIBRARY_IDENTIFIER
        ))
        .create(BufWriter::with_capacity(1 << 20, file))
        .map_err(|e| McapFailure::new(partial, "start MCAP", e).into())
}

/// The caller's side: checks, encoding into the current batch, counters.
#[derive(Debug)]
pub(crate) struct Sink {
    /// The `.partial` file being written (named in errors).
    path: PathBuf,
    state: State,
    batch: Batch,
    /// Log time of the batch's first message.
    batch_start_ns: u64,
    flushes: FlushSchedule,
    stats: WriterStats,
    latest_ns: u64,
    /// Acknowledges the last flush handed to the writer thread once it is on disk.
    prev_flush: Option<mpsc::Receiver<()>>,
}

impl Sink {
    /// Hands the writer (everything before the first message written and flushed) to its
    /// thread.
    pub(crate) fn start(
        w: McapWriter,
        partial: PathBuf,
        flush_interval: f64,
    ) -> Result<Self, CreateError> {
        let worker = Worker::spawn(
            w,
            partial.clone(),
            QUEUE_BATCHES,
            BATCH_BYTES + BATCH_BYTES / 4,
            BATCH_MESSAGES,
        )?;
        let batch = worker.fresh_batch();
        Ok(Sink {
            path: partial,
            state: State::Running(worker),
            batch,
            batch_start_ns: 0,
            flushes: FlushSchedule::new(flush_interval),
            stats: WriterStats {
                flushes: 1,
                ..WriterStats::default()
            },
            latest_ns: 0,
            prev_flush: None,
        })
    }

    /// The `.partial` file.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    pub(crate) fn stats(&self) -> WriterStats {
        self.stats
    }

    /// The latest log time written so far, ns.
    pub(crate) fn latest_ns(&self) -> u64 {
        self.latest_ns
    }

    pub(crate) fn is_running(&self) -> bool {
        matches!(self.state, State::Running(_))
    }

    pub(crate) fn is_finished(&self) -> bool {
        matches!(self.state, State::Finished)
    }

    /// `Ok` while messages can be written; surfaces a writer-thread error once.
    fn live(&mut self) -> Result<(), WriteError> {
        match &self.state {
            State::Running(w) if w.failed() => Err(self.fail()),
            State::Running(_) => Ok(()),
            State::Failed(first) => Err(WriteError::Stopped {
                path: self.path.clone(),
                first: Arc::clone(first),
            }),
            State::Finished => Err(WriteError::Finished {
                path: self.path.clone(),
            }),
        }
    }

    /// Collects the error of a writer thread that stopped, and remembers it.
    fn fail(&mut self) -> WriteError {
        let lost = |what| WriteError::Lost {
            path: self.path.clone(),
            what,
        };
        let e = match std::mem::replace(&mut self.state, State::Finished) {
            State::Running(mut w) => match w.join(&self.path) {
                Err(e) => e,
                Ok(_) => lost("the writer thread stopped unexpectedly"),
            },
            _ => lost("the writer thread is not running"),
        };
        self.stop(e)
    }

    /// Remembers the error that stopped the log, and returns it (shared) for the caller.
    fn stop(&mut self, e: WriteError) -> WriteError {
        let e = Arc::new(e);
        self.state = State::Failed(Arc::clone(&e));
        WriteError::Thread(e)
    }

    /// `t` as log time, ns.
    pub(crate) fn time(&self, topic: &str, t: f64) -> Result<u64, WriteError> {
        let ns = (t * 1e9).round();
        // 2^64 ns ≈ 584 years; `>= 0.0` also refuses NaN.
        if t >= 0.0 && ns < 18_446_744_073_709_551_615.0 {
            Ok(ns as u64)
        } else {
            Err(WriteError::BadTime {
                path: self.path.clone(),
                topic: topic.to_string(),
                t,
            })
        }
    }

    /// Refuses a record holding NaN or an infinity.
    pub(crate) fn check(
        &self,
        topic: &str,
        t: f64,
        rec: &impl CheckFinite,
    ) -> Result<(), WriteError> {
        match rec.non_finite() {
            None => Ok(()),
            Some((field, value)) => Err(self.non_finite(topic, field, value, t)),
        }
    }

    pub(crate) fn non_finite(&self, topic: &str, field: String, value: f64, t: f64) -> WriteError {
        WriteError::NonFinite {
            path: self.path.clone(),
            topic: topic.to_string(),
            field,
            value,
            t,
        }
    }

    /// Appends a CDR record as the next message of `chan`.
    pub(crate) fn cdr(
        &mut self,
        chan: &mut Chan,
        t_ns: u64,
        t: f64,
        rec: &impl CdrRecord,
    ) -> Result<(), WriteError> {
        self.push(chan, t_ns, t, |buf| {
            rec.encode_into(buf);
            Ok(())
        })
    }

    /// Appends a JSON record as the next message of `chan`.
    pub(crate) fn json<T: Serialize>(
        &mut self,
        chan: &mut Chan,
        t_ns: u64,
        t: f64,
        rec: &T,
    ) -> Result<(), WriteError> {
        self.push(chan, t_ns, t, |buf| serde_json::to_writer(buf, rec))
    }

    /// Appends a message encoded by `encode` to the batch as the next message of `chan`.
    pub(crate) fn push(
        &mut self,
        chan: &mut Chan,
        t_ns: u64,
        t: f64,
        encode: impl FnOnce(&mut Vec<u8>) -> serde_json::Result<()>,
    ) -> Result<(), WriteError> {
        self.live()?;
        self.cut(t_ns)?;
        let start = self.batch.data.len();
        if let Err(source) = encode(&mut self.batch.data) {
            self.batch.data.truncate(start);
            return Err(WriteError::Encode {
                path: self.path.clone(),
                topic: chan.topic.clone(),
                source,
            });
        }
        self.commit(chan, t_ns, t, start)
    }

    /// Sends the batch first when a message at `t_ns` would make it span too much time.
    fn cut(&mut self, t_ns: u64) -> Result<(), WriteError> {
        if !self.batch.is_empty() && t_ns >= self.batch_start_ns.saturating_add(BATCH_NS) {
            self.send(false, None)?;
        }
        Ok(())
    }

    /// Indexes the payload written at `start..` as the next message of `chan`, then sends
    /// the batch when a flush is due or the batch is full.
    fn commit(
        &mut self,
        chan: &mut Chan,
        t_ns: u64,
        t: f64,
        start: usize,
    ) -> Result<(), WriteError> {
        if self.batch.is_empty() {
            self.batch_start_ns = t_ns;
        }
        let end = self.batch.data.len();
        self.batch.index.push(Entry {
            channel: chan.id,
            sequence: chan.seq,
            log_time: t_ns,
            end,
        });
        chan.seq = chan.seq.wrapping_add(1);
        self.stats.messages += 1;
        self.stats.payload_bytes += (end - start) as u64;
        self.latest_ns = self.latest_ns.max(t_ns);
        if self.flushes.due(t, self.stats.last_flush_t) {
            if let Some(done) = self.prev_flush.take()
                && done.recv().is_err()
            {
                return Err(self.fail());
            }
            self.stats.flushes += 1;
            self.stats.flushed_messages = self.stats.messages;
            self.stats.last_flush_t = t;
            let (ack, done) = mpsc::sync_channel(1);
            self.prev_flush = Some(done);
            self.send(true, Some(ack))
        } else if self.batch.index.len() >= BATCH_MESSAGES || end >= BATCH_BYTES {
            self.send(false, None)
        } else {
            Ok(())
        }
    }

    /// Hands the current batch to the writer thread (flushing after it if `flush`).
    fn send(&mut self, flush: bool, ack: Option<mpsc::SyncSender<()>>) -> Result<(), WriteError> {
        let State::Running(w) = &self.state else {
            return self.live();
        };
        let next = w.fresh_batch();
        let mut batch = std::mem::replace(&mut self.batch, next);
        batch.flush = flush;
        batch.ack = ack;
        if w.send(batch).is_err() {
            return Err(self.fail());
        }
        Ok(())
    }

    /// Hands every message so far to the writer thread and waits until it has written them.
    pub(crate) fn wait_written(&mut self) -> Result<(), WriteError> {
        self.live()?;
        let (ack, done) = mpsc::sync_channel(1);
        self.send(false, Some(ack))?;
        if done.recv().is_err() {
            return Err(self.fail());
        }
        Ok(())
    }

    /// Waits for the writer thread to write everything, then finishes the file with
    /// `results` and renames it to `final_path`.
    pub(crate) fn close(
        &mut self,
        results: &BTreeMap<String, String>,
        final_path: &Path,
    ) -> Result<(), WriteError> {
        self.live()?;
        if !self.batch.is_empty() {
            self.send(false, None)?;
        }
        let State::Running(mut worker) = std::mem::replace(&mut self.state, State::Finished) else {
            return Err(WriteError::Finished {
                path: self.path.clone(),
            });
        };
        let w = match worker.join(&self.path) {
            Ok(w) => w,
            Err(e) => return Err(self.stop(e)),
        };
        finish_file(w, &self.path, final_path, results)
    }
}

/// Finishes an MCAP file (summary, footer), flushes it and syncs it to disk. Errors of the
/// finishing name `finish_path` and `finish_op`; those of the flush and sync `file_path`.
pub(crate) fn finish_synced<E: From<McapFailure> + From<IoFailure>>(
    mut w: McapWriter,
    finish_path: &Path,
    finish_op: &'static str,
    file_path: &Path,
) -> Result<(), E> {
    w.finish()
        .map_err(|e| McapFailure::new(finish_path, finish_op, e))?;
    let file = w
        .into_inner()
        .into_inner()
        .map_err(|e| IoFailure::new(file_path, "flush", e.into_error()))?;
    file.sync_all()
        .map_err(|e| IoFailure::new(file_path, "sync to disk", e))?;
    Ok(())
}

/// Writes `results`, the summary and footer, syncs, renames `partial` to `final_path`.
fn finish_file(
    mut w: McapWriter,
    partial: &Path,
    final_path: &Path,
    results: &BTreeMap<String, String>,
) -> Result<(), WriteError> {
    w.write_metadata(&Metadata {
        name: RESULTS_METADATA.to_string(),
        metadata: results.clone(),
    })
    .map_err(|e| McapFailure::new(partial, "write metadata `results`", e))?;
    finish_synced::<WriteError>(w, partial, "finish MCAP", partial)?;
    fs::rename(partial, final_path)
        .map_err(|e| IoFailure::new(final_path, "rename the .partial file to", e))?;
    // Make the rename itself durable; not every platform can sync a directory.
    if let Some(dir) = final_path.parent() {
        let _ = File::open(dir).and_then(|d| d.sync_all());
    }
    Ok(())
}
