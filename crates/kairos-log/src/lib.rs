//! Run logs as MCAP: one file per run with every arm's state, command and TBG internals, the
//! schedule, clearances, events and a Foxglove 3D scene, plus the run's metadata and input
//! files; readable from Rust ([`LogFile`]), Python (`tests/python/check_log.py`) and Foxglove,
//! and recoverable after a crash ([`recover`]).
//!
//! **Encoding.** The three per-arm, per-tick topics are **CDR** (message encoding `cdr`,
//! ROS 2 `.msg` schemas, schema encoding `ros2msg`): several times cheaper to encode than
//! JSON, and decoded natively by Foxglove, `mcap-ros2-support` (Python) and every ROS 2 tool. Every
//! other topic is **JSON** (`json`) with a JSON Schema record (`jsonschema`, draft 2020-12):
//! the `kairos.*` schemas are written by hand in [`schemas`]; `/scene`
//! (`foxglove.SceneUpdate`) and `/log` (`foxglove.Log`) use the official Foxglove schemas,
//! vendored unchanged under `schemas/`. Optional JSON fields are *omitted* when `None` (not
//! written as `null`): Foxglove's JSON Schema parser rejects a field typed
//! `["number", "null"]`, which would make the whole topic undecodable there. The writer
//! refuses NaN and infinite numbers everywhere ([`WriteError::NonFinite`]): JSON has none, and
//! in CDR a NaN means "absent".
//!
//! **CDR mapping.** Schema names are ROS 2 style, `kairos/msg/<Type>` (decoders resolve
//! ros2msg schemas as `package/msg/Type`; `mcap-ros2-support` refuses `kairos.ArmState`).
//! Each message is the header `00 01 00 00` (CDR_LE) and the fields in schema order,
//! little endian, each aligned to its size relative to the body after the header; the
//! schema texts are [`schemas::ARM_STATE`], [`schemas::ARM_COMMAND`], [`schemas::TBG_STATE`].
//!
//! | record field | ros2msg field | absent (`None`) | Foxglove plot path |
//! | --- | --- | --- | --- |
//! | [`ArmState`] `t`, `tick` | `float64 t`, `uint64 tick` | | `/arm/left/state.t` |
//! | `q`, `qd` | `float64[] q`, `float64[] qd` (same length) | | `.q[1]`, `.qd[0]`, `.q[:]` |
//! | `x`, `xd` | `float64[2] x`, `float64[2] xd` | | `.x[0]`, `.x[1]` |
//! | `goal: Option<[f64; 2]>` | `float64[2] goal` | `[NaN, NaN]` | `.goal[0]` (gap when idle) |
//! | `error: Option<f64>` | `float64 error` | NaN | `.error` (gap when no goal) |
//! | [`ArmCommand`] `t`, `tick`, `tau` | `float64 t`, `uint64 tick`, `float64[] tau` | | `/arm/left/command.tau[2]` |
//! | [`TbgState`] `t`, `tick` | `float64 t`, `uint64 tick` | | |
//! | `task: Option<u64>` | `int64 task` | -1 | `/arm/left/tbg.task` |
//! | `xi`, `s`, `a`, `zeta` | `float64` each, same names | | `.xi`, `.s` |
//! | `q_subtask` (JSON `Q`) | `float64 q_subtask` | | `.q_subtask` |
//! | `phase` | `string phase` (last: no padding after it) | | State Transitions on `.phase` |
//!
//! NaN is always `0x7ff8_0000_0000_0000`, so files stay byte-identical. [`LogFile::read_topic`]
//! decodes CDR back into the same records, bit-exact (−0.0, subnormals, `f64::MAX`); asked for
//! another type (e.g. [`serde_json::Value`] via [`LogFile::json_messages`]) it gives the
//! record's JSON form, the same as the JSON encoding would have stored.
//!
//! **Time.** Log time = publish time = simulated time in ns, `(t * 1e9).round()`; the same
//! instant is in each Foxglove message's `timestamp`. Sequence numbers count per channel.
//!
//! **Topics** (`<name>` is the arm's name):
//!
//! | topic | schema | encoding | rate |
//! | --- | --- | --- | --- |
//! | `/arm/<name>/state` | `kairos/msg/ArmState` ([`ArmState`]) | cdr | every call |
//! | `/arm/<name>/command` | `kairos/msg/ArmCommand` ([`ArmCommand`]) | cdr | every call |
//! | `/arm/<name>/tbg` | `kairos/msg/TbgState` ([`TbgState`]) | cdr | every call |
//! | `/schedule` | `kairos.Schedule` ([`ScheduleRecord`]) | json | once |
//! | `/clearance` | `kairos.Clearance` ([`ClearanceRecord`]) | json | decimated to [`LogOptions::clearance_rate`] |
//! | `/scene` | `foxglove.SceneUpdate` | json | decimated to [`LogOptions::scene_rate`] |
//! | `/events` | `kairos.Event` ([`EventRecord`]) | json | every call |
//! | `/log` | `foxglove.Log` | json | one per event |
//!
//! **Threads.** [`RunLog`]'s methods check and encode in the caller's thread and hand
//! batches (up to 10 ms of simulated time) over a bounded queue (about a second of data) to
//! a writer thread that owns the MCAP writer: zstd compression and file I/O never run in the
//! caller's thread, and the caller blocks only when that queue is full. One consumer writes
//! in call order, so the same calls still give a byte-identical file. A write error in the
//! thread is returned by the next call (and [`RunLog::finish`]).
//!
//! **Crash safety.** [`RunLog`] writes `<path>.partial`: metadata `run` and the attachments
//! first, then the chunks; at every [`LogOptions::flush_interval`] of simulated time the
//! writer thread closes a chunk and flushes it to the OS when it reaches that point.
//! Chunks are zstd by default, or lz4 or uncompressed ([`LogCompression`]); the reader and
//! [`recover`] read all three.
//! [`RunLog::finish`] (or `Drop`, e.g. while a panic unwinds) waits for the thread, writes
//! metadata `results`, the summary and footer, syncs and renames to `<path>`. A killed run
//! leaves the `.partial` file, which [`recover`] turns into a valid indexed file holding
//! everything up to the last flush the thread had done.
#![warn(missing_docs)]
#![warn(clippy::missing_errors_doc)]

mod cdr;
mod decimation;
mod error;
mod layout;
mod options;
mod reader;
mod records;
mod recover;
mod run_log;
mod scene;
pub mod schemas;
mod sink;
mod walk;
mod worker;

pub use error::{CreateError, IoFailure, McapFailure, OpenError, RecoverError, WriteError};
pub use layout::{LayoutArm, LayoutSpec, foxglove_layout};
pub use options::{LogCompression, LogOptions};
pub use reader::{AttachmentInfo, ChannelInfo, Info, LogFile, LogMessage, Messages};
pub use records::{
    ArmCommand, ArmState, ClearanceRecord, EventRecord, Level, OptimizeRecord, PairDistance,
    ScheduleEntry, ScheduleFigures, ScheduleRecord, TaskTiming, TbgState,
};
pub use recover::{DroppedChunk, RecoverReport, recover, recover_bytes};
pub use run_log::{AttachmentSpec, RunLog};
pub use scene::{ArmGeometry, ObstacleGeometry, SceneInfo};
pub use sink::WriterStats;

/// Topic names and their builders, so writers and readers agree.
pub mod topics {
    /// The schedule, written once.
    pub const SCHEDULE: &str = "/schedule";
    /// Pairwise clearances.
    pub const CLEARANCE: &str = "/clearance";
    /// The Foxglove 3D scene.
    pub const SCENE: &str = "/scene";
    /// Discrete events.
    pub const EVENTS: &str = "/events";
    /// The events again, as `foxglove.Log` for Foxglove's Log panel.
    pub const LOG: &str = "/log";

    /// `/arm/<name>/state`.
    pub fn arm_state(name: &str) -> String {
        format!("/arm/{name}/state")
    }

    /// `/arm/<name>/command`.
    pub fn arm_command(name: &str) -> String {
        format!("/arm/{name}/command")
    }

    /// `/arm/<name>/tbg`.
    pub fn arm_tbg(name: &str) -> String {
        format!("/arm/{name}/tbg")
    }
}

/// Name of the metadata record written first, from `run_meta`.
pub const RUN_METADATA: &str = "run";
/// Name of the metadata record written last, by [`RunLog::finish`] (or `Drop`).
pub const RESULTS_METADATA: &str = "results";
/// Name of the metadata record [`recover`] writes when it lost something: whether the input
/// was finished, the chunks, records and bytes it dropped, and each dropped chunk's offset,
/// log-time range and message count (keys `finished`, `dropped_chunks`, `dropped_records`,
/// `dropped_bytes`, `dropped`).
pub const RECOVERY_METADATA: &str = "recovery";
