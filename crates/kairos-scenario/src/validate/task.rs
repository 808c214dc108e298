//! Tasks, their references to other arms' tasks, and disturbances.

use super::*;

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

fn arm_ref(c: &Check<'_>, field: &str, name: &str, names: &[(String, usize)]) -> Result<usize> {
    names.iter().position(|(n, _)| n == name).ok_or_else(|| {
        let known: Vec<&str> = names.iter().map(|(n, _)| n.as_str()).collect();
        c.err(
            field,
            format!("unknown arm {name:?}; the arms are: {}", known.join(", ")),
        )
    })
}

/// `"arm/k"`: task k (from 1) of arm "arm", as (arm, task) from 0.
fn task_ref(
    c: &Check<'_>,
    field: &str,
    text: &str,
    names: &[(String, usize)],
) -> Result<(usize, usize)> {
    let Some((name, k)) = text.rsplit_once('/') else {
        return Err(c.err(
            field,
            format!("{text:?}: write \"arm/k\", task k (from 1) of arm \"arm\""),
        ));
    };
    let arm = arm_ref(c, field, name, names)?;
    let count = names[arm].1;
    let task = match k.parse::<usize>() {
        Ok(k) if (1..=count).contains(&k) => k - 1,
        _ => {
            return Err(c.err(
                field,
                format!("arm {name:?} has tasks 1 to {count}, got {k:?}"),
            ));
        }
    };
    Ok((arm, task))
}

pub(super) fn disturbance(
    c: &Check<'_>,
    p: &str,
    d: &raw::Disturbance,
    names: &[(String, usize)],
) -> Result<Disturbance> {
    let need = |key: &str, present: bool| -> Result<()> {
        if present {
            Ok(())
        } else {
            Err(c.err(
                &format!("{p}.kind"),
                format!("this kind of disturbance needs `{key}`"),
            ))
        }
    };
    match d.kind {
        raw::DisturbanceKind::LateStart => {
            let why = "by a late_start (it names its task and delay)";
            c.unused(&format!("{p}.arm"), d.arm.is_some(), why)?;
            c.unused(&format!("{p}.at"), d.at.is_some(), why)?;
            c.unused(&format!("{p}.duration"), d.duration.is_some(), why)?;
            c.unused(&format!("{p}.mode"), d.mode.is_some(), why)?;
            need("task", d.task.is_some())?;
            need("delay", d.delay.is_some())?;
            let (arm, task) = task_ref(
                c,
                &format!("{p}.task"),
                d.task.as_deref().unwrap_or(""),
                names,
            )?;
            let delay = c.non_negative(&format!("{p}.delay"), d.delay.unwrap_or(0.0))?;
            Ok(Disturbance::LateStart { arm, task, delay })
        }
        raw::DisturbanceKind::Pause => {
            let why = "by a pause (it names its arm, at and duration)";
            c.unused(&format!("{p}.task"), d.task.is_some(), why)?;
            c.unused(&format!("{p}.delay"), d.delay.is_some(), why)?;
            need("arm", d.arm.is_some())?;
            need("at", d.at.is_some())?;
            need("duration", d.duration.is_some())?;
            let arm = arm_ref(
                c,
                &format!("{p}.arm"),
                d.arm.as_deref().unwrap_or(""),
                names,
            )?;
            let at = c.non_negative(&format!("{p}.at"), d.at.unwrap_or(0.0))?;
            let duration = c.positive(&format!("{p}.duration"), d.duration.unwrap_or(0.0))?;
            Ok(Disturbance::Pause {
                arm,
                at,
                duration,
                mode: d.mode.unwrap_or_default(),
            })
        }
    }
}

/// Simulated time the disturbances can add to a run [s].
pub fn extra_time(list: &[Disturbance]) -> f64 {
    list.iter().map(Disturbance::extra_time).sum()
}

/// A pause must end within the run (`run` seconds): one that ends after it would never resume.
pub fn check_disturbances_within(src: &Source, list: &[Disturbance], run: f64) -> Result<()> {
    for (i, d) in list.iter().enumerate() {
        if let Disturbance::Pause { at, duration, .. } = *d
            && at + duration > run
        {
            return Err(src.error(
                &format!("{}.duration", Disturbance::field(i)),
                format!(
                    "the pause from {at} s for {duration} s ends at {} s, after the run (duration = {run} s)",
                    at + duration
                ),
            ));
        }
    }
    Ok(())
}
