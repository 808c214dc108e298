//! Run logs as MCAP: one file per run with every arm's state, command and TBG internals, the
//! schedule, clearances, events and a Foxglove 3D scene, plus the run's metadata and input
//! files; readable from Rust ([`LogFile`]), Python (`tests/python/check_log.py`) and Foxglove,
//! and recoverable after a crash ([`recover`]).
//!
//! **Encoding.** Every message is JSON (`json`) with a JSON Schema record (`jsonschema`,
//! draft 2020-12): the `kairos.*` schemas are written by hand in [`schemas`]; `/scene`
//! (`foxglove.SceneUpdate`) and `/log` (`foxglove.Log`) use the official Foxglove schemas,
//! vendored unchanged under `schemas/`. Optional fields are *omitted* when `None` (not
//! written as `null`): Foxglove's JSON Schema parser rejects a field typed
//! `["number", "null"]`, which would make the whole topic undecodable there. JSON has no NaN
//! or infinity, so the writer refuses non-finite numbers ([`LogError::NonFinite`]).
//!
//! **Time.** Log time = publish time = simulated time in ns, `(t * 1e9).round()`; the same
//! instant is in each Foxglove message's `timestamp`. Sequence numbers count per channel.
//!
//! **Topics** (`<name>` is the arm's name):
//!
//! | topic | schema | rate |
//! | --- | --- | --- |
//! | `/arm/<name>/state` | `kairos.ArmState` ([`ArmState`]) | every call |
//! | `/arm/<name>/command` | `kairos.ArmCommand` ([`ArmCommand`]) | every call |
//! | `/arm/<name>/tbg` | `kairos.TbgState` ([`TbgState`]) | every call |
//! | `/schedule` | `kairos.Schedule` ([`ScheduleRecord`]) | once |
//! | `/clearance` | `kairos.Clearance` ([`ClearanceRecord`]) | decimated to [`LogOptions::clearance_rate`] |
//! | `/scene` | `foxglove.SceneUpdate` | decimated to [`LogOptions::scene_rate`] |
//! | `/events` | `kairos.Event` ([`EventRecord`]) | every call |
//! | `/log` | `foxglove.Log` | one per event |
//!
//! **Crash safety.** [`RunLog`] writes `<path>.partial`: metadata `run` and the attachments
//! first, then zstd chunks, closing a chunk and flushing it to the OS every
//! [`LogOptions::flush_interval`] of simulated time; [`RunLog::finish`] (or `Drop`, e.g. while
//! a panic unwinds) writes metadata `results`, the summary and footer, syncs and renames to
//! `<path>`. A killed run leaves the `.partial` file, which [`recover`] turns into a valid
//! indexed file holding everything up to the last flush.
#![warn(missing_docs)]

mod error;
mod reader;
mod records;
mod recover;
mod scene;
pub mod schemas;
mod writer;

pub use error::LogError;
pub use reader::{AttachmentInfo, ChannelInfo, Info, LogFile, LogMessage, Messages};
pub use records::{
    ArmCommand, ArmState, ClearanceRecord, EventRecord, Level, PairDistance, ScheduleRecord,
    ScheduledTask, TbgState,
};
pub use recover::{RecoverReport, recover};
pub use scene::{ArmGeometry, ObstacleGeometry, SceneInfo};
pub use writer::{AttachmentSpec, LogOptions, RunLog, WriterStats};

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
