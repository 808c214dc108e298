//! Helpers shared by the integration tests.
#![allow(dead_code, unused_imports, clippy::expect_used, clippy::unwrap_used)]

use kairos_scenario::{Coupling, Scenario};
use kairos_schedule::Schedule;
use kairos_sim::metrics::Summary;
use kairos_sim::trace::Trace;
use kairos_sim::{Resolved, Timing};
use kairos_test_support::cli::{Cli, texts};
pub use kairos_test_support::root;
use std::path::{Path, PathBuf};
use std::process::Output;

/// The `kairos` executable under test; its run logs go under cargo's per-target temporary
/// directory (`target/tmp/kairos-test-runs`), not to the repository's `runs/`.
pub fn cli() -> Cli {
    Cli::new(env!("CARGO_BIN_EXE_kairos")).runs_dir(fixtures().join("kairos-test-runs"))
}

/// Cargo's per-target temporary directory (`target/tmp`): for what outlives one test — a
/// fixture several tests share, the runs' default logs — and goes with `target/`.
pub fn fixtures() -> &'static Path {
    Path::new(env!("CARGO_TARGET_TMPDIR"))
}

/// A fresh, empty `name` under [`fixtures`]: for a fixture several tests of one binary share
/// (a test cannot know it is the last to read it, so it stays, under `target/`).
pub fn fixture_dir(name: &str) -> PathBuf {
    fresh(fixtures().join(name))
}

/// `dir`, emptied: what an earlier run left there removed.
fn fresh(dir: PathBuf) -> PathBuf {
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    dir
}

/// Runs `kairos ARGS` to the end; its output.
pub fn kairos(args: &[&str]) -> Output {
    cli().output(args)
}

/// Runs `kairos ARGS` to the end; its (exit code, stdout, stderr), -1 for a signal.
pub fn kairos_texts(args: &[&str]) -> (i32, String, String) {
    texts(&kairos(args))
}

/// The path of a file shipped in `scenarios/`, as a command-line argument.
pub fn shipped(rel: &str) -> String {
    root()
        .join("scenarios")
        .join(rel)
        .to_string_lossy()
        .into_owned()
}

/// Loads a scenario shipped in `scenarios/`.
pub fn scenario(rel: &str) -> Scenario {
    let path = kairos_test_support::scenario_path(rel);
    match Scenario::load(&path) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

/// Runs a scenario with a coupling and its file's timing; returns its summary and trace.
pub fn run(mut s: Scenario, coupling: Coupling) -> (Summary, Trace) {
    s.coupling = coupling;
    run_as_written(&s)
}

/// Runs a scenario in-process with its file's timing; returns its summary and trace.
pub fn run_as_written(s: &Scenario) -> (Summary, Trace) {
    let timing = Timing::as_written(s).unwrap_or_else(|e| panic!("{e}"));
    kairos_sim::run_recorded(s, &timing).unwrap_or_else(|e| panic!("{e}"))
}

/// Schedules a TBG cell: its timing and schedule (panics if infeasible).
pub fn scheduled(s: &Scenario) -> (Timing, Schedule) {
    match kairos_sim::resolve(s) {
        Ok(Resolved {
            timing,
            schedule: Some(schedule),
        }) => (timing, schedule),
        Ok(_) => panic!("{}: not a TBG cell", s.name),
        Err(e) => panic!("{e}"),
    }
}

/// Runs a scenario in-process with `timing`; returns its summary and trace.
pub fn run_timed(s: &Scenario, timing: &Timing) -> (Summary, Trace) {
    kairos_sim::run_recorded(s, timing).unwrap_or_else(|e| panic!("{e}"))
}

/// A unique scratch directory for one test (`kairos-test-PID-NAME` under the system's
/// temporary directory), removed when the test passes.
pub fn scratch(name: &str) -> Scratch {
    Scratch::new(&format!("kairos-test-{}-{name}", std::process::id()))
}

/// A test's scratch directory: removed when it is dropped, unless the test is failing —
/// then kept, and named on stderr, for a look at what the run left.
#[derive(Debug)]
pub struct Scratch(PathBuf);

impl Scratch {
    /// A fresh, empty `name` under the system's temporary directory.
    pub fn new(name: &str) -> Self {
        Self(fresh(std::env::temp_dir().join(name)))
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("scratch directory kept: {}", self.0.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// Parses scenario text labelled `path`.
pub fn parse(path: &Path, text: &str) -> Result<Scenario, kairos_scenario::ScenarioError> {
    Scenario::parse(path, text.to_owned())
}

/// A copy of a shipped scenario with `duration` set (a long run to interrupt).
pub fn with_duration(dir: &Path, rel: &str, duration: f64) -> PathBuf {
    let text = std::fs::read_to_string(kairos_test_support::scenario_path(rel)).unwrap();
    let mut out = String::new();
    let mut done = false;
    for line in text.lines() {
        if line.starts_with("duration") {
            continue;
        }
        out.push_str(line);
        out.push('\n');
        if !done && line.starts_with("dt ") {
            out.push_str(&format!("duration = {duration}\n"));
            done = true;
        }
    }
    assert!(done, "{rel} has no dt line");
    let p = dir.join(Path::new(rel).file_name().unwrap());
    std::fs::write(&p, out).unwrap();
    p
}
