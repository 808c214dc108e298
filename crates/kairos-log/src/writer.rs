//! [`RunLog`]: the crash-safe writer of one run.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::{self, File};
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, Compression, WriteOptions, Writer};
use serde::Serialize;

use crate::error::LogError;
use crate::records::{
    ArmCommand, ArmState, CheckFinite, ClearanceRecord, EventRecord, ScheduleRecord, TbgState,
};
use crate::scene::{SceneInfo, Time, write_scene};
use crate::{RESULTS_METADATA, RUN_METADATA, schemas, topics};

/// Tuning of a [`RunLog`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogOptions {
    /// Simulated time between flushes, s: a killed run loses at most about this much.
    /// Each flush closes a chunk (~1.4 % bigger files at 0.5 s for a 1 kHz, 2-arm run).
    pub flush_interval: f64,
    /// Rate of `/scene`, Hz (simulated time).
    pub scene_rate: f64,
    /// Rate of `/clearance`, Hz (simulated time).
    pub clearance_rate: f64,
    /// zstd level, 0..=22; 0 = the library default (3). Level 1 writes ~1.5× faster for
    /// ~7 % more bytes.
    pub compression_level: i32,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            flush_interval: 0.5,
            scene_rate: 50.0,
            clearance_rate: 50.0,
            compression_level: 0,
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
    /// Messages written.
    pub messages: u64,
    /// JSON payload bytes written (before framing and compression).
    pub payload_bytes: u64,
    /// Flushes done (closed chunk + data handed to the OS), including the one at creation.
    pub flushes: u64,
    /// Messages written before the last flush: what a kill now would keep.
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
}

/// The MCAP writer and what every message goes through.
struct Sink {
    /// The `.partial` file being written (named in errors).
    path: PathBuf,
    writer: Option<Writer<BufWriter<File>>>,
    buf: Vec<u8>,
    flush_interval: f64,
    stats: WriterStats,
    latest_ns: u64,
}

impl Sink {
    fn writer(&mut self) -> Result<&mut Writer<BufWriter<File>>, LogError> {
        self.writer
            .as_mut()
            .ok_or_else(|| LogError::invalid(&self.path, "the log is already finished"))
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

    /// Serialises `rec` into the reused buffer and writes it.
    fn json<T: Serialize>(
        &mut self,
        chan: &mut Chan,
        t_ns: u64,
        t: f64,
        rec: &T,
    ) -> Result<(), LogError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, rec).map_err(|source| LogError::Encode {
            path: self.path.clone(),
            topic: chan.topic.clone(),
            source,
        })?;
        self.emit(chan, t_ns, t)
    }

    /// Writes the buffer as the next message of `chan`, then flushes when due.
    fn emit(&mut self, chan: &mut Chan, t_ns: u64, t: f64) -> Result<(), LogError> {
        let header = MessageHeader {
            channel_id: chan.id,
            sequence: chan.seq,
            log_time: t_ns,
            publish_time: t_ns,
        };
        let Self {
            path, writer, buf, ..
        } = self;
        let w = writer
            .as_mut()
            .ok_or_else(|| LogError::invalid(path, "the log is already finished"))?;
        w.write_to_known_channel(&header, buf)
            .map_err(|e| LogError::mcap(path, "write message", e))?;
        chan.seq = chan.seq.wrapping_add(1);
        self.stats.messages += 1;
        self.stats.payload_bytes += self.buf.len() as u64;
        self.latest_ns = self.latest_ns.max(t_ns);
        if t >= self.stats.last_flush_t + self.flush_interval {
            self.flush(t)?;
        }
        Ok(())
    }

    /// Closes the chunk and hands everything to the OS: mcap's `flush` finishes the chunk and
    /// flushes its sink, the `BufWriter`, which writes through to the file.
    fn flush(&mut self, t: f64) -> Result<(), LogError> {
        let path = self.path.clone();
        self.writer()?
            .flush()
            .map_err(|e| LogError::mcap(&path, "flush", e))?;
        self.stats.flushes += 1;
        self.stats.flushed_messages = self.stats.messages;
        self.stats.last_flush_t = t;
        Ok(())
    }
}

/// The log of one run: a crash-safe MCAP writer (see the crate docs for topics and layout).
///
/// Every method takes simulated time `t` in seconds (finite, ≥ 0); log time and publish
/// time are `(t * 1e9).round()` ns. Messages are serialised deterministically: the same
/// calls give a byte-identical file.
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
            .field("finished", &self.sink.writer.is_none())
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
    /// `{"arm": name}`), and flushes, so even a run killed at once leaves them recoverable.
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
        let file = File::create(&partial).map_err(|e| LogError::io(&partial, "create", e))?;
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

    /// Writes the header, metadata `run`, attachments, schemas and channels to `file`.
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
        for (name, text) in schemas::ALL {
            let id = w
                .add_schema(name, schemas::SCHEMA_ENCODING, text.as_bytes())
                .map_err(mcap_err("add schema"))?;
            schema_ids.insert(name, id);
        }
        let mut chan = |schema: &str, topic: String, meta: BTreeMap<String, String>| {
            let sid = schema_ids.get(schema).copied().unwrap_or(0);
            w.add_channel(sid, &topic, schemas::MESSAGE_ENCODING, &meta)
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
            });
        }
        let none = BTreeMap::new;
        let schedule = chan(schemas::SCHEDULE_NAME, topics::SCHEDULE.into(), none())?;
        let clearance = chan(schemas::CLEARANCE_NAME, topics::CLEARANCE.into(), none())?;
        let scene_chan = chan(schemas::SCENE_UPDATE_NAME, topics::SCENE.into(), none())?;
        let events = chan(schemas::EVENT_NAME, topics::EVENTS.into(), none())?;
        let log = chan(schemas::LOG_NAME, topics::LOG.into(), none())?;

        let mut sink = Sink {
            path: partial,
            writer: Some(w),
            buf: Vec::with_capacity(4096),
            flush_interval: options.flush_interval,
            stats: WriterStats::default(),
            latest_ns: 0,
        };
        // The channels sit in the first chunk: close it now so no crash can lose them.
        sink.flush(0.0)?;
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

    /// Writes an arm's state on `/arm/<name>/state`.
    pub fn arm_state(&mut self, arm: usize, rec: &ArmState) -> Result<(), LogError> {
        let chan = &mut arm_mut(&mut self.arms, &self.sink.path, arm)?.state;
        let t_ns = self.sink.time(&chan.topic, rec.t)?;
        self.sink.check(&chan.topic, rec.t, rec)?;
        self.sink.json(chan, t_ns, rec.t, rec)
    }

    /// Writes an arm's command on `/arm/<name>/command`.
    pub fn arm_command(&mut self, arm: usize, rec: &ArmCommand) -> Result<(), LogError> {
        let chan = &mut arm_mut(&mut self.arms, &self.sink.path, arm)?.command;
        let t_ns = self.sink.time(&chan.topic, rec.t)?;
        self.sink.check(&chan.topic, rec.t, rec)?;
        self.sink.json(chan, t_ns, rec.t, rec)
    }

    /// Writes an arm's TBG internals on `/arm/<name>/tbg`.
    pub fn tbg(&mut self, arm: usize, rec: &TbgState) -> Result<(), LogError> {
        let chan = &mut arm_mut(&mut self.arms, &self.sink.path, arm)?.tbg;
        let t_ns = self.sink.time(&chan.topic, rec.t)?;
        self.sink.check(&chan.topic, rec.t, rec)?;
        self.sink.json(chan, t_ns, rec.t, rec)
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
        self.sink.buf.clear();
        write_scene(&mut self.sink.buf, &self.scene_info, t_ns, tick, points).map_err(
            |source| LogError::Encode {
                path: self.sink.path.clone(),
                topic: topics::SCENE.into(),
                source,
            },
        )?;
        self.sink.emit(&mut self.scene, t_ns, t)?;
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

    /// Writes metadata `results` last, the summary and footer, syncs the file to disk and
    /// renames `<path>.partial` to `<path>`; returns `<path>`.
    pub fn finish(mut self, results: &BTreeMap<String, String>) -> Result<PathBuf, LogError> {
        self.close(results)
    }

    fn close(&mut self, results: &BTreeMap<String, String>) -> Result<PathBuf, LogError> {
        let partial = self.sink.path.clone();
        let Some(mut w) = self.sink.writer.take() else {
            return Err(LogError::invalid(&partial, "the log is already finished"));
        };
        w.write_metadata(&Metadata {
            name: RESULTS_METADATA.to_string(),
            metadata: results.clone(),
        })
        .map_err(|e| LogError::mcap(&partial, "write metadata `results`", e))?;
        w.finish()
            .map_err(|e| LogError::mcap(&partial, "finish MCAP", e))?;
        let file = w
            .into_inner()
            .into_inner()
            .map_err(|e| LogError::io(&partial, "flush", e.into_error()))?;
        file.sync_all()
            .map_err(|e| LogError::io(&partial, "sync to disk", e))?;
        drop(file);
        fs::rename(&partial, &self.final_path)
            .map_err(|e| LogError::io(&self.final_path, "rename the .partial file to", e))?;
        // Make the rename itself durable; not every platform can sync a directory.
        if let Some(dir) = self.final_path.parent() {
            let _ = File::open(dir).and_then(|d| d.sync_all());
        }
        Ok(self.final_path.clone())
    }
}

/// Finishes a log dropped without [`RunLog::finish`] (an early return, a panic unwinding)
/// with results `{"status": "aborted", "panicking": "true"|"false"}`; errors are ignored.
impl Drop for RunLog {
    fn drop(&mut self) {
        if self.sink.writer.is_some() {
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
