//! Planar serial arms with revolute joints: kinematics, Jacobians, joint-space and
//! operational-space dynamics, manipulability, and the capsule geometry of the links; and
//! the timing of a task and a schedule's figures ([`TaskTiming`], [`ScheduleFigures`]), the
//! vocabulary every floor above shares.
//!
//! Conventions (EQUATIONS.md §1): joint angles `q` are relative, the absolute angle of
//! link `i` is `θ_i = q_1 + … + q_i` (radians, counter-clockwise from the world x axis);
//! lengths in metres, masses in kilograms, inertias in kg·m² about each link's centre of
//! mass, torques in N·m. The world frame has y up; gravity is a vector of the arm model.
//!
//! The hot path allocates nothing: joint-space quantities live in fixed-capacity
//! nalgebra types sized for [`MAX_JOINTS`]; only the first `n` entries are used and the
//! rest stay zero. Every evaluation is `O(n²)` (the mass-matrix factorisation is
//! `n³/6`, which for `n ≤ 8` is below the assembly cost).
#![warn(missing_docs)]
#![warn(clippy::missing_errors_doc)]

mod arm;
mod cholesky;
mod dynamics;
mod kernel;
mod kinematics;
mod limits;
mod manipulability;
mod opspace;
mod timing;
mod torque;

pub use arm::{Arm, Link, ModelError};
pub use cholesky::MassFactor;
pub use dynamics::Dynamics;
pub use kinematics::Kinematics;
pub use limits::{JointLimits, LimitViolation};
pub use manipulability::Manipulability;
pub use opspace::OpSpace;
pub use timing::{ScheduleFigures, TaskTiming};
pub use torque::TorqueError;

use nalgebra::{SMatrix, SVector, Vector2};

/// Most joints an arm may have.
pub const MAX_JOINTS: usize = 8;
/// Fewest joints an arm may have (the end effector is 2-D, so two joints are the
/// smallest arm that can reach a point; more joints make it redundant).
pub const MIN_JOINTS: usize = 2;

/// A joint-space vector (first `n` entries used, the rest zero).
pub type JVec = SVector<f64, MAX_JOINTS>;
/// A joint-space matrix (top-left `n × n` block used, the rest zero).
pub type JMat = SMatrix<f64, MAX_JOINTS, MAX_JOINTS>;
/// The end-effector Jacobian `∂x/∂q` (first `n` columns used).
pub type Jacobian = SMatrix<f64, 2, MAX_JOINTS>;
/// A `n × 2` matrix such as `M⁻¹ Jᵀ` or the dynamically consistent inverse `J̄`.
pub type JMat2 = SMatrix<f64, MAX_JOINTS, 2>;
/// A planar vector or point in the world frame \[m\].
pub type Vec2 = Vector2<f64>;

/// Builds a [`JVec`] from a slice of at most [`MAX_JOINTS`] values (the rest zero).
pub fn jvec(values: &[f64]) -> JVec {
    let mut v = JVec::zeros();
    for (dst, src) in v.iter_mut().zip(values) {
        *dst = *src;
    }
    v
}

/// Joint position and velocity of one arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState {
    /// Joint angles \[rad\].
    pub q: JVec,
    /// Joint velocities [rad/s].
    pub qd: JVec,
}

impl JointState {
    /// An arm at rest at posture `q`.
    pub fn at_rest(q: JVec) -> Self {
        Self {
            q,
            qd: JVec::zeros(),
        }
    }
}
