//! How a controller is coupled to a plant, and whether a plant can do it.

use crate::Plant;

/// How the controller is coupled to the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// Command computed once per tick from the sampled state, held over the tick
    /// ([`Held`](crate::Held)): a digital controller at rate `1/dt`.
    #[default]
    Sampled,
    /// Controller re-evaluated wherever the integrator needs a torque (the paper's
    /// idealisation); needs a plant that can re-evaluate within a step.
    Continuous,
}

impl Coupling {
    /// The name used in scenario files, summaries and logs.
    pub fn name(self) -> &'static str {
        match self {
            Coupling::Sampled => "sampled",
            Coupling::Continuous => "continuous",
        }
    }

    /// Whether `plant` can run this coupling: continuous coupling needs a plant that
    /// evaluates the torque law within its step; asking another is an error, never a
    /// silent downgrade to sampled.
    ///
    /// # Errors
    /// [`CouplingError::CannotReevaluate`]: continuous coupling on a plant that calls the
    /// law once per step (rapier).
    pub fn check(self, plant: &dyn Plant) -> Result<(), CouplingError> {
        match self {
            Coupling::Continuous if !plant.reevaluates_within_step() => {
                Err(CouplingError::CannotReevaluate {
                    plant: plant.name(),
                })
            }
            _ => Ok(()),
        }
    }
}

/// A coupling the plant cannot run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CouplingError {
    /// Continuous coupling on a plant that calls the law once per step.
    #[error(
        "the {plant} plant cannot re-evaluate the controller within a step: continuous coupling needs one that can (use sampled coupling)"
    )]
    CannotReevaluate {
        /// The plant's name.
        plant: &'static str,
    },
}

/// Which physics plant a run steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantKind {
    /// The controller's own model, integrated by fixed-step RK4 (`kairos_plant::ExactPlant`):
    /// a perfect plant without contacts.
    #[default]
    Exact,
    /// rapier2d multibodies with contacts (`kairos_plant::RapierPlant`): a physics
    /// engine that is not the controller's model.
    Rapier,
}

impl PlantKind {
    /// The name used in scenario files, summaries and logs.
    pub fn name(self) -> &'static str {
        match self {
            PlantKind::Exact => "exact",
            PlantKind::Rapier => "rapier",
        }
    }

    /// Integrator substeps per control tick when the file gives none: one RK4 step for the
    /// exact plant (its error at 1 ms is far below the controller's), four rapier solver
    /// substeps (rapier's error is first order in the substep).
    pub fn default_substeps(self) -> usize {
        match self {
            PlantKind::Exact => 1,
            PlantKind::Rapier => 4,
        }
    }

    /// Whether the plant can run `coupling` (continuous coupling needs a plant that
    /// re-evaluates the law within a step: not rapier).
    pub fn supports(self, coupling: Coupling) -> bool {
        !(self == PlantKind::Rapier && coupling == Coupling::Continuous)
    }
}

/// A plant and its options, as a scenario gives them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlantSpec {
    /// Which plant.
    pub kind: PlantKind,
    /// Integrator substeps per control tick (RK4 steps for the exact plant, rapier solver
    /// substeps for rapier); ≥ 1.
    pub substeps: usize,
    /// rapier: arm–arm and arm–obstacle contacts (on) or none (off); always off for the
    /// exact plant, which has no contacts.
    pub contacts: bool,
}

impl Default for PlantSpec {
    fn default() -> Self {
        Self::of(PlantKind::Exact)
    }
}

impl PlantSpec {
    /// `kind` with its default options.
    pub fn of(kind: PlantKind) -> Self {
        Self {
            kind,
            substeps: kind.default_substeps(),
            contacts: kind == PlantKind::Rapier,
        }
    }
}
