//! What sees a run tick by tick: CSV writers, trace recorders, the run log.

use crate::monitor::ClearanceMonitor;
use crate::timing::Timing;
use crate::trace::{ArmTrace, Sample, Trace};
use kairos_contract::Fault;
use kairos_scenario::Scenario;

/// Sees every arm's sample at every tick.
pub trait Observer {
    /// Arm `arm` (scenario order) at one tick.
    fn observe(&mut self, arm: usize, sample: &Sample);

    /// The whole tick, after every arm's [`observe`](Observer::observe).
    fn end_tick(&mut self, _tick: &TickView<'_>) {}
}

/// One tick of a run, as the world saw it.
#[derive(Debug)]
pub struct TickView<'a> {
    /// Tick number.
    pub tick: u64,
    /// Simulated time \[s\].
    pub t: f64,
    /// Every arm's sample, scenario order.
    pub samples: &'a [Sample],
    /// Joint positions of every arm, base to end effector.
    pub points: &'a [Vec<kairos_model::Vec2>],
    /// The collision monitor, with this tick's clearances.
    pub clearance: &'a ClearanceMonitor,
    /// The plant's contacts during the step that ended at this tick (rapier; the exact
    /// plant has none).
    pub contacts: &'a [kairos_contract::Contact],
    /// Arms whose command missed this tick's deadline (real time).
    pub missed: &'a [bool],
    /// Every fault so far.
    pub faults: &'a [Fault],
    /// The re-timings fired at this tick (before its commands).
    pub retimes: &'a [crate::retimer::RetimeRecord],
}

impl Observer for () {
    fn observe(&mut self, _arm: usize, _sample: &Sample) {}
}

/// Several observers as one, each told in turn (in the order given).
#[derive(Default)]
pub struct Fanout<'a>(pub Vec<&'a mut dyn Observer>);

impl std::fmt::Debug for Fanout<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Fanout({} observers)", self.0.len())
    }
}

impl Observer for Fanout<'_> {
    fn observe(&mut self, arm: usize, sample: &Sample) {
        for o in &mut self.0 {
            o.observe(arm, sample);
        }
    }

    fn end_tick(&mut self, tick: &TickView<'_>) {
        for o in &mut self.0 {
            o.end_tick(tick);
        }
    }
}

/// Records every sample into a [`Trace`].
#[derive(Debug, Clone)]
pub struct Recorder(pub Trace);

impl Recorder {
    /// An empty trace shaped after the scenario, sized for `timing`'s ticks.
    pub fn new(scenario: &Scenario, timing: &Timing) -> Self {
        let ticks = timing.ticks() as usize + 1;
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
