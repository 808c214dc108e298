//! Resolved timing: every task's absolute start and `t_f`, and the run's duration — a value
//! the scheduler returns, and that the controllers, the arm processes' setup, the log's
//! `config.json` and `/schedule` all consume. The scenario stays as written in its file.

use kairos_control::{Controller, TimedTask};
use kairos_scenario::{SETTLE_TIME, Scenario, ScenarioError, ScheduleMethod};
use kairos_schedule::{
    ArmProblem, Method, OptimizeOptions, Problem, Schedule, TaskProblem, TaskRef,
};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// The timing a run executes.
#[derive(Debug, Clone, PartialEq)]
pub struct Timing {
    /// Per arm (scenario order), its tasks with absolute start and duration.
    pub arms: Vec<Vec<TimedTask>>,
    /// Simulated duration \[s\].
    pub duration: f64,
    /// Control period \[s\].
    pub dt: f64,
}

impl Timing {
    /// Number of ticks the run takes: `round(duration / dt)`.
    pub fn ticks(&self) -> u64 {
        (self.duration / self.dt).round() as u64
    }

    /// The file's own timing: every task at its `start` and `t_f`, the file's duration.
    /// A task whose `t_f` the file leaves to the scheduler is an error located at it.
    ///
    /// # Errors
    /// A [`ScenarioError`] located at the first task without a `t_f`.
    pub fn as_written(s: &Scenario) -> Result<Self, ScenarioError> {
        for (i, a) in s.arms.iter().enumerate() {
            if let Some(k) = a.tasks.iter().position(|t| t.t_f.is_none()) {
                return Err(s.origin.error(
                    &format!("arms[{i}].tasks[{k}].goal"),
                    "t_f is required to run the file's own timing (only the scheduler chooses a duration)",
                ));
            }
        }
        let arms = s.arms.iter().filter_map(|a| a.timed_tasks()).collect();
        Ok(Self {
            arms,
            duration: s.duration,
            dt: s.dt,
        })
    }

    /// A schedule's timing: each task's scheduled start and `t_f` (sequenced like the
    /// file's), and a duration that covers the makespan — the file's if it gives one (an
    /// error if that ends before the last arrival), else the makespan plus the settle time
    /// rounded up to a tick.
    ///
    /// # Errors
    /// A [`ScenarioError`] located at the file's `duration` when it ends before the last
    /// arrival, or at a bound the duration breaks (ticks, arm-ticks).
    pub fn scheduled(s: &Scenario, schedule: &Schedule) -> Result<Self, ScenarioError> {
        let arms = s
            .arms
            .iter()
            .zip(&schedule.tasks)
            .map(|(arm, times)| {
                let times: Vec<(f64, f64)> = times
                    .iter()
                    .map(|t| (t.timing.start, t.timing.t_f))
                    .collect();
                arm.timed_tasks_at(&times)
            })
            .collect();
        let end = schedule.figures.makespan;
        let duration = if s.duration_given {
            if s.duration + 0.5 * s.dt < end {
                return Err(s.origin.error(
                    "duration",
                    format!(
                        "duration = {} s ends before the schedule's last arrival at {end:.3} s",
                        s.duration
                    ),
                ));
            }
            s.duration
        } else {
            let extra: f64 = s.disturbances.iter().map(|d| d.extra_time()).sum();
            ((end + extra + SETTLE_TIME) / s.dt).ceil() * s.dt
        };
        // The scheduler keeps every arrival within the bound; a schedule given from
        // elsewhere is checked here.
        if (duration / s.dt).round() as u64 > s.max_ticks() {
            return Err(s.origin.error(
                "duration",
                format!(
                    "the schedule runs until {duration} s, longer than the longest run allowed, {}",
                    kairos_scenario::limits::ticks_limit_words(s.arms.len())
                ),
            ));
        }
        kairos_scenario::check_disturbances_within(&s.origin.0, &s.disturbances, duration)?;
        Ok(Self {
            arms,
            duration,
            dt: s.dt,
        })
    }
}

/// A scenario's timing and, for a scheduled cell, the schedule it came from.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// What the run executes.
    pub timing: Timing,
    /// `None` for a cell with an APF arm (it runs with the file's timing).
    pub schedule: Option<Schedule>,
}

/// The scheduling problem of a scenario; `None` when an arm uses the classic APF
/// controller, which cannot be retimed (such scenarios run with the file's timing).
pub fn problem(s: &Scenario) -> Option<Problem> {
    let arms = s
        .arms
        .iter()
        .map(|a| {
            let Controller::Tbg(c) = a.controller else {
                return None;
            };
            Some(ArmProblem {
                name: a.name.clone(),
                arm: a.arm.clone(),
                controller: c,
                subtask: a.subtask.clone(),
                q0: a.q0,
                tau_max: a.tau_max,
                tasks: a
                    .tasks
                    .iter()
                    .map(|t| TaskProblem {
                        goal: t.goal,
                        t_f: t.t_f,
                        start: t.start,
                        hold: t.hold,
                        sync: t.sync.clone(),
                        after: t
                            .after
                            .map(|(arm, task)| vec![TaskRef { arm, task }])
                            .unwrap_or_default(),
                        deadline: t.deadline,
                    })
                    .collect(),
            })
        })
        .collect::<Option<Vec<_>>>()?;
    // The run ends at the file's duration, or settles for SETTLE_TIME after the last
    // arrival (rounded up to a tick): the arrivals leave room for that within the bound.
    let max = s.max_ticks() as i64;
    let max_ticks = if s.duration_given {
        max
    } else {
        max - (SETTLE_TIME / s.dt).ceil() as i64 - 1
    };
    Some(Problem {
        continuous: s.coupling == kairos_scenario::Coupling::Continuous,
        dt: s.dt,
        margin: s.margin,
        obstacles: s.obstacles.clone(),
        arms,
        max_ticks,
    })
}

/// Schedules a scenario (for the coupling it will run with: the scheduler certifies that
/// execution). Scheduling errors are located in the scenario file (they are the file's
/// fault: exit code 2).
///
/// # Errors
/// A [`ScenarioError`] located at the field that makes the cell unschedulable (a goal out
/// of reach, a collision no timing avoids, a torque limit no duration meets).
pub fn schedule(s: &Scenario) -> Result<Option<Schedule>, ScenarioError> {
    schedule_until(s, None)
}

/// [`schedule`], with a flag that stops the optimiser (`[schedule] method = "optimal"`)
/// early with the best certified schedule so far (a Ctrl-C handler sets it).
///
/// # Errors
/// Those of [`schedule`]; a stop is no error (the best schedule so far is returned).
pub fn schedule_until(
    s: &Scenario,
    stop: Option<Arc<AtomicBool>>,
) -> Result<Option<Schedule>, ScenarioError> {
    let Some(problem) = problem(s) else {
        return Ok(None);
    };
    let method = match s.schedule.method {
        ScheduleMethod::Greedy => Method::Greedy,
        ScheduleMethod::Optimal => Method::Optimal(OptimizeOptions {
            time_limit: s.schedule.time_limit,
            stop,
        }),
    };
    kairos_schedule::schedule_with(&problem, &method)
        .map(Some)
        .map_err(|e| s.origin.error(&e.field, e.reason))
}

/// The timing a run of `s` executes: scheduled for a TBG cell, the file's for an APF one.
///
/// # Errors
/// Those of [`schedule`] and of [`Timing::scheduled`] or [`Timing::as_written`].
pub fn resolve(s: &Scenario) -> Result<Resolved, ScenarioError> {
    resolve_until(s, None)
}

/// [`resolve`], with the optimiser's stop flag ([`schedule_until`]).
///
/// # Errors
/// Those of [`resolve`]; a stop is no error.
pub fn resolve_until(
    s: &Scenario,
    stop: Option<Arc<AtomicBool>>,
) -> Result<Resolved, ScenarioError> {
    match schedule_until(s, stop)? {
        Some(schedule) => Ok(Resolved {
            timing: Timing::scheduled(s, &schedule)?,
            schedule: Some(schedule),
        }),
        None => Ok(Resolved {
            timing: Timing::as_written(s)?,
            schedule: None,
        }),
    }
}
