//! Collision geometry of a cell, on parry2d: every link is a capsule around the segment
//! between its joints (the model's `radius`), obstacles are circles and boxes.
//!
//! Clearances are **signed**: the distance between the surfaces, negative when two bodies
//! overlap. Capsule–capsule uses parry's closed-form segment–segment closest points minus
//! the radii (exact; ~10× cheaper than capsule GJK, see `benches/`), capsule–circle the
//! point–segment projection, capsule–box parry's distance (or, when touching, its contact
//! depth).
#![warn(missing_docs)]
#![warn(clippy::missing_errors_doc)]

mod border;
mod obstacle;
mod proximity;

pub use obstacle::Obstacle;
pub use proximity::{
    Proximity, arm_arm, arm_obstacle, arm_self, capsule_capsule, segment_segment_closest,
    self_pairs,
};

use kairos_model::{Arm, JVec, Vec2};

/// Distance from the point `p` to the segment `a b` (closed form).
pub fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let u = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * u)).norm()
}

/// The capsules of one arm in one posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmShape {
    n: usize,
    points: [Vec2; kairos_model::MAX_JOINTS + 1],
    radii: [f64; kairos_model::MAX_JOINTS],
    self_collision: bool,
}

impl ArmShape {
    /// The capsules of `arm` at posture `q`.
    pub fn new(arm: &Arm, q: &JVec) -> Self {
        let kin = arm.kinematics(q);
        let mut points = [Vec2::zeros(); kairos_model::MAX_JOINTS + 1];
        points[..=arm.dof()].copy_from_slice(kin.points());
        let mut radii = [0.0; kairos_model::MAX_JOINTS];
        for (r, l) in radii.iter_mut().zip(arm.links()) {
            *r = l.radius;
        }
        Self {
            n: arm.dof(),
            points,
            radii,
            self_collision: arm.self_collision(),
        }
    }

    /// Whether the links collide with each other ([`Arm::self_collision`]).
    pub fn self_collision(&self) -> bool {
        self.self_collision
    }

    /// Number of links.
    pub fn links(&self) -> usize {
        self.n
    }

    /// Link `i` (from 0): its segment end points and radius.
    pub fn link(&self, i: usize) -> (Vec2, Vec2, f64) {
        (self.points[i], self.points[i + 1], self.radii[i])
    }

    /// Signed clearance between the point `p` and the nearest capsule (negative inside).
    /// Against a body within a disc of radius `R` around `p`, `point_clearance(p) − R` is a
    /// lower bound of the clearance: a cheap test that skips exact queries.
    pub fn point_clearance(&self, p: Vec2) -> f64 {
        let mut best = f64::INFINITY;
        for i in 0..self.n {
            let (a, b, r) = self.link(i);
            best = best.min(point_segment_distance(p, a, b) - r);
        }
        best
    }

    /// The axis-aligned box around every capsule: `(min, max)`.
    pub fn aabb(&self) -> (Vec2, Vec2) {
        let mut lo = Vec2::repeat(f64::INFINITY);
        let mut hi = Vec2::repeat(f64::NEG_INFINITY);
        for i in 0..self.n {
            let (a, b, r) = self.link(i);
            lo = lo.inf(&(a.inf(&b) - Vec2::repeat(r)));
            hi = hi.sup(&(a.sup(&b) + Vec2::repeat(r)));
        }
        (lo, hi)
    }
}
