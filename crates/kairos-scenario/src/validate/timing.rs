//! The cell's timing as a whole, checked once every arm is: a cell with an apf arm is not
//! scheduled, the run fits the tick bounds and its `duration`, and `[schedule]` (the
//! scheduler's method and budget).

use super::check::{Check, Result, num};
use crate::{ArmSpec, ScheduleSettings, raw};
use kairos_control::Controller;

/// The classic APF controller cannot be retimed, so a cell with an apf arm is not
/// scheduled: every task needs its t_f, and scheduling constraints would be ignored.
pub(super) fn apf_not_scheduled(c: &Check<'_>, arms: &[ArmSpec]) -> Result<()> {
    if let Some(apf) = arms
        .iter()
        .position(|a| matches!(a.controller, Controller::Apf(_)))
    {
        for (i, arm) in arms.iter().enumerate() {
            for (k, t) in arm.tasks.iter().enumerate() {
                let tp = format!("arms[{i}].tasks[{k}]");
                let why = format!(
                    "arm {:?} uses the apf controller, which cannot be retimed, so this cell is not scheduled",
                    arms[apf].name
                );
                if t.t_f.is_none() {
                    return Err(c.err(&format!("{tp}.goal"), format!("t_f is required: {why}")));
                }
                for (key, present) in [
                    ("sync", t.sync.is_some()),
                    ("after", t.after.is_some()),
                    ("deadline", t.deadline.is_some()),
                ] {
                    if present {
                        return Err(
                            c.err(&format!("{tp}.{key}"), format!("cannot be honoured: {why}"))
                        );
                    }
                }
            }
        }
    }
    Ok(())
}

/// The last arrival of the tasks with the file's timing \[s\]; an arm with a task the
/// scheduler times counts 0.
pub(super) fn fixed_end(arms: &[ArmSpec]) -> f64 {
    arms.iter()
        .map(|a| {
            a.timed_tasks()
                .and_then(|t| t.last().map(|l| l.arrival()))
                .unwrap_or(0.0)
        })
        .fold(0.0_f64, f64::max)
}

/// A run without a duration lasts until its last arrival and settles: it may not outlast
/// the tick bounds, even one the scheduler times. Its tasks arrive no earlier than their
/// starts, fixed durations and holds allow (a task the scheduler times takes at least one
/// tick). A given duration is bounded itself.
pub(super) fn settles_within_bounds(c: &Check<'_>, arms: &[ArmSpec], dt: f64) -> Result<()> {
    let end_allowed = c.max_time - crate::SETTLE_TIME;
    for (i, a) in arms.iter().enumerate() {
        let times: Vec<(Option<f64>, f64)> = a
            .tasks
            .iter()
            .map(|t| (t.start, t.t_f.unwrap_or(dt)))
            .collect();
        if let Some(k) = a
            .sequence(&times)
            .iter()
            .position(|t| t.arrival() > end_allowed)
        {
            return Err(c.err(
                &format!("arms[{i}].tasks[{k}]"),
                format!(
                    "arrives at {} s at the earliest (its start, and the durations and holds before it), so the run, which settles for {} s after the last arrival, would be longer than the longest run allowed, {}",
                    num(a.sequence(&times)[k].arrival()),
                    crate::SETTLE_TIME,
                    c.max_time_words
                ),
            ));
        }
    }
    Ok(())
}

/// With every task's timing in the file, the last arrival `fixed_end` comes by the given
/// `duration` (within half a tick).
pub(super) fn arrives_within(
    c: &Check<'_>,
    arms: &[ArmSpec],
    duration: f64,
    fixed_end: f64,
    dt: f64,
) -> Result<()> {
    let all_fixed = arms.iter().all(|a| a.timed_tasks().is_some());
    if all_fixed && fixed_end > duration + 0.5 * dt {
        return Err(c.err(
            "duration",
            format!(
                "the tasks arrive until {fixed_end} s, after the run ends (duration = {duration} s)"
            ),
        ));
    }
    Ok(())
}

/// `[schedule]`, checked.
pub(super) fn schedule_settings(
    c: &Check<'_>,
    raw: Option<&raw::ScheduleTable>,
) -> Result<ScheduleSettings> {
    let mut out = ScheduleSettings::default();
    let Some(raw) = raw else {
        return Ok(out);
    };
    if let Some(m) = raw.method {
        out.method = m;
    }
    if let Some(t) = raw.time_limit {
        out.time_limit =
            crate::check_time_limit(t).map_err(|why| c.err("schedule.time_limit", why))?;
    }
    Ok(out)
}
