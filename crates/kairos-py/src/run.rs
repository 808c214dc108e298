//! `Scenario.run` and `kairos.Run`: a run of a cell as `kairos run` makes it (the same
//! schedule, plant, coupling, command source, log and verdict), its summary and its
//! trajectories.

use crate::errors::{self, LogError, RunError};
use crate::scenario::schedule_error;
use kairos_contract::{CommandSource, RunMode};
use kairos_log::LogOptions;
use kairos_scenario::{Coupling, PlantKind, PlantSpec, Scenario as Cell};
use kairos_sim::runlog::{LogObserver, RunInfo};
use kairos_sim::trace::Sample;
use kairos_sim::{Ended, Fanout, Local, Observer, Parts, RunSpec, Stop, Verdict};
use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What `Scenario.run` was asked for.
pub(crate) struct Request {
    pub(crate) plant: Option<String>,
    pub(crate) coupling: Option<String>,
    pub(crate) in_process: bool,
    pub(crate) log: Option<PathBuf>,
    pub(crate) force: bool,
    /// The program and arguments that serve an arm (`… arm --name NAME` is appended).
    #[cfg_attr(not(feature = "multi-process"), allow(dead_code))]
    pub(crate) arm_command: Vec<String>,
}

/// Every arm's samples as the `--csv` files hold them: per tick `t, x, y, vx, vy, q…, qd…,
/// tau…, xi, s`.
struct Trajectories {
    dof: Vec<usize>,
    rows: Vec<Vec<f64>>,
}

impl Observer for Trajectories {
    fn observe(&mut self, arm: usize, s: &Sample) {
        if let (Some(&dof), Some(out)) = (self.dof.get(arm), self.rows.get_mut(arm)) {
            out.extend(kairos_sim::csv::values(s, dof));
        }
    }
}

/// A finished run: its summary (as `kairos run --summary` writes it), its verdict (the
/// command's exit code and message) and every arm's trajectory.
#[pyclass(module = "kairos._kairos", frozen)]
pub(crate) struct Run {
    summary: String,
    names: Vec<String>,
    dof: Vec<usize>,
    rows: Vec<Vec<f64>>,
    code: u8,
    verdict: String,
    log: Option<String>,
}

#[pymethods]
impl Run {
    /// The summary as `kairos run --summary` writes it (JSON text).
    #[getter]
    fn summary_json(&self) -> &str {
        &self.summary
    }

    /// The command's exit code for this run (0: done; 4: an arrival missed; 5: a limit
    /// broken; 3: a fault; 1: real time behind).
    #[getter]
    fn code(&self) -> u8 {
        self.code
    }

    /// The verdict in words (`done` or what failed).
    #[getter]
    fn verdict(&self) -> &str {
        &self.verdict
    }

    /// Where the MCAP log was written, if one was asked for.
    #[getter]
    fn log_path(&self) -> Option<&str> {
        self.log.as_deref()
    }

    /// The arms' names, scenario order.
    #[getter]
    fn arms(&self) -> Vec<String> {
        self.names.clone()
    }

    /// One arm's trajectory: its column names (as the `--csv` header) and the rows, one
    /// per tick, as little-endian `f64` bytes.
    fn trajectory_raw<'py>(
        &self,
        py: Python<'py>,
        name: &str,
    ) -> PyResult<(Vec<String>, Bound<'py, PyBytes>)> {
        let i = self.names.iter().position(|n| n == name).ok_or_else(|| {
            PyValueError::new_err(format!(
                "no arm {name:?} in this run: its arms are {:?}",
                self.names
            ))
        })?;
        let columns = kairos_sim::csv::columns(self.dof[i]);
        let bytes: Vec<u8> = self.rows[i].iter().flat_map(|v| v.to_le_bytes()).collect();
        Ok((columns, PyBytes::new(py, &bytes)))
    }

    fn __repr__(&self) -> String {
        format!("Run(arms={:?}, verdict={:?})", self.names, self.verdict)
    }
}

fn choice<T: Copy>(what: &str, given: Option<&str>, choices: &[(&str, T)]) -> PyResult<Option<T>> {
    let Some(g) = given else { return Ok(None) };
    match choices.iter().find(|(n, _)| *n == g) {
        Some((_, v)) => Ok(Some(*v)),
        None => Err(PyValueError::new_err(format!(
            "{what}={g:?}: must be one of {}",
            choices
                .iter()
                .map(|(n, _)| format!("{n:?}"))
                .collect::<Vec<_>>()
                .join(", ")
        ))),
    }
}

/// The cell with the keywords applied (as `kairos run --plant/--coupling` apply them).
fn configured(cell: &Cell, req: &Request) -> PyResult<Cell> {
    let plant = choice(
        "plant",
        req.plant.as_deref(),
        &[("exact", PlantKind::Exact), ("rapier", PlantKind::Rapier)],
    )?;
    let coupling = choice(
        "coupling",
        req.coupling.as_deref(),
        &[
            ("sampled", Coupling::Sampled),
            ("continuous", Coupling::Continuous),
        ],
    )?;
    let mut cell = cell.clone();
    if let Some(c) = coupling {
        cell.coupling = c;
    }
    if let Some(kind) = plant
        && kind != cell.plant.kind
    {
        cell.plant = PlantSpec::of(kind);
    }
    if !cell.plant.kind.supports(cell.coupling) {
        return Err(PyValueError::new_err(format!(
            "{}: continuous coupling re-evaluates the controller within a step, which the {} plant cannot: use coupling=\"sampled\"",
            cell.origin.0.path(),
            cell.plant.kind.name()
        )));
    }
    Ok(cell)
}

/// The log's final path, checked as `kairos run --log` checks it (a finished log is not
/// replaced without `force`).
fn log_target(py: Python<'_>, path: &Path, force: bool) -> PyResult<PathBuf> {
    let mut plan = kairos_files::Plan::new();
    plan.record("log", path, force);
    let checked = plan
        .check()
        .map_err(|e| errors::at_path(py, LogError::new_err(e.to_string()), path))?;
    Ok(checked.target("log").unwrap_or(path).to_owned())
}

/// The arm processes of a multi-process lock-step run, with the command's defaults.
#[cfg(feature = "multi-process")]
fn processes(
    cell: &Cell,
    timing: &kairos_sim::Timing,
    command: &[String],
) -> Result<(kairos_sim::multi::ArmProcesses, String, String), kairos_sim::RunError> {
    use kairos_runtime::{Mode, OnFault, WorldOptions};
    use std::time::Duration;
    let choice = kairos_runtime::default_wait(false, cell.arms.len(), kairos_runtime::cores());
    let (exe, args) = command.split_first().map_or_else(
        || (PathBuf::from("kairos"), Vec::new()),
        |(e, a)| (PathBuf::from(e), a.iter().map(Into::into).collect()),
    );
    let opts = kairos_sim::multi::MultiOptions {
        world: WorldOptions {
            wait: choice.strategy,
            mode: Mode::LockStep {
                timeout: Duration::from_millis(kairos_runtime::LOCK_STEP_TIMEOUT_MS),
            },
            on_fault: OnFault::Stop,
            startup_timeout: kairos_runtime::STARTUP_TIMEOUT,
            dt: cell.dt,
            readmit: kairos_sim::timing::problem(cell).is_some(),
        },
        exe,
        exe_args: args,
        inject: Vec::new(),
    };
    let arms = kairos_sim::multi::ArmProcesses::start(cell, timing, &opts)?;
    Ok((arms, choice.strategy.name().to_owned(), choice.reason))
}

/// Runs `spec` with every output watching; `Err` before the run started (nothing ran).
fn execute(
    spec: &RunSpec<'_>,
    req: &Request,
    info: &mut RunInfo,
    log: Option<(&Path, &LogOptions)>,
    flag: &AtomicUsize,
) -> Result<(Ended, Trajectories, Option<LogObserver>), String> {
    let (cell, timing) = (spec.scenario(), spec.timing());
    let mut plant = spec.plant().map_err(|e| e.to_string())?;
    let mut local;
    #[cfg(feature = "multi-process")]
    let mut arms;
    let source: &mut dyn CommandSource = if req.in_process {
        local = Local::new(cell, timing).map_err(|e| e.to_string())?;
        &mut local
    } else {
        #[cfg(feature = "multi-process")]
        {
            let (a, wait, reason) =
                processes(cell, timing, &req.arm_command).map_err(|e| e.to_string())?;
            arms = a;
            info.mode = RunMode::LockStep;
            info.wait = wait;
            info.wait_reason = Some(reason);
            arms.source()
        }
        #[cfg(not(feature = "multi-process"))]
        {
            return Err("in_process=False needs the multi-process runtime, which this build of kairos leaves out".into());
        }
    };
    let mut log = match log {
        Some((path, options)) => Some(spec.log(path, options, info).map_err(|e| e.to_string())?),
        None => None,
    };
    let mut traj = Trajectories {
        dof: cell.arms.iter().map(|a| a.arm.dof()).collect(),
        rows: vec![Vec::new(); cell.arms.len()],
    };
    let ended = {
        let mut observer = Fanout::default();
        observer.0.push(&mut traj);
        if let Some(l) = log.as_mut() {
            observer.0.push(l);
        }
        spec.execute(Parts {
            plant: Some(&mut *plant),
            source: Some(source),
            observer: Some(&mut observer),
            stop: Some(flag),
        })
        .map_err(|e| format!("{}: {e}", cell.origin.0.path()))?
    };
    Ok((ended, traj, log))
}

/// `Scenario.run`: schedules the cell, runs it, finishes its log; a Ctrl-C stops it at the
/// next tick (the log finished as interrupted) and raises `KeyboardInterrupt`.
pub(crate) fn run(py: Python<'_>, cell: &Arc<Cell>, req: Request) -> PyResult<Run> {
    let cell = configured(cell, &req)?;
    let label = cell.origin.0.path().to_owned();
    let label = label.as_str();
    let log_path = match req.log.as_deref() {
        Some(p) => Some(log_target(py, p, req.force)?),
        None => None,
    };
    let flag = Arc::new(AtomicUsize::new(0));
    let sigint = signal_hook::consts::SIGINT;
    let id = signal_hook::flag::register_usize(sigint, Arc::clone(&flag), sigint as usize)
        .map_err(|e| RunError::new_err(format!("cannot install the signal handler: {e}")))?;
    let outcome = py.detach(|| {
        let resolved = kairos_sim::timing::resolve(&cell).map_err(Err)?;
        let spec = RunSpec::new(&cell, &resolved).retime(true);
        let mut info = RunInfo {
            mode: RunMode::InProcess,
            plant: cell.plant,
            wait: "none".into(),
            wait_reason: None,
        };
        let options = LogOptions::default();
        let log = log_path.as_deref().map(|p| (p, &options));
        let (ended, traj, log) = execute(&spec, &req, &mut info, log, &flag).map_err(Ok)?;
        let summary = serde_json::to_string_pretty(&ended.summary)
            .map_err(|e| Ok(format!("summary: {e}")))?;
        let written = match log {
            Some(l) => Some(
                l.finish(&ended.summary, ended.stopped.as_ref())
                    .map_err(|e| Ok(format!("log: {e}")))?,
            ),
            None => None,
        };
        Ok((ended, traj, summary, written))
    });
    signal_hook::low_level::unregister(id);
    let (ended, traj, summary, written) = outcome.map_err(|e| match e {
        Err(schedule) => schedule_error(py, &schedule),
        Ok(message) => RunError::new_err(message),
    })?;
    if let Some(Stop::Signal(_)) = ended.stopped {
        return Err(interrupt(
            py,
            format!(
                "{label}: run interrupted at tick {}{}",
                ended.summary.ticks,
                written
                    .as_ref()
                    .map(|p| format!(" (log: {})", p.display()))
                    .unwrap_or_default()
            ),
        ));
    }
    let verdict = Verdict::of(&ended.summary, ended.stopped.as_ref());
    Ok(Run {
        summary,
        names: cell.arms.iter().map(|a| a.name.clone()).collect(),
        dof: traj.dof,
        rows: traj.rows,
        code: verdict.code(),
        verdict: match verdict {
            Verdict::Done => "done".into(),
            v => format!("{}: {v}", label),
        },
        log: written.map(|p| p.display().to_string()),
    })
}

/// The `KeyboardInterrupt` of a stopped run or sweep, saying what was kept. The interpreter
/// saw the signal too (its handler is chained): its handler runs now, so the interrupt is
/// raised once, with `message`.
pub(crate) fn interrupt(py: Python<'_>, message: String) -> PyErr {
    let err = match py.check_signals() {
        Err(e) => e,
        Ok(()) => PyKeyboardInterrupt::new_err(message.clone()),
    };
    match pyo3::types::PyTuple::new(py, [message]) {
        Ok(args) => errors::with_attrs(py, err, &[("args", args.into_any())]),
        Err(e) => e,
    }
}

/// Reads the flag a signal set (for the sweep's stop).
pub(crate) fn interrupted(flag: &AtomicUsize) -> bool {
    flag.load(Ordering::Relaxed) != 0
}
