//! Scenario files: a cell of arms, their controllers, subtasks and tasks, in TOML.
//!
//! [`Scenario::load`] reads a file, checks every key and value, and returns the resolved
//! scenario or one [`ScenarioError`] that names the file, line, column and field:
//! `scenarios/cell.toml:14:9: arms[1].controller.beta: must lie in (0, 1), got 1.2`.
//! Array indices in field paths count from 0; joints in `joint_target` count from 1.
#![warn(missing_docs)]
#![warn(clippy::missing_errors_doc)]

mod error;
pub mod limits;
mod raw;
pub mod schema;
mod source;
mod validate;

pub use error::ScenarioError;
pub use source::{Source, read_text};
pub use validate::check_disturbances_within;

use kairos_control::{ArmController, ControlError, Controller, Subtask, TimedTask};
pub use kairos_geometry::Obstacle;
use kairos_model::{Arm, JVec, Vec2};
use std::path::Path;
use std::sync::Arc;

/// Default minimum clearance between two bodies \[m\].
pub const DEFAULT_MARGIN: f64 = 0.05;

pub use kairos_contract::{Coupling, PlantKind, PlantSpec};

/// A file-name-safe form of a scenario or arm name (for output files): ASCII letters,
/// digits, `-` and `_` are kept, every other character becomes `_`.
pub fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Scenario name.
    pub name: String,
    /// Control period and plant step \[s\].
    pub dt: f64,
    /// Simulated time \[s\]. When the file omits it, the sum of the fixed task durations and
    /// holds, and after scheduling the makespan plus [`SETTLE_TIME`].
    pub duration: f64,
    /// Whether the file gives `duration`.
    pub duration_given: bool,
    /// Minimum clearance between any two bodies \[m\].
    pub margin: f64,
    /// Static obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Gravity acceleration [m/s²].
    pub gravity: Vec2,
    /// Controller–plant coupling.
    pub coupling: Coupling,
    /// The physics plant and its options (`plant = …`; default: the exact model).
    pub plant: PlantSpec,
    /// The arms.
    pub arms: Vec<ArmSpec>,
    /// What goes wrong during the run (`[[disturbances]]`), in file order.
    pub disturbances: Vec<Disturbance>,
    /// The file it came from, for locating later errors (scheduling) in it.
    pub origin: Origin,
    /// How the scheduler times the tasks (`[schedule]`).
    pub schedule: ScheduleSettings,
}

pub use raw::ScheduleMethod;

/// `[schedule]`: the method and the optimiser's wall-clock budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScheduleSettings {
    /// Greedy or optimal.
    pub method: ScheduleMethod,
    /// The optimiser's budget \[s\].
    pub time_limit: f64,
}

/// The optimiser's default budget \[s\].
pub const DEFAULT_TIME_LIMIT: f64 = 10.0;

impl Default for ScheduleSettings {
    fn default() -> Self {
        Self {
            method: ScheduleMethod::Greedy,
            time_limit: DEFAULT_TIME_LIMIT,
        }
    }
}

/// An optimiser budget as given (file or command line): finite, > 0, at most
/// [`limits::MAX_TIME_LIMIT`]; the reason otherwise.
///
/// # Errors
///
/// The reason in words (a `String`) when `t` is not finite, not above 0, or above
/// [`limits::MAX_TIME_LIMIT`].
pub fn check_time_limit(t: f64) -> std::result::Result<f64, String> {
    if !t.is_finite() || !(t > 0.0) {
        return Err(format!("must be a number of seconds above 0, not {t}"));
    }
    if t > limits::MAX_TIME_LIMIT {
        return Err(format!(
            "{t} s is more than the longest budget allowed, {} s",
            limits::MAX_TIME_LIMIT
        ));
    }
    Ok(t)
}

/// Something that goes wrong during a run (`[[disturbances]]`): for tests and what-if
/// studies of online re-timing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Disturbance {
    /// Task `task` of arm `arm` (both from 0) may start only `delay` seconds after its
    /// scheduled start (a precondition arrives late).
    LateStart {
        /// Arm index.
        arm: usize,
        /// Task index within the arm.
        task: usize,
        /// Delay \[s\], ≥ 0.
        delay: f64,
    },
    /// Arm `arm` stops at `at` and stands for `duration` seconds: on its path (`mode =
    /// "on_path"`: it brakes along it, stands on it, resumes on it) or by the hold law
    /// (`"hold"`: then its remaining motion is a new one from where it came to rest).
    Pause {
        /// Arm index.
        arm: usize,
        /// Start of the pause, absolute \[s\].
        at: f64,
        /// Length \[s\], > 0: the standing time (on the path: after its braking window).
        duration: f64,
        /// How it stops.
        mode: PauseMode,
    },
}

pub use raw::PauseMode;

/// Simulated time an on-path pause adds beyond its `duration`: its braking and rising
/// windows (twice `kairos_control::warp::Profile::window`: 2 s down to a braking rate of
/// about 5 /s) \[s\].
pub const STOP_ALLOWANCE: f64 = 2.0;

impl Disturbance {
    /// The field path of entry `i` (`disturbances[i]`), for located errors.
    pub fn field(i: usize) -> String {
        format!("disturbances[{i}]")
    }

    /// Simulated time the disturbance can add to the run \[s\] (its delay or duration).
    pub fn extra_time(&self) -> f64 {
        match *self {
            Disturbance::LateStart { delay, .. } => delay,
            Disturbance::Pause {
                duration,
                mode: PauseMode::OnPath,
                ..
            } => duration + STOP_ALLOWANCE,
            Disturbance::Pause { duration, .. } => duration,
        }
    }
}

/// Simulated time after the last arrival when the file gives no `duration` \[s\].
pub const SETTLE_TIME: f64 = 1.0;

/// The parsed source of a scenario, kept to locate errors found after loading.
#[derive(Clone)]
pub struct Origin(pub Arc<Source>);

impl std::fmt::Debug for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Origin({})", self.0.path())
    }
}

impl PartialEq for Origin {
    fn eq(&self, other: &Self) -> bool {
        self.0.path() == other.0.path()
    }
}

impl Origin {
    /// A [`ScenarioError`] located at `field` of the file.
    pub fn error(&self, field: &str, reason: impl Into<String>) -> ScenarioError {
        self.0.error(field, reason)
    }
}

/// One arm of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSpec {
    /// Arm name (unique in the scenario).
    pub name: String,
    /// The model.
    pub arm: Arm,
    /// Initial posture \[rad\] (the arm starts at rest).
    pub q0: JVec,
    /// The control law.
    pub controller: Controller,
    /// The null-space subtask.
    pub subtask: Subtask,
    /// Per-joint torque limits [N·m].
    pub tau_max: Option<JVec>,
    /// The tasks, in order.
    pub tasks: Vec<TaskSpec>,
}

/// One task of an arm as written in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskSpec {
    /// End-effector goal, world frame \[m\].
    pub goal: Vec2,
    /// Motion duration from the task's start \[s\]; `None` for the scheduler to choose.
    pub t_f: Option<f64>,
    /// Tasks with one label arrive at the same time.
    pub sync: Option<String>,
    /// `(arm, task)` (both from 0) that must have arrived before this task starts.
    pub after: Option<(usize, usize)>,
    /// Latest absolute arrival \[s\].
    pub deadline: Option<f64>,
    /// Earliest absolute start \[s\] (default: as soon as the previous task's hold ends, or 0).
    pub start: Option<f64>,
    /// Time the arm holds the goal after arrival before its next task may start \[s\].
    pub hold: f64,
    /// Largest arrival error the task accepts \[m\]; `None`: the plant's default
    /// ([`default_arrival_tolerance`]).
    pub arrival_tolerance: Option<f64>,
}

/// Default arrival tolerance on the exact plant \[m\]: 1 µm. Measured arrival errors: at
/// most 7.3e-9 m over the 96 feasible cells of `cells-plant` and 6.6e-9 m on the shipped
/// cells (1.6e-14 m on the paper cases), so more than 100 times the worst.
pub const EXACT_ARRIVAL_TOLERANCE: f64 = 1e-6;

/// Default arrival tolerance on the rapier plant \[m\]: 10 µm. Measured: at most 9.9e-9 m
/// over the same cells (9.1e-9 m on the shipped ones); rapier's joints and contacts are
/// solved iteratively (a contact impulse, a substep count or solver setting moves the arm
/// off the exact path), so the margin is ten times the exact plant's.
pub const RAPIER_ARRIVAL_TOLERANCE: f64 = 1e-5;

/// The arrival tolerance of a task whose file gives none, by plant and controller \[m\];
/// `None` for the classic APF controller, which promises no arrival time (it is compared,
/// not checked, unless the task sets `arrival_tolerance`).
#[must_use]
pub fn default_arrival_tolerance(plant: PlantKind, controller: &Controller) -> Option<f64> {
    if matches!(controller, Controller::Apf(_)) {
        return None;
    }
    Some(match plant {
        PlantKind::Exact => EXACT_ARRIVAL_TOLERANCE,
        PlantKind::Rapier => RAPIER_ARRIVAL_TOLERANCE,
    })
}

impl ArmSpec {
    /// Each task's arrival tolerance on `plant` \[m\]: the file's, else the default
    /// ([`default_arrival_tolerance`]); `None`: not checked.
    pub fn arrival_tolerances(&self, plant: PlantKind) -> Vec<Option<f64>> {
        self.tasks
            .iter()
            .map(|t| {
                t.arrival_tolerance
                    .or_else(|| default_arrival_tolerance(plant, &self.controller))
            })
            .collect()
    }

    /// The tasks with their absolute timing as written in the file: each starts at the
    /// later of its `start` and the previous arrival plus that task's `hold`. `None` while
    /// a `t_f` is unknown (the scheduler chooses it).
    pub fn timed_tasks(&self) -> Option<Vec<TimedTask>> {
        let times: Option<Vec<(Option<f64>, f64)>> =
            self.tasks.iter().map(|t| Some((t.start, t.t_f?))).collect();
        Some(self.sequence(&times?))
    }

    /// The tasks with the given `(start, t_f)` each (a schedule's), sequenced like the
    /// file's: a task never starts before the previous arrival plus its `hold`.
    pub fn timed_tasks_at(&self, times: &[(f64, f64)]) -> Vec<TimedTask> {
        let times: Vec<(Option<f64>, f64)> = times.iter().map(|&(s, t_f)| (Some(s), t_f)).collect();
        self.sequence(&times)
    }

    fn sequence(&self, times: &[(Option<f64>, f64)]) -> Vec<TimedTask> {
        let mut free_at = 0.0_f64;
        self.tasks
            .iter()
            .zip(times)
            .map(|(t, &(start, t_f))| {
                let start = start.map_or(free_at, |s| s.max(free_at));
                free_at = start + t_f + t.hold;
                TimedTask {
                    goal: t.goal,
                    start,
                    t_f,
                }
            })
            .collect()
    }

    /// The arm's controller over the whole run with the file's timing; every task needs
    /// its `t_f`.
    ///
    /// # Errors
    ///
    /// [`ControlError::Parameter`] (field `t_f`) when a task has no `t_f` yet, else the
    /// errors of [`ArmSpec::controller_for`].
    pub fn arm_controller(&self) -> Result<ArmController, ControlError> {
        let tasks = self.timed_tasks().ok_or(ControlError::Parameter {
            field: "t_f",
            value: f64::NAN,
            reason: "a task has no duration yet: schedule the scenario first",
        })?;
        self.controller_for(&tasks)
    }

    /// The arm's controller for resolved tasks (a schedule's timing).
    ///
    /// # Errors
    ///
    /// [`ControlError::Parameter`] from [`ArmController::new`]: a task starts before the
    /// previous arrival or not at a finite time, or its `t_f` or the law's parameters are invalid.
    pub fn controller_for(&self, tasks: &[TimedTask]) -> Result<ArmController, ControlError> {
        ArmController::new(
            self.arm.clone(),
            self.controller,
            self.subtask.clone(),
            &self.q0,
            tasks,
        )
    }
}

impl Scenario {
    /// Reads and validates a scenario file.
    ///
    /// # Errors
    ///
    /// A [`ScenarioError`] when the file cannot be read (field `(file)`), is not valid TOML,
    /// does not match the schema, or a value fails validation: the first problem found.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let source = Source::read(path)?;
        let raw: raw::Scenario = source.deserialize()?;
        validate::scenario(Arc::new(source), raw)
    }

    /// Validates scenario text; `path` only labels errors.
    ///
    /// # Errors
    ///
    /// A [`ScenarioError`] when the text is not valid TOML, does not match the schema, or
    /// a value fails validation: the first problem found.
    pub fn parse(path: &Path, text: String) -> Result<Self, ScenarioError> {
        let source = Source::new(path, text)?;
        let raw: raw::Scenario = source.deserialize()?;
        validate::scenario(Arc::new(source), raw)
    }

    /// The longest run its tick bounds allow ([`limits::max_ticks`] for its arms) \[ticks\].
    pub fn max_ticks(&self) -> u64 {
        limits::max_ticks(self.arms.len())
    }

    /// Number of ticks the run takes: `round(duration / dt)`.
    pub fn ticks(&self) -> u64 {
        (self.duration / self.dt).round() as u64
    }
}
