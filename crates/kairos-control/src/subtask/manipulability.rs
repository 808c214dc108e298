//! Manipulability `Q = √det(J Jᵀ)` with its exact gradient (kairos-model).

use super::SubtaskValue;
use kairos_model::Kinematics;

pub(super) fn eval(kin: &Kinematics) -> SubtaskValue {
    let m = kin.manipulability();
    SubtaskValue {
        value: m.value,
        gradient: m.gradient,
    }
}
