//! Run a cell in-process with an observer of one's own: it sees every arm's sample at every
//! tick (and the whole tick after), here to find each arm's peak end-effector speed — the
//! top of the TBG's bell-shaped profile — and when it came.
//!
//! `cargo run --example custom_observer [SCENARIO]` (default: the handover cell).

use kairos::prelude::*;
use std::path::PathBuf;

/// Each arm's peak end-effector speed [m/s] and its time \[s\].
struct PeakSpeed {
    peaks: Vec<(f64, f64)>,
    ticks: u64,
}

impl Observer for PeakSpeed {
    fn observe(&mut self, arm: usize, sample: &Sample) {
        let speed = sample.v.norm();
        if speed > self.peaks[arm].0 {
            self.peaks[arm] = (speed, sample.t);
        }
    }

    fn end_tick(&mut self, _tick: &TickView<'_>) {
        self.ticks += 1;
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/cell/handover.toml"),
        PathBuf::from,
    );
    let scenario = Scenario::load(&path)?;
    let Resolved { timing, schedule } = resolve(&scenario)?;
    let mut peaks = PeakSpeed {
        peaks: vec![(0.0, 0.0); scenario.arms.len()],
        ticks: 0,
    };
    // The exact plant and the in-process controllers unless told otherwise.
    let ended = Run::new(&scenario, &timing)
        .schedule(schedule.as_ref())
        .observer(&mut peaks)
        .execute()?;
    println!("{}: {} ticks observed", scenario.name, peaks.ticks);
    for ((arm, (speed, t)), summary) in scenario
        .arms
        .iter()
        .zip(&peaks.peaks)
        .zip(&ended.summary.arms)
    {
        let errors: Vec<String> = summary
            .tasks
            .iter()
            .map(|task| format!("{:.1e} m", task.arrival_error))
            .collect();
        println!(
            "  {}: peak speed {speed:.3} m/s at {t:.3} s; arrival errors {}",
            arm.name,
            errors.join(", ")
        );
    }
    Ok(())
}
