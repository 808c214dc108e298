//! [`RunLog`]: the crash-safe writer of one run. The caller's thread checks and encodes
//! each message (CDR or JSON) into a batch; a writer thread ([`crate::worker`]) owns the MCAP
//! writer, compresses and writes.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::{self, File};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc;

use mcap::records::Metadata;
use mcap::{Attachment, Compression, WriteOptions};
use serde::Serialize;

use crate::cdr::CdrRecord;
use crate::error::LogError;
use crate::records::{
    ArmCommand, ArmState, CheckFinite, ClearanceRecord, EventRecord, ScheduleRecord, TbgState,
};
use crate::scene::{SceneInfo, Time, write_scene};
use crate::worker::{Batch, Entry, McapWriter, Worker};
use crate::{RESULTS_METADATA, RUN_METADATA, schemas, topics};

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

/// Tuning of a [`RunLog`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogOptions {
    /// The most simulated time a killed run may lose, s: the writer flushes every half
    /// interval and, before each flush, waits until the previous one is on disk (so the
    /// writer thread never lags more than that). Each flush closes a chunk.
    pub flush_interval: f64,
    /// Rate of `/scene`, Hz (simulated time).
    pub scene_rate: f64,
    /// Rate of `/clearance`, Hz (simulated time).
    pub clearance_rate: f64,
    /// zstd level, 0..=22; 0 = the library's default (3). Default 1: at the control rate the
    /// writer thread's zstd is the log's whole cost, and level 1 is the fastest zstd level
    /// (measured 15–25 % faster than 3 here, for ~7 % more bytes).
    pub compression_level: i32,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            flush_interval: 0.5,
            scene_rate: 50.0,
            clearance_rate: 50.0,
            compression_level: 1,
        }
    }
}

/// A file stored in the log (scenario, resolved configuration, ...).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AttachmentSpec {
    /// File name, e.g. `scenario.toml`.
    pub name: String,
    /// Media type, e.g. `application/toml`.
    pub media_type: String,
    /// Contents.
    pub data: Vec<u8>,
}

/// Counters of a [`RunLog`] so far.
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
    /// [`RunLog::wait_written`]), what a kill would keep.
    pub flushed_messages: u64,
    /// Simulated time of the message that triggered the last flush, s (0 for creation).
    pub last_flush_t: f64,
}

/// Tolerance of the decimation grid, s: `k / rate` computed from ticks may fall a few ulps
/// short.
const GRID_EPS: f64 = 1e-9;

/// Writes a message at the first time `t ≥ k / rate` (within [`GRID_EPS`]) for k = 0, 1, 2, …:
/// at most one per grid interval, never drifting. 0..=2 s at 1 kHz and 50 Hz gives 101.
#[derive(Debug, Clone, Copy)]
struct Decimator {
    period: f64,
    next: u64,
}

impl Decimator {
    fn new(rate: f64) -> Self {
        Self {
            period: 1.0 / rate,
            next: 0,
        }
    }

    fn due(&self, t: f64) -> bool {
        t + GRID_EPS >= self.next as f64 * self.period
    }

    fn advance(&mut self, t: f64) {
        self.next = ((t + GRID_EPS) / self.period).floor() as u64 + 1;
    }
}

#[derive(Debug)]
struct Chan {
    id: u16,
    seq: u32,
    topic: String,
}

#[derive(Debug)]
struct ArmChannels {
    name: String,
    state: Chan,
    command: Chan,
    tbg: Chan,
    /// Joint count, fixed by the first state or command.
    joints: Option<usize>,
}

impl ArmChannels {
    /// Checks that a record of `field` with `n` entries fits the arm's joint count.
    fn check_joints(
        &self,
        path: &Path,
        topic: &str,
        field: &str,
        n: usize,
    ) -> Result<(), LogError> {
        match self.joints {
            Some(j) if j != n => Err(LogError::invalid(
                path,
                format!("{topic}: {field} has {n} entries, the arm has {j} joints"),
            )),
            _ => Ok(()),
        }
    }
}

/// Where the writer thread stands.
#[derive(Debug)]
enum State {
    Running(Worker),
    /// Stopped at a write error (already returned once; its text).
    Failed(String),
    Finished,
}

/// The caller's side: checks, encoding into the current batch, counters.
#[derive(Debug)]
struct Sink {
    /// The `.partial` file being written (named in errors).
    path: PathBuf,
    state: State,
    batch: Batch,
    /// Log time of the batch's first message.
    batch_start_ns: u64,
    flush_interval: f64,
    stats: WriterStats,
    latest_ns: u64,
    /// Acknowledges the last flush handed to the writer thread once it is on disk.
    prev_flush: Option<mpsc::Receiver<()>>,
}

impl Sink {
    /// `Ok` while messages can be written; surfaces a writer-thread error once.
    fn live(&mut self) -> Result<(), LogError> {
        match &self.state {
            State::Running(w) if w.failed() => Err(self.fail()),
            State::Running(_) => Ok(()),
            State::Failed(msg) => Err(LogError::invalid(
                &self.path,
                format!("the log stopped at an earlier write error: {msg}"),
            )),
            State::Finished => Err(LogError::invalid(&self.path, "the log is already finished")),
        }
    }

    /// Collects the error of a writer thread that stopped, and remembers it.
    fn fail(&mut self) -> LogError {
        let e = match std::mem::replace(&mut self.state, State::Finished) {
            State::Running(mut w) => match w.join(&self.path) {
                Err(e) => e,
                Ok(_) => LogError::invalid(&self.path, "the writer thread stopped unexpectedly"),
            },
            _ => LogError::invalid(&self.path, "the writer thread is not running"),
        };
        self.state = State::Failed(e.to_string());
        e
    }

    fn time(&self, topic: &str, t: f64) -> Result<u64, LogError> {
        let ns = (t * 1e9).round();
        // 2^64 ns ≈ 584 years; `>= 0.0` also refuses NaN.
        if t >= 0.0 && ns < 18_446_744_073_709_551_615.0 {
            Ok(ns as u64)
        } else {
            Err(LogError::invalid(
                &self.path,
                format!("{topic}: time t = {t} s: must be finite, ≥ 0 and below 584 years"),
            ))
        }
    }

    fn check(&self, topic: &str, t: f64, rec: &impl CheckFinite) -> Result<(), LogError> {
        match rec.non_finite() {
            None => Ok(()),
            Some((field, value)) => Err(LogError::NonFinite {
                path: self.path.clone(),
                topic: topic.to_string(),
                field,
                value,
                t,
            }),
        }
    }

    fn cdr(
        &mut self,
        chan: &mut Chan,
        t_ns: u64,
        t: f64,
        rec: &impl CdrRecord,
    ) -> Result<(), LogError> {
        self.push(chan, t_ns, t, |buf| {
            rec.encode_into(buf);
            Ok(())
        })
    }

    fn json<T: Serialize>(
        &mut self,
        chan: &mut Chan,
        t_ns: u64,
        t: f64,
        rec: &T,
    ) -> Result<(), LogError> {
        self.push(chan, t_ns, t, |buf| serde_json::to_writer(buf, rec))
    }

    /// Appends a message encoded by `encode` to the batch as the next message of `chan`.
    fn push(
        &mut self,
        chan: &mut Chan,
        t_ns: u64,
        t: f64,
        encode: impl FnOnce(&mut Vec<u8>) -> serde_json::Result<()>,
    ) -> Result<(), LogError> {
        self.live()?;
        self.cut(t_ns)?;
        let start = self.batch.data.len();
        if let Err(source) = encode(&mut self.batch.data) {
            self.batch.data.truncate(start);
            return Err(LogError::Encode {
                path: self.path.clone(),
                topic: chan.topic.clone(),
                source,
            });
        }
        self.commit(chan, t_ns, t, start)
    }

    /// Sends the batch first when a message at `t_ns` would make it span too much time.
    fn cut(&mut self, t_ns: u64) -> Result<(), LogError> {
        if !self.batch.is_empty() && t_ns >= self.batch_start_ns.saturating_add(BATCH_NS) {
            self.send(false, None)?;
        }
        Ok(())
    }

    /// Indexes the payload written at `start..` as the next message of `chan`, then sends
    /// the batch when a flush is due or the batch is full.
    fn commit(&mut self, chan: &mut Chan, t_ns: u64, t: f64, start: usize) -> Result<(), LogError> {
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
        // Flushes every half interval, and before each one waits until the previous one
        // is on disk: then a SIGKILL loses at most one interval, however far the writer
        // thread lags. In real time the previous flush (half an interval ago) is long
        // written, so the loop does not wait.
        if t >= self.stats.last_flush_t + 0.5 * self.flush_interval {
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
    fn send(&mut self, flush: bool, ack: Option<mpsc::SyncSender<()>>) -> Result<(), LogError> {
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
}

/// The log of one run: a crash-safe MCAP writer (see the crate docs for topics and layout).
///
/// Every method takes simulated time `t` in seconds (finite, ≥ 0); log time and publish
/// time are `(t * 1e9).round()` ns. Messages are serialised deterministically: the same
/// calls give a byte-identical file.
///
/// The methods only check and encode (CDR or JSON) in the caller's thread; batches of
/// messages (up to 10 ms of simulated time) go over a bounded queue to a writer thread that
/// compresses and writes them in order. The caller blocks only when about a second of data
/// is waiting (the disk stalls, or the writer cannot keep up with a faster-than-real-time
/// run). A write error in that thread stops it: the next call returns the error, later
/// calls and [`finish`](Self::finish) say the log stopped, and the `.partial` file stays
/// for [`recover`](crate::recover).
pub struct RunLog {
    sink: Sink,
    final_path: PathBuf,
    arms: Vec<ArmChannels>,
    schedule: Chan,
    clearance: Chan,
    events: Chan,
    log: Chan,
    scene: Chan,
    scene_info: SceneInfo,
    scene_dec: Decimator,
    clearance_dec: Decimator,
}

impl std::fmt::Debug for RunLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunLog")
            .field("path", &self.final_path)
            .field("arms", &self.arm_names().collect::<Vec<_>>())
            .field("stats", &self.sink.stats)
            .field("finished", &matches!(self.sink.state, State::Finished))
            .finish_non_exhaustive()
    }
}

fn arm_mut<'a>(
    arms: &'a mut [ArmChannels],
    path: &Path,
    arm: usize,
) -> Result<&'a mut ArmChannels, LogError> {
    let n = arms.len();
    arms.get_mut(arm).ok_or_else(|| {
        LogError::invalid(
            path,
            format!("arm index {arm} out of range: the log has {n} arms"),
        )
    })
}

fn partial_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

fn validate(
    path: &Path,
    o: &LogOptions,
    scene: &SceneInfo,
    arm_names: &[String],
) -> Result<(), LogError> {
    let positive = |field: &'static str, v: f64| {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(LogError::InvalidOption {
                path: path.to_path_buf(),
                field,
                value: v.to_string(),
                reason: "must be positive and finite",
            })
        }
    };
    positive("flush_interval", o.flush_interval)?;
    positive("scene_rate", o.scene_rate)?;
    positive("clearance_rate", o.clearance_rate)?;
    if !(0..=22).contains(&o.compression_level) {
        return Err(LogError::InvalidOption {
            path: path.to_path_buf(),
            field: "compression_level",
            value: o.compression_level.to_string(),
            reason: "must lie in 0..=22 (0 = zstd default)",
        });
    }
    if path.file_name().is_none() {
        return Err(LogError::invalid(path, "the log path names no file"));
    }
    if path.is_dir() {
        return Err(LogError::IsDirectory {
            path: path.to_path_buf(),
        });
    }
    for (i, name) in arm_names.iter().enumerate() {
        if name.is_empty() || name.contains('/') || name.chars().any(char::is_control) {
            return Err(LogError::invalid(
                path,
                format!(
                    "arm {i} name {name:?}: must be non-empty, without '/' or control characters (it is part of the topics)"
                ),
            ));
        }
        if arm_names[..i].contains(name) {
            return Err(LogError::invalid(
                path,
                format!("arm name {name:?} is used twice"),
            ));
        }
    }
    if !scene.arms.is_empty() {
        let scene_names: Vec<&str> = scene.arms.iter().map(|a| a.name.as_str()).collect();
        if scene_names != arm_names.iter().map(String::as_str).collect::<Vec<_>>() {
            return Err(LogError::invalid(
                path,
                format!(
                    "scene arms {scene_names:?} must be the logged arms {arm_names:?}, in order (or none)"
                ),
            ));
        }
    }
    if let Some((field, value)) = scene.non_finite() {
        return Err(LogError::invalid(
            path,
            format!("{field} = {value}: must be finite"),
        ));
    }
    Ok(())
}

impl RunLog {
    /// Creates the log at `path`, writing `<path>.partial` until [`finish`](Self::finish)
    /// (parent directories are created). Writes metadata `run` (from `run_meta`) and the
    /// attachments first, registers every schema and channel (arm channels carry metadata
    /// `{"arm": name}`), and flushes, so even a run killed at once leaves them recoverable;
    /// then starts the writer thread.
    ///
    /// `scene.arms` must be empty or name the `arm_names` in order; arm names must be
    /// unique, non-empty, without `/`.
    pub fn create(
        path: &Path,
        options: &LogOptions,
        run_meta: &BTreeMap<String, String>,
        attachments: &[AttachmentSpec],
        scene: SceneInfo,
        arm_names: &[String],
    ) -> Result<RunLog, LogError> {
        validate(path, options, &scene, arm_names)?;
        let partial = partial_path(path);
        if let Some(dir) = path.parent() {
            fs::create_dir_all(dir).map_err(|e| LogError::io(dir, "create directory", e))?;
        }
        // Never over another run's (or a crashed run's unrecovered) partial file.
        let file = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&partial)
            .map_err(|e| LogError::io(&partial, "create (it must not exist yet)", e))?;
        let started = Self::start(
            path,
            partial.clone(),
            file,
            options,
            run_meta,
            attachments,
            scene,
            arm_names,
        );
        if started.is_err() {
            let _ = fs::remove_file(&partial);
        }
        started
    }

    /// Writes the header, metadata `run`, attachments, schemas and channels to `file`, then
    /// hands the writer to its thread.
    #[allow(clippy::too_many_arguments)]
    fn start(
        path: &Path,
        partial: PathBuf,
        file: File,
        options: &LogOptions,
        run_meta: &BTreeMap<String, String>,
        attachments: &[AttachmentSpec],
        scene: SceneInfo,
        arm_names: &[String],
    ) -> Result<RunLog, LogError> {
        let level = u32::try_from(options.compression_level).unwrap_or(0);
        let mut w = WriteOptions::new()
            .compression(Some(Compression::Zstd))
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
            .map_err(|e| LogError::mcap(&partial, "start MCAP", e))?;
        let mcap_err = |op| {
            let p = partial.clone();
            move |e| LogError::mcap(&p, op, e)
        };

        w.write_metadata(&Metadata {
            name: RUN_METADATA.to_string(),
            metadata: run_meta.clone(),
        })
        .map_err(mcap_err("write metadata `run`"))?;
        for a in attachments {
            w.attach(&Attachment {
                log_time: 0,
                create_time: 0,
                name: a.name.clone(),
                media_type: a.media_type.clone(),
                data: Cow::Borrowed(&a.data),
            })
            .map_err(mcap_err("write attachment"))?;
        }

        let mut schema_ids = BTreeMap::new();
        let json = schemas::ALL.map(|(n, t)| (n, schemas::SCHEMA_ENCODING, t));
        let ros2 = schemas::ROS2MSG.map(|(n, t)| (n, schemas::CDR_SCHEMA_ENCODING, t));
        for (name, encoding, text) in ros2.into_iter().chain(json) {
            let id = w
                .add_schema(name, encoding, text.as_bytes())
                .map_err(mcap_err("add schema"))?;
            schema_ids.insert(name, id);
        }
        let mut chan = |schema: &str, topic: String, meta: BTreeMap<String, String>| {
            let sid = schema_ids.get(schema).copied().unwrap_or(0);
            let encoding = if schemas::ROS2MSG.iter().any(|(n, _)| *n == schema) {
                schemas::CDR_MESSAGE_ENCODING
            } else {
                schemas::MESSAGE_ENCODING
            };
            w.add_channel(sid, &topic, encoding, &meta)
                .map(|id| Chan { id, seq: 0, topic })
                .map_err(mcap_err("add channel"))
        };
        let mut arms = Vec::with_capacity(arm_names.len());
        for name in arm_names {
            let meta = BTreeMap::from([("arm".to_string(), name.clone())]);
            arms.push(ArmChannels {
                name: name.clone(),
                state: chan(
                    schemas::ARM_STATE_NAME,
                    topics::arm_state(name),
                    meta.clone(),
                )?,
                command: chan(
                    schemas::ARM_COMMAND_NAME,
                    topics::arm_command(name),
                    meta.clone(),
                )?,
                tbg: chan(schemas::TBG_STATE_NAME, topics::arm_tbg(name), meta)?,
                joints: None,
            });
        }
        let none = BTreeMap::new;
        let schedule = chan(schemas::SCHEDULE_NAME, topics::SCHEDULE.into(), none())?;
        let clearance = chan(schemas::CLEARANCE_NAME, topics::CLEARANCE.into(), none())?;
        let scene_chan = chan(schemas::SCENE_UPDATE_NAME, topics::SCENE.into(), none())?;
        let events = chan(schemas::EVENT_NAME, topics::EVENTS.into(), none())?;
        let log = chan(schemas::LOG_NAME, topics::LOG.into(), none())?;

        // The channels sit in the first chunk: close it now so no crash can lose them.
        w.flush().map_err(mcap_err("flush"))?;
        let worker = Worker::spawn(
            w,
            partial.clone(),
            QUEUE_BATCHES,
            BATCH_BYTES + BATCH_BYTES / 4,
            BATCH_MESSAGES,
        )?;
        let batch = worker.fresh_batch();
        let sink = Sink {
            path: partial,
            state: State::Running(worker),
            batch,
            batch_start_ns: 0,
            flush_interval: options.flush_interval,
            stats: WriterStats {
                flushes: 1,
                ..WriterStats::default()
            },
            latest_ns: 0,
            prev_flush: None,
        };
        Ok(RunLog {
            sink,
            final_path: path.to_path_buf(),
            arms,
            schedule,
            clearance,
            events,
            log,
            scene: scene_chan,
            scene_info: scene,
            scene_dec: Decimator::new(options.scene_rate),
            clearance_dec: Decimator::new(options.clearance_rate),
        })
    }

    /// The final path (where [`finish`](Self::finish) puts the file).
    pub fn path(&self) -> &Path {
        &self.final_path
    }

    /// The file being written, `<path>.partial`.
    pub fn partial_path(&self) -> &Path {
        &self.sink.path
    }

    /// The logged arms' names, in index order.
    pub fn arm_names(&self) -> impl Iterator<Item = &str> {
        self.arms.iter().map(|a| a.name.as_str())
    }

    /// Counters so far.
    pub fn stats(&self) -> WriterStats {
        self.sink.stats
    }

    /// Hands every message so far to the writer thread and waits until it has written them
    /// (and done every flush requested so far); returns its error if it stopped at one.
    /// Messages after the last flush may still sit in the open chunk. For tests,
    /// measurements and checkpoints; never needed for correctness.
    pub fn wait_written(&mut self) -> Result<(), LogError> {
        self.sink.live()?;
        let (ack, done) = mpsc::sync_channel(1);
        self.sink.send(false, Some(ack))?;
        if done.recv().is_err() {
            return Err(self.sink.fail());
        }
        Ok(())
    }

    /// Writes an arm's state on `/arm/<name>/state` (CDR). `q` and `qd` must have one entry
    /// per joint (the joint count is fixed by the arm's first state or command).
    pub fn arm_state(&mut self, arm: usize, rec: &ArmState) -> Result<(), LogError> {
        let a = arm_mut(&mut self.arms, &self.sink.path, arm)?;
        let t_ns = self.sink.time(&a.state.topic, rec.t)?;
        self.sink.check(&a.state.topic, rec.t, rec)?;
        let path = &self.sink.path;
        a.check_joints(path, &a.state.topic, "q", rec.q.len())?;
        if rec.qd.len() != rec.q.len() {
            return Err(LogError::invalid(
                path,
                format!(
                    "{}: qd has {} entries, q has {}",
                    a.state.topic,
                    rec.qd.len(),
                    rec.q.len()
                ),
            ));
        }
        check_count(path, &a.state.topic, rec.q.len())?;
        self.sink.cdr(&mut a.state, t_ns, rec.t, rec)?;
        a.joints = Some(rec.q.len());
        Ok(())
    }

    /// Writes an arm's command on `/arm/<name>/command` (CDR). `tau` must have one entry per
    /// joint.
    pub fn arm_command(&mut self, arm: usize, rec: &ArmCommand) -> Result<(), LogError> {
        let a = arm_mut(&mut self.arms, &self.sink.path, arm)?;
        let t_ns = self.sink.time(&a.command.topic, rec.t)?;
        self.sink.check(&a.command.topic, rec.t, rec)?;
        a.check_joints(&self.sink.path, &a.command.topic, "tau", rec.tau.len())?;
        check_count(&self.sink.path, &a.command.topic, rec.tau.len())?;
        self.sink.cdr(&mut a.command, t_ns, rec.t, rec)?;
        a.joints = Some(rec.tau.len());
        Ok(())
    }

    /// Writes an arm's TBG internals on `/arm/<name>/tbg` (CDR). `task` must be at most
    /// `i64::MAX`, `phase` without NUL characters.
    pub fn tbg(&mut self, arm: usize, rec: &TbgState) -> Result<(), LogError> {
        let a = arm_mut(&mut self.arms, &self.sink.path, arm)?;
        let topic = &a.tbg.topic;
        let t_ns = self.sink.time(topic, rec.t)?;
        self.sink.check(topic, rec.t, rec)?;
        if let Some(task) = rec.task.filter(|&k| i64::try_from(k).is_err()) {
            return Err(LogError::invalid(
                &self.sink.path,
                format!("{topic}: task = {task}: must be at most {}", i64::MAX),
            ));
        }
        if rec.phase.contains('\0') || rec.phase.len() >= u32::MAX as usize {
            return Err(LogError::invalid(
                &self.sink.path,
                format!(
                    "{topic}: phase {:?}: must not contain NUL characters",
                    rec.phase
                ),
            ));
        }
        self.sink.cdr(&mut a.tbg, t_ns, rec.t, rec)
    }

    /// Writes the schedule on `/schedule` (meant once, usually before the first tick). Its
    /// log time is the latest log time written so far (0 at the start).
    pub fn schedule(&mut self, rec: &ScheduleRecord) -> Result<(), LogError> {
        let t_ns = self.sink.latest_ns;
        let t = t_ns as f64 * 1e-9;
        self.sink.check(topics::SCHEDULE, t, rec)?;
        self.sink.json(&mut self.schedule, t_ns, t, rec)
    }

    /// Whether [`clearance`](Self::clearance) at `t` would write (see [`LogOptions`]): lets
    /// the caller skip computing clearances that would be dropped.
    pub fn clearance_due(&self, t: f64) -> bool {
        self.clearance_dec.due(t)
    }

    /// Writes clearances on `/clearance`, decimated to [`LogOptions::clearance_rate`]: the
    /// first call at or after each `k / rate` writes, the others return `Ok` and write
    /// nothing.
    pub fn clearance(&mut self, rec: &ClearanceRecord) -> Result<(), LogError> {
        let t_ns = self.sink.time(topics::CLEARANCE, rec.t)?;
        if !self.clearance_dec.due(rec.t) {
            return Ok(());
        }
        self.sink.check(topics::CLEARANCE, rec.t, rec)?;
        self.sink.json(&mut self.clearance, t_ns, rec.t, rec)?;
        self.clearance_dec.advance(rec.t);
        Ok(())
    }

    /// Whether [`scene`](Self::scene) at `t` would write.
    pub fn scene_due(&self, t: f64) -> bool {
        self.scene_dec.due(t)
    }

    /// Writes the 3D scene on `/scene`, decimated to [`LogOptions::scene_rate`] like
    /// [`clearance`](Self::clearance). `points[i]` are the joint points of arm `i` (of the
    /// [`SceneInfo`] given at creation), base first, end effector last, m.
    pub fn scene(&mut self, t: f64, tick: u64, points: &[Vec<[f64; 2]>]) -> Result<(), LogError> {
        let t_ns = self.sink.time(topics::SCENE, t)?;
        if !self.scene_dec.due(t) {
            return Ok(());
        }
        if points.len() != self.scene_info.arms.len() {
            return Err(LogError::invalid(
                &self.sink.path,
                format!(
                    "/scene at t = {t} s: {} point lists for {} scene arms",
                    points.len(),
                    self.scene_info.arms.len()
                ),
            ));
        }
        for (i, pts) in points.iter().enumerate() {
            let flat: Vec<f64> = pts.iter().flatten().copied().collect();
            if let Some((field, value)) = crate::records::slice(&format!("points[{i}]"), &flat) {
                return Err(LogError::NonFinite {
                    path: self.sink.path.clone(),
                    topic: topics::SCENE.into(),
                    field,
                    value,
                    t,
                });
            }
        }
        let info = &self.scene_info;
        self.sink.push(&mut self.scene, t_ns, t, |buf| {
            write_scene(buf, info, t_ns, tick, points)
        })?;
        self.scene_dec.advance(t);
        Ok(())
    }

    /// Writes an event on `/events` and the same as a `foxglove.Log` on `/log`.
    pub fn event(&mut self, rec: &EventRecord) -> Result<(), LogError> {
        let t_ns = self.sink.time(topics::EVENTS, rec.t)?;
        self.sink.check(topics::EVENTS, rec.t, rec)?;
        self.sink.json(&mut self.events, t_ns, rec.t, rec)?;

        let mut message = rec.kind.clone();
        if let Some(arm) = &rec.arm {
            message.push_str(" arm ");
            message.push_str(arm);
        }
        if let Some(task) = rec.task {
            message.push_str(&format!(" task {task}"));
        }
        message.push_str(": ");
        message.push_str(&rec.message);
        let log = FoxgloveLog {
            timestamp: Time::from_ns(t_ns),
            level: rec.level.foxglove(),
            message,
            name: "kairos",
            file: "",
            line: 0,
        };
        self.sink.json(&mut self.log, t_ns, rec.t, &log)
    }

    /// Waits for the writer thread to write everything, writes metadata `results` last, the
    /// summary and footer, syncs the file to disk and renames `<path>.partial` to `<path>`;
    /// returns `<path>`. After a write error the `.partial` file stays (recover it).
    pub fn finish(mut self, results: &BTreeMap<String, String>) -> Result<PathBuf, LogError> {
        self.close(results)
    }

    fn close(&mut self, results: &BTreeMap<String, String>) -> Result<PathBuf, LogError> {
        self.sink.live()?;
        if !self.sink.batch.is_empty() {
            self.sink.send(false, None)?;
        }
        let partial = self.sink.path.clone();
        let State::Running(mut worker) = std::mem::replace(&mut self.sink.state, State::Finished)
        else {
            return Err(LogError::invalid(&partial, "the log is already finished"));
        };
        let w = worker.join(&partial).inspect_err(|e| {
            self.sink.state = State::Failed(e.to_string());
        })?;
        finish_file(w, &partial, &self.final_path, results)?;
        Ok(self.final_path.clone())
    }
}

/// Writes `results`, the summary and footer, syncs, renames `partial` to `final_path`.
fn finish_file(
    mut w: McapWriter,
    partial: &Path,
    final_path: &Path,
    results: &BTreeMap<String, String>,
) -> Result<(), LogError> {
    w.write_metadata(&Metadata {
        name: RESULTS_METADATA.to_string(),
        metadata: results.clone(),
    })
    .map_err(|e| LogError::mcap(partial, "write metadata `results`", e))?;
    w.finish()
        .map_err(|e| LogError::mcap(partial, "finish MCAP", e))?;
    let file = w
        .into_inner()
        .into_inner()
        .map_err(|e| LogError::io(partial, "flush", e.into_error()))?;
    file.sync_all()
        .map_err(|e| LogError::io(partial, "sync to disk", e))?;
    drop(file);
    fs::rename(partial, final_path)
        .map_err(|e| LogError::io(final_path, "rename the .partial file to", e))?;
    // Make the rename itself durable; not every platform can sync a directory.
    if let Some(dir) = final_path.parent() {
        let _ = File::open(dir).and_then(|d| d.sync_all());
    }
    Ok(())
}

/// A sequence's length must fit CDR's u32 count.
fn check_count(path: &Path, topic: &str, n: usize) -> Result<(), LogError> {
    if u32::try_from(n).is_ok() {
        Ok(())
    } else {
        Err(LogError::invalid(
            path,
            format!("{topic}: {n} joints: too many"),
        ))
    }
}

/// Finishes a log dropped without [`RunLog::finish`] (an early return, a panic unwinding)
/// with results `{"status": "aborted", "panicking": "true"|"false"}`, after the writer
/// thread has written everything; errors are ignored.
impl Drop for RunLog {
    fn drop(&mut self) {
        if matches!(self.sink.state, State::Running(_)) {
            let results = BTreeMap::from([
                ("status".to_string(), "aborted".to_string()),
                (
                    "panicking".to_string(),
                    std::thread::panicking().to_string(),
                ),
            ]);
            let _ = self.close(&results);
        }
    }
}

/// `foxglove.Log`, with every required field.
#[derive(Serialize)]
struct FoxgloveLog {
    timestamp: Time,
    level: u8,
    message: String,
    name: &'static str,
    file: &'static str,
    line: u32,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimator_writes_on_the_grid_without_drift() {
        let mut d = Decimator::new(50.0);
        let mut n = 0;
        for tick in 0..=2000u64 {
            let t = tick as f64 * 0.001;
            if d.due(t) {
                d.advance(t);
                n += 1;
            }
        }
        assert_eq!(n, 101);
        // A coarse caller (every 30 ms) writes once per call, never twice per interval.
        let mut d = Decimator::new(50.0);
        let written = (0..10)
            .map(|k| k as f64 * 0.03)
            .filter(|&t| {
                let due = d.due(t);
                if due {
                    d.advance(t);
                }
                due
            })
            .count();
        assert_eq!(written, 10);
    }

    #[test]
    fn writer_can_move_to_another_thread() {
        fn is_send<T: Send>() {}
        is_send::<RunLog>();
    }

    #[test]
    fn partial_path_appends_suffix() {
        assert_eq!(
            partial_path(Path::new("out/run.mcap")),
            PathBuf::from("out/run.mcap.partial")
        );
    }
}
