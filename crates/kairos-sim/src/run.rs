//! The one simulation loop, behind the [`Run`] builder: a scenario, its resolved timing, a
//! plant (the exact model unless one is injected), a command source (the in-process
//! controllers unless one is injected: the arm processes) and observers give a summary.
//!
//! Tick `k` at `t = k·dt`: the source computes every arm's command from the sampled state;
//! the monitors and observers see `(t, state, command)`; the plant steps to `t + dt` —
//! holding the command over the tick (sampled coupling) or re-evaluating the controller
//! wherever its integrator needs a torque (continuous coupling, on a plant that can). After
//! the last step the final state is observed too, so a run of `N` ticks yields `N + 1`
//! samples per arm.

use crate::local::Local;
use crate::metrics::{Summary, SyncSummary};
use crate::observer::{Observer, TickView};
use crate::retimer::Retimer;
use crate::tick::Monitors;
use crate::timing::Timing;
use crate::trace::Sample;
use kairos_contract::{
    ArmHold, CommandSource, Coupling, CouplingError, Fault, Held, Plant, PlantError, SourceError,
    TorqueLaw, Transport,
};
use kairos_control::{Command, ControlError};
use kairos_model::{JVec, JointState};
#[cfg(feature = "rapier")]
use kairos_plant::RapierError;
use kairos_scenario::Scenario;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// An arm's controller could not be built from the scenario.
    #[error("arm {arm}: {error}")]
    Setup {
        /// Arm name.
        arm: String,
        /// The cause.
        error: ControlError,
    },
    /// The rapier plant could not be built from the scenario.
    #[error("rapier plant: {0}")]
    #[cfg(feature = "rapier")]
    Rapier(#[from] RapierError),
    /// The scenario asks for a part this build leaves out (a cargo feature turned off).
    #[error("{what} is not in this build of kairos (built without the cargo feature `{feature}`)")]
    NotBuilt {
        /// What was asked for.
        what: &'static str,
        /// The feature that builds it.
        feature: &'static str,
    },
    /// The plant cannot run the requested coupling.
    #[error("{0}")]
    Coupling(#[from] CouplingError),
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
    /// An arm's controller refused a re-timing.
    #[error("arm {arm}: re-timing refused: {message}")]
    Retime {
        /// Arm name.
        arm: String,
        /// The controller's reason.
        message: String,
    },
    /// An arm process faulted.
    #[error("{0}")]
    Fault(Fault),
    /// Real time could not hold its rate.
    #[error("real time cannot keep up: {0}")]
    Behind(String),
    /// The arm processes could not be started.
    #[error("runtime: {0}")]
    #[cfg(feature = "multi-process")]
    Spawn(#[source] kairos_runtime::SpawnError),
    /// The network transport could not start (the endpoint, its port, the certificates).
    #[error("network: {0}")]
    #[cfg(feature = "zenoh")]
    Net(#[source] kairos_net::NetError),
    /// An arm process's setup could not be encoded.
    #[error("runtime: arm {arm}: setup: {source}")]
    ArmSetup {
        /// Arm name.
        arm: String,
        /// The cause.
        #[source]
        source: serde_json::Error,
    },
    /// The multi-process runtime failed during the run.
    #[error("runtime: {0}")]
    Runtime(#[source] Transport),
    /// The plant failed during the run.
    #[error("tick {tick}: {error}")]
    Plant {
        /// Tick.
        tick: u64,
        /// The cause.
        error: PlantError,
    },
}

/// Why a run ended before its last tick.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// An arm faulted (`--on-fault stop`).
    Fault(Fault),
    /// A signal (SIGINT, SIGTERM) asked for a clean stop.
    Signal(i32),
    /// Real time could not hold its rate (the world's rule): the cause and the fix.
    Behind(String),
}

/// A finished run: its summary and, if it stopped early, why.
#[derive(Debug, Clone, PartialEq)]
pub struct Ended {
    /// The summary up to the last tick run.
    pub summary: Summary,
    /// `None`: it ran to the end.
    pub stopped: Option<Stop>,
}

/// One run of a scenario: what to run it on and who watches. Everything but the scenario
/// and its timing has a default — the scenario's coupling and plant, the in-process
/// controllers, no observer, no stop signal.
///
/// ```no_run
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let scenario = kairos_scenario::Scenario::load("scenarios/paper/case3.toml".as_ref())?;
/// let timing = kairos_sim::timing::resolve(&scenario)?.timing;
/// let ended = kairos_sim::Run::new(&scenario, &timing).execute()?;
/// println!("{} ticks", ended.summary.ticks);
/// # Ok(())
/// # }
/// ```
pub struct Run<'a> {
    scenario: &'a Scenario,
    timing: &'a Timing,
    coupling: Coupling,
    plant: Option<&'a mut dyn Plant>,
    source: Option<&'a mut dyn CommandSource>,
    observer: Option<&'a mut dyn Observer>,
    signal: Option<&'a AtomicUsize>,
    schedule: Option<&'a kairos_schedule::Schedule>,
    retime: bool,
}

impl std::fmt::Debug for Run<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Run")
            .field("scenario", &self.scenario.name)
            .field("coupling", &self.coupling)
            .field("plant", &self.plant.as_ref().map(|p| p.name()))
            .finish_non_exhaustive()
    }
}

impl<'a> Run<'a> {
    /// A run of `scenario` with `timing`, in the scenario's coupling.
    pub fn new(scenario: &'a Scenario, timing: &'a Timing) -> Self {
        Self {
            scenario,
            timing,
            coupling: scenario.coupling,
            plant: None,
            source: None,
            observer: None,
            signal: None,
            schedule: None,
            retime: true,
        }
    }

    /// The schedule the timing came from: with it the scenario's disturbances re-time the
    /// cell online (its paths certify the new timing); without it only the disturbed arm's
    /// own tasks move.
    pub fn schedule(mut self, schedule: Option<&'a kairos_schedule::Schedule>) -> Self {
        self.schedule = schedule;
        self
    }

    /// Whether a disturbance re-times the other arms (default on; `kairos run --retime`).
    pub fn retime(mut self, on: bool) -> Self {
        self.retime = on;
        self
    }

    /// Runs with this coupling instead of the scenario's.
    pub fn coupling(mut self, coupling: Coupling) -> Self {
        self.coupling = coupling;
        self
    }

    /// Steps this plant (its arms in scenario order, in their initial state) instead of
    /// the one the scenario names.
    pub fn plant(mut self, plant: &'a mut dyn Plant) -> Self {
        self.plant = Some(plant);
        self
    }

    /// Takes the commands from this source (e.g. the arm processes) instead of the
    /// in-process controllers.
    pub fn source(mut self, source: &'a mut dyn CommandSource) -> Self {
        self.source = Some(source);
        self
    }

    /// Shows every tick to this observer.
    pub fn observer(mut self, observer: &'a mut dyn Observer) -> Self {
        self.observer = Some(observer);
        self
    }

    /// Polls `signal` every tick: a nonzero value (the signal number) stops the run
    /// cleanly at that tick.
    pub fn stop_on(mut self, signal: &'a AtomicUsize) -> Self {
        self.signal = Some(signal);
        self
    }

    /// Runs to the end (or to a stop) and summarises. The source is finished (its
    /// processes stopped and reaped) whatever happens.
    ///
    /// # Errors
    /// [`RunError`]: a controller that cannot be built or that refuses a state or a
    /// re-timing (naming the arm and the tick), a coupling the plant cannot run, a plant
    /// step that fails (a non-finite state), an arm process that faults under
    /// `--on-fault stop`, the transport failing, real time that cannot keep up. A signal
    /// is no error: the run ends with [`Ended::stopped`].
    pub fn execute(self) -> Result<Ended, RunError> {
        let mut own;
        let plant: &mut dyn Plant = match self.plant {
            Some(p) => p,
            None => {
                own = crate::plant::plant(self.scenario, self.scenario.plant)?;
                &mut *own
            }
        };
        let mut local;
        let source: &mut dyn CommandSource = match self.source {
            Some(s) => s,
            None => {
                local = Local::new(self.scenario, self.timing)?;
                &mut local
            }
        };
        let mut none = ();
        let observer: &mut dyn Observer = match self.observer {
            Some(o) => o,
            None => &mut none,
        };
        let looped = self
            .coupling
            .check(plant)
            .map_err(RunError::from)
            .and_then(|()| {
                Loop {
                    scenario: self.scenario,
                    timing: self.timing,
                    coupling: self.coupling,
                    signal: self.signal,
                    retimer: Retimer::new(self.scenario, self.timing, self.schedule, self.retime),
                }
                .run(plant, source, observer)
            });
        let runtime = source.finish();
        let faults = source.faults().to_vec();
        let (mut summary, stopped) = looped?;
        summary.runtime = runtime;
        summary.faults = faults;
        Ok(Ended { summary, stopped })
    }
}

struct Loop<'a> {
    scenario: &'a Scenario,
    timing: &'a Timing,
    coupling: Coupling,
    signal: Option<&'a AtomicUsize>,
    retimer: Retimer,
}

/// A paused arm's torque: the hold law, saturated at the arm's torque limits (a drive
/// cannot give more; the stop then takes a little longer).
fn pause_torque(scenario: &Scenario, arm: usize, state: &JointState) -> JVec {
    let a = &scenario.arms[arm];
    let mut tau = kairos_contract::hold::hold_torque(&a.arm, state, scenario.dt);
    saturate(scenario, arm, &mut tau);
    tau
}

/// Clamps a torque to the arm's limits, if it has any.
fn saturate(scenario: &Scenario, arm: usize, tau: &mut JVec) {
    let a = &scenario.arms[arm];
    if let Some(lim) = a.tau_max {
        for j in 0..a.arm.dof() {
            tau[j] = tau[j].clamp(-lim[j], lim[j]);
        }
    }
}

/// The source's law, with paused arms on the hold law and the arms the source holds on the
/// re-timer's stop law where they brake on their path, saturated at their limits
/// (continuous coupling).
struct Paused<'a> {
    source: &'a mut dyn CommandSource,
    retimer: &'a Retimer,
    holds: &'a [ArmHold],
    scenario: &'a Scenario,
}

impl TorqueLaw for Paused<'_> {
    fn torque(&mut self, arm: usize, t: f64, state: &JointState) -> Result<JVec, PlantError> {
        if self.retimer.paused().get(arm).copied().unwrap_or(false) {
            return Ok(pause_torque(self.scenario, arm, state));
        }
        let held = self
            .holds
            .get(arm)
            .is_some_and(|h| *h != ArmHold::Commanded);
        let braked = held
            .then(|| self.retimer.brake_torque(arm, t, state))
            .flatten();
        let mut tau = match braked {
            Some(tau) => tau,
            None => self.source.torque(arm, t, state)?,
        };
        if held {
            saturate(self.scenario, arm, &mut tau);
        }
        Ok(tau)
    }
}

impl Loop<'_> {
    fn arm_name(&self, i: usize) -> String {
        self.scenario
            .arms
            .get(i)
            .map_or_else(|| i.to_string(), |a| a.name.clone())
    }

    fn source_error(&self, e: SourceError) -> RunError {
        match e {
            SourceError::Control { arm, tick, message } => RunError::Control {
                arm: self.arm_name(arm),
                tick,
                message,
            },
            SourceError::Retime { arm, message } => RunError::Retime {
                arm: self.arm_name(arm),
                message,
            },
            SourceError::Fault(f) => RunError::Fault(f),
            SourceError::Behind(m) => RunError::Behind(m),
            SourceError::Runtime(e) => RunError::Runtime(e),
        }
    }

    fn run(
        &mut self,
        plant: &mut dyn Plant,
        source: &mut dyn CommandSource,
        observer: &mut dyn Observer,
    ) -> Result<(Summary, Option<Stop>), RunError> {
        let scenario = self.scenario;
        let dt = scenario.dt;
        let models: Vec<_> = scenario.arms.iter().map(|a| &a.arm).collect();
        let mut monitors = Monitors::new(scenario, self.timing);
        // a run whose file gives no duration ends SETTLE_TIME after its last arrival — the
        // re-timed one, if a disturbance or a hold moved it later (within the tick bound)
        let mut ticks = self.timing.ticks();
        let extend = !scenario.duration_given;
        let n = models.len();
        let mut taus = vec![JVec::zeros(); n];
        let mut commands: Vec<Command> = vec![Command::idle(); n];
        let mut states = vec![JointState::at_rest(JVec::zeros()); n];
        let mut samples = Vec::with_capacity(n);
        let mut points = vec![Vec::new(); n];
        let mut stopped = None;
        let mut last_tick;
        let mut holds = Vec::new();
        let mut tick = 0;
        loop {
            last_tick = tick;
            if let Some(sig) = self
                .signal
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
            // `holds`: what the source did at the last tick (an arm it held is re-timed around)
            let step = if self.retimer.is_idle(&holds) {
                Default::default()
            } else {
                self.retimer
                    .tick(scenario, tick, t, &states, &holds, source.faults())
            };
            if extend
                && !step.records.is_empty()
                && let Some(end) = self.retimer.latest_arrival()
            {
                let want = ((end + kairos_scenario::SETTLE_TIME) / dt - 1e-9).ceil() as u64;
                ticks = ticks.max(want.min(scenario.max_ticks()));
            }
            if !step.changes.is_empty() {
                source
                    .retime(tick, self.retimer.version(), &step.changes)
                    .map_err(|e| self.source_error(e))?;
                for (arm, change) in &step.changes {
                    let k = change.task();
                    if let (Some((start, t_f)), Some(arrival)) =
                        (self.retimer.motion(*arm, k), self.retimer.arrival(*arm, k))
                    {
                        monitors.retime(*arm, k, start, t_f, arrival);
                    }
                }
            }
            match source.commands(tick, t, &states, &mut commands) {
                Ok(()) => {}
                Err(SourceError::Fault(f)) => {
                    stopped = Some(Stop::Fault(f));
                    break;
                }
                Err(SourceError::Behind(m)) => {
                    stopped = Some(Stop::Behind(m));
                    break;
                }
                Err(e) => return Err(self.source_error(e)),
            }
            for (i, &held) in self.retimer.paused().iter().enumerate() {
                if held {
                    commands[i].tau = pause_torque(scenario, i, &states[i]);
                }
            }
            holds.clear();
            holds.extend_from_slice(source.holds());
            // an arm the world holds brakes on its planned path where it can (the re-timer's
            // stop law), and the world's law, too, gets no more than the drives can give
            for (i, &h) in holds.iter().enumerate().take(n) {
                if h != ArmHold::Commanded {
                    if let Some(tau) = self.retimer.hold_law(t, i, &states[i], h) {
                        commands[i].tau = tau;
                    }
                    saturate(scenario, i, &mut commands[i].tau);
                }
            }
            samples.clear();
            for i in 0..n {
                let state = states[i];
                let kin = models[i].kinematics(&state.q);
                samples.push(Sample {
                    t,
                    state,
                    x: kin.end_effector(),
                    v: kin.jacobian() * state.qd,
                    command: commands[i],
                });
                points[i].clear();
                points[i].extend_from_slice(kin.points());
                taus[i] = commands[i].tau;
            }
            monitors.observe_tick(t, &samples);
            for (i, sample) in samples.iter().enumerate() {
                observer.observe(i, sample);
            }
            observer.end_tick(&TickView {
                tick,
                t,
                samples: &samples,
                points: &points,
                clearance: monitors.clearance(),
                contacts: plant.contacts(),
                missed: source.missed(),
                faults: source.faults(),
                retimes: &step.records,
            });
            if tick >= ticks {
                break;
            }
            let stepped = match self.coupling {
                Coupling::Sampled => plant.step(&mut Held(&taus)),
                Coupling::Continuous
                    if self.retimer.paused().iter().any(|&p| p)
                        || holds.iter().any(|h| *h != ArmHold::Commanded) =>
                {
                    plant.step(&mut Paused {
                        source: &mut *source,
                        retimer: &self.retimer,
                        holds: &holds,
                        scenario,
                    })
                }
                Coupling::Continuous => plant.step(source),
            };
            if let Err(error) = stepped {
                return match source.take_error() {
                    Some(SourceError::Fault(f)) => {
                        stopped = Some(Stop::Fault(f));
                        break;
                    }
                    Some(e) => Err(self.source_error(e)),
                    None => Err(RunError::Plant { tick, error }),
                };
            }
            tick += 1;
        }
        let crate::tick::Findings {
            arms,
            clearance,
            violations,
        } = monitors.finish();
        let summary = Summary {
            violations,
            sync: SyncSummary::of(scenario, &arms),
            retimes: self.retimer.records().to_vec(),
            scenario: scenario.name.clone(),
            dt,
            ticks: last_tick,
            coupling: self.coupling,
            schedule: None,
            clearance,
            arms,
            runtime: None,
            faults: Vec::new(),
            shortfalls: Vec::new(),
        };
        Ok((summary, stopped))
    }
}

/// Runs a scenario with its file's timing (or its schedule's, if `timing` came from one)
/// in-process and records the whole trace: the tests' and benchmarks' shortcut.
///
/// # Errors
/// Those of [`Run::execute`] in-process on the scenario's plant: a controller that cannot be
/// built or refuses a state or a re-timing, the plant or the coupling.
pub fn run_recorded(
    scenario: &Scenario,
    timing: &Timing,
) -> Result<(Summary, crate::trace::Trace), RunError> {
    let mut rec = crate::observer::Recorder::new(scenario, timing);
    let ended = Run::new(scenario, timing).observer(&mut rec).execute()?;
    Ok((ended.summary, rec.0))
}
