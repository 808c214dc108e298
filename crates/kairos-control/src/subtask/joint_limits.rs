//! Joint-limit avoidance (Liégeois): `Q = (1/2n) Σ_i ((q_i − q̄_i) / (q_max,i − q_min,i))²`,
//! minimised, which pulls every joint towards the middle of its range, the more strongly
//! the narrower the range.

use super::SubtaskValue;
use crate::ControlError;
use kairos_model::JVec;

/// Per-joint angle limits \[rad\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    lower: JVec,
    upper: JVec,
}

impl JointLimits {
    /// Limits with `lower[i] < upper[i]` for the first `n` joints.
    ///
    /// # Errors
    /// [`ControlError::Parameter`] (field `joint_limits`) when a joint's limits are not finite or
    /// its lower limit is not below its upper one.
    pub fn new(lower: &[f64], upper: &[f64]) -> Result<Self, ControlError> {
        for (&lo, &hi) in lower.iter().zip(upper) {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(ControlError::Parameter {
                    field: "joint_limits",
                    value: hi - lo,
                    reason: "every joint needs finite limits with lower < upper",
                });
            }
        }
        Ok(Self {
            lower: kairos_model::jvec(lower),
            upper: kairos_model::jvec(upper),
        })
    }

    /// Lower limits.
    pub fn lower(&self) -> &JVec {
        &self.lower
    }

    /// Upper limits.
    pub fn upper(&self) -> &JVec {
        &self.upper
    }

    pub(super) fn eval(&self, q: &JVec, n: usize) -> SubtaskValue {
        let mut value = 0.0;
        let mut gradient = JVec::zeros();
        let scale = 1.0 / n as f64;
        for i in 0..n {
            let range = self.upper[i] - self.lower[i];
            let mid = 0.5 * (self.upper[i] + self.lower[i]);
            let r = (q[i] - mid) / range;
            value += 0.5 * scale * r * r;
            gradient[i] = scale * r / range;
        }
        SubtaskValue { value, gradient }
    }
}
