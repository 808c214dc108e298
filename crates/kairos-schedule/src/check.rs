//! Step 3 — clearance between two timed arms, certified between samples by conservative
//! advancement.
//!
//! At a sample `t` with clearance `d`, every link point of arm A moves no faster than
//! `v_A = max_u Σ_j |Q'_j(u)| R_j / t_f` (`R_j` the largest distance from joint `j` to a
//! point it moves), likewise `v_B`; so over `[t, t + (d − margin)/(v_A + v_B)]` the
//! clearance cannot fall below the margin. The check steps by exactly that, holds steps
//! through phases where both arms are still, and refuses (reports a conflict) where it
//! would have to step by less than [`MIN_STEP_FRACTION`] of the margin's travel time,
//! i.e. where the clearance is within 10 % of the margin. So a passed check proves the
//! clearance stays ≥ margin at every instant, not only at samples.

use crate::Timeline;
use kairos_geometry::{ArmShape, arm_arm};
use kairos_model::Arm;

/// Steps shorter than this fraction of `margin / speed` are refused.
pub const MIN_STEP_FRACTION: f64 = 0.1;
/// Longest step even when the arms are far apart \[s\] (bounds the staleness of speeds).
pub const MAX_STEP: f64 = 0.5;

/// Result of a timed pair check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairCheck {
    /// Smallest sampled clearance \[m\] and when \[s\].
    pub min_clearance: f64,
    /// Time of the smallest clearance \[s\].
    pub at: f64,
    /// First time the clearance could not be certified above the margin, if any \[s\].
    pub conflict: Option<f64>,
}

/// Checks two arms over `[from, ∞)`; stops at the first conflict when `stop_early`.
pub fn pair(
    arm_a: &Arm,
    a: &Timeline,
    arm_b: &Arm,
    b: &Timeline,
    margin: f64,
    from: f64,
    stop_early: bool,
) -> PairCheck {
    pair_with(arm_a, a, arm_b, b, margin, from, stop_early, &mut |_, _| {})
}

/// [`pair`], calling `on_sample(t, clearance)` at every sample.
#[allow(clippy::too_many_arguments)]
pub fn pair_with(
    arm_a: &Arm,
    a: &Timeline,
    arm_b: &Arm,
    b: &Timeline,
    margin: f64,
    from: f64,
    stop_early: bool,
    on_sample: &mut dyn FnMut(f64, f64),
) -> PairCheck {
    let settled = a.settled().max(b.settled());
    let mut t = from;
    let mut out = PairCheck {
        min_clearance: f64::INFINITY,
        at: from,
        conflict: None,
    };
    loop {
        let sa = ArmShape::new(arm_a, &a.posture(t));
        let sb = ArmShape::new(arm_b, &b.posture(t));
        let d = arm_arm(&sa, &sb).distance;
        on_sample(t, d);
        if d < out.min_clearance {
            out.min_clearance = d;
            out.at = t;
        }
        if t >= settled {
            if d < margin && out.conflict.is_none() {
                out.conflict = Some(t);
            }
            return out;
        }
        let horizon = t + MAX_STEP;
        let v = a.speed(t, horizon) + b.speed(t, horizon);
        let slack = d - margin;
        let step = if v == 0.0 {
            a.next_event(t).min(b.next_event(t)).min(horizon) - t
        } else if slack >= MIN_STEP_FRACTION * margin {
            (slack / v).min(MAX_STEP)
        } else {
            if out.conflict.is_none() {
                out.conflict = Some(t);
            }
            if stop_early {
                return out;
            }
            // keep scanning for the true minimum at the resolution of the margin
            (MIN_STEP_FRACTION * margin / v).min(MAX_STEP)
        };
        t = (t + step.max(1e-9)).min(settled.max(t + 1e-9));
    }
}
