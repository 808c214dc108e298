//! How a controller is coupled to a plant, and whether a plant can do it.

use crate::Plant;

/// How the controller is coupled to the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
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
