//! One place that builds a run: what `kairos run`, `kairos bench` and a sweep's rows run.
//!
//! A scenario and its resolved timing give the plant the scenario names (checked against
//! its coupling), the run log, the loop ([`Run`]) with the schedule for online re-timing,
//! and the summary as every caller reports it: the schedule's figures and the
//! certificate's shortfalls filled in. What stays with a caller is its own: `kairos run`
//! plans and prints its outputs, a sweep turns the summary into a row, a bench into
//! figures.

use crate::metrics::Summary;
use crate::observer::Observer;
use crate::run::{Ended, Run, RunError};
use crate::runlog::{LogObserver, RunInfo, StartError};
use crate::timing::{Resolved, Timing};
use kairos_contract::{CommandSource, Plant};
use kairos_log::LogOptions;
use kairos_scenario::Scenario;
use std::path::Path;
use std::sync::atomic::AtomicUsize;

/// One run of a scenario with its resolved timing.
///
/// ```no_run
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let scenario = kairos_scenario::Scenario::load("scenarios/cell/handover.toml".as_ref())?;
/// let resolved = kairos_sim::resolve(&scenario)?;
/// let spec = kairos_sim::RunSpec::new(&scenario, &resolved);
/// let ended = spec.execute(kairos_sim::Parts::default())?;
/// println!("makespan {:?}", ended.summary.schedule.map(|s| s.figures.makespan));
/// # Ok(())
/// # }
/// ```
#[derive(Debug, Clone, Copy)]
pub struct RunSpec<'a> {
    scenario: &'a Scenario,
    resolved: &'a Resolved,
    retime: bool,
    online: bool,
}

/// What a run is given beyond its spec; each part has the run's default when `None` (the
/// plant the scenario names, the in-process controllers, no observer, no stop signal).
#[derive(Default)]
pub struct Parts<'p> {
    /// The plant to step (its arms in scenario order, in their initial state).
    pub plant: Option<&'p mut dyn Plant>,
    /// Where the commands come from (e.g. the arm processes).
    pub source: Option<&'p mut dyn CommandSource>,
    /// Who watches every tick.
    pub observer: Option<&'p mut dyn Observer>,
    /// A signal number set here stops the run cleanly at the next tick.
    pub stop: Option<&'p AtomicUsize>,
}

impl std::fmt::Debug for Parts<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Parts")
            .field("plant", &self.plant.as_ref().map(|p| p.name()))
            .field("source", &self.source.is_some())
            .field("observer", &self.observer.is_some())
            .field("stop", &self.stop.is_some())
            .finish()
    }
}

impl<'a> RunSpec<'a> {
    /// The run of `scenario` with the timing and schedule `resolved` holds; a disturbance
    /// re-times the other arms (see [`RunSpec::retime`]).
    pub fn new(scenario: &'a Scenario, resolved: &'a Resolved) -> Self {
        Self {
            scenario,
            resolved,
            retime: true,
            online: true,
        }
    }

    /// Whether a disturbance re-times the other arms (default on; `kairos run --retime`).
    #[must_use]
    pub fn retime(mut self, on: bool) -> Self {
        self.retime = on;
        self
    }

    /// Whether the run is given the schedule, so that a disturbance or a hold re-times the
    /// cell online on its paths (default on). Off, only the disturbed arm's own tasks move:
    /// `kairos bench` runs so, its figures measuring the runtime and not the re-timer.
    #[must_use]
    pub fn online(mut self, on: bool) -> Self {
        self.online = on;
        self
    }

    /// The scenario.
    pub fn scenario(&self) -> &'a Scenario {
        self.scenario
    }

    /// What the run executes.
    pub fn timing(&self) -> &'a Timing {
        &self.resolved.timing
    }

    /// The schedule the timing came from (`None` for a cell with an APF arm, or a timing
    /// taken as written).
    pub fn schedule(&self) -> Option<&'a kairos_schedule::Schedule> {
        self.resolved.schedule.as_ref()
    }

    /// The plant the scenario names, every arm at rest in its initial posture, checked
    /// against the scenario's coupling.
    ///
    /// # Errors
    /// [`RunError::Coupling`] when the plant cannot run the scenario's coupling; the
    /// errors of [`crate::plant()`] when it cannot be built (`RunError::Rapier`,
    /// [`RunError::NotBuilt`]).
    pub fn plant(&self) -> Result<Box<dyn Plant>, RunError> {
        let plant = crate::plant::plant(self.scenario, self.scenario.plant)?;
        self.scenario.coupling.check(&*plant)?;
        Ok(plant)
    }

    /// The run log of this run at `path`, its metadata, configuration and schedule
    /// written ([`LogObserver::create`]).
    ///
    /// # Errors
    /// [`StartError`]: the file cannot be created (a bad option, the disk), or its
    /// configuration or schedule cannot be written.
    pub fn log(
        &self,
        path: &Path,
        options: &LogOptions,
        info: &RunInfo,
    ) -> Result<LogObserver, StartError> {
        LogObserver::create(
            path,
            options,
            self.scenario,
            self.timing(),
            self.schedule(),
            info,
        )
    }

    /// Runs it to the end (or to a stop) on `parts`; the summary carries the schedule's
    /// figures and the certificate's shortfalls.
    ///
    /// # Errors
    /// The errors of [`Run::execute`].
    pub fn execute(&self, parts: Parts<'_>) -> Result<Ended, RunError> {
        let mut run = Run::new(self.scenario, self.timing())
            .schedule(self.schedule().filter(|_| self.online))
            .retime(self.retime);
        if let Some(p) = parts.plant {
            run = run.plant(p);
        }
        if let Some(s) = parts.source {
            run = run.source(s);
        }
        if let Some(o) = parts.observer {
            run = run.observer(o);
        }
        if let Some(s) = parts.stop {
            run = run.stop_on(s);
        }
        let mut ended = run.execute()?;
        self.summarise(&mut ended.summary);
        Ok(ended)
    }

    /// Fills in what the loop does not know: the schedule's figures and the certificate's
    /// shortfalls.
    fn summarise(&self, summary: &mut Summary) {
        summary.schedule = self.schedule().map(Into::into);
        summary.shortfalls = crate::certificate::shortfalls(self.scenario, summary);
    }
}
