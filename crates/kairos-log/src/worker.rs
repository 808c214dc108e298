//! The writer thread: owns the MCAP [`Writer`] (zstd chunks, indexes, the file) so that
//! compression and I/O never run in the caller's thread.
//!
//! The caller encodes messages into a [`Batch`] (one byte arena plus an index) and hands
//! whole batches over a bounded channel; the thread writes them in arrival order (one
//! producer, one consumer: the file is the same as if the caller had written it), flushes
//! when a batch asks for it, and sends the emptied batch back for reuse, so a running log
//! allocates nothing per batch. The first write error stops the thread; the caller sees
//! [`Worker::failed`] and collects the error with [`Worker::join`].

use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, SyncSender, TrySendError};
use std::thread::JoinHandle;

use mcap::Writer;
use mcap::records::MessageHeader;

use crate::error::{CreateError, IoFailure, McapFailure, WriteError};

pub(crate) type McapWriter = Writer<BufWriter<File>>;

/// One message of a [`Batch`]: its header and where its payload ends in the arena.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Entry {
    pub(crate) channel: u16,
    pub(crate) sequence: u32,
    pub(crate) log_time: u64,
    /// End of the payload in [`Batch::data`]; it starts where the previous one ends.
    pub(crate) end: usize,
}

/// Messages handed to the thread at once.
#[derive(Debug, Default)]
pub(crate) struct Batch {
    /// The payloads, back to back.
    pub(crate) data: Vec<u8>,
    pub(crate) index: Vec<Entry>,
    /// Flush (close the chunk, hand it to the OS) after writing the messages.
    pub(crate) flush: bool,
    /// Told once the batch is written (see `RunLog::wait_written`).
    pub(crate) ack: Option<SyncSender<()>>,
}

impl Batch {
    fn with_capacity(bytes: usize, messages: usize) -> Self {
        Self {
            data: Vec::with_capacity(bytes),
            index: Vec::with_capacity(messages),
            ..Self::default()
        }
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    fn clear(&mut self) {
        self.data.clear();
        self.index.clear();
        self.flush = false;
        self.ack = None;
    }
}

/// The caller's handle on the writer thread.
#[derive(Debug)]
pub(crate) struct Worker {
    tx: Option<SyncSender<Batch>>,
    recycled: Receiver<Batch>,
    handle: Option<JoinHandle<Result<McapWriter, WriteError>>>,
    failed: Arc<AtomicBool>,
    /// Capacity of a fresh batch.
    batch_bytes: usize,
    batch_messages: usize,
}

impl Worker {
    /// Starts the thread; at most `queue` batches wait for it before [`send`](Self::send)
    /// blocks.
    pub(crate) fn spawn(
        writer: McapWriter,
        path: PathBuf,
        queue: usize,
        batch_bytes: usize,
        batch_messages: usize,
    ) -> Result<Self, CreateError> {
        let (tx, rx) = mpsc::sync_channel::<Batch>(queue);
        let (recycle, recycled) = mpsc::channel();
        let failed = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&failed);
        let thread_path = path.clone();
        let handle = std::thread::Builder::new()
            .name("kairos-log".into())
            .spawn(move || run(writer, &thread_path, &rx, &recycle, &flag))
            .map_err(|e| IoFailure::new(&path, "start the writer thread", e))?;
        Ok(Self {
            tx: Some(tx),
            recycled,
            handle: Some(handle),
            failed,
            batch_bytes,
            batch_messages,
        })
    }

    /// An empty batch: one the thread has sent back, or a new one.
    pub(crate) fn fresh_batch(&self) -> Batch {
        self.recycled
            .try_recv()
            .unwrap_or_else(|_| Batch::with_capacity(self.batch_bytes, self.batch_messages))
    }

    /// Whether the thread has stopped at an error (collect it with [`join`](Self::join)).
    pub(crate) fn failed(&self) -> bool {
        self.failed.load(Ordering::Acquire)
    }

    /// Queues a batch; blocks only while the queue is full. `Err` when the thread has
    /// stopped (at an error: [`join`](Self::join) it).
    pub(crate) fn send(&self, batch: Batch) -> Result<(), ()> {
        let Some(tx) = &self.tx else { return Err(()) };
        match tx.try_send(batch) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(batch)) => tx.send(batch).map_err(|_| ()),
            Err(TrySendError::Disconnected(_)) => Err(()),
        }
    }

    /// Closes the queue, waits for the thread to write everything queued and returns the
    /// MCAP writer, or the thread's error.
    pub(crate) fn join(&mut self, path: &std::path::Path) -> Result<McapWriter, WriteError> {
        self.tx = None;
        let Some(handle) = self.handle.take() else {
            return Err(WriteError::Lost {
                path: path.to_path_buf(),
                what: "the writer thread was already joined",
            });
        };
        match handle.join() {
            Ok(r) => r,
            Err(panic) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                Err(WriteError::Panicked {
                    path: path.to_path_buf(),
                    message: what,
                })
            }
        }
    }
}

fn run(
    mut w: McapWriter,
    path: &std::path::Path,
    rx: &Receiver<Batch>,
    recycle: &Sender<Batch>,
    failed: &AtomicBool,
) -> Result<McapWriter, WriteError> {
    for mut batch in rx {
        if let Err(e) = write(&mut w, path, &batch) {
            failed.store(true, Ordering::Release);
            return Err(e.into());
        }
        if let Some(ack) = batch.ack.take() {
            let _ = ack.send(());
        }
        batch.clear();
        // The caller may be gone (finishing): then the batch is simply dropped.
        let _ = recycle.send(batch);
    }
    Ok(w)
}

fn write(w: &mut McapWriter, path: &std::path::Path, batch: &Batch) -> Result<(), McapFailure> {
    let mut start = 0;
    for e in &batch.index {
        let header = MessageHeader {
            channel_id: e.channel,
            sequence: e.sequence,
            log_time: e.log_time,
            publish_time: e.log_time,
        };
        w.write_to_known_channel(&header, &batch.data[start..e.end])
            .map_err(|err| McapFailure::new(path, "write message", err))?;
        start = e.end;
    }
    if batch.flush {
        // Closes the chunk and flushes the BufWriter through to the file.
        w.flush()
            .map_err(|err| McapFailure::new(path, "flush", err))?;
    }
    Ok(())
}
