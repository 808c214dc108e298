//! Clearance from static obstacles (null-space, minimised): a FIRAS-style potential
//! `Q = gain Σ_links Σ_obstacles ½ (1/d − 1/d0)²` for clearances `0 < d < d0`, zero beyond
//! the influence distance `d0`. It depends on `q` only, so the retiming property of the
//! TBG controller is intact; it moves the links, never the end-effector path.

use super::SubtaskValue;
use kairos_geometry::Obstacle;
use kairos_model::{JVec, Kinematics, Vec2};

/// Below this clearance \[m\] the potential continues linearly (finite on contact, still
/// pushing outwards).
const FLOOR: f64 = 1e-3;

/// The clearance subtask's parameters (a control objective; the geometric query result is
/// `kairos_geometry::Proximity`).
#[derive(Debug, Clone, PartialEq)]
pub struct Clearance {
    /// The obstacles the links keep away from.
    pub obstacles: Vec<Obstacle>,
    /// Weight of the potential.
    pub gain: f64,
    /// Influence distance `d0` \[m\].
    pub influence: f64,
    /// Capsule radius per link \[m\].
    pub radii: JVec,
}

impl Clearance {
    pub(super) fn eval(&self, kin: &Kinematics) -> SubtaskValue {
        let n = kin.dof();
        let pts = kin.points();
        let mut value = 0.0;
        let mut gradient = JVec::zeros();
        let d0 = self.influence;
        for i in 0..n {
            for obs in &self.obstacles {
                // beyond the influence distance for certain (1e-9 m spare for rounding): no
                // contribution, and no exact query
                if obs.capsule_lower_bound(pts[i], pts[i + 1], self.radii[i]) >= d0 + 1e-9 {
                    continue;
                }
                let (d, p, normal) = obs.capsule(pts[i], pts[i + 1], self.radii[i]);
                if d >= d0 {
                    continue;
                }
                let at = d.max(FLOOR);
                let x = 1.0 / at - 1.0 / d0;
                let dphi = -self.gain * x / (at * at);
                value += 0.5 * self.gain * x * x + dphi * (d - at);
                // ∂d/∂q_j = n · (e_z × (p − p_j)) for the joints j ≤ i that move link i.
                for (j, pj) in pts.iter().enumerate().take(i + 1) {
                    let r: Vec2 = p - pj;
                    gradient[j] += dphi * normal.dot(&Vec2::new(-r.y, r.x));
                }
            }
        }
        SubtaskValue { value, gradient }
    }
}
