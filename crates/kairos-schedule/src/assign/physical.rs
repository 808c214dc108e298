//! Step 4b′ — physical truth of one path, which no timing can repair: the arm never folds
//! through itself, never leaves its joint limits, and never rides a path whose shape
//! depends on the duration (near a singular posture, where the retiming property
//! `q(t) = Q(t/t_f)` every other step rests on stops holding in floating point).
//!
//! - **Self-collision** ([`kairos_geometry::arm_self`]): sampled along the path and
//!   certified between samples — two points of one arm separate no faster than twice the
//!   largest link-point speed `Σ_j |Q'_j| R_j` near the sample (the samples either side,
//!   inflated by [`crate::SPEED_SAFETY`]), so over half a sample either side the
//!   self-clearance moves by at most that speed times `du`.
//! - **Joint limits**: every sample inside `[lo, hi]`; between samples the cubic
//!   interpolant overshoots by `O(du²)` (1e-7 of the joint's travel at 2000 samples).
//! - **Duration sensitivity**: the path computed a second time as a motion of
//!   [`PROBE_DURATION`] in [`PROBE_SAMPLES`] steps. In exact arithmetic both are `Q(u)`;
//!   their difference is round-off and integration error amplified by the path. A
//!   difference above [`SHAPE_TOLERANCE`] refuses the path, with where it happened and
//!   `σ_min(J)` along it. Measured, the continuous-coupling path is robust even near a
//!   singular posture (cell 280's task 2, through `σ_min(J)` = 0.093 m: 8.6e-7 rad; so are
//!   its executions at dt = 1 ms for t_f = 4, 8, 15 and 60 s, within 1.1e-6 rad of it): the
//!   probe guards the property, the sensitivity that broke it lives in the sampled
//!   execution, which the next check probes.
//! - **Sampled execution** (cells in sampled coupling, the default): the task executed as
//!   the run will, at its shortest duration and at twice it; a departure from the path above
//!   [`SAMPLED_TOLERANCE`] refuses it — near a singular posture the held command is
//!   amplified (cell 280's task 2: 0.88 rad and 4.4× its torque limit), where an ordinary
//!   path drifts by at most a few 1e-2 rad.

use crate::Path;
use crate::problem::{Problem, ScheduleError, TaskRef};
use kairos_geometry::{ArmShape, arm_self};

/// Largest joint-angle difference accepted between a path and its re-computation as a
/// motion of another duration \[rad\]: 1 mrad, a link-point displacement of about 1 mm per
/// metre of reach. Measured: 1.6e-8 rad on the paper's case 3, 1.5e-8 and 8.6e-7 rad on
/// cell 280's tasks 1 and 2 — three orders of magnitude below it.
pub const SHAPE_TOLERANCE: f64 = 1e-3;
/// The probe's duration \[s\] (the reference path has duration 1): gravity weighs 400×
/// more against the inertial torque, as it does in a motion 20× slower.
pub const PROBE_DURATION: f64 = 20.0;
/// The probe's number of steps (the reference has [`crate::PATH_SAMPLES`]): another
/// integration error too.
pub const PROBE_SAMPLES: usize = 1500;

/// Largest joint-angle difference accepted between the planned path and its sampled
/// execution \[rad\], at the task's shortest duration and at twice it. A sampled controller
/// holds its command over the tick, so its null-space motion drifts from the continuous
/// path by O(dt/t_f) per unit of virtual time, accumulating with the ticks: measured on the
/// shipped cells 1e-3–8e-3 rad at the shortest duration, up to 1.5e-2 at twice and 3e-2 at
/// four times it. Near a singular posture the held command is amplified instead: cell
/// 280's task 2 leaves its path by 0.88 rad at its shortest duration and 2.3 rad at twice
/// it, drawing 4.4× its torque limit (122× at four times).
pub const SAMPLED_TOLERANCE: f64 = 0.1;
/// Longest sampled execution the probe simulates \[ticks\] (its samples are kept: 256 B
/// each, 26 MB here): 100 s at dt = 1 ms. A task longer than that at its shortest duration
/// is checked on the certification's execution only.
pub const SAMPLED_PROBE_TICKS: i64 = 100_000;

/// Where a path breaks physical truth.
#[derive(Debug, Clone, Copy)]
pub(crate) enum PathFault {
    /// Links `link` and `other` (from 0) overlap, or come within the travel between
    /// samples of it, at `u`.
    SelfCollision {
        link: usize,
        other: usize,
        u: f64,
        distance: f64,
    },
    /// Joint `joint` (from 0) at `value` beyond `limit` at `u`.
    Limit {
        joint: usize,
        u: f64,
        value: f64,
        limit: f64,
    },
}

impl PathFault {
    /// The refusal of task `r`'s planned (or `executed`) path.
    pub(crate) fn error(&self, p: &Problem, r: TaskRef, executed: bool) -> ScheduleError {
        let (which, why) = if executed {
            (
                "the executed path of this task",
                "the sampled execution drifts from the planned path",
            )
        } else {
            (
                "the path to this goal",
                "the path's shape does not depend on timing, so no schedule avoids it",
            )
        };
        let reason = match *self {
            PathFault::SelfCollision {
                link,
                other,
                u,
                distance,
            } => format!(
                "{which} folds arm {} through itself: links {} and {} {} at u = {u:.3} (self-clearance {distance:.4} m); {why}: choose another goal or start posture, a subtask that keeps the joints unfolded (joint_limits), or self_collision = false if the links move in parallel planes",
                p.arms[r.arm].name,
                link + 1,
                other + 1,
                if distance < 0.0 {
                    "overlap"
                } else {
                    "touch between samples"
                },
            ),
            PathFault::Limit {
                joint,
                u,
                value,
                limit,
            } => format!(
                "{which} takes joint {} of arm {} to {value:.4} rad at u = {u:.3}, beyond its joint limit {limit} rad; choose another goal or start posture, or the joint_limits subtask to keep the joint inside",
                joint + 1,
                p.arms[r.arm].name,
            ),
        };
        ScheduleError::at(r, "goal", reason)
    }
}

/// Self-collision and joint limits along `path` of arm `a`.
pub(crate) fn check(p: &Problem, a: usize, path: &Path) -> Result<(), PathFault> {
    let arm = &p.arms[a].arm;
    let n = arm.dof();
    let du = 1.0 / path.intervals() as f64;
    let levers = crate::lever_arms(arm);
    let speeds: Vec<f64> = path
        .samples()
        .map(|(_, _, dq, ..)| (0..n).map(|j| dq[j].abs() * levers[j]).sum())
        .collect();
    let limited = arm.limits().any();
    for (k, (u, q, ..)) in path.samples().enumerate() {
        if limited && let Some(v) = arm.limits().violation(q, n) {
            return Err(PathFault::Limit {
                joint: v.joint,
                u,
                value: v.value,
                limit: v.limit,
            });
        }
        if let Some(s) = arm_self(&ArmShape::new(arm, q)) {
            // the fastest link point within a sample either side, inflated for the
            // interpolant's overshoot between samples
            let local = speeds[k.saturating_sub(1)..(k + 2).min(speeds.len())]
                .iter()
                .fold(0.0_f64, |m, v| m.max(*v));
            let travel = local * crate::SPEED_SAFETY * du;
            if s.distance - travel < 0.0 {
                return Err(PathFault::SelfCollision {
                    link: s.link,
                    other: s.other,
                    u,
                    distance: s.distance,
                });
            }
        }
    }
    Ok(())
}

/// The duration-sensitivity probe of task `r`'s planned `path` (see the module doc).
pub(crate) fn check_shape(
    p: &Problem,
    r: TaskRef,
    start: &kairos_model::JVec,
    path: &Path,
) -> Result<f64, ScheduleError> {
    let arm = &p.arms[r.arm];
    let goal = p.arms[r.arm].tasks[r.task].goal;
    let probe = Path::compute_over(
        &arm.arm,
        &arm.controller,
        &arm.subtask,
        start,
        goal,
        PROBE_DURATION,
        PROBE_SAMPLES,
    );
    let (diff, u, joint) = match &probe {
        Ok(probe) => path.shape_difference(probe),
        Err(e) => {
            return Err(ScheduleError::at(
                r,
                "goal",
                format!(
                    "the path to this goal cannot be computed again as a {PROBE_DURATION} s motion (the check that its shape does not depend on the duration): {e}"
                ),
            ));
        }
    };
    if diff <= SHAPE_TOLERANCE {
        return Ok(diff);
    }
    let (sigma, at) = path.min_sigma();
    let typical = arm.arm.kinematics(start).sigma_min();
    Err(ScheduleError::at(
        r,
        "goal",
        format!(
            "the path to this goal changes shape with the motion's duration: computed again as a {PROBE_DURATION} s motion, joint {} differs by {} at u = {u:.3} (tolerance {SHAPE_TOLERANCE} rad); the smallest singular value of J along it is {sigma:.3} m at u = {at:.3} ({typical:.3} m at the start): near a singular posture round-off is amplified, so no duration can be trusted to follow it: choose another goal or start posture, or a subtask that keeps the arm away from the singular posture (manipulability)",
            joint + 1,
            if diff.is_finite() {
                format!("{diff:.3e} rad")
            } else {
                "a non-finite amount".to_owned()
            },
        ),
    ))
}

/// The sampled-coupling probe of task `r`'s planned `path` from `start`: the task executed
/// alone as the run will (the controller's rate cap, steps of `dt`, the command held over
/// each tick) at its shortest duration `min_ticks` and at twice it (a `fixed` duration: at
/// that one only), each compared with the path. A difference above [`SAMPLED_TOLERANCE`]
/// refuses the task. Durations beyond twice the shortest (the search may stretch a motion
/// further) are not probed; the certification executes what it places.
pub(crate) fn check_sampled(
    p: &Problem,
    r: TaskRef,
    start: &kairos_model::JVec,
    path: &Path,
    min_ticks: i64,
    fixed: bool,
) -> Result<(), ScheduleError> {
    let arm = &p.arms[r.arm];
    let goal = arm.tasks[r.task].goal;
    let (sigma, at) = path.min_sigma();
    let typical = arm.arm.kinematics(start).sigma_min();
    let conditioning = format!(
        "the smallest singular value of J along its path is {sigma:.3} m at u = {at:.3} ({typical:.3} m at the start)"
    );
    let advice = "choose another goal or start posture, a subtask that keeps the arm away from the singular posture, or continuous coupling";
    // a fixed duration runs at that duration only; the probe's samples are held in memory,
    // so it stops at SAMPLED_PROBE_TICKS (and within the run's tick bound)
    let factors: &[i64] = if fixed { &[1] } else { &[1, 2] };
    let mut figures = Vec::with_capacity(2);
    for &factor in factors {
        let ticks = min_ticks.max(1) * factor;
        if ticks > SAMPLED_PROBE_TICKS.min(p.max_ticks) {
            break;
        }
        let t_f = ticks as f64 * p.dt;
        let executed = Path::execute(
            &arm.arm,
            &arm.controller,
            &arm.subtask,
            start,
            goal,
            t_f,
            p.dt,
            false,
        )
        .map_err(|e| {
            ScheduleError::at(
                r,
                "goal",
                format!(
                    "the sampled execution of this motion at t_f = {t_f:.3} s fails: {e}; {conditioning}: {advice}"
                ),
            )
        })?;
        let (diff, u, joint) = path.shape_difference(&executed);
        let torque = match &arm.tau_max {
            Some(lim) => crate::torque_ratio(&executed, lim, t_f),
            None => f64::NAN,
        };
        figures.push((t_f, diff, u, joint, torque));
    }
    // NaN compares false: a non-finite departure is over the tolerance
    if figures.iter().all(|f| f.1 <= SAMPLED_TOLERANCE) {
        return Ok(());
    }
    let described: Vec<String> = figures
        .iter()
        .map(|&(t_f, d, u, j, tau)| {
            let by = if d.is_finite() {
                format!("{d:.3} rad (joint {} at u = {u:.3})", j + 1)
            } else {
                "a non-finite amount".to_owned()
            };
            let torque = if tau.is_finite() {
                format!(", {tau:.2}x its torque limit")
            } else {
                String::new()
            };
            format!("at t_f = {t_f:.3} s by {by}{torque}")
        })
        .collect();
    Err(ScheduleError::at(
        r,
        "goal",
        format!(
            "the sampled execution of this motion leaves its planned path {} (tolerance {SAMPLED_TOLERANCE} rad); {conditioning}: near a singular posture the command held over a tick is amplified; {advice}",
            described.join(" and ")
        ),
    ))
}
