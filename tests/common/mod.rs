//! Helpers shared by the integration tests.
#![allow(dead_code, clippy::expect_used, clippy::unwrap_used)]

use kairos_scenario::{Coupling, Scenario};
use kairos_sim::metrics::Summary;
use kairos_sim::trace::Trace;
use std::path::{Path, PathBuf};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Loads a scenario shipped in `scenarios/`.
pub fn scenario(rel: &str) -> Scenario {
    let path = root().join("scenarios").join(rel);
    match Scenario::load(&path) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

/// Runs a scenario with a coupling and returns its summary and trace.
pub fn run(mut s: Scenario, coupling: Coupling) -> (Summary, Trace) {
    s.coupling = coupling;
    match kairos_sim::sim::run_recorded(&s) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    }
}

/// A unique scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kairos-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Parses scenario text labelled `path`.
pub fn parse(path: &Path, text: &str) -> Result<Scenario, kairos_scenario::ScenarioError> {
    Scenario::parse(path, text.to_owned())
}
