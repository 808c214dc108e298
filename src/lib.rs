//! kairos: schedule and synchronise redundant robot arms that share a workspace.
//!
//! The figures of the `kairos` command (moving to `kairos-plot`). The run pipeline is
//! `kairos-sim`; the physics and control live in the other workspace crates.
#![warn(missing_docs)]

pub mod plot;

use kairos_sim::trace;
