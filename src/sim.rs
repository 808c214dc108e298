//! The in-process simulation: every arm's controller and the exact plant in one loop.
//!
//! Tick `k` at `t = k·dt`: each arm's controller computes its command from the sampled
//! state; the monitor and observers see `(t, state, command)`; the plant steps to
//! `t + dt` — holding the command over the tick (sampled coupling) or re-evaluating the
//! controller at every RK4 stage (continuous coupling). After the last step the final
//! state is observed too, so a run of `N` ticks yields `N + 1` samples per arm.

use crate::metrics::{ArmMonitor, Summary};
use crate::monitor::ClearanceMonitor;
use crate::trace::{ArmTrace, Sample, Trace};
use kairos_control::{ArmController, ControlError};
use kairos_geometry::ArmShape;
use kairos_model::{JVec, JointState};
use kairos_plant::{ExactPlant, Held, Plant, PlantError};
use kairos_scenario::{Coupling, Scenario};

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// An arm's controller could not be built from the scenario.
    #[error("arm {arm}: {error}")]
    Setup {
        /// Arm name.
        arm: String,
        /// The cause.
        error: ControlError,
    },
    /// A controller failed during the run.
    #[error("arm {arm}, tick {tick}: {error}")]
    Control {
        /// Arm name.
        arm: String,
        /// Tick.
        tick: u64,
        /// The cause.
        error: ControlError,
    },
    /// The plant failed during the run.
    #[error("tick {tick}: {error}")]
    Plant {
        /// Tick.
        tick: u64,
        /// The cause.
        error: PlantError,
    },
}

/// Sees every arm's sample at every tick.
pub trait Observer {
    /// Arm `arm` (scenario order) at one tick.
    fn observe(&mut self, arm: usize, sample: &Sample);
}

impl Observer for () {
    fn observe(&mut self, _arm: usize, _sample: &Sample) {}
}

/// Records every sample into a [`Trace`].
#[derive(Debug, Clone)]
pub struct Recorder(pub Trace);

impl Recorder {
    /// An empty trace shaped after the scenario.
    pub fn new(scenario: &Scenario) -> Self {
        let ticks = scenario.ticks() as usize + 1;
        Self(Trace {
            scenario: scenario.name.clone(),
            dt: scenario.dt,
            arms: scenario
                .arms
                .iter()
                .map(|a| ArmTrace {
                    name: a.name.clone(),
                    dof: a.arm.dof(),
                    base: a.arm.base(),
                    goals: a.tasks.iter().map(|t| t.goal).collect(),
                    samples: Vec::with_capacity(ticks),
                })
                .collect(),
        })
    }
}

impl Observer for Recorder {
    fn observe(&mut self, arm: usize, sample: &Sample) {
        if let Some(a) = self.0.arms.get_mut(arm) {
            a.samples.push(*sample);
        }
    }
}

/// The controllers of every arm of a scenario.
pub fn controllers(scenario: &Scenario) -> Result<Vec<ArmController>, RunError> {
    scenario
        .arms
        .iter()
        .map(|a| {
            a.arm_controller().map_err(|error| RunError::Setup {
                arm: a.name.clone(),
                error,
            })
        })
        .collect()
}

/// Runs a scenario with its own coupling; `observer` sees every sample.
pub fn run(scenario: &Scenario, observer: &mut dyn Observer) -> Result<Summary, RunError> {
    run_with(scenario, scenario.coupling, observer)
}

/// Runs a scenario and records the whole trace.
pub fn run_recorded(scenario: &Scenario) -> Result<(Summary, Trace), RunError> {
    let mut rec = Recorder::new(scenario);
    let summary = run(scenario, &mut rec)?;
    Ok((summary, rec.0))
}

/// Runs a scenario with the given coupling.
pub fn run_with(
    scenario: &Scenario,
    coupling: Coupling,
    observer: &mut dyn Observer,
) -> Result<Summary, RunError> {
    let ctrls = controllers(scenario)?;
    let dt = scenario.dt;
    let models = scenario.arms.iter().map(|a| a.arm.clone()).collect();
    let initial = scenario
        .arms
        .iter()
        .map(|a| JointState::at_rest(a.q0))
        .collect();
    let mut plant = ExactPlant::new(models, initial, dt);
    let mut monitors: Vec<ArmMonitor> = scenario
        .arms
        .iter()
        .zip(&ctrls)
        .map(|(a, c)| {
            let tasks: Vec<_> = c.tasks().copied().collect();
            ArmMonitor::new(&a.name, a.arm.dof(), dt, &tasks)
        })
        .collect();
    let ticks = scenario.ticks();
    let mut taus = vec![JVec::zeros(); ctrls.len()];
    let mut monitor = ClearanceMonitor::new(scenario);
    let mut shapes = Vec::with_capacity(ctrls.len());
    for tick in 0..=ticks {
        let t = tick as f64 * dt;
        shapes.clear();
        for (i, ctrl) in ctrls.iter().enumerate() {
            let state = *plant.state(i);
            let command = ctrl.command(t, &state).map_err(|error| RunError::Control {
                arm: scenario.arms[i].name.clone(),
                tick,
                error,
            })?;
            let kin = ctrl.arm().kinematics(&state.q);
            let sample = Sample {
                t,
                state,
                x: kin.end_effector(),
                v: kin.jacobian() * state.qd,
                command,
            };
            monitors[i].observe(&sample);
            observer.observe(i, &sample);
            taus[i] = command.tau;
            if !monitor.is_empty() {
                shapes.push(ArmShape::new(ctrl.arm(), &state.q));
            }
        }
        if !monitor.is_empty() {
            monitor.observe(t, &shapes);
        }
        if tick == ticks {
            break;
        }
        let stepped = match coupling {
            Coupling::Sampled => plant.step(&mut Held(&taus)),
            Coupling::Continuous => plant.step(&mut kairos_schedule::Continuous(&ctrls)),
        };
        stepped.map_err(|error| RunError::Plant { tick, error })?;
    }
    Ok(Summary {
        scenario: scenario.name.clone(),
        dt,
        ticks,
        coupling: coupling.name().to_owned(),
        schedule: None,
        clearance: monitor.finish(),
        arms: monitors.iter().map(ArmMonitor::finish).collect(),
    })
}
