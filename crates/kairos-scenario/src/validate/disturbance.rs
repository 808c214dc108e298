//! `[[disturbances]]`: late starts and pauses, their references to arms and tasks, a pause
//! within the run, and none in a cell with an apf arm.

use super::check::{Check, Result};
use super::names::{arm_ref, task_ref};
use crate::{ArmSpec, Disturbance, Source, raw};
use kairos_control::Controller;

/// Every disturbance, in file order; `names` are the arms', `duration` the run's if the
/// file gives it.
pub(super) fn disturbances(
    c: &Check<'_>,
    list: &[raw::Disturbance],
    names: &[(String, usize)],
    duration: Option<f64>,
    arms: &[ArmSpec],
) -> Result<Vec<Disturbance>> {
    let disturbances = list
        .iter()
        .enumerate()
        .map(|(i, d)| disturbance(c, &Disturbance::field(i), d, names))
        .collect::<Result<Vec<_>>>()?;
    if let Some(d) = duration {
        check_disturbances_within(c.src, &disturbances, d)?;
    }
    if let Some(apf) = arms
        .iter()
        .find(|a| matches!(a.controller, Controller::Apf(_)))
        && !disturbances.is_empty()
    {
        return Err(c.err(
            &format!("{}.kind", Disturbance::field(0)),
            format!(
                "cannot be honoured: arm {:?} uses the apf controller, which cannot be retimed",
                apf.name
            ),
        ));
    }
    Ok(disturbances)
}

fn disturbance(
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

/// Simulated time the disturbances can add to a run \[s\].
pub fn extra_time(list: &[Disturbance]) -> f64 {
    list.iter().map(Disturbance::extra_time).sum()
}

/// A pause must end within the run (`run` seconds): one that ends after it would never resume.
///
/// # Errors
///
/// A [`ScenarioError`](crate::ScenarioError) at `disturbances[i].duration` for the first pause that ends after
/// `run`.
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
