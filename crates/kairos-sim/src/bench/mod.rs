//! Benchmarks of the multi-process runtime on this machine, as library code: `kairos bench
//! ipc` ([`ipc`](mod@ipc): throughput and latency per wait strategy, lock-step and real time) and
//! `kairos bench log` ([`log`](mod@log): what the run log costs), on a generated bench cell.
//!
//! A bench cell has `n` copies of the paper's arm, 5 m apart (no contention: the figures
//! measure the runtime, not the scheduler), each moving to its goal in 5 s. Lock-step runs
//! report ticks per second of wall time and the round trip (state sent → command in) per
//! wait strategy; real-time runs report misses and tick latency at the cell's 1 kHz. Every
//! bench run is built by [`RunSpec`], as `kairos run` builds its run.

pub mod ipc;
pub mod log;

pub use ipc::{IpcBench, IpcBenchOptions, LockStepRow, RealTimeRow, ipc};
pub use log::{LogBenchOptions, LogRow, load_note, log, log_table};

use crate::multi::{ArmProcesses, MultiOptions};
use crate::runlog::{RunInfo, StartError};
use crate::{Parts, RunError, RunSpec, Stop};
use kairos_log::{LogCompression, LogOptions, OpenError, WriteError};
use kairos_runtime::{Mode, OnFault, RuntimeStats, WaitStrategy, WorldOptions};
use kairos_scenario::{Scenario, ScenarioError};
use serde::Serialize;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Why a bench run failed.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The bench cell did not load or schedule (a bench option out of its range).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The run failed: its processes, its controllers, its plant.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A bench run stopped before its end (a fault, a signal, real time behind).
    #[error("bench run stopped: {}", stop_text(.0))]
    Stopped(Stop),
    /// The run had no runtime figures (it did not run multi-process).
    #[error("no runtime figures")]
    NoRuntime,
    /// A logged run wrote no log to measure.
    #[error("no log written")]
    NoLog,
    /// The log could not be created.
    #[error(transparent)]
    LogStart(#[from] StartError),
    /// The log could not be finished.
    #[error(transparent)]
    LogWrite(#[from] WriteError),
    /// The finished log could not be read back.
    #[error(transparent)]
    LogOpen(#[from] OpenError),
    /// The temporary log could not be removed.
    #[error("removing the bench log: {0}")]
    Io(#[from] std::io::Error),
}

/// Why a bench run stopped, in words.
fn stop_text(stop: &Stop) -> String {
    match stop {
        Stop::Fault(f) => f.to_string(),
        Stop::Signal(n) => format!("signal {n}"),
        Stop::Behind(m) => format!("real time cannot keep up: {m}"),
    }
}

/// The bench cell's scenario text: `arms` paper arms, `duration` seconds (at least 1 s;
/// the motion lasts `min(duration, 5 s)`).
pub fn cell(arms: usize, duration: f64) -> String {
    let mut s = format!(
        "name = \"bench-{arms}\"\ndt = 0.001\nduration = {duration}\ngravity = [0.0, -9.81]\n"
    );
    for i in 0..arms {
        let x = 5.0 * i as f64;
        let _ = write!(
            s,
            r#"
[[arms]]
name = "arm{i}"
base = [{x}, 0.0]
q0 = [3.141592653589793, -2.9670597283903604, -1.0471975511965976]
links = [
  {{ length = 1.0, mass = 0.8, com = 0.4,  inertia = 0.06666, radius = 0.05 }},
  {{ length = 1.5, mass = 1.2, com = 0.6,  inertia = 0.225,   radius = 0.05 }},
  {{ length = 0.5, mass = 0.4, com = 0.25, inertia = 0.00833, radius = 0.05 }},
]
controller = {{ kind = "tbg", p = 8.0, beta = 0.5, alpha = 1.0, k1 = [0.25, 0.25], k2 = [1.0, 1.0], k3 = [1.0, 1.0, 1.0] }}
subtask = {{ kind = "joint_target", joint = 1, target = 2.6179938779914944 }}

[[arms.tasks]]
goal = [{gx}, 1.5]
t_f = {t_f}
"#,
            gx = x,
            t_f = duration.min(5.0)
        );
    }
    s
}

/// What carries a bench run: iceoryx2, or zenoh on loopback (through a delaying relay when
/// its [`crate::net::NetRun::relay`] is set).
#[derive(Debug, Clone)]
pub enum Link {
    /// iceoryx2 shared memory.
    SharedMemory,
    /// zenoh, every arm a local process joining over the network transport.
    #[cfg(feature = "zenoh")]
    Zenoh(Box<crate::net::NetRun>),
}

impl Link {
    /// Its name in the tables.
    pub fn name(&self) -> String {
        match self {
            Self::SharedMemory => "iceoryx2".into(),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(n) => match n.relay {
                None => "zenoh".into(),
                Some(d) => format!(
                    "zenoh, relay {:.2} ± {:.2} ms{}",
                    d.delay.as_secs_f64() * 1e3,
                    d.jitter.as_secs_f64() * 1e3,
                    if d.stall.is_zero() {
                        String::new()
                    } else {
                        format!(
                            ", {:.0} ms stall every {:.0} s",
                            d.stall.as_secs_f64() * 1e3,
                            d.stall_every.as_secs_f64()
                        )
                    }
                ),
            },
        }
    }

    /// zenoh on loopback, any free port, every end announcing a lease of `lease_ms`,
    /// optionally through a delaying relay.
    ///
    /// # Errors
    /// [`kairos_net::NetError::Lease`] for a lease out of
    /// [`kairos_net::options::LEASE_RANGE_MS`].
    #[cfg(feature = "zenoh")]
    pub fn zenoh(
        relay: Option<kairos_net::relay::Delay>,
        lease_ms: u64,
    ) -> Result<Self, kairos_net::NetError> {
        Ok(Self::Zenoh(Box::new(crate::net::NetRun {
            options: kairos_net::NetOptions::new("tcp/127.0.0.1:0", None, false, lease_ms)?,
            tls: None,
            remote: Vec::new(),
            relay,
        })))
    }
}

/// A bench-cell run: the runtime figures.
fn run_cell(
    arms: usize,
    duration: f64,
    wait: WaitStrategy,
    mode: Mode,
    exe: &Path,
    link: &Link,
) -> Result<RuntimeStats, BenchError> {
    run_logged(arms, duration, wait, mode, exe, None, link).map(|(rt, _)| rt)
}

/// A bench-cell run, logged to the path given with that compression: the runtime figures
/// and the log's size (the log removed again).
fn run_logged(
    arms: usize,
    duration: f64,
    wait: WaitStrategy,
    mode: Mode,
    exe: &Path,
    log: Option<(&Path, LogCompression)>,
    link: &Link,
) -> Result<(RuntimeStats, Option<LogFigures>), BenchError> {
    let label = PathBuf::from(format!("<bench cell, {arms} arms>"));
    let s = Scenario::parse(&label, cell(arms, duration))?;
    let resolved = crate::resolve(&s)?;
    // without the schedule: a held arm re-times only itself, not the cell (the figures
    // measure the runtime, not the re-timer)
    let spec = RunSpec::new(&s, &resolved).online(false);
    let mut plant = spec.plant()?;
    let mut observer = match log {
        Some((p, compression)) => Some(spec.log(
            p,
            &LogOptions {
                compression,
                ..LogOptions::default()
            },
            &RunInfo {
                mode: mode.run_mode(),
                plant: s.plant,
                wait: wait.name().into(),
                wait_reason: None,
            },
        )?),
        None => None,
    };
    let opts = MultiOptions {
        world: WorldOptions {
            wait,
            mode,
            on_fault: OnFault::Stop,
            startup_timeout: kairos_runtime::STARTUP_TIMEOUT,
            dt: s.dt,
            readmit: crate::timing::problem(&s).is_some(),
        },
        exe: exe.to_owned(),
        exe_args: Vec::new(),
        inject: Vec::new(),
    };
    let mut processes = match link {
        Link::SharedMemory => ArmProcesses::start(&s, spec.timing(), &opts)?,
        #[cfg(feature = "zenoh")]
        Link::Zenoh(net) => ArmProcesses::start_net(&s, spec.timing(), &opts, net, |_| {})?,
    };
    let ended = spec.execute(Parts {
        plant: Some(&mut *plant),
        source: Some(processes.source()),
        observer: observer.as_mut().map(|o| o as &mut dyn crate::Observer),
        stop: None,
    })?;
    drop(processes);
    if let Some(stop) = ended.stopped {
        return Err(BenchError::Stopped(stop));
    }
    let figures = match observer {
        Some(o) => {
            let path = o.finish(&ended.summary, None)?;
            let bytes = std::fs::metadata(&path).map_or(0, |m| m.len());
            let file = kairos_log::LogFile::open(&path)?;
            let info = file.info();
            std::fs::remove_file(&path)?;
            Some(LogFigures {
                bytes,
                messages: info.messages,
                arm_ticks: (ended.summary.ticks + 1) * arms as u64,
            })
        }
        None => None,
    };
    let rt = ended.summary.runtime.ok_or(BenchError::NoRuntime)?;
    Ok((rt, figures))
}

/// A log's size.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LogFigures {
    /// File size \[bytes\].
    pub bytes: u64,
    /// Messages.
    pub messages: u64,
    /// Arm-ticks logged.
    pub arm_ticks: u64,
}
