//! The file's schema as serde reads it, before validation. Every table denies unknown
//! keys; optional keys get their defaults in `validate`.
//!
//! The same types give the file's JSON Schema ([`crate::schema`]): every doc comment on a
//! field is that key's description (with its unit), and the `schemars` attributes state
//! the bounds `validate` checks that need no other key (ranges, lengths, names). Bounds
//! that depend on other keys (the convergence condition, reach, joint counts per arm) are
//! `validate`'s alone: the schema is the editor's help, `kairos check` the judge.

use crate::Coupling;
use crate::limits::{MAX_JOINTS, MIN_JOINTS};
use crate::schema;
use kairos_contract::PlantKind;
use schemars::JsonSchema;
use serde::Deserialize;

/// A kairos scenario: a cell of planar arms, their controllers, subtasks and tasks.
/// Lengths in m, angles in rad, times in s, masses in kg, torques in N m.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Scenario name (names the run's log and outputs): one line of printable text.
    #[schemars(regex(
        pattern = r"^[^\u0000-\u001f\u007f-\u009f]*[^\s\u0000-\u001f\u007f-\u009f][^\u0000-\u001f\u007f-\u009f]*$"
    ))]
    pub name: String,
    /// Control period and plant step [s].
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub dt: f64,
    /// Simulated time [s]. Default: the last arrival of the schedule + 1 s.
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub duration: Option<f64>,
    /// Gravity acceleration [m/s^2], world frame (x, y).
    #[schemars(length(equal = 2), extend("default" = [0.0, -9.81]))]
    pub gravity: Option<Vec<f64>>,
    /// Controller–plant coupling: "sampled" (command computed once per tick and held, a
    /// digital controller at 1/dt) or "continuous" (re-evaluated at every RK4 stage, the
    /// paper's idealisation).
    #[serde(default)]
    #[schemars(schema_with = "schema::coupling")]
    pub coupling: Coupling,
    /// The physics plant: "exact" (the controllers' own model, RK4) or "rapier"
    /// (rapier2d multibodies with contacts), or a table with its options.
    pub plant: Option<Plant>,
    /// Minimum clearance between any two bodies [m] (at least 1e-4).
    #[schemars(range(min = crate::limits::MIN_MARGIN), extend("default" = crate::DEFAULT_MARGIN))]
    pub margin: Option<f64>,
    /// Static obstacles.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// The arms (at least one; names unique).
    #[schemars(length(min = 1))]
    pub arms: Vec<Arm>,
    /// What-if disturbances the run applies (late starts, pauses); with `--retime on` the
    /// affected arms and their partners are re-timed online.
    #[serde(default)]
    pub disturbances: Vec<Disturbance>,
    /// How the scheduler times the tasks (`kairos schedule --optimize` and `--time-limit`
    /// override it).
    pub schedule: Option<ScheduleTable>,
}

/// How the scheduler chooses the tasks' starts and durations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ScheduleMethod {
    /// Prioritised list scheduling: fast, with no bound on how good.
    #[default]
    Greedy,
    /// The greedy's schedule improved by branch and bound over who passes each conflict
    /// zone first, with a proven lower bound on the makespan.
    Optimal,
}

impl ScheduleMethod {
    /// The name used in scenario files and reports.
    pub fn name(self) -> &'static str {
        match self {
            ScheduleMethod::Greedy => "greedy",
            ScheduleMethod::Optimal => "optimal",
        }
    }
}

/// `[schedule]`: the scheduler's method and the optimiser's budget.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScheduleTable {
    /// "greedy" (the default) or "optimal".
    pub method: Option<ScheduleMethod>,
    /// The optimiser's wall-clock budget [s] (default 10, at most 3600): it stops there
    /// with the best certified schedule so far and the bound proven so far.
    #[schemars(extend("exclusiveMinimum" = 0.0), range(max = crate::limits::MAX_TIME_LIMIT))]
    pub time_limit: Option<f64>,
}

/// The kind of a disturbance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceKind {
    /// A task's precondition arrives late: it may start only `delay` s after its scheduled start.
    LateStart,
    /// An operator or safety stop: `arm` is held from `at` for `duration` s, then resumes.
    Pause,
}

/// One disturbance (`kind = "late_start"` with `task` and `delay`, or `kind = "pause"` with
/// `arm`, `at` and `duration`).
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    /// `late_start` or `pause`.
    pub kind: DisturbanceKind,
    /// `late_start`: the task, as "arm/k" (k counted from 1).
    pub task: Option<String>,
    /// `late_start`: how late the task may start [s] (≥ 0).
    pub delay: Option<f64>,
    /// `pause`: the arm's name.
    pub arm: Option<String>,
    /// `pause`: when the pause begins, absolute time [s].
    pub at: Option<f64>,
    /// `pause`: how long the arm is held [s] (> 0).
    pub duration: Option<f64>,
    /// `pause`: "on_path" (the default: it brakes along its planned path within its torque
    /// limits, stands `duration` s on it and resumes on it) or "hold" (the hold law where it
    /// is, then a new motion from where it stopped, once it is at rest).
    pub mode: Option<PauseMode>,
}

/// How a paused arm stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PauseMode {
    /// Brake along the planned path, stand on it, resume on it: the same path, later.
    #[default]
    OnPath,
    /// The hold law where the arm is; then a new motion from where it came to rest.
    Hold,
}

/// An obstacle's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// A disc: `radius`.
    Circle,
    /// A rectangle: `half_extents` and `angle`.
    Box,
}

/// A static obstacle.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// "circle" (needs radius) or "box" (needs half_extents; angle optional).
    pub shape: Shape,
    /// Centre (x, y) [m], world frame.
    #[schemars(length(equal = 2))]
    pub center: Vec<f64>,
    /// Circle radius [m] (circle only).
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub radius: Option<f64>,
    /// Box half extents (hx, hy) [m], each positive (box only).
    #[schemars(length(equal = 2))]
    pub half_extents: Option<Vec<f64>>,
    /// Box rotation [rad], counter-clockwise (box only).
    #[schemars(extend("default" = 0.0))]
    pub angle: Option<f64>,
}

/// A planar serial arm.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Arm {
    /// Arm name, unique in the scenario, without slashes or control characters (it names
    /// files and log topics).
    #[schemars(regex(
        pattern = r"^[^/\\\u0000-\u001f\u007f-\u009f]*[^\s/\\\u0000-\u001f\u007f-\u009f][^/\\\u0000-\u001f\u007f-\u009f]*$"
    ))]
    pub name: String,
    /// Base position (x, y) [m], world frame.
    #[schemars(length(equal = 2), extend("default" = [0.0, 0.0]))]
    pub base: Option<Vec<f64>>,
    /// Initial joint angles [rad], one per link, relative (joint 1 from the x axis); the arm
    /// starts at rest.
    #[schemars(length(min = MIN_JOINTS, max = MAX_JOINTS))]
    pub q0: Vec<f64>,
    /// The links from the base outwards (2 to 8).
    #[schemars(length(min = MIN_JOINTS, max = MAX_JOINTS))]
    pub links: Vec<Link>,
    /// The control law.
    pub controller: Controller,
    /// The null-space subtask (default none).
    pub subtask: Option<Subtask>,
    /// Per-joint torque limits [N m], each positive; needed for tasks without t_f (the
    /// scheduler derives the minimal duration from them).
    #[schemars(length(min = MIN_JOINTS, max = MAX_JOINTS))]
    pub tau_max: Option<Vec<f64>>,
    /// Whether the arm's links collide with each other (default true: the 2D world is one
    /// plane). false for arms whose links move in parallel planes (SCARA-like, or the
    /// paper's arm, whose start posture folds link 2 back over link 1).
    #[schemars(extend("default" = true))]
    pub self_collision: Option<bool>,
    /// Joint position limits, one entry per joint: [lo, hi] of the relative joint angle
    /// [rad] (lo < hi, finite), or [] for an unlimited joint. Planned paths must stay
    /// inside; executed violations fail the run.
    #[schemars(length(min = MIN_JOINTS, max = MAX_JOINTS), extend("items" = {"type": "array", "items": {"type": "number"}, "anyOf": [{"maxItems": 0}, {"minItems": 2, "maxItems": 2}]}))]
    pub joint_limits: Option<Vec<Vec<f64>>>,
    /// The arm's tasks, run in order.
    #[serde(default)]
    pub tasks: Vec<Task>,
}

/// One rigid link.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Link {
    /// Length, joint to joint [m].
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub length: f64,
    /// Mass [kg].
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub mass: f64,
    /// Centre of mass along the link from its joint [m], in [0, length].
    #[schemars(range(min = 0.0))]
    pub com: f64,
    /// Moment of inertia about the centre of mass [kg m^2].
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub inertia: f64,
    /// Capsule radius for collisions [m].
    #[schemars(range(min = 0.0), extend("default" = crate::validate::DEFAULT_RADIUS))]
    pub radius: Option<f64>,
}

/// The control law's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// The time-base-generator APF controller (arrives exactly at t_f).
    Tbg,
    /// The classic APF controller (no time scaling; cannot be scheduled).
    Apf,
}

/// The control law and its gains.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Controller {
    /// "tbg" (needs p) or "apf" (p, beta and a_max not used).
    pub kind: ControllerKind,
    /// TBG gain p (virtual time s = -p ln xi) [1]; tbg only, required there. Must satisfy
    /// the convergence condition (Eq. 41) with beta, k1, k2.
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub p: Option<f64>,
    /// TBG exponent beta, in (0, 1) [1]; tbg only.
    #[schemars(extend("exclusiveMinimum" = 0.0, "exclusiveMaximum" = 1.0, "default" = 0.5))]
    pub beta: Option<f64>,
    /// Subtask weight alpha (zeta(s) = alpha e^(-zeta_rate s)) [1].
    #[schemars(range(min = 0.0), extend("default" = 1.0))]
    pub alpha: Option<f64>,
    /// Task-space stiffness k1 (x, y) [1], each positive.
    #[schemars(length(equal = 2))]
    pub k1: Vec<f64>,
    /// Task-space damping k2 (x, y) [1], each positive.
    #[schemars(length(equal = 2))]
    pub k2: Vec<f64>,
    /// Joint damping k3, one per joint [1], each positive.
    #[schemars(length(min = MIN_JOINTS, max = MAX_JOINTS))]
    pub k3: Vec<f64>,
    /// Decay rate c of the subtask weight in virtual time [1].
    #[schemars(extend("exclusiveMinimum" = 0.0, "default" = 1.0))]
    pub zeta_rate: Option<f64>,
    /// Cap on the time scale a(t) near and after t_f [1/s]; tbg only;
    /// a_max * dt * max(k3, 1/k2) must not exceed 0.5.
    #[schemars(extend("exclusiveMinimum" = 0.0, "default" = kairos_control::DEFAULT_A_MAX))]
    pub a_max: Option<f64>,
}

/// The subtask's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SubtaskKind {
    /// No subtask.
    None,
    /// Maximise manipulability.
    Manipulability,
    /// Keep joints centred between lower and upper.
    JointLimits,
    /// Drive joints towards targets.
    JointTarget,
    /// Keep links away from obstacles.
    Clearance,
}

/// A null-space subtask (it never disturbs the end effector).
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Subtask {
    /// "none", "manipulability", "joint_limits" (lower, upper), "joint_target" (joint and
    /// target, or joints, targets, weights) or "clearance" (gain, influence; needs obstacles).
    pub kind: SubtaskKind,
    /// `joint_target`: the one joint to drive (joints count from 1).
    #[schemars(range(min = 1))]
    pub joint: Option<usize>,
    /// `joint_target`: that joint's target angle [rad].
    pub target: Option<f64>,
    /// `joint_target`: several joints to drive (from 1), each listed once.
    #[schemars(inner(range(min = 1)))]
    pub joints: Option<Vec<usize>>,
    /// `joint_target`: their target angles [rad], one per joint listed.
    pub targets: Option<Vec<f64>>,
    /// `joint_target`: their weights [1], one per joint listed, each positive (default 1).
    pub weights: Option<Vec<f64>>,
    /// `joint_limits`: lower limits per joint [rad].
    #[schemars(length(min = MIN_JOINTS, max = MAX_JOINTS))]
    pub lower: Option<Vec<f64>>,
    /// `joint_limits`: upper limits per joint [rad], each above its lower limit.
    #[schemars(length(min = MIN_JOINTS, max = MAX_JOINTS))]
    pub upper: Option<Vec<f64>>,
    /// `clearance`: weight of the obstacle potential [1].
    #[schemars(extend("exclusiveMinimum" = 0.0, "default" = crate::validate::DEFAULT_CLEARANCE_GAIN))]
    pub gain: Option<f64>,
    /// `clearance`: distance beyond which an obstacle has no effect [m].
    #[schemars(extend("exclusiveMinimum" = 0.0, "default" = crate::validate::DEFAULT_INFLUENCE))]
    pub influence: Option<f64>,
}

/// One motion of an arm's end effector to a goal.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// End-effector goal (x, y) [m], world frame, within the arm's reach.
    #[schemars(length(equal = 2))]
    pub goal: Vec<f64>,
    /// Motion duration [s], at least dt. Omitted: the scheduler chooses it (needs tau_max).
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub t_f: Option<f64>,
    /// Earliest absolute start [s]. Default: when the previous task's hold ends, or 0.
    #[schemars(range(min = 0.0))]
    pub start: Option<f64>,
    /// Time held at the goal before this arm's next task may start [s].
    #[schemars(range(min = 0.0), extend("default" = 0.0))]
    pub hold: Option<f64>,
    /// Sync label: tasks with one label arrive at the same time.
    #[schemars(regex(pattern = r"\S"))]
    pub sync: Option<String>,
    /// "arm/k": this task starts after task k (from 1) of arm "arm" has arrived.
    #[schemars(regex(pattern = r"^.+/[1-9][0-9]*$"))]
    pub after: Option<String>,
    /// Latest absolute arrival [s].
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub deadline: Option<f64>,
    /// Largest end-effector error at the arrival that counts as arrived [m] (> 0; default
    /// 1e-6 on the exact plant, 1e-5 on rapier, none for an APF arm). A miss exits 4.
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub arrival_tolerance: Option<f64>,
}

/// `plant = "rapier"`, or a table: `plant = { kind = "rapier", substeps = 4 }` / `[plant]`.
/// Its schema is [`schema::plant`] (a name or a table).
#[derive(Debug, Default)]
pub struct Plant {
    pub kind: Option<PlantKind>,
    pub substeps: Option<i64>,
    pub contacts: Option<bool>,
}

impl<'de> Deserialize<'de> for Plant {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Plant;

            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a plant name (\"exact\" or \"rapier\") or a table with kind, substeps, contacts")
            }

            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Plant, E> {
                let kind = PlantKind::deserialize(serde::de::value::StrDeserializer::<E>::new(v))?;
                Ok(Plant {
                    kind: Some(kind),
                    ..Plant::default()
                })
            }

            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<Plant, A::Error> {
                const FIELDS: &[&str] = &["kind", "substeps", "contacts"];
                let mut p = Plant::default();
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "kind" => p.kind = Some(map.next_value()?),
                        "substeps" => p.substeps = Some(map.next_value()?),
                        "contacts" => p.contacts = Some(map.next_value()?),
                        other => return Err(serde::de::Error::unknown_field(other, FIELDS)),
                    }
                }
                Ok(p)
            }
        }
        d.deserialize_any(V)
    }
}
