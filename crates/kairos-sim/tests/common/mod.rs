//! Helpers shared by the run pipeline's integration tests.
#![allow(dead_code)]

use kairos_scenario::{Scenario, ScenarioError};
use kairos_sim::Timing;
use kairos_sim::metrics::Summary;
use kairos_sim::trace::Trace;
use std::path::Path;

/// Loads a scenario shipped in `scenarios/`.
pub fn scenario(rel: &str) -> Scenario {
    Scenario::load(&kairos_test_support::scenario_path(rel)).unwrap_or_else(|e| panic!("{e}"))
}

/// Parses scenario text labelled `path`.
pub fn parse(path: &Path, text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::parse(path, text.to_owned())
}

/// Runs a scenario in-process with its file's timing; returns its summary and trace.
pub fn run_as_written(s: &Scenario) -> (Summary, Trace) {
    let timing = Timing::as_written(s).unwrap_or_else(|e| panic!("{e}"));
    kairos_sim::run_recorded(s, &timing).unwrap_or_else(|e| panic!("{e}"))
}
