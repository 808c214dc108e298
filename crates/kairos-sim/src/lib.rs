//! The run pipeline as a library: a scenario, its resolved timing, a plant, a command
//! source (in-process controllers or arm processes) and observers give a run summary.
//!
//! Everything that runs a cell goes through here — `kairos run`, `kairos bench`, the tests
//! and sweeps — so there is one simulation loop, and the monitors that make the summary are
//! the same ones `kairos inspect` runs over a log.
#![warn(missing_docs)]

pub mod csv;
pub mod metrics;
pub mod monitor;
pub mod multi;
pub mod plan;
pub mod report;
pub mod runlog;
pub mod sim;
pub mod trace;
