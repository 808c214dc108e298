//! kairos: schedule and synchronise redundant robot arms that share a workspace.
//!
//! The library half of the `kairos` command: the figures and the runtime benchmarks. The run
//! pipeline is `kairos-sim`; the physics and control live in the other workspace crates.
#![warn(missing_docs)]

pub mod bench;
pub mod plot;

use kairos_sim::trace;
