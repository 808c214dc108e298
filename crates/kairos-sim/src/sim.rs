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
use kairos_control::Command;
use kairos_control::{ArmController, ControlError};
use kairos_geometry::ArmShape;
use kairos_model::{JVec, JointState};
use kairos_plant::{ExactPlant, Held, Plant, PlantError, TorqueLaw};
use kairos_runtime::{CommandSource, Fault, SourceError};
use kairos_scenario::{Coupling, Scenario};
use std::sync::atomic::{AtomicUsize, Ordering};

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
    #[error("arm {arm}, tick {tick}: {message}")]
    Control {
        /// Arm name.
        arm: String,
        /// Tick.
        tick: u64,
        /// The controller's reason.
        message: String,
    },
    /// An arm process faulted.
    #[error("{0}")]
    Fault(Fault),
    /// The multi-process runtime failed.
    #[error("runtime: {0}")]
    Runtime(String),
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

    /// The whole tick, after every arm's [`observe`](Observer::observe).
    fn end_tick(&mut self, _tick: &TickView<'_>) {}
}

/// One tick of a run, as the world saw it.
#[derive(Debug)]
pub struct TickView<'a> {
    /// Tick number.
    pub tick: u64,
    /// Simulated time [s].
    pub t: f64,
    /// Every arm's sample, scenario order.
    pub samples: &'a [Sample],
    /// Joint positions of every arm, base to end effector.
    pub points: &'a [Vec<kairos_model::Vec2>],
    /// The collision monitor, with this tick's clearances.
    pub clearance: &'a ClearanceMonitor,
    /// Arms whose command missed this tick's deadline (real time).
    pub missed: &'a [bool],
    /// Every fault so far.
    pub faults: &'a [Fault],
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

/// The in-process [`CommandSource`]: every arm's controller, called directly.
#[derive(Debug, Clone)]
pub struct Local(pub Vec<ArmController>);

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
}

/// Runs a scenario with the given coupling, in-process.
pub fn run_with(
    scenario: &Scenario,
    coupling: Coupling,
    observer: &mut dyn Observer,
) -> Result<Summary, RunError> {
    let mut local = Local(controllers(scenario)?);
    let ended = run_source(scenario, coupling, &mut local, observer, None)?;
    Ok(ended.summary)
}

/// Why a run ended before its last tick.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// An arm faulted (`--on-fault stop`).
    Fault(Fault),
    /// A signal (SIGINT, SIGTERM) asked for a clean stop.
    Signal(i32),
}

/// A finished run: its summary and, if it stopped early, why.
#[derive(Debug, Clone, PartialEq)]
pub struct Ended {
    /// The summary up to the last tick run.
    pub summary: Summary,
    /// `None`: it ran to the end.
    pub stopped: Option<Stop>,
}

/// Runs a scenario with any command source (in-process controllers or arm processes).
/// `signal`, when given, is polled every tick: a nonzero value (the signal number) stops
/// the run cleanly at that tick.
pub fn run_source(
    scenario: &Scenario,
    coupling: Coupling,
    source: &mut dyn CommandSource,
    observer: &mut dyn Observer,
    signal: Option<&AtomicUsize>,
) -> Result<Ended, RunError> {
    let result = run_loop(scenario, coupling, source, observer, signal);
    let runtime = source.finish();
    let faults = source.faults().to_vec();
    let (mut summary, stopped) = result?;
    summary.runtime = runtime;
    summary.faults = faults;
    Ok(Ended { summary, stopped })
}

fn arm_name(scenario: &Scenario, i: usize) -> String {
    scenario
        .arms
        .get(i)
        .map_or_else(|| i.to_string(), |a| a.name.clone())
}

fn source_error(scenario: &Scenario, e: SourceError) -> RunError {
    match e {
        SourceError::Control { arm, tick, message } => RunError::Control {
            arm: arm_name(scenario, arm),
            tick,
            message,
        },
        SourceError::Fault(f) => RunError::Fault(f),
        SourceError::Runtime(e) => RunError::Runtime(e.to_string()),
    }
}

fn run_loop(
    scenario: &Scenario,
    coupling: Coupling,
    source: &mut dyn CommandSource,
    observer: &mut dyn Observer,
    signal: Option<&AtomicUsize>,
) -> Result<(Summary, Option<Stop>), RunError> {
    let ctrls = controllers(scenario)?;
    let dt = scenario.dt;
    let models: Vec<_> = scenario.arms.iter().map(|a| a.arm.clone()).collect();
    let initial = scenario
        .arms
        .iter()
        .map(|a| JointState::at_rest(a.q0))
        .collect();
    let mut plant = ExactPlant::new(models.clone(), initial, dt);
    let mut monitors: Vec<ArmMonitor> = scenario
        .arms
        .iter()
        .zip(&ctrls)
        .map(|(a, c)| {
            let tasks: Vec<_> = c.tasks().copied().collect();
            ArmMonitor::new(&a.name, a.arm.dof(), dt, &tasks)
        })
        .collect();
    drop(ctrls);
    let ticks = scenario.ticks();
    let n = models.len();
    let mut taus = vec![JVec::zeros(); n];
    let mut commands = vec![kairos_runtime::msg::idle_command(); n];
    let mut states = vec![JointState::at_rest(JVec::zeros()); n];
    let mut monitor = ClearanceMonitor::new(scenario);
    let mut shapes = Vec::with_capacity(n);
    let mut samples = Vec::with_capacity(n);
    let mut points = vec![Vec::new(); n];
    let mut stopped = None;
    let mut last_tick = 0;
    for tick in 0..=ticks {
        last_tick = tick;
        if let Some(sig) = signal
            .map(|s| s.load(Ordering::Relaxed))
            .filter(|&s| s != 0)
        {
            stopped = Some(Stop::Signal(sig as i32));
            break;
        }
        let t = tick as f64 * dt;
        for (i, s) in states.iter_mut().enumerate() {
            *s = *plant.state(i);
        }
        match source.commands(tick, t, &states, &mut commands) {
            Ok(()) => {}
            Err(SourceError::Fault(f)) => {
                stopped = Some(Stop::Fault(f));
                break;
            }
            Err(e) => return Err(source_error(scenario, e)),
        }
        shapes.clear();
        samples.clear();
        for i in 0..n {
            let state = states[i];
            let kin = models[i].kinematics(&state.q);
            let sample = Sample {
                t,
                state,
                x: kin.end_effector(),
                v: kin.jacobian() * state.qd,
                command: commands[i],
            };
            monitors[i].observe(&sample);
            observer.observe(i, &sample);
            samples.push(sample);
            points[i].clear();
            points[i].extend_from_slice(kin.points());
            taus[i] = commands[i].tau;
            if !monitor.is_empty() {
                shapes.push(ArmShape::new(&models[i], &state.q));
            }
        }
        if !monitor.is_empty() {
            monitor.observe(t, &shapes);
        }
        observer.end_tick(&TickView {
            tick,
            t,
            samples: &samples,
            points: &points,
            clearance: &monitor,
            missed: source.missed(),
            faults: source.faults(),
        });
        if tick == ticks {
            break;
        }
        let stepped = match coupling {
            Coupling::Sampled => plant.step(&mut Held(&taus)),
            Coupling::Continuous => plant.step(source),
        };
        if let Err(error) = stepped {
            return match source.take_error() {
                Some(SourceError::Fault(f)) => {
                    stopped = Some(Stop::Fault(f));
                    break;
                }
                Some(e) => Err(source_error(scenario, e)),
                None => Err(RunError::Plant { tick, error }),
            };
        }
    }
    let summary = Summary {
        scenario: scenario.name.clone(),
        dt,
        ticks: last_tick,
        coupling: coupling.name().to_owned(),
        schedule: None,
        clearance: monitor.finish(),
        arms: monitors.iter().map(ArmMonitor::finish).collect(),
        runtime: None,
        faults: Vec::new(),
    };
    Ok((summary, stopped))
}
