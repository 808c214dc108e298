//! One task of an arm: its goal within reach, its times, its sync label and its `after`
//! reference to another arm's task.

use super::check::{Bound, Check, Result};
use super::names::task_ref;
use crate::{TaskSpec, raw};
use kairos_model::Arm;

/// The task `t` at field `p` of arm number `own` (from 0) with model `arm`.
pub(super) fn task(
    c: &Check<'_>,
    p: &str,
    t: &raw::Task,
    arm: &Arm,
    dt: f64,
    own: usize,
    names: &[(String, usize)],
) -> Result<TaskSpec> {
    let gf = format!("{p}.goal");
    let goal = c.vec2(&gf, &t.goal)?;
    let d = (goal - arm.base()).norm();
    let reach = arm.reach();
    if d >= reach {
        return Err(c.err(
            &gf,
            format!(
                "out of reach: the goal is {d:.6} m from the base, the arm reaches at most {reach:.6} m"
            ),
        ));
    }
    let inner = arm.inner_reach();
    if d <= inner {
        return Err(c.err(
            &gf,
            format!("out of reach: the goal is {d:.6} m from the base, the arm cannot come closer than {inner:.6} m"),
        ));
    }
    let tf_field = format!("{p}.t_f");
    let t_f = match t.t_f {
        Some(v) => {
            let v = c.time(&tf_field, c.positive(&tf_field, v)?)?;
            if dt > v {
                return Err(c.err(
                    &tf_field,
                    format!("must be at least one control period dt = {dt} s, got {v}"),
                ));
            }
            Some(v)
        }
        None => None,
    };
    let sf = format!("{p}.start");
    let start = match t.start {
        Some(v) => Some(c.time(&sf, c.non_negative(&sf, v)?)?),
        None => None,
    };
    let hf = format!("{p}.hold");
    let hold = c.time(&hf, c.non_negative(&hf, t.hold.unwrap_or(0.0))?)?;
    let df = format!("{p}.deadline");
    let deadline = match t.deadline {
        Some(v) => Some(c.time(&df, c.positive(&df, v)?)?),
        None => None,
    };
    let sync = match &t.sync {
        Some(s) if s.trim().is_empty() => {
            return Err(c.err(&format!("{p}.sync"), "a sync label must not be empty"));
        }
        Some(s) => Some(s.clone()),
        None => None,
    };
    let after = match &t.after {
        Some(text) => Some(after(c, &format!("{p}.after"), text, own, names)?),
        None => None,
    };
    let af = format!("{p}.arrival_tolerance");
    let arrival_tolerance = match t.arrival_tolerance {
        Some(v) => Some(c.within(&af, c.positive(&af, v)?, Bound::Length)?),
        None => None,
    };
    Ok(TaskSpec {
        goal,
        t_f,
        sync,
        after,
        deadline,
        start,
        hold,
        arrival_tolerance,
    })
}

fn after(
    c: &Check<'_>,
    field: &str,
    text: &str,
    own: usize,
    names: &[(String, usize)],
) -> Result<(usize, usize)> {
    let (arm, task) = task_ref(c, field, text, names)?;
    if arm == own {
        return Err(c.err(
            field,
            "refers to its own arm: an arm's tasks already run in order",
        ));
    }
    Ok((arm, task))
}
