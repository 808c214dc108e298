//! Schedule a cell from code: load a scenario, let the scheduler give every task its start
//! and arrival time `t_f`, and print the schedule and its references.
//!
//! `cargo run --example schedule_cell [SCENARIO]` (default: the four-arm cell).

use kairos::prelude::*;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/cell/four-arms.toml"),
        PathBuf::from,
    );
    let scenario = Scenario::load(&path)?;
    // The scenario stays as written; the timing is the scheduler's answer as a value.
    let Resolved { timing, schedule } = resolve(&scenario)?;
    let Some(schedule) = schedule else {
        println!("{}: every task is timed by the file itself", scenario.name);
        return Ok(());
    };
    println!(
        "{}: makespan {:.3} s (collision-free lower bound {:.3} s, one arm at a time {:.3} s); run lasts {:.3} s",
        scenario.name,
        schedule.figures.makespan,
        schedule.figures.lower_bound,
        schedule.figures.sequential_makespan,
        timing.duration
    );
    for (arm, tasks) in scenario.arms.iter().zip(&schedule.tasks) {
        for (k, task) in tasks.iter().enumerate() {
            println!(
                "  {} task {k}: start {:.3} s, t_f {:.3} s, arrival {:.3} s (shortest {:.3} s), predicted clearance {:.3} m",
                arm.name,
                task.timing.start,
                task.timing.t_f,
                task.timing.arrival,
                task.shortest,
                task.predicted_clearance
            );
        }
    }
    Ok(())
}
