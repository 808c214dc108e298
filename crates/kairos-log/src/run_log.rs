//! [`RunLog`]: the crash-safe writer of one run. It registers the channels, checks each
//! record against its arm and the encoding, and hands it to the [`Sink`](crate::sink::Sink), which encodes it
//! (CDR or JSON) in the caller's thread for the writer thread ([`crate::worker`]).

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use mcap::Attachment;
use mcap::records::Metadata;
use serde::Serialize;

use crate::decimation::Decimator;
use crate::error::{CreateError, IoFailure, McapFailure, WriteError};
use crate::options::{LogOptions, validate};
use crate::records::{
    ArmCommand, ArmState, ClearanceRecord, EventRecord, ScheduleRecord, TbgState,
};
use crate::scene::{SceneInfo, Time, write_scene};
use crate::sink::{Chan, Sink, WriterStats, open_writer};
use crate::worker::McapWriter;
use crate::{RUN_METADATA, schemas, topics};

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
    ) -> Result<(), WriteError> {
        match self.joints {
            Some(j) if j != n => Err(WriteError::invalid(
                path,
                format!("{topic}: {field} has {n} entries, the arm has {j} joints"),
            )),
            _ => Ok(()),
        }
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
            .field("stats", &self.sink.stats())
            .field("finished", &self.sink.is_finished())
            .finish_non_exhaustive()
    }
}

fn arm_mut<'a>(
    arms: &'a mut [ArmChannels],
    path: &Path,
    arm: usize,
) -> Result<&'a mut ArmChannels, WriteError> {
    let n = arms.len();
    arms.get_mut(arm).ok_or_else(|| WriteError::UnknownArm {
        path: path.to_path_buf(),
        arm,
        arms: n,
    })
}

use kairos_files::partial_path;

impl RunLog {
    /// Creates the log at `path`, writing `<path>.partial` until [`finish`](Self::finish)
    /// (parent directories are created). Writes metadata `run` (from `run_meta`) and the
    /// attachments first, registers every schema and channel (arm channels carry metadata
    /// `{"arm": name}`), and flushes, so even a run killed at once leaves them recoverable;
    /// then starts the writer thread.
    ///
    /// `scene.arms` must be empty or name the `arm_names` in order; arm names must be
    /// unique, non-empty, without `/`.
    ///
    /// # Errors
    ///
    /// [`CreateError::InvalidOption`], [`CreateError::NoFileName`], [`CreateError::IsDirectory`],
    /// [`CreateError::BadArmName`], [`CreateError::DuplicateArm`], [`CreateError::SceneArms`] or
    /// [`CreateError::NonFiniteScene`] for bad arguments; [`CreateError::Io`] (e.g. the
    /// `.partial` file exists already) or [`CreateError::Mcap`] when writing the start fails.
    pub fn create(
        path: &Path,
        options: &LogOptions,
        run_meta: &BTreeMap<String, String>,
        attachments: &[AttachmentSpec],
        scene: SceneInfo,
        arm_names: &[String],
    ) -> Result<RunLog, CreateError> {
        validate(path, options, &scene, arm_names)?;
        let partial = partial_path(path);
        if let Some(dir) = path.parent() {
            fs::create_dir_all(dir).map_err(|e| IoFailure::new(dir, "create directory", e))?;
        }
        // Never over another run's (or a crashed run's unrecovered) partial file.
        let file = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&partial)
            .map_err(|e| IoFailure::new(&partial, "create (it must not exist yet)", e))?;
        // Locked while written (released when the file closes, also by a kill): `inspect`
        // and the next run can tell a live writer's file from a stopped one's.
        // (a reader's brief shared lock can be in the way: a few tries)
        for _ in 0..20 {
            if file.try_lock().is_ok() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        // From here on an error removes the partial file again.
        let guard = RemoveOnError(Some(partial.clone()));
        let mut w = open_writer(file, &partial, options)?;
        let Channels {
            arms,
            schedule,
            clearance,
            scene: scene_chan,
            events,
            log,
        } = write_preamble(&mut w, &partial, run_meta, attachments, arm_names)?;
        // The channels sit in the first chunk: close it now so no crash can lose them.
        w.flush()
            .map_err(|e| McapFailure::new(&partial, "flush", e))?;
        let sink = Sink::start(w, partial, options.flush_interval)?;
        guard.disarm();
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
        self.sink.path()
    }

    /// The logged arms' names, in index order.
    pub fn arm_names(&self) -> impl Iterator<Item = &str> {
        self.arms.iter().map(|a| a.name.as_str())
    }

    /// Counters so far.
    pub fn stats(&self) -> WriterStats {
        self.sink.stats()
    }

    /// Hands every message so far to the writer thread and waits until it has written them
    /// (and done every flush requested so far); returns its error if it stopped at one.
    /// Messages after the last flush may still sit in the open chunk. For tests,
    /// measurements and checkpoints; never needed for correctness.
    ///
    /// # Errors
    ///
    /// A failed write in the writer thread: [`WriteError::Thread`] once, [`WriteError::Stopped`]
    /// on every later call.
    pub fn wait_written(&mut self) -> Result<(), WriteError> {
        self.sink.wait_written()
    }

    /// Writes an arm's state on `/arm/<name>/state` (CDR). `q` and `qd` must have one entry
    /// per joint (the joint count is fixed by the arm's first state or command).
    ///
    /// # Errors
    ///
    /// [`WriteError::UnknownArm`], [`WriteError::BadTime`], [`WriteError::NonFinite`];
    /// [`WriteError::InvalidRecord`] for a joint count that changed, `qd` not as long as `q`,
    /// or too many joints.
    /// A failed write in the writer thread: [`WriteError::Thread`] once, [`WriteError::Stopped`]
    /// on every later call.
    pub fn arm_state(&mut self, arm: usize, rec: &ArmState) -> Result<(), WriteError> {
        let a = arm_mut(&mut self.arms, self.sink.path(), arm)?;
        let t_ns = self.sink.time(&a.state.topic, rec.t)?;
        self.sink.check(&a.state.topic, rec.t, rec)?;
        let path = self.sink.path();
        a.check_joints(path, &a.state.topic, "q", rec.q.len())?;
        if rec.qd.len() != rec.q.len() {
            return Err(WriteError::invalid(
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
    ///
    /// # Errors
    ///
    /// [`WriteError::UnknownArm`], [`WriteError::BadTime`], [`WriteError::NonFinite`];
    /// [`WriteError::InvalidRecord`] for a joint count that changed or too many joints.
    /// A failed write in the writer thread: [`WriteError::Thread`] once, [`WriteError::Stopped`]
    /// on every later call.
    pub fn arm_command(&mut self, arm: usize, rec: &ArmCommand) -> Result<(), WriteError> {
        let a = arm_mut(&mut self.arms, self.sink.path(), arm)?;
        let t_ns = self.sink.time(&a.command.topic, rec.t)?;
        self.sink.check(&a.command.topic, rec.t, rec)?;
        a.check_joints(self.sink.path(), &a.command.topic, "tau", rec.tau.len())?;
        check_count(self.sink.path(), &a.command.topic, rec.tau.len())?;
        self.sink.cdr(&mut a.command, t_ns, rec.t, rec)?;
        a.joints = Some(rec.tau.len());
        Ok(())
    }

    /// Writes an arm's TBG internals on `/arm/<name>/tbg` (CDR). `task` must be at most
    /// `i64::MAX`, `phase` without NUL characters.
    ///
    /// # Errors
    ///
    /// [`WriteError::UnknownArm`], [`WriteError::BadTime`], [`WriteError::NonFinite`];
    /// [`WriteError::InvalidRecord`] for a `task` or `phase` as above.
    /// A failed write in the writer thread: [`WriteError::Thread`] once, [`WriteError::Stopped`]
    /// on every later call.
    pub fn tbg(&mut self, arm: usize, rec: &TbgState) -> Result<(), WriteError> {
        let a = arm_mut(&mut self.arms, self.sink.path(), arm)?;
        let topic = &a.tbg.topic;
        let t_ns = self.sink.time(topic, rec.t)?;
        self.sink.check(topic, rec.t, rec)?;
        if let Some(task) = rec.task.filter(|&k| i64::try_from(k).is_err()) {
            return Err(WriteError::invalid(
                self.sink.path(),
                format!("{topic}: task = {task}: must be at most {}", i64::MAX),
            ));
        }
        if rec.phase.contains('\0') || rec.phase.len() >= u32::MAX as usize {
            return Err(WriteError::invalid(
                self.sink.path(),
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
    ///
    /// # Errors
    ///
    /// [`WriteError::NonFinite`], [`WriteError::Encode`].
    /// A failed write in the writer thread: [`WriteError::Thread`] once, [`WriteError::Stopped`]
    /// on every later call.
    pub fn schedule(&mut self, rec: &ScheduleRecord) -> Result<(), WriteError> {
        let t_ns = self.sink.latest_ns();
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
    ///
    /// # Errors
    ///
    /// [`WriteError::BadTime`] (even when not due), [`WriteError::NonFinite`],
    /// [`WriteError::Encode`].
    /// A failed write in the writer thread: [`WriteError::Thread`] once, [`WriteError::Stopped`]
    /// on every later call.
    pub fn clearance(&mut self, rec: &ClearanceRecord) -> Result<(), WriteError> {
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
    ///
    /// # Errors
    ///
    /// [`WriteError::BadTime`] (even when not due); [`WriteError::InvalidRecord`] when there
    /// is not one point list per scene arm; [`WriteError::NonFinite`], [`WriteError::Encode`].
    /// A failed write in the writer thread: [`WriteError::Thread`] once, [`WriteError::Stopped`]
    /// on every later call.
    pub fn scene(&mut self, t: f64, tick: u64, points: &[Vec<[f64; 2]>]) -> Result<(), WriteError> {
        let t_ns = self.sink.time(topics::SCENE, t)?;
        if !self.scene_dec.due(t) {
            return Ok(());
        }
        if points.len() != self.scene_info.arms.len() {
            return Err(WriteError::invalid(
                self.sink.path(),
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
                return Err(self.sink.non_finite(topics::SCENE, field, value, t));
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
    ///
    /// # Errors
    ///
    /// [`WriteError::BadTime`], [`WriteError::NonFinite`], [`WriteError::Encode`].
    /// A failed write in the writer thread: [`WriteError::Thread`] once, [`WriteError::Stopped`]
    /// on every later call.
    pub fn event(&mut self, rec: &EventRecord) -> Result<(), WriteError> {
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
    ///
    /// # Errors
    ///
    /// [`WriteError::Thread`] or [`WriteError::Stopped`] for a failed write in the writer
    /// thread; [`WriteError::Mcap`] (metadata `results`, the summary) or [`WriteError::Io`]
    /// (flush, sync, rename) when finishing the file fails.
    pub fn finish(mut self, results: &BTreeMap<String, String>) -> Result<PathBuf, WriteError> {
        self.close(results)
    }

    fn close(&mut self, results: &BTreeMap<String, String>) -> Result<PathBuf, WriteError> {
        self.sink.close(results, &self.final_path)?;
        Ok(self.final_path.clone())
    }
}

/// The channels of a log (besides the per-arm ones in [`ArmChannels`]).
struct Channels {
    arms: Vec<ArmChannels>,
    schedule: Chan,
    clearance: Chan,
    scene: Chan,
    events: Chan,
    log: Chan,
}

/// Writes metadata `run`, the attachments, every schema and channel (the header is written
/// by [`open_writer`]).
fn write_preamble(
    w: &mut McapWriter,
    partial: &Path,
    run_meta: &BTreeMap<String, String>,
    attachments: &[AttachmentSpec],
    arm_names: &[String],
) -> Result<Channels, McapFailure> {
    let mcap_err = |op| move |e| McapFailure::new(partial, op, e);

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
    let scene = chan(schemas::SCENE_UPDATE_NAME, topics::SCENE.into(), none())?;
    let events = chan(schemas::EVENT_NAME, topics::EVENTS.into(), none())?;
    let log = chan(schemas::LOG_NAME, topics::LOG.into(), none())?;
    Ok(Channels {
        arms,
        schedule,
        clearance,
        scene,
        events,
        log,
    })
}

/// Removes a file when dropped unless disarmed: a creation failing halfway leaves nothing.
struct RemoveOnError(Option<PathBuf>);

impl RemoveOnError {
    fn disarm(mut self) {
        self.0 = None;
    }
}

impl Drop for RemoveOnError {
    fn drop(&mut self) {
        if let Some(p) = &self.0 {
            let _ = fs::remove_file(p);
        }
    }
}

/// A sequence's length must fit CDR's u32 count.
fn check_count(path: &Path, topic: &str, n: usize) -> Result<(), WriteError> {
    if u32::try_from(n).is_ok() {
        Ok(())
    } else {
        Err(WriteError::invalid(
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
        if self.sink.is_running() {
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
