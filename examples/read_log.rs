//! Log a run to MCAP and read it back: the file's channels and counts, a channel's records
//! decoded, and the physics recomputed from the log alone — equal to the run's own summary.
//!
//! `cargo run --example read_log [LOG]` (default: runs the handover cell into a fresh log
//! under the system's temporary directory, removed once read; given a log, reads that one).

use kairos::prelude::*;
use std::path::{Path, PathBuf};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    match std::env::args().nth(1) {
        Some(log) => read(&PathBuf::from(log)),
        None => {
            // The demo's own log is removed once read, whatever the reading found.
            let path = record()?;
            let read = read(&path);
            if let Some(dir) = path.parent() {
                let _ = std::fs::remove_dir_all(dir);
            }
            read
        }
    }
}

/// Prints what the log at `path` holds and what it recomputes.
fn read(path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let log = LogFile::open(path)?;
    let info = log.info();
    println!(
        "{}: {} bytes, {:.3} s of run, {} messages",
        path.display(),
        info.file_bytes,
        info.duration_s,
        info.messages
    );
    for topic in log.topics() {
        let n = log.topic_messages(&topic)?.len();
        println!("  {topic}: {n} message(s)");
    }
    // One channel decoded into its record type.
    if let Some(topic) = log.topics().into_iter().find(|t| t.ends_with("/state")) {
        let states: Vec<kairos::log::ArmState> = log.read_topic(&topic)?;
        if let Some(last) = states.last() {
            println!("  last {topic}: q = {:?}", last.q);
        }
    }
    // The figures recomputed from the log alone (what `kairos inspect` prints).
    let inspection = inspect(path)?;
    println!(
        "recomputed from the log: {} arm(s); equal to the run's own summary: {}",
        inspection.physics.arms.len(),
        inspection
            .matches_run_summary
            .map_or("no summary in the log".to_owned(), |m| m.to_string())
    );
    Ok(())
}

/// Runs the handover cell in-process with a log observer; returns the finished log.
fn record() -> Result<PathBuf, Box<dyn std::error::Error>> {
    let scenario = Scenario::load(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/cell/handover.toml"),
    )?;
    let Resolved { timing, schedule } = resolve(&scenario)?;
    let dir = std::env::temp_dir().join(format!("kairos-read-log-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let info = RunInfo {
        mode: kairos::contract::RunMode::InProcess,
        plant: scenario.plant,
        wait: "none".into(),
        wait_reason: None,
    };
    let mut observer = LogObserver::create(
        &dir.join("handover.mcap"),
        &LogOptions::default(),
        &scenario,
        &timing,
        schedule.as_ref(),
        &info,
    )?;
    let ended = Run::new(&scenario, &timing)
        .schedule(schedule.as_ref())
        .observer(&mut observer)
        .execute()?;
    // Finished with the summary: complete under its final name (written as `.partial`).
    Ok(observer.finish(&ended.summary, ended.stopped.as_ref())?)
}
