//! One tick's monitoring, shared by the run loop and by `kairos inspect`'s recompute from a
//! log: the same monitors fed the same way give the same summary, by construction.

use crate::metrics::{ArmMonitor, ArmSummary};
use crate::monitor::{ClearanceMonitor, PairClearance};
use crate::timing::Timing;
use crate::trace::Sample;
use kairos_geometry::ArmShape;
use kairos_model::Arm;
use kairos_scenario::Scenario;

/// The monitors that make a run's summary: per arm its task figures, per pair of bodies its
/// clearance.
#[derive(Debug, Clone)]
pub struct Monitors {
    models: Vec<Arm>,
    arms: Vec<ArmMonitor>,
    clearance: ClearanceMonitor,
    shapes: Vec<ArmShape>,
}

impl Monitors {
    /// Monitors for a scenario run with `timing`.
    pub fn new(scenario: &Scenario, timing: &Timing) -> Self {
        let arms = scenario
            .arms
            .iter()
            .zip(&timing.arms)
            .map(|(a, tasks)| {
                let tolerances = a.arrival_tolerances(scenario.plant.kind);
                ArmMonitor::new(&a.name, a.arm.dof(), timing.dt, tasks, &tolerances)
            })
            .collect();
        Self {
            models: scenario.arms.iter().map(|a| a.arm.clone()).collect(),
            arms,
            clearance: ClearanceMonitor::new(scenario),
            shapes: Vec::with_capacity(scenario.arms.len()),
        }
    }

    /// Takes one tick at time `t` [s]: every arm's sample, in scenario order.
    pub fn observe_tick(&mut self, t: f64, samples: &[Sample]) {
        for (monitor, sample) in self.arms.iter_mut().zip(samples) {
            monitor.observe(sample);
        }
        if self.clearance.is_empty() {
            return;
        }
        self.shapes.clear();
        for (model, sample) in self.models.iter().zip(samples) {
            self.shapes.push(ArmShape::new(model, &sample.state.q));
        }
        self.clearance.observe(t, &self.shapes);
    }

    /// Arm `arm`'s task `task` now runs from `start` for `t_f` to `arrival` (re-timed).
    pub fn retime(&mut self, arm: usize, task: usize, start: f64, t_f: f64, arrival: f64) {
        if let Some(m) = self.arms.get_mut(arm) {
            m.retime(task, start, t_f, arrival);
        }
    }

    /// The collision monitor, with the last tick's clearances.
    pub fn clearance(&self) -> &ClearanceMonitor {
        &self.clearance
    }

    /// Per arm and per pair, the figures of the run so far.
    pub fn finish(self) -> (Vec<ArmSummary>, Vec<PairClearance>) {
        (
            self.arms.iter().map(ArmMonitor::finish).collect(),
            self.clearance.finish(),
        )
    }
}
