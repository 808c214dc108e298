//! The records a run publishes. [`ArmState`], [`ArmCommand`] and [`TbgState`] are stored as
//! CDR (see the crate docs for the field mapping), the others as one JSON message each; serde
//! gives every record its JSON form: field names are the JSON names, and `Option` fields are
//! omitted when `None` (see the crate docs for why not `null`). Reading accepts both an
//! absent field and `null`.

pub use kairos_model::{ScheduleFigures, TaskTiming};
use serde::{Deserialize, Serialize};

/// State of one arm at one control tick (`/arm/<name>/state`, `kairos/msg/ArmState`, CDR).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ArmState {
    /// Simulated time, s.
    pub t: f64,
    /// Control tick, from 0.
    pub tick: u64,
    /// Joint angles, rad.
    pub q: Vec<f64>,
    /// Joint velocities, rad/s.
    pub qd: Vec<f64>,
    /// End-effector position in the world frame, m.
    pub x: [f64; 2],
    /// End-effector velocity, m/s.
    pub xd: [f64; 2],
    /// Goal of the active task, m; absent when the arm has no active task (CDR: NaN, NaN).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal: Option<[f64; 2]>,
    /// `|x − goal|`, m; absent when there is no goal (CDR: NaN).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<f64>,
}

/// The torque command of one arm at one tick (`/arm/<name>/command`, `kairos/msg/ArmCommand`,
/// CDR).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ArmCommand {
    /// Simulated time, s.
    pub t: f64,
    /// Control tick, from 0.
    pub tick: u64,
    /// Joint torques, N·m.
    pub tau: Vec<f64>,
}

/// Internals of an arm's time-base generator and subtask (`/arm/<name>/tbg`,
/// `kairos/msg/TbgState`, CDR).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TbgState {
    /// Simulated time, s.
    pub t: f64,
    /// Control tick, from 0.
    pub tick: u64,
    /// Index of the active task, from 0, at most `i64::MAX`; absent when idle (CDR: -1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<u64>,
    /// Sequencer phase (e.g. "move", "hold"); no NUL characters.
    pub phase: String,
    /// TBG `ξ(t)`.
    pub xi: f64,
    /// Virtual time `s`.
    pub s: f64,
    /// `a(t)`.
    pub a: f64,
    /// `ζ`.
    pub zeta: f64,
    /// The subtask objective `Q` (JSON name `Q`, CDR name `q_subtask`).
    #[serde(rename = "Q")]
    pub q_subtask: f64,
}

/// The cell's schedule (`/schedule`, `kairos.Schedule`), written once.
///
/// All numbers must be finite: use e.g. `f64::MAX` for "no pair to clear".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScheduleRecord {
    /// Scenario name or path.
    pub scenario: String,
    /// Clearance margin the schedule keeps, m.
    pub margin: f64,
    /// Makespan, its lower bound, the one-task-at-a-time makespan (s) and the smallest
    /// predicted clearance over the schedule (m) (the fields `makespan`, `lower_bound`,
    /// `sequential_makespan`, `predicted_min_clearance`).
    #[serde(flatten)]
    pub figures: ScheduleFigures,
    /// The scheduled tasks.
    pub tasks: Vec<ScheduleEntry>,
    /// What the optimiser found and proved (absent for the greedy's schedule).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimize: Option<OptimizeRecord>,
}

/// The optimiser's result in a [`ScheduleRecord`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OptimizeRecord {
    /// The best certified makespan, s.
    pub makespan: f64,
    /// Proven lower bound on the makespan of every collision-free timing of the paths, s.
    pub lower_bound: f64,
    /// `(makespan - lower_bound) / makespan`.
    pub gap: f64,
    /// Whether the makespan is proven optimal.
    pub proven: bool,
    /// The greedy's makespan, s.
    pub greedy_makespan: f64,
    /// Branch-and-bound nodes solved.
    pub nodes: u64,
    /// Wall-clock time spent, s (0 in a sweep's rows, whose tables are deterministic).
    pub seconds: f64,
    /// Whether the time limit or Ctrl-C ended the search.
    pub stopped: bool,
    /// Conflict zones in the safe model.
    pub zones: usize,
}

/// One task of a [`ScheduleRecord`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScheduleEntry {
    /// Arm name.
    pub arm: String,
    /// Task number on its arm, from 1.
    pub task: usize,
    /// Goal, m.
    pub goal: [f64; 2],
    /// Start, prescribed motion time `t_f` and arrival, s (the fields `start`, `t_f`,
    /// `arrival`).
    #[serde(flatten)]
    pub timing: TaskTiming,
    /// Torque-limited minimal `t_f`, s.
    pub min_t_f: f64,
    /// Smallest predicted clearance during the task, m.
    pub predicted_clearance: f64,
}

/// Clearances of every monitored pair (`/clearance`, `kairos.Clearance`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClearanceRecord {
    /// Simulated time, s.
    pub t: f64,
    /// Control tick, from 0.
    pub tick: u64,
    /// One entry per monitored pair.
    pub pairs: Vec<PairDistance>,
}

/// Signed clearance of one pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairDistance {
    /// Pair label (e.g. "a-b", "a-obstacle0").
    pub pair: String,
    /// Signed clearance, m (negative = overlap).
    pub clearance: f64,
}

/// Severity of an [`EventRecord`]; JSON: lower-case names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Level {
    /// Diagnostic detail.
    Debug,
    /// Normal progress (task start, arrival).
    Info,
    /// Something to look at (a near miss, a late arrival).
    Warning,
    /// A failure of part of the run (a deadline miss, a fault).
    Error,
    /// The run cannot go on.
    Fatal,
}

impl Level {
    /// The `foxglove.Log` level: DEBUG = 1, INFO = 2, WARNING = 3, ERROR = 4, FATAL = 5.
    pub fn foxglove(self) -> u8 {
        match self {
            Self::Debug => 1,
            Self::Info => 2,
            Self::Warning => 3,
            Self::Error => 4,
            Self::Fatal => 5,
        }
    }
}

/// A discrete event (`/events`, `kairos.Event`; also published on `/log` as `foxglove.Log`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventRecord {
    /// Simulated time, s.
    pub t: f64,
    /// What happened: "task_start", "arrival", "deadline_miss", "fault", "contact", "stop", ...
    pub kind: String,
    /// The arm concerned, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arm: Option<String>,
    /// The task concerned (index from 0), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<u64>,
    /// Severity.
    pub level: Level,
    /// Human-readable text.
    pub message: String,
}

/// The first NaN or infinite number of a record, as (field, value).
pub(crate) trait CheckFinite {
    fn non_finite(&self) -> Option<(String, f64)>;
}

fn scalar(name: &str, v: f64) -> Option<(String, f64)> {
    (!v.is_finite()).then(|| (name.to_string(), v))
}

pub(crate) fn slice(name: &str, v: &[f64]) -> Option<(String, f64)> {
    v.iter()
        .position(|x| !x.is_finite())
        .map(|i| (format!("{name}[{i}]"), v[i]))
}

impl CheckFinite for ArmState {
    fn non_finite(&self) -> Option<(String, f64)> {
        scalar("t", self.t)
            .or_else(|| slice("q", &self.q))
            .or_else(|| slice("qd", &self.qd))
            .or_else(|| slice("x", &self.x))
            .or_else(|| slice("xd", &self.xd))
            .or_else(|| self.goal.and_then(|g| slice("goal", &g)))
            .or_else(|| self.error.and_then(|e| scalar("error", e)))
    }
}

impl CheckFinite for ArmCommand {
    fn non_finite(&self) -> Option<(String, f64)> {
        scalar("t", self.t).or_else(|| slice("tau", &self.tau))
    }
}

impl CheckFinite for TbgState {
    fn non_finite(&self) -> Option<(String, f64)> {
        scalar("t", self.t)
            .or_else(|| scalar("xi", self.xi))
            .or_else(|| scalar("s", self.s))
            .or_else(|| scalar("a", self.a))
            .or_else(|| scalar("zeta", self.zeta))
            .or_else(|| scalar("Q", self.q_subtask))
    }
}

impl CheckFinite for ScheduleRecord {
    fn non_finite(&self) -> Option<(String, f64)> {
        scalar("margin", self.margin)
            .or_else(|| scalar("makespan", self.figures.makespan))
            .or_else(|| scalar("lower_bound", self.figures.lower_bound))
            .or_else(|| scalar("sequential_makespan", self.figures.sequential_makespan))
            .or_else(|| {
                scalar(
                    "predicted_min_clearance",
                    self.figures.predicted_min_clearance,
                )
            })
            .or_else(|| {
                let o = self.optimize.as_ref()?;
                scalar("optimize.makespan", o.makespan)
                    .or_else(|| scalar("optimize.lower_bound", o.lower_bound))
                    .or_else(|| scalar("optimize.gap", o.gap))
                    .or_else(|| scalar("optimize.greedy_makespan", o.greedy_makespan))
                    .or_else(|| scalar("optimize.seconds", o.seconds))
            })
            .or_else(|| {
                self.tasks.iter().enumerate().find_map(|(i, k)| {
                    let f = |n: &str| format!("tasks[{i}].{n}");
                    slice(&f("goal"), &k.goal)
                        .or_else(|| scalar(&f("start"), k.timing.start))
                        .or_else(|| scalar(&f("t_f"), k.timing.t_f))
                        .or_else(|| scalar(&f("arrival"), k.timing.arrival))
                        .or_else(|| scalar(&f("min_t_f"), k.min_t_f))
                        .or_else(|| scalar(&f("predicted_clearance"), k.predicted_clearance))
                })
            })
    }
}

impl CheckFinite for ClearanceRecord {
    fn non_finite(&self) -> Option<(String, f64)> {
        scalar("t", self.t).or_else(|| {
            self.pairs
                .iter()
                .enumerate()
                .find_map(|(i, p)| scalar(&format!("pairs[{i}].clearance"), p.clearance))
        })
    }
}

impl CheckFinite for EventRecord {
    fn non_finite(&self) -> Option<(String, f64)> {
        scalar("t", self.t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn optional_fields_are_omitted_and_read_back_from_absent_or_null() {
        let s = ArmState {
            t: 0.5,
            tick: 500,
            q: vec![0.1, 0.2],
            qd: vec![0.0, -0.0],
            x: [1.0, 2.0],
            xd: [0.0, 0.0],
            goal: None,
            error: None,
        };
        let json = serde_json::to_string(&s).unwrap();
        assert!(!json.contains("goal") && !json.contains("error"), "{json}");
        assert_eq!(serde_json::from_str::<ArmState>(&json).unwrap(), s);
        let with_null = json.replace('}', r#","goal":null,"error":null}"#);
        assert_eq!(serde_json::from_str::<ArmState>(&with_null).unwrap(), s);
    }

    #[test]
    fn tbg_subtask_objective_is_named_q_in_json() {
        let r = TbgState {
            t: 0.0,
            tick: 0,
            task: Some(0),
            phase: "move".into(),
            xi: 0.0,
            s: 0.0,
            a: 1.0,
            zeta: 0.5,
            q_subtask: 0.25,
        };
        let v = serde_json::to_value(&r).unwrap();
        assert_eq!(v["Q"], 0.25);
        assert!(v.get("q_subtask").is_none());
    }

    #[test]
    fn level_names_and_foxglove_values() {
        assert_eq!(
            serde_json::to_string(&Level::Warning).unwrap(),
            r#""warning""#
        );
        let all = [
            Level::Debug,
            Level::Info,
            Level::Warning,
            Level::Error,
            Level::Fatal,
        ];
        assert_eq!(all.map(Level::foxglove), [1, 2, 3, 4, 5]);
    }

    #[test]
    fn first_non_finite_field_is_named() {
        let c = ArmCommand {
            t: 1.0,
            tick: 1,
            tau: vec![0.0, f64::NAN],
        };
        let (field, v) = c.non_finite().unwrap();
        assert_eq!(field, "tau[1]");
        assert!(v.is_nan());
    }
}
