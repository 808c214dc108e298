//! kairos as a library: schedule and synchronise redundant robot arms that share a
//! workspace, each end effector arriving exactly at its prescribed time (TBG-timed
//! potential-field control).
//!
//! This façade names every crate of the house under one roof and gathers what a program
//! needs in [`prelude`], so `use kairos::prelude::*;` is the one `use` of the examples
//! (`examples/`, `cargo run --example NAME`):
//!
//! | example | shows |
//! | --- | --- |
//! | `schedule_cell` | a cell scheduled from code: every task's start, `t_f`, arrival |
//! | `custom_observer` | a run in-process with an observer of one's own |
//! | `rapier_plant` | the same cell on the rapier2d plant (feature `rapier`) |
//! | `small_sweep` | a sweep of a few variants, its result table read back |
//! | `read_log` | a run logged to MCAP, the log read back and its physics recomputed |
//! | `model_terms` | the model terms of the benched arms as JSON (`benches/peers/peers.py` checks MuJoCo and pinocchio against them) |
//! | `python_peer_runs` | a loop of runs timed, as the Python module makes them (`benches/python/loop.py` compares the two) |
//!
//! The crates, floor by floor (`docs/ARCHITECTURE.md`): [`model`], [`geometry`],
//! [`control`], [`contract`], [`plant`], [`scenario`], [`schedule`], [`log`], [`files`],
//! [`sim`], [`sweep`], [`plot`] (and `runtime`, the iceoryx2 runtime, with the feature
//! `multi-process`).
#![warn(missing_docs)]

pub use kairos_contract as contract;
pub use kairos_control as control;
pub use kairos_files as files;
pub use kairos_geometry as geometry;
pub use kairos_log as log;
pub use kairos_model as model;
pub use kairos_plant as plant;
pub use kairos_plot as plot;
#[cfg(feature = "multi-process")]
pub use kairos_runtime as runtime;
pub use kairos_scenario as scenario;
pub use kairos_schedule as schedule;
pub use kairos_sim as sim;
pub use kairos_sweep as sweep;

/// What a program that schedules, runs, sweeps or reads back a cell needs.
pub mod prelude {
    pub use kairos_contract::{CommandSource, Coupling, Plant, PlantKind, PlantSpec};
    pub use kairos_log::{LogFile, LogOptions};
    pub use kairos_model::{ScheduleFigures, TaskTiming};
    pub use kairos_scenario::{Scenario, ScenarioError};
    pub use kairos_schedule::{Schedule, ScheduledTask};
    pub use kairos_sim::metrics::{ArmSummary, Summary, TaskSummary};
    pub use kairos_sim::runlog::{LogObserver, RunInfo, inspect};
    pub use kairos_sim::trace::{Sample, Trace};
    pub use kairos_sim::{
        Ended, Fanout, Local, Observer, Parts, Recorder, Resolved, Run, RunError, RunSpec, Stop,
        TickView, Timing, Verdict, exact_plant, plant, resolve, run_recorded,
    };
    pub use kairos_sweep::{Row, Status, Sweep, execute as run_sweep};
}
