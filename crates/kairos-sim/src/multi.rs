//! `kairos run` across processes: the world (this process) and one `kairos arm` child per
//! arm, over the run's private iceoryx2 domain.
//!
//! Each arm process gets its setup on stdin: the scenario text it was parsed from (the
//! cell's one source of truth, so the arm rebuilds its controller with the very same
//! numbers), its index, and the scheduled start and `t_f` of each of its tasks as exact
//! bit patterns. It keeps only its own arm.

#[cfg(doc)]
use crate::run::Run;
use crate::run::RunError;
use crate::timing::Timing;
use kairos_control::TimedTask;
use kairos_runtime::arm::{Injected, RunLink};
use kairos_runtime::ipc::RunId;
use kairos_runtime::world::ArmSpawn;
use kairos_runtime::{CommandSource, Remote, WorldOptions};
use kairos_scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What an arm process reads on stdin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmSetup {
    /// The scenario's label (file path) for error messages.
    pub label: String,
    /// The scenario text.
    pub text: String,
    /// Per task of this arm, its resolved `(start, t_f)` as `f64::to_bits`.
    pub timing: Vec<[u64; 2]>,
    /// Its link to the run.
    pub link: RunLink,
}

/// Why an arm process could not serve.
#[derive(Debug, thiserror::Error)]
pub enum ArmError {
    /// The setup on stdin was unreadable.
    #[error("arm setup: {0}")]
    Setup(String),
    /// The runtime failed.
    #[error("{0}")]
    Runtime(#[from] kairos_runtime::ServeError),
    /// The network transport could not join the world.
    #[cfg(feature = "zenoh")]
    #[error("{0}")]
    Net(#[from] kairos_net::NetError),
}

/// The setup of arm `i` of a scenario run with `timing`.
pub fn setup(scenario: &Scenario, timing: &Timing, i: usize, link: RunLink) -> ArmSetup {
    ArmSetup {
        label: scenario.origin.0.path().to_owned(),
        text: scenario.origin.0.text().to_owned(),
        timing: timing.arms[i]
            .iter()
            .map(|t| [t.start.to_bits(), t.t_f.to_bits()])
            .collect(),
        link,
    }
}

/// Serves one arm (the body of `kairos arm`): reads the setup from `input`, rebuilds the
/// controller, answers the world until it says stop.
///
/// # Errors
/// [`ArmError::Setup`] when the setup does not decode, its scenario does not parse, or
/// its arm, tasks or controller do not fit it; [`ArmError::Runtime`] when iceoryx2 fails or
/// the world process is gone.
pub fn serve_arm(input: impl std::io::Read) -> Result<(), ArmError> {
    let setup: ArmSetup =
        serde_json::from_reader(input).map_err(|e| ArmError::Setup(e.to_string()))?;
    let mut ctrl = controller(&setup)?;
    kairos_runtime::arm::serve(&setup.link, &mut ctrl)?;
    Ok(())
}

/// The controller a setup describes: its scenario parsed, its arm's tasks at the setup's
/// exact timing.
///
/// # Errors
/// [`ArmError::Setup`] when the scenario does not parse, or the arm, its tasks or its
/// controller do not fit it.
pub fn controller(setup: &ArmSetup) -> Result<kairos_control::ArmController, ArmError> {
    let scenario = Scenario::parse(Path::new(&setup.label), setup.text.clone())
        .map_err(|e| ArmError::Setup(e.to_string()))?;
    let i = setup.link.arm;
    let arm = scenario
        .arms
        .get(i)
        .ok_or_else(|| ArmError::Setup(format!("no arm {i} in the scenario")))?;
    if arm.tasks.len() != setup.timing.len() {
        return Err(ArmError::Setup(format!(
            "arm {}: {} tasks but {} timings",
            arm.name,
            arm.tasks.len(),
            setup.timing.len()
        )));
    }
    let tasks: Vec<TimedTask> = arm
        .tasks
        .iter()
        .zip(&setup.timing)
        .map(|(task, [start, t_f])| TimedTask {
            goal: task.goal,
            start: f64::from_bits(*start),
            t_f: f64::from_bits(*t_f),
        })
        .collect();
    arm.controller_for(&tasks)
        .map_err(|e| ArmError::Setup(format!("arm {}: {e}", arm.name)))
}

/// The setup of arm `i` of run `token` as the bytes an arm process reads (on stdin, or
/// over the network with `world_pid` 0): its link from the run's options.
///
/// # Errors
/// [`RunError::ArmSetup`] when the setup does not encode.
pub(crate) fn encoded_setup(
    scenario: &Scenario,
    timing: &Timing,
    opts: &MultiOptions,
    token: u64,
    i: usize,
    world_pid: u32,
) -> Result<Vec<u8>, RunError> {
    let link = RunLink {
        token,
        arm: i,
        wait: opts.world.wait,
        world_pid,
        inject: opts.inject.iter().find(|(k, _)| *k == i).map(|(_, f)| *f),
        priority: opts.world.priority(),
    };
    serde_json::to_vec(&setup(scenario, timing, i, link)).map_err(|source| RunError::ArmSetup {
        arm: scenario.arms[i].name.clone(),
        source,
    })
}

/// An arm's name and process id.
pub type ArmPid = (String, u32);

/// Options of a multi-process run.
#[derive(Debug, Clone)]
pub struct MultiOptions {
    /// The world's settings.
    pub world: WorldOptions,
    /// The `kairos` executable to spawn as `kairos arm`.
    pub exe: std::path::PathBuf,
    /// Arguments before `arm` (none for the `kairos` executable; the Python module spawns
    /// its interpreter with `-m kairos._arm`).
    pub exe_args: Vec<std::ffi::OsString>,
    /// Simulated faults: `(arm index, fault)`.
    pub inject: Vec<(usize, Injected)>,
}

/// The arm processes of one run: a [`CommandSource`] for [`Run`] that starts one
/// `kairos arm` child per arm over the run's private iceoryx2 domain, and stops, reaps and
/// removes them (and the run's iceoryx2 files) when dropped.
///
/// ```no_run
/// # use kairos_sim::{Run, multi::{ArmProcesses, MultiOptions}};
/// # fn demo(scenario: &kairos_scenario::Scenario, timing: &kairos_sim::Timing, opts: &MultiOptions) -> Result<(), kairos_sim::RunError> {
/// let mut arms = ArmProcesses::start(scenario, timing, opts)?;
/// let ended = Run::new(scenario, timing).source(arms.source()).execute()?;
/// # Ok(()) }
/// ```
#[derive(Debug)]
pub struct ArmProcesses {
    // Fields drop in order: the processes are stopped and reaped before the run's files go.
    pub(crate) remote: Remote,
    pub(crate) files: RunFiles,
    pub(crate) pids: Vec<ArmPid>,
    /// A delaying relay between the world and its arms (measurements only), last to go.
    #[cfg(feature = "zenoh")]
    pub(crate) _relay: Option<kairos_net::relay::Relay>,
}

/// Removes a run's iceoryx2 files when dropped.
#[derive(Debug)]
pub(crate) struct RunFiles(pub(crate) RunId);

impl Drop for RunFiles {
    fn drop(&mut self) {
        kairos_runtime::clean::remove_run(self.0);
    }
}

impl ArmProcesses {
    /// Spawns and connects every arm of `scenario` for `timing`; returns once each has said
    /// hello (tick 0 has not gone out yet).
    ///
    /// # Errors
    /// [`RunError::Setup`] for a controller the scenario cannot build (before any process
    /// starts), [`RunError::ArmSetup`] for a setup that does not encode, [`RunError::Spawn`]
    /// when iceoryx2 refuses the run or an arm process cannot be started or does not say
    /// hello in time.
    pub fn start(
        scenario: &Scenario,
        timing: &Timing,
        opts: &MultiOptions,
    ) -> Result<Self, RunError> {
        // Fail on a bad controller here, before any process starts.
        crate::local::controllers(scenario, timing)?;
        // Leftovers of killed runs (never in the way: every run has its own prefix).
        kairos_runtime::clean::clean(std::time::Duration::from_secs(10));
        let run = RunId::fresh();
        let world_pid = std::process::id();
        let spawns = scenario
            .arms
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let stdin = encoded_setup(scenario, timing, opts, run.token, i, world_pid)?;
                let mut command = std::process::Command::new(&opts.exe);
                command
                    .args(&opts.exe_args)
                    .arg("arm")
                    .arg("--name")
                    .arg(&a.name);
                Ok(ArmSpawn {
                    name: a.name.clone(),
                    model: a.arm.clone(),
                    command: Some(command),
                    stdin,
                })
            })
            .collect::<Result<Vec<_>, RunError>>()?;
        let remote = Remote::start(run, spawns, opts.world).map_err(RunError::Spawn)?;
        let pids = scenario
            .arms
            .iter()
            .map(|a| a.name.clone())
            .zip(remote.pids())
            .collect();
        Ok(Self {
            remote,
            files: RunFiles(run),
            pids,
            #[cfg(feature = "zenoh")]
            _relay: None,
        })
    }

    /// The run's iceoryx2 prefix (every shared-memory object and file of the run; over a
    /// network, the run's token in the same form).
    pub fn prefix(&self) -> String {
        self.files.0.prefix()
    }

    /// Every arm's name and process id, scenario order.
    pub fn pids(&self) -> &[ArmPid] {
        &self.pids
    }

    /// The command source to give [`Run::source`].
    pub fn source(&mut self) -> &mut dyn CommandSource {
        &mut self.remote
    }
}
