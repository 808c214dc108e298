//! The run summary, computed online tick by tick (no trace needed).

use crate::trace::Sample;
use kairos_control::TimedTask;
use kairos_model::{ScheduleFigures, TaskTiming};
use serde::Serialize;

/// The end-effector error below which an arm counts as arrived for `time_within_1mm` \[m\].
pub const WITHIN: f64 = 1e-3;

/// Summary of a whole run (`kairos run --summary`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Control period \[s\].
    pub dt: f64,
    /// Plant steps taken.
    pub ticks: u64,
    /// Controller–plant coupling.
    pub coupling: kairos_contract::Coupling,
    /// The schedule the run executed and its references (absent for APF cells, which run
    /// with the file's timing).
    pub schedule: Option<ScheduleSummary>,
    /// Per pair of bodies: the measured minimum clearance, when, and ticks in contact.
    pub clearance: Vec<crate::monitor::PairClearance>,
    /// Per arm, in scenario order.
    pub arms: Vec<ArmSummary>,
    /// Every limit an arm broke during the run: torque above `tau_max`, a joint outside its
    /// `joint_limits`, links overlapping (empty: none; any makes the run exit 5).
    pub violations: Vec<crate::violations::Violation>,
    /// Multi-process runtime figures (latencies, misses): the only part of a summary that
    /// is not deterministic; absent for in-process runs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub runtime: Option<kairos_contract::RuntimeStats>,
    /// Arm processes that faulted.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<kairos_contract::Fault>,
    /// Where the run fell short of its schedule's certificate (a plant that is not the
    /// scheduler's model; absent when none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub shortfalls: Vec<crate::certificate::Shortfall>,
    /// Per sync group, how far apart its tasks arrived (absent for cells without sync).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub sync: Vec<SyncSummary>,
    /// Every online re-timing: its cause, the tasks it moved, what it could not keep
    /// (absent for runs without disturbances).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub retimes: Vec<crate::retimer::RetimeRecord>,
}

/// One sync group of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SyncSummary {
    /// The label.
    pub group: String,
    /// Its tasks, `arm/k`.
    pub tasks: Vec<String>,
    /// Their arrivals, in that order \[s\].
    pub arrivals: Vec<f64>,
    /// Latest minus earliest arrival \[s\] (0: together).
    pub sync_error: f64,
}

impl SyncSummary {
    /// The sync groups of `scenario` from a run's arm summaries.
    pub fn of(scenario: &kairos_scenario::Scenario, arms: &[ArmSummary]) -> Vec<Self> {
        let mut groups: Vec<Self> = Vec::new();
        for (i, a) in scenario.arms.iter().enumerate() {
            for (k, t) in a.tasks.iter().enumerate() {
                let (Some(label), Some(done)) = (&t.sync, arms.get(i).and_then(|s| s.tasks.get(k)))
                else {
                    continue;
                };
                let name = format!("{}/{}", a.name, k + 1);
                match groups.iter_mut().find(|g| &g.group == label) {
                    Some(g) => {
                        g.tasks.push(name);
                        g.arrivals.push(done.timing.arrival);
                    }
                    None => groups.push(Self {
                        group: label.clone(),
                        tasks: vec![name],
                        arrivals: vec![done.timing.arrival],
                        sync_error: 0.0,
                    }),
                }
            }
        }
        for g in &mut groups {
            let (lo, hi) = g
                .arrivals
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                    (l.min(v), h.max(v))
                });
            g.sync_error = hi - lo;
        }
        groups
    }
}

/// A task that missed its arrival tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct Miss {
    /// The arm's name.
    pub arm: String,
    /// The task, from 1.
    pub task: usize,
    /// Its arrival error \[m\] (NaN: the arrival was never sampled).
    pub error: f64,
    /// Its tolerance \[m\].
    pub tolerance: f64,
    /// For a task that never arrived: its distance from its goal when the run ended \[m\].
    pub left: Option<f64>,
}

impl std::fmt::Display for Miss {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.left {
            Some(left) => write!(
                f,
                "arm {} task {}: not arrived when the run ended, {left:.3e} m from its goal",
                self.arm, self.task
            ),
            None => write!(
                f,
                "arm {} task {}: arrival error {:.3e} m over its tolerance {:e} m",
                self.arm, self.task, self.error, self.tolerance
            ),
        }
    }
}

impl Summary {
    /// Every task whose arrival error is over its tolerance (or was never sampled), in
    /// arm and task order.
    pub fn misses(&self) -> Vec<Miss> {
        self.arms
            .iter()
            .flat_map(|a| {
                a.tasks
                    .iter()
                    .enumerate()
                    .filter(|(_, t)| t.arrived == Some(false))
                    .map(|(k, t)| Miss {
                        arm: a.name.clone(),
                        task: k + 1,
                        error: t.arrival_error,
                        tolerance: t.arrival_tolerance.unwrap_or(f64::NAN),
                        left: t.distance_left,
                    })
            })
            .collect()
    }
}

/// The schedule's figures in a run summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScheduleSummary {
    /// Makespan, its lower bound ignoring collisions, the makespan with one arm moving at
    /// a time \[s\] and the smallest clearance the schedule predicts \[m\] (the fields
    /// `makespan`, `lower_bound`, `sequential_makespan`, `predicted_min_clearance`).
    #[serde(flatten)]
    pub figures: ScheduleFigures,
    /// What the optimiser found and proved, its lower bound with collisions among it
    /// (absent for the greedy's schedule).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub optimize: Option<kairos_log::OptimizeRecord>,
}

impl From<&kairos_schedule::Schedule> for ScheduleSummary {
    fn from(s: &kairos_schedule::Schedule) -> Self {
        Self {
            figures: s.figures,
            optimize: s.optimize.as_ref().map(crate::report::optimize_record),
        }
    }
}

/// Summary of one arm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmSummary {
    /// Arm name.
    pub name: String,
    /// Joint angles at the end of the run \[rad\].
    pub final_q: Vec<f64>,
    /// End-effector position at the end of the run \[m\].
    pub final_x: [f64; 2],
    /// Largest |τ_i| over the run, per joint [N·m].
    pub max_torque: Vec<f64>,
    /// Per task, in order.
    pub tasks: Vec<TaskSummary>,
}

/// Summary of one task.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TaskSummary {
    /// End-effector goal \[m\].
    pub goal: [f64; 2],
    /// Start and motion duration \[s\], and the arrival the task ran to: `start + t_f`, or
    /// its re-timed arrival (the fields `start`, `t_f`, `arrival`).
    #[serde(flatten)]
    pub timing: TaskTiming,
    /// The arrival the schedule planned before any re-timing \[s\].
    pub planned_arrival: f64,
    /// `|x − goal|` at the first tick at or after the arrival \[m\] (`null` in JSON, NaN in
    /// memory, when the run ended before it: see `distance_left`).
    pub arrival_error: f64,
    /// A task whose arrival the run never reached: `|x − goal|` when the run ended \[m\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distance_left: Option<f64>,
    /// The largest arrival error the task accepts \[m\] (the file's `arrival_tolerance` or
    /// the plant's default); `null`: not checked (the classic APF controller).
    pub arrival_tolerance: Option<f64>,
    /// Whether `arrival_error ≤ arrival_tolerance` (false when the arrival was never
    /// sampled); `null` when not checked.
    pub arrived: Option<bool>,
    /// First time after which `|x − goal|` stays below 1 mm until the task's hold ends \[s\];
    /// `null` if it never does.
    pub time_within_1mm: Option<f64>,
    /// Largest end-effector speed during the motion [m/s].
    pub peak_speed: f64,
    /// When it occurred \[s\].
    pub peak_speed_time: f64,
    /// Largest `|q̇_i|` from the arrival until the arm starts its next task (or the run ends): the
    /// whole time it holds this goal [rad/s].
    pub max_joint_speed_after: f64,
    /// Subtask objective `Q` at the task's start.
    pub subtask_start: f64,
    /// Subtask objective `Q` at the arrival.
    pub subtask_end: f64,
}

#[derive(Debug, Clone)]
struct TaskAcc {
    task: TimedTask,
    tolerance: Option<f64>,
    arrival: f64,
    planned_arrival: f64,
    /// The task's window ends here (the next task's start; infinity for the last).
    until: f64,
    arrival_error: Option<f64>,
    last_outside: Option<f64>,
    first_seen: Option<f64>,
    last_seen: Option<f64>,
    peak_speed: f64,
    peak_speed_time: f64,
    max_joint_speed_after: f64,
    subtask_start: Option<f64>,
    subtask_end: Option<f64>,
}

/// Accumulates one arm's summary.
#[derive(Debug, Clone)]
pub struct ArmMonitor {
    name: String,
    dof: usize,
    dt: f64,
    tasks: Vec<TaskAcc>,
    max_torque: Vec<f64>,
    last: Option<Sample>,
}

impl ArmMonitor {
    /// A monitor for an arm with `dof` joints and the given timed tasks, sampled every `dt`;
    /// `tolerances` are the tasks' arrival tolerances (`None`: not checked; missing
    /// entries are `None`).
    pub fn new(
        name: &str,
        dof: usize,
        dt: f64,
        tasks: &[TimedTask],
        tolerances: &[Option<f64>],
    ) -> Self {
        let accs = tasks
            .iter()
            .enumerate()
            .map(|(k, t)| TaskAcc {
                task: *t,
                tolerance: tolerances.get(k).copied().flatten(),
                arrival: t.arrival(),
                planned_arrival: t.arrival(),
                until: tasks.get(k + 1).map_or(f64::INFINITY, |n| n.start),
                arrival_error: None,
                last_outside: None,
                first_seen: None,
                last_seen: None,
                peak_speed: 0.0,
                peak_speed_time: t.start,
                max_joint_speed_after: 0.0,
                subtask_start: None,
                subtask_end: None,
            })
            .collect();
        Self {
            name: name.to_owned(),
            dof,
            dt,
            tasks: accs,
            max_torque: vec![0.0; dof],
            last: None,
        }
    }

    /// Task `k` now runs from `start` for `t_f` and arrives at `arrival` (re-timed).
    pub fn retime(&mut self, k: usize, start: f64, t_f: f64, arrival: f64) {
        if let Some(acc) = self.tasks.get_mut(k) {
            // re-timed to arrive later than it was sampled arriving (a restart after a hold
            // outlasted the arrival it had then): that arrival is measured again
            if arrival > acc.arrival {
                acc.arrival_error = None;
                acc.subtask_end = None;
                acc.max_joint_speed_after = 0.0;
            }
            acc.task.start = start;
            acc.task.t_f = t_f;
            acc.arrival = arrival;
        }
        if k > 0
            && let Some(prev) = self.tasks.get_mut(k - 1)
        {
            prev.until = start;
        }
    }

    /// Takes one tick's sample.
    pub fn observe(&mut self, s: &Sample) {
        // Tolerance for comparing tick times with task boundaries.
        let eps = 1e-9 * self.dt;
        for (m, tau) in self.max_torque.iter_mut().zip(s.command.tau.iter()) {
            *m = m.max(tau.abs());
        }
        let speed = s.v.norm();
        let joint_speed = s
            .state
            .qd
            .iter()
            .take(self.dof)
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        for acc in &mut self.tasks {
            let t0 = acc.task.start;
            let arrival = acc.arrival;
            if s.t < t0 - eps || s.t > acc.until + eps {
                continue;
            }
            let err = (s.x - acc.task.goal).norm();
            acc.first_seen.get_or_insert(s.t);
            acc.last_seen = Some(s.t);
            if acc.subtask_start.is_none() {
                acc.subtask_start = Some(s.command.subtask);
            }
            if err >= WITHIN {
                acc.last_outside = Some(s.t);
            }
            if s.t <= arrival + eps && speed > acc.peak_speed {
                acc.peak_speed = speed;
                acc.peak_speed_time = s.t;
            }
            if s.t >= arrival - eps {
                if acc.arrival_error.is_none() {
                    acc.arrival_error = Some(err);
                    acc.subtask_end = Some(s.command.subtask);
                }
                acc.max_joint_speed_after = acc.max_joint_speed_after.max(joint_speed);
            }
        }
        self.last = Some(*s);
    }

    /// The arm's summary; tasks whose arrival was never sampled report `NaN` errors.
    pub fn finish(&self) -> ArmSummary {
        let (final_q, final_x) = match &self.last {
            Some(s) => (
                s.state.q.iter().take(self.dof).copied().collect(),
                [s.x.x, s.x.y],
            ),
            None => (vec![], [f64::NAN, f64::NAN]),
        };
        let tasks = self
            .tasks
            .iter()
            .map(|a| {
                let within = match (a.last_outside, a.first_seen, a.last_seen) {
                    (None, first, _) => first,
                    (Some(out), _, Some(seen)) if out < seen => Some(out + self.dt),
                    _ => None,
                };
                TaskSummary {
                    goal: [a.task.goal.x, a.task.goal.y],
                    timing: TaskTiming {
                        start: a.task.start,
                        t_f: a.task.t_f,
                        arrival: a.arrival,
                    },
                    planned_arrival: a.planned_arrival,
                    arrival_error: a.arrival_error.unwrap_or(f64::NAN),
                    distance_left: match (a.arrival_error, &self.last) {
                        (None, Some(last)) => Some((last.x - a.task.goal).norm()),
                        _ => None,
                    },
                    arrival_tolerance: a.tolerance,
                    // NaN (never sampled) compares false: a miss.
                    arrived: a
                        .tolerance
                        .map(|tol| a.arrival_error.is_some_and(|e| e <= tol)),
                    time_within_1mm: within,
                    peak_speed: a.peak_speed,
                    peak_speed_time: a.peak_speed_time,
                    max_joint_speed_after: a.max_joint_speed_after,
                    subtask_start: a.subtask_start.unwrap_or(f64::NAN),
                    subtask_end: a.subtask_end.unwrap_or(f64::NAN),
                }
            })
            .collect();
        ArmSummary {
            name: self.name.clone(),
            final_q,
            final_x,
            max_torque: self.max_torque.clone(),
            tasks,
        }
    }
}
