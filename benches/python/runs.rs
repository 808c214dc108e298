//! The Rust side of `benches/python/loop.py`: `N` runs of a scenario in a loop, each as
//! `Scenario.run()` makes it (schedule, run in-process with every sample kept, the summary
//! as JSON), timed; prints the seconds per run. `cargo run --release --example python_peer_runs -- SCENARIO N`
use kairos::prelude::*;
use kairos::sim::{Observer, trace::Sample};
use std::time::Instant;

/// Keeps every sample's values, as the Python module's trajectories do (the CSV row);
/// the arms' joint counts.
struct Keep(Vec<f64>, Vec<usize>);

impl Observer for Keep {
    fn observe(&mut self, arm: usize, s: &Sample) {
        self.0.extend(kairos::sim::csv::values(s, self.1[arm]));
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .unwrap_or_else(|| "scenarios/paper/case1.toml".into());
    let n: usize = args.next().map_or(Ok(100), |s| s.parse())?;
    let scenario = Scenario::load(std::path::Path::new(&path))?;
    let start = Instant::now();
    let mut bytes = 0;
    for _ in 0..n {
        let resolved = kairos::sim::timing::resolve(&scenario)?;
        let spec = kairos::sim::RunSpec::new(&scenario, &resolved).retime(true);
        let mut keep = Keep(
            Vec::new(),
            scenario.arms.iter().map(|a| a.arm.dof()).collect(),
        );
        let ended = spec.execute(kairos::sim::Parts {
            observer: Some(&mut keep),
            ..Default::default()
        })?;
        bytes += serde_json::to_string_pretty(&ended.summary)?.len() + keep.0.len();
    }
    let per_run = start.elapsed().as_secs_f64() / n as f64;
    println!("{per_run:.6e} s per run ({n} runs, {bytes} values)");
    Ok(())
}
