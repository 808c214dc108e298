//! A warp of a motion under way: where and how long its blend lasts, and the torque it
//! asks along its path.

use super::plan::{Plan, PlanTask};
use crate::assign::TORQUE_RESERVE;
use crate::problem::Problem;
use kairos_control::warp::{CAP_GUARD, cap_distance, window_for};
use kairos_model::JVec;

/// Where and how long a warp of a motion under way to `arrival` blends: from the first
/// tick at or after both `now` and the end of its previous blend, over the shortest of
/// `WINDOW` × 1, 2, 4, 8 (`kairos_control::warp`) whose torque stays within the limits — the
/// extra torque falls as `1/w` — ending before the rate cap's guard; refused when the
/// motion (as planned or as new) is too close to its arrival. Where no window keeps the
/// torque, the longest is returned (and the certification names the torque).
pub(super) fn warp_window(
    problem: &Problem,
    plan: &Plan,
    arm: usize,
    task: usize,
    now: f64,
    arrival: f64,
) -> Result<(f64, f64), String> {
    let c = &problem.arms[arm].controller;
    let p = &plan.arms[arm][task];
    let dt = problem.dt;
    let t0 = (now.max(p.map.busy_until()) / dt - 1e-9).ceil() * dt;
    let close = CAP_GUARD * cap_distance(c);
    let too_close = || {
        format!(
            "under way and due at {:.3} s: too close to its arrival to be slowed to {arrival:.3} s",
            p.timing.arrival
        )
    };
    let Some(first) = window_for(c, t0, arrival) else {
        return Err(too_close());
    };
    let room = (arrival - t0 - close).min(p.timing.arrival - t0 - close);
    if room < first {
        return Err(too_close());
    }
    let planned = p.timing.start + p.timing.t_f;
    let mut chosen = None;
    let mut mdq = Vec::new();
    for w in [1.0, 2.0, 4.0, 8.0].map(|m| m * first) {
        if w > room {
            break;
        }
        let mut trial = p.clone();
        if trial.map.warp(t0, w, planned, arrival).is_err() {
            break;
        }
        trial.timing.arrival = arrival;
        chosen = Some(w);
        if blend_torque(problem, arm, task, &trial, now, &mut mdq).is_none() {
            break;
        }
    }
    match chosen {
        Some(w) => Ok((t0, w)),
        None => p
            .map
            .rate_for(t0, first, planned, arrival)
            .map(|_| (t0, first))
            .map_err(|e| e.to_string()),
    }
}

/// The torque of a warped motion along its path, against the scheduler's limits (with
/// its reserve): `τ = A φ'²/t_f² + g + M Q' φ''/t_f`, every tick of the blend, then every
/// path sample at the final rate.
pub(super) fn warp_torque(
    problem: &Problem,
    plan: &Plan,
    arm: usize,
    task: usize,
    now: f64,
) -> Option<String> {
    blend_torque(
        problem,
        arm,
        task,
        &plan.arms[arm][task],
        now,
        &mut Vec::new(),
    )
}

/// [`warp_torque`] of one planned task (its last piece a blend).
/// `mdq`: `M(Q) Q'` per path sample where computed already (shared by the windows tried).
fn blend_torque(
    problem: &Problem,
    arm: usize,
    task: usize,
    p: &PlanTask,
    now: f64,
    mdq: &mut Vec<Option<JVec>>,
) -> Option<String> {
    let a = &problem.arms[arm];
    let lim = a.tau_max? * (1.0 - TORQUE_RESERVE);
    let kairos_control::warp::Piece::Blend(seg) = *p.map.pieces().last()? else {
        return None;
    };
    let n = a.arm.dof();
    let path = &p.path;
    let k_of = |phi: f64| {
        let u = ((phi - p.timing.start) / p.timing.t_f).clamp(0.0, 1.0);
        (u * path.intervals() as f64).round() as usize
    };
    let samples: Vec<_> = path.samples().collect();
    if mdq.len() != samples.len() {
        *mdq = vec![None; samples.len()];
    }
    let check = |tau: &JVec, t: f64| -> Option<String> {
        (0..n).find(|&j| tau[j].abs() > lim[j]).map(|j| {
            format!(
                "the re-timed task {} needs {:.3} N m at joint {} at {t:.3} s (limit {:.3} with the reserve)",
                task + 1,
                tau[j],
                j + 1,
                lim[j]
            )
        })
    };
    let mut t = seg.t0.max(now);
    while t < seg.window_end() && t < p.timing.arrival {
        let (phi, d1, d2) = p.map.eval(t);
        let k = k_of(phi);
        let (_, q, dq, inertial, gravity) = samples[k];
        let m = *mdq[k].get_or_insert_with(|| a.arm.dynamics(q, &JVec::zeros()).mass * dq);
        let tau = inertial * (d1 * d1 / (p.timing.t_f * p.timing.t_f))
            + gravity
            + m * (d2 / p.timing.t_f);
        if let Some(why) = check(&tau, t) {
            return Some(why);
        }
        t += problem.dt;
    }
    let (phi, ..) = p.map.eval(seg.window_end());
    let r2 = seg.r1 * seg.r1 / (p.timing.t_f * p.timing.t_f);
    for &(_, _, _, inertial, gravity) in &samples[k_of(phi)..] {
        let tau = inertial * r2 + gravity;
        if let Some(why) = check(&tau, seg.window_end()) {
            return Some(why);
        }
    }
    None
}
