//! Joint-angle target `Q = ½ Σ w_i (q_i* − q_i)²`.

use super::SubtaskValue;
use kairos_model::JVec;

pub(super) fn eval(q: &JVec, target: &JVec, weight: &JVec) -> SubtaskValue {
    let err = target - q;
    let value = 0.5 * err.component_mul(&err).dot(weight);
    let gradient = -weight.component_mul(&err);
    SubtaskValue { value, gradient }
}
