//! The plant a run steps, built from the scenario's plant spec (`plant = …`): the exact
//! model or rapier2d, with its substeps, contacts and the cell's obstacles.

use crate::run::RunError;
use kairos_model::JointState;
use kairos_plant::{ExactPlant, Plant, PlantKind, PlantSpec};
#[cfg(feature = "rapier")]
use kairos_plant::{RapierOptions, RapierPlant};
use kairos_scenario::Scenario;

/// The exact-model plant of a scenario (one RK4 step per tick), every arm at rest in its
/// initial posture.
pub fn exact_plant(scenario: &Scenario) -> ExactPlant {
    ExactPlant::new(models(scenario), initial(scenario), scenario.dt)
}

/// The plant `spec` describes for `scenario`, every arm at rest in its initial posture.
///
/// # Errors
/// `RunError::Rapier` when rapier cannot build the cell; [`RunError::NotBuilt`] for the
/// rapier plant in a build without the feature `rapier`.
pub fn plant(scenario: &Scenario, spec: PlantSpec) -> Result<Box<dyn Plant>, RunError> {
    Ok(match spec.kind {
        PlantKind::Exact => Box::new(exact_plant(scenario).with_substeps(spec.substeps)),
        #[cfg(not(feature = "rapier"))]
        PlantKind::Rapier => {
            return Err(RunError::NotBuilt {
                what: "the rapier plant",
                feature: "rapier",
            });
        }
        #[cfg(feature = "rapier")]
        PlantKind::Rapier => Box::new(RapierPlant::new(
            &models(scenario),
            initial(scenario),
            scenario.dt,
            RapierOptions {
                substeps: spec.substeps,
                contacts: spec.contacts,
                obstacles: scenario.obstacles.clone(),
            },
        )?),
    })
}

fn models(scenario: &Scenario) -> Vec<kairos_model::Arm> {
    scenario.arms.iter().map(|a| a.arm.clone()).collect()
}

fn initial(scenario: &Scenario) -> Vec<JointState> {
    scenario
        .arms
        .iter()
        .map(|a| JointState::at_rest(a.q0))
        .collect()
}
