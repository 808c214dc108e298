//! The controller and subtask tables of an arm.

use super::check::{Bound, Check, Result};
use crate::Obstacle;
use crate::limits::MAX_SAMPLED_RATE;
use crate::raw::{self, ControllerKind, SubtaskKind};
use kairos_control::{
    ApfController, Clearance, Controller, DEFAULT_A_MAX, Gains, JointLimits, Subtask, TbgController,
};
use kairos_model::{Arm, JVec, jvec};

/// Default weight of the clearance potential.
pub const DEFAULT_CLEARANCE_GAIN: f64 = 0.01;
/// Default influence distance of the clearance potential \[m\].
pub const DEFAULT_INFLUENCE: f64 = 0.3;

pub(super) fn controller(
    c: &Check<'_>,
    p: &str,
    r: &raw::Controller,
    n: usize,
    dt: f64,
) -> Result<Controller> {
    let k1 = c.vec2(&format!("{p}.k1"), &r.k1)?;
    let k2 = c.vec2(&format!("{p}.k2"), &r.k2)?;
    for i in 0..2 {
        for (k, v) in [("k1", k1[i]), ("k2", k2[i])] {
            let f = format!("{p}.{k}[{i}]");
            c.within(&f, c.positive(&f, v)?, Bound::Magnitude)?;
        }
    }
    let k3 = c.joints_within(&format!("{p}.k3"), &r.k3, n, Bound::Magnitude)?;
    for i in 0..n {
        c.positive(&format!("{p}.k3[{i}]"), k3[i])?;
    }
    let af = format!("{p}.alpha");
    let alpha = c.within(
        &af,
        c.non_negative(&af, r.alpha.unwrap_or(1.0))?,
        Bound::Magnitude,
    )?;
    let zf = format!("{p}.zeta_rate");
    let zeta_rate = c.within(
        &zf,
        c.positive(&zf, r.zeta_rate.unwrap_or(1.0))?,
        Bound::Magnitude,
    )?;
    let gains = Gains {
        k1,
        k2,
        k3,
        alpha,
        zeta_rate,
    };
    match r.kind {
        ControllerKind::Apf => {
            let why = "by the apf controller (it has no time scaling)";
            c.unused(&format!("{p}.p"), r.p.is_some(), why)?;
            c.unused(&format!("{p}.beta"), r.beta.is_some(), why)?;
            c.unused(&format!("{p}.a_max"), r.a_max.is_some(), why)?;
            Ok(Controller::Apf(ApfController { gains }))
        }
        ControllerKind::Tbg => {
            let pf = format!("{p}.p");
            let gain = match r.p {
                Some(v) => c.within(&pf, c.positive(&pf, v)?, Bound::Magnitude)?,
                None => return Err(c.err(&pf, "the tbg controller needs p (e.g. p = 8.0)")),
            };
            let bf = format!("{p}.beta");
            let beta = c.finite(&bf, r.beta.unwrap_or(0.5))?;
            if !(beta > 0.0 && beta < 1.0) {
                return Err(c.err(&bf, format!("must lie in (0, 1), got {beta}")));
            }
            let af = format!("{p}.a_max");
            let a_max = c.within(
                &af,
                c.positive(&af, r.a_max.unwrap_or(DEFAULT_A_MAX))?,
                Bound::Magnitude,
            )?;
            let k3max = (0..n).fold(0.0_f64, |m, i| m.max(k3[i]));
            let rate = a_max * dt * k3max.max(1.0 / k2[0]).max(1.0 / k2[1]);
            if rate > MAX_SAMPLED_RATE {
                return Err(c.err(
                    &af,
                    format!(
                        "a_max * dt * max(k3, 1/k2) = {rate} exceeds {MAX_SAMPLED_RATE}: the hold loop would be unstable or ring at this dt; lower a_max or dt"
                    ),
                ));
            }
            Ok(Controller::Tbg(TbgController {
                gains,
                p: gain,
                beta,
                a_max,
            }))
        }
    }
}

pub(super) fn subtask(
    c: &Check<'_>,
    p: &str,
    s: &raw::Subtask,
    model: &Arm,
    obstacles: &[Obstacle],
) -> Result<Subtask> {
    let n = model.dof();
    let why = |kind: &str| format!("by subtask kind {kind}");
    let only_limits = |kind: &str| -> Result<()> {
        c.unused(&format!("{p}.lower"), s.lower.is_some(), &why(kind))?;
        c.unused(&format!("{p}.upper"), s.upper.is_some(), &why(kind))
    };
    let only_clearance = |kind: &str| -> Result<()> {
        c.unused(&format!("{p}.gain"), s.gain.is_some(), &why(kind))?;
        c.unused(&format!("{p}.influence"), s.influence.is_some(), &why(kind))
    };
    let only_target = |kind: &str| -> Result<()> {
        c.unused(&format!("{p}.joint"), s.joint.is_some(), &why(kind))?;
        c.unused(&format!("{p}.target"), s.target.is_some(), &why(kind))?;
        c.unused(&format!("{p}.joints"), s.joints.is_some(), &why(kind))?;
        c.unused(&format!("{p}.targets"), s.targets.is_some(), &why(kind))?;
        c.unused(&format!("{p}.weights"), s.weights.is_some(), &why(kind))
    };
    match s.kind {
        SubtaskKind::None | SubtaskKind::Manipulability => {
            let kind = if s.kind == SubtaskKind::None {
                "none"
            } else {
                "manipulability"
            };
            only_limits(kind)?;
            only_target(kind)?;
            only_clearance(kind)?;
            Ok(if s.kind == SubtaskKind::None {
                Subtask::None
            } else {
                Subtask::Manipulability
            })
        }
        SubtaskKind::JointLimits => {
            only_target("joint_limits")?;
            only_clearance("joint_limits")?;
            let need = |f: &str, v: &Option<Vec<f64>>| -> Result<JVec> {
                let field = format!("{p}.{f}");
                match v {
                    Some(v) => c.joints_within(&field, v, n, Bound::Angle),
                    None => Err(c.err(&field, "joint_limits needs lower and upper, one per joint")),
                }
            };
            let lower = need("lower", &s.lower)?;
            let upper = need("upper", &s.upper)?;
            for i in 0..n {
                if lower[i] >= upper[i] {
                    return Err(c.err(
                        &format!("{p}.upper[{i}]"),
                        format!("must exceed lower[{i}] = {}, got {}", lower[i], upper[i]),
                    ));
                }
            }
            let limits = JointLimits::new(&lower.as_slice()[..n], &upper.as_slice()[..n])
                .map_err(|e| c.err(p, e.to_string()))?;
            Ok(Subtask::JointLimits(limits))
        }
        SubtaskKind::Clearance => {
            only_limits("clearance")?;
            only_target("clearance")?;
            if obstacles.is_empty() {
                return Err(c.err(
                    &format!("{p}.kind"),
                    "the clearance subtask needs [[obstacles]] in the scenario",
                ));
            }
            let gf = format!("{p}.gain");
            let gain = c.within(
                &gf,
                c.positive(&gf, s.gain.unwrap_or(DEFAULT_CLEARANCE_GAIN))?,
                Bound::Magnitude,
            )?;
            let inf = format!("{p}.influence");
            let influence = c.within(
                &inf,
                c.positive(&inf, s.influence.unwrap_or(DEFAULT_INFLUENCE))?,
                Bound::Length,
            )?;
            let radii = jvec(&model.links().iter().map(|l| l.radius).collect::<Vec<_>>());
            Ok(Subtask::Clearance(Clearance {
                obstacles: obstacles.to_vec(),
                gain,
                influence,
                radii,
            }))
        }
        SubtaskKind::JointTarget => {
            only_limits("joint_target")?;
            only_clearance("joint_target")?;
            let (joints, targets, jf, tf) = match (&s.joint, &s.target, &s.joints, &s.targets) {
                (Some(j), Some(t), None, None) => (
                    vec![*j],
                    vec![*t],
                    format!("{p}.joint"),
                    format!("{p}.target"),
                ),
                (None, None, Some(j), Some(t)) => (
                    j.clone(),
                    t.clone(),
                    format!("{p}.joints"),
                    format!("{p}.targets"),
                ),
                _ => {
                    return Err(c.err(
                        p,
                        "joint_target needs either joint and target, or joints and targets",
                    ));
                }
            };
            if joints.len() != targets.len() || joints.is_empty() {
                return Err(c.err(
                    &tf,
                    format!(
                        "needs one target per joint listed: {} joints, {} targets",
                        joints.len(),
                        targets.len()
                    ),
                ));
            }
            let weights = match &s.weights {
                Some(w) if w.len() != joints.len() => {
                    return Err(c.err(
                        &format!("{p}.weights"),
                        format!(
                            "needs one weight per joint listed: {} joints, {} weights",
                            joints.len(),
                            w.len()
                        ),
                    ));
                }
                Some(w) => w.clone(),
                None => vec![1.0; joints.len()],
            };
            let mut target = JVec::zeros();
            let mut weight = JVec::zeros();
            for (k, ((&j, &t), &w)) in joints.iter().zip(&targets).zip(&weights).enumerate() {
                let field = if s.joints.is_some() {
                    format!("{jf}[{k}]")
                } else {
                    jf.clone()
                };
                if j < 1 || j > n {
                    return Err(c.err(
                        &field,
                        format!("joint {j} does not exist: joints count from 1 to {n}"),
                    ));
                }
                if weight[j - 1] != 0.0 {
                    return Err(c.err(&field, format!("joint {j} is listed twice")));
                }
                let tfield = if s.targets.is_some() {
                    format!("{tf}[{k}]")
                } else {
                    tf.clone()
                };
                target[j - 1] = c.within(&tfield, t, Bound::Angle)?;
                let wf = format!("{p}.weights[{k}]");
                weight[j - 1] = c.within(&wf, c.positive(&wf, w)?, Bound::Magnitude)?;
            }
            Ok(Subtask::JointTarget { target, weight })
        }
    }
}
