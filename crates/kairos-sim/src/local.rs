//! The in-process command source: every arm's controller, called directly (the reference
//! the multi-process runtime reproduces bit for bit in lock-step).

use crate::run::RunError;
use crate::timing::Timing;
use kairos_contract::{CommandSource, PlantError, SourceError, TorqueLaw};
use kairos_control::{ArmController, Command};
use kairos_model::{JVec, JointState};
use kairos_scenario::Scenario;

/// The controllers of every arm of a scenario, for `timing`.
///
/// # Errors
/// [`RunError::Setup`] naming the arm whose controller the scenario cannot build.
pub fn controllers(scenario: &Scenario, timing: &Timing) -> Result<Vec<ArmController>, RunError> {
    scenario
        .arms
        .iter()
        .zip(&timing.arms)
        .map(|(a, tasks)| {
            a.controller_for(tasks).map_err(|error| RunError::Setup {
                arm: a.name.clone(),
                error,
            })
        })
        .collect()
}

/// The in-process [`CommandSource`]: every arm's controller, called directly.
#[derive(Debug, Clone)]
pub struct Local(pub Vec<ArmController>);

impl Local {
    /// The controllers of `scenario` for `timing`.
    ///
    /// # Errors
    /// Those of [`controllers`].
    pub fn new(scenario: &Scenario, timing: &Timing) -> Result<Self, RunError> {
        controllers(scenario, timing).map(Self)
    }
}

impl TorqueLaw for Local {
    fn torque(&mut self, arm: usize, t: f64, state: &JointState) -> Result<JVec, PlantError> {
        kairos_schedule::Continuous(&self.0).torque(arm, t, state)
    }
}

impl CommandSource for Local {
    fn commands(
        &mut self,
        tick: u64,
        t: f64,
        states: &[JointState],
        out: &mut [Command],
    ) -> Result<(), SourceError> {
        for (i, (ctrl, state)) in self.0.iter().zip(states).enumerate() {
            out[i] = ctrl.command(t, state).map_err(|e| SourceError::Control {
                arm: i,
                tick,
                message: e.to_string(),
            })?;
        }
        Ok(())
    }

    fn retime(
        &mut self,
        _tick: u64,
        _version: u32,
        changes: &[(usize, kairos_control::Retime)],
    ) -> Result<(), SourceError> {
        apply_retime(&mut self.0, changes)
    }
}

/// Applies each arm's changes to its controller (all of an arm's at once).
///
/// # Errors
/// [`SourceError::Retime`] for the first arm whose controller refuses its changes; the
/// arms before it keep theirs.
pub fn apply_retime(
    ctrls: &mut [ArmController],
    changes: &[(usize, kairos_control::Retime)],
) -> Result<(), SourceError> {
    for (arm, ctrl) in ctrls.iter_mut().enumerate() {
        let mine: Vec<_> = changes.iter().filter(|c| c.0 == arm).map(|c| c.1).collect();
        if mine.is_empty() {
            continue;
        }
        ctrl.retime(&mine).map_err(|e| SourceError::Retime {
            arm,
            message: e.to_string(),
        })?;
    }
    Ok(())
}
