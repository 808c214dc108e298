//! Errors of the control laws.

/// Why a controller cannot produce a torque.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A parameter is outside its domain.
    #[error("{field} = {value}: {reason}")]
    Parameter {
        /// Parameter name.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// The arm is at a kinematic singularity: `J M⁻¹ Jᵀ` is not invertible, so the
    /// operational-space inertia does not exist.
    #[error("kinematic singularity at t = {t} s: the end effector has lost a direction of motion")]
    Singular {
        /// Time of the evaluation \[s\].
        t: f64,
    },
    /// The state or the computed torque is not finite.
    #[error("non-finite {what} at t = {t} s")]
    NonFinite {
        /// What was not finite.
        what: &'static str,
        /// Time of the evaluation \[s\].
        t: f64,
    },
}
