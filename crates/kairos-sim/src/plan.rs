//! From a scenario to a timed scenario: every task gets its start and `t_f` from the
//! scheduler (`kairos-schedule`), and the run's duration covers the makespan.

use kairos_control::Controller;
use kairos_scenario::{SETTLE_TIME, Scenario, ScenarioError};
use kairos_schedule::{ArmProblem, Problem, Schedule, TaskProblem, TaskRef};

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
    Some(Problem {
        continuous: s.coupling == kairos_scenario::Coupling::Continuous,
        dt: s.dt,
        margin: s.margin,
        obstacles: s.obstacles.clone(),
        arms,
    })
}

/// Schedules a scenario and writes the timing into it. Scheduling errors are located in
/// the scenario file (they are the file's fault: exit code 2).
pub fn schedule(s: &mut Scenario) -> Result<Option<Schedule>, ScenarioError> {
    let Some(problem) = problem(s) else {
        return Ok(None);
    };
    let schedule =
        kairos_schedule::schedule(&problem).map_err(|e| s.origin.error(&e.field, e.reason))?;
    apply(s, &schedule)?;
    Ok(Some(schedule))
}

/// Writes a schedule's starts and durations into the scenario and sets its duration.
pub fn apply(s: &mut Scenario, schedule: &Schedule) -> Result<(), ScenarioError> {
    for (arm, times) in s.arms.iter_mut().zip(&schedule.tasks) {
        for (task, t) in arm.tasks.iter_mut().zip(times) {
            task.start = Some(t.start);
            task.t_f = Some(t.t_f);
        }
    }
    let end = schedule.makespan;
    if s.duration_given {
        if s.duration + 0.5 * s.dt < end {
            return Err(s.origin.error(
                "duration",
                format!(
                    "duration = {} s ends before the schedule's last arrival at {end:.3} s",
                    s.duration
                ),
            ));
        }
    } else {
        s.duration = ((end + SETTLE_TIME) / s.dt).ceil() * s.dt;
    }
    Ok(())
}
