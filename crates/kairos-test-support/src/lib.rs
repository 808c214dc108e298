//! Fixtures shared by the tests and benchmarks of the workspace (dev-only, never a
//! dependency of a library): the SplitMix64 generator, seeded random cells, the paper arm,
//! the runner of the `kairos` executable and the repository's paths.
#![warn(missing_docs)]

pub mod cli;
pub mod paper;

// The generator and the cells are a user feature (`kairos sweep`) now; the tests keep
// their old paths.
pub use kairos_random::{cells, rng};

use std::path::{Path, PathBuf};

/// The repository root (the workspace's directory).
pub fn root() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    // crates/kairos-test-support → the workspace root
    here.ancestors()
        .nth(2)
        .map_or_else(|| here.to_path_buf(), Path::to_path_buf)
}

/// A file shipped in `scenarios/`.
pub fn scenario_path(rel: &str) -> PathBuf {
    root().join("scenarios").join(rel)
}
