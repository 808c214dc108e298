//! One tick's monitoring, shared by the run loop and by `kairos inspect`'s recompute from a
//! log: the same monitors fed the same way give the same summary, by construction.

use crate::metrics::{ArmMonitor, ArmSummary};
use crate::monitor::{ClearanceMonitor, PairClearance};
use crate::timing::Timing;
use crate::trace::Sample;
use crate::violations::{Violation, ViolationMonitor};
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
    violations: ViolationMonitor,
    shapes: Vec<ArmShape>,
}

/// What the monitors found over a run.
#[derive(Debug, Clone)]
pub struct Findings {
    /// Per arm, in scenario order.
    pub arms: Vec<ArmSummary>,
    /// Per pair of bodies.
    pub clearance: Vec<PairClearance>,
    /// Every limit broken, per arm.
    pub violations: Vec<Violation>,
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
            violations: ViolationMonitor::new(scenario),
            shapes: Vec::with_capacity(scenario.arms.len()),
        }
    }

    /// Takes one tick at time `t` \[s\]: every arm's sample, in scenario order.
    pub fn observe_tick(&mut self, t: f64, samples: &[Sample]) {
        for (monitor, sample) in self.arms.iter_mut().zip(samples) {
            monitor.observe(sample);
        }
        // an arm whose links collide has a pair of its own: the shapes are needed exactly
        // when there is a pair to watch
        self.shapes.clear();
        if !self.clearance.is_empty() {
            for (model, sample) in self.models.iter().zip(samples) {
                self.shapes.push(ArmShape::new(model, &sample.state.q));
            }
            self.clearance.observe(t, &self.shapes);
        }
        self.violations
            .observe(t, samples, &self.shapes, &self.clearance);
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
    pub fn finish(self) -> Findings {
        Findings {
            arms: self.arms.iter().map(ArmMonitor::finish).collect(),
            clearance: self.clearance.finish(),
            violations: self.violations.finish(),
        }
    }
}
