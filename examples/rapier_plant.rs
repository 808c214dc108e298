//! Run a cell on the rapier2d plant — a physics engine that is not the controller's model,
//! whose links and obstacles collide — and compare its arrivals with the exact plant's.
//!
//! `cargo run --example rapier_plant [SCENARIO]` (default: the paper's case 3; needs the
//! default feature `rapier`).

use kairos::prelude::*;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper/case3.toml"),
        PathBuf::from,
    );
    let scenario = Scenario::load(&path)?;
    let Resolved { timing, schedule } = resolve(&scenario)?;
    for kind in [PlantKind::Exact, PlantKind::Rapier] {
        // Rapier runs sampled coupling (its solver calls the law once per substep).
        let mut plant = plant(&scenario, PlantSpec::of(kind))?;
        let ended = Run::new(&scenario, &timing)
            .schedule(schedule.as_ref())
            .coupling(Coupling::Sampled)
            .plant(&mut *plant)
            .execute()?;
        let contacts: u64 = ended.summary.clearance.iter().map(|p| p.contacts).sum();
        for arm in &ended.summary.arms {
            for (k, task) in arm.tasks.iter().enumerate() {
                println!(
                    "{:6} {} task {k}: arrival error {:.1e} m at {:.3} s; {contacts} contact tick(s)",
                    kind.name(),
                    arm.name,
                    task.arrival_error,
                    task.timing.arrival
                );
            }
        }
    }
    Ok(())
}
