//! One arm: its links, base and joint limits (the model), its start posture, controller,
//! subtask and torque limits, the controller's convergence, and its tasks.

use super::check::{Bound, Check, Result, num};
use super::controller::{controller, subtask};
use super::names::arm_name;
use super::posture::start_posture;
use super::task::task;
use crate::limits::{MAX_JOINTS, MAX_TASKS, MIN_JOINTS};
use crate::{ArmSpec, Obstacle, raw};
use kairos_control::{Controller, Subtask, check_convergence};
use kairos_model::JointLimits as PositionLimits;
use kairos_model::{Arm, Link, Vec2};

/// Default capsule radius of a link \[m\].
pub const DEFAULT_RADIUS: f64 = 0.05;

/// `joint_limits = [[lo, hi], [], …]`: one entry per joint, `[]` for an unlimited one.
fn joint_limits(
    c: &Check<'_>,
    f: &str,
    v: Option<&[Vec<f64>]>,
    n: usize,
) -> Result<PositionLimits> {
    let Some(v) = v else {
        return Ok(PositionLimits::none());
    };
    if v.len() != n {
        return Err(c.err(
            f,
            format!(
                "needs one entry per joint ([lo, hi] in rad, or [] for an unlimited joint): {n} entries, got {}",
                v.len()
            ),
        ));
    }
    let mut out = Vec::with_capacity(n);
    for (j, e) in v.iter().enumerate() {
        let ef = format!("{f}[{j}]");
        match e.as_slice() {
            [] => out.push(None),
            [lo, hi] => {
                let lo = c.within(&format!("{ef}[0]"), *lo, Bound::Angle)?;
                let hi = c.within(&format!("{ef}[1]"), *hi, Bound::Angle)?;
                if !(lo < hi) {
                    return Err(c.err(
                        &ef,
                        format!(
                            "the lower limit must be below the upper one, got [{}, {}]",
                            num(lo),
                            num(hi)
                        ),
                    ));
                }
                out.push(Some((lo, hi)));
            }
            _ => {
                return Err(c.err(
                    &ef,
                    format!(
                        "needs [lo, hi] (rad) or [] for an unlimited joint, got {} values",
                        e.len()
                    ),
                ));
            }
        }
    }
    Ok(PositionLimits::new(&out))
}

/// The arm `a`, number `index` (from 0) at field `p`; `names` are every arm's, for its
/// tasks' references.
#[allow(clippy::too_many_arguments)]
pub(super) fn arm(
    c: &Check<'_>,
    p: &str,
    index: usize,
    a: raw::Arm,
    gravity: Vec2,
    dt: f64,
    obstacles: &[Obstacle],
    names: &[(String, usize)],
) -> Result<ArmSpec> {
    arm_name(c, p, &a.name)?;
    c.count(
        &format!("{p}.tasks"),
        a.tasks.len(),
        MAX_TASKS,
        "tasks per arm",
    )?;
    let n = a.links.len();
    if !(MIN_JOINTS..=MAX_JOINTS).contains(&n) {
        return Err(c.err(
            &format!("{p}.links"),
            format!("an arm needs {MIN_JOINTS} to {MAX_JOINTS} links, got {n}"),
        ));
    }
    let mut links = Vec::with_capacity(n);
    for (k, l) in a.links.iter().enumerate() {
        let lp = format!("{p}.links[{k}]");
        let lf = format!("{lp}.length");
        let length = c.within(&lf, c.positive(&lf, l.length)?, Bound::Length)?;
        let mf = format!("{lp}.mass");
        let mass = c.within(&mf, c.positive(&mf, l.mass)?, Bound::Magnitude)?;
        let jf = format!("{lp}.inertia");
        let inertia = c.within(&jf, c.positive(&jf, l.inertia)?, Bound::Magnitude)?;
        let com = c.non_negative(&format!("{lp}.com"), l.com)?;
        if com > length {
            return Err(c.err(
                &format!("{lp}.com"),
                format!(
                    "the centre of mass must lie on the link, in [0, length = {length}], got {com}"
                ),
            ));
        }
        let rf = format!("{lp}.radius");
        let radius = c.non_negative(&rf, l.radius.unwrap_or(DEFAULT_RADIUS))?;
        c.within(&rf, radius, Bound::Length)?;
        links.push(Link {
            length,
            mass,
            com,
            inertia,
            radius,
        });
    }
    let base = c.point(
        &format!("{p}.base"),
        a.base.as_deref().unwrap_or(&[0.0, 0.0]),
    )?;
    let model = Arm::new(base, &links, gravity).map_err(|e| c.err(p, e.to_string()))?;
    let limits = joint_limits(
        c,
        &format!("{p}.joint_limits"),
        a.joint_limits.as_deref(),
        n,
    )?;
    let model = model
        .with_limits(limits)
        .with_self_collision(a.self_collision.unwrap_or(true));
    let q0 = c.joints_within(&format!("{p}.q0"), &a.q0, n, Bound::Angle)?;
    start_posture(c, &format!("{p}.q0"), &model, &q0)?;
    let controller = controller(c, &format!("{p}.controller"), &a.controller, n, dt)?;
    let subtask = match &a.subtask {
        Some(s) => subtask(c, &format!("{p}.subtask"), s, &model, obstacles)?,
        None => Subtask::None,
    };
    let tau_max = match &a.tau_max {
        Some(v) => {
            let f = format!("{p}.tau_max");
            let t = c.joints_within(&f, v, n, Bound::Magnitude)?;
            for i in 0..n {
                c.positive(&format!("{f}[{i}]"), t[i])?;
            }
            Some(t)
        }
        None => None,
    };
    if let Controller::Tbg(t) = &controller {
        let k3: Vec<f64> = t.gains.k3.iter().take(n).copied().collect();
        let zeta = (subtask != Subtask::None).then_some(t.gains.zeta_rate);
        let k1 = [t.gains.k1.x, t.gains.k1.y];
        let k2 = [t.gains.k2.x, t.gains.k2.y];
        check_convergence(t.p, t.beta, k1, k2, &k3, zeta)
            .map_err(|e| c.err(&format!("{p}.controller.{}", e.parameter), e.message))?;
    }
    let mut tasks = Vec::with_capacity(a.tasks.len());
    for (k, t) in a.tasks.iter().enumerate() {
        let tp = format!("{p}.tasks[{k}]");
        let spec = task(c, &tp, t, &model, dt, index, names)?;
        if spec.t_f.is_none() {
            if tau_max.is_none() {
                return Err(c.err(
                    &format!("{tp}.goal"),
                    "t_f is omitted, so the scheduler chooses it from the torque limits, but the arm has no tau_max: give t_f or tau_max",
                ));
            }
            if matches!(controller, Controller::Apf(_)) {
                return Err(c.err(
                    &format!("{tp}.goal"),
                    "t_f is omitted but the apf controller cannot arrive at a chosen time: give t_f or use kind = \"tbg\"",
                ));
            }
        }
        tasks.push(spec);
    }
    Ok(ArmSpec {
        name: a.name,
        arm: model,
        q0,
        controller,
        subtask,
        tau_max,
        tasks,
    })
}
