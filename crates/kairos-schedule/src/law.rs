//! Continuous coupling: arm controllers evaluated at every integrator stage of a plant.

use kairos_control::ArmController;
use kairos_model::{JVec, JointState};
use kairos_plant::{PlantError, TorqueLaw};

/// Arm `i` of the plant driven by `controllers[i]`, re-evaluated at every RK4 stage.
#[derive(Debug, Clone, Copy)]
pub struct Continuous<'a>(pub &'a [ArmController]);

impl TorqueLaw for Continuous<'_> {
    fn torque(&mut self, arm: usize, t: f64, state: &JointState) -> Result<JVec, PlantError> {
        let ctrl = self.0.get(arm).ok_or(PlantError::Law {
            arm,
            message: "no controller for this arm".into(),
        })?;
        ctrl.command(t, state)
            .map(|c| c.tau)
            .map_err(|e| PlantError::Law {
                arm,
                message: e.to_string(),
            })
    }
}
