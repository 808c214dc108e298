//! kairos: schedule and synchronise redundant robot arms that share a workspace.
//!
//! The library behind the `kairos` command: the in-process simulation loop, run
//! summaries, CSV traces and figures. The physics and control live in the workspace
//! crates (`kairos-model`, `kairos-control`, `kairos-plant`, `kairos-scenario`).
#![warn(missing_docs)]

pub mod bench;
pub mod cells;
pub mod csv;
pub mod metrics;
pub mod monitor;
pub mod multi;
pub mod plan;
pub mod plot;
pub mod report;
pub mod runlog;
pub mod sim;
pub mod trace;

pub use kairos_control as control;
pub use kairos_model as model;
pub use kairos_plant as plant;
pub use kairos_scenario as scenario;
