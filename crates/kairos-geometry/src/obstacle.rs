//! Static obstacles.

use crate::border::{from_parry, to_parry};
use kairos_model::Vec2;
use parry2d_f64::math::Pose;
use parry2d_f64::query::{self, PointQuery};
use parry2d_f64::shape::{Cuboid, Segment};

/// A static obstacle in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Obstacle {
    /// A disc.
    Circle {
        /// Centre \[m\].
        center: Vec2,
        /// Radius \[m\].
        radius: f64,
    },
    /// A rectangle.
    Box {
        /// Centre \[m\].
        center: Vec2,
        /// Half side lengths along its own axes \[m\].
        half_extents: Vec2,
        /// Rotation of its axes from the world x axis \[rad\].
        angle: f64,
    },
}

impl Obstacle {
    fn pose(&self) -> Pose {
        match self {
            Obstacle::Circle { center, .. } => Pose::from_translation(to_parry(*center)),
            Obstacle::Box { center, angle, .. } => Pose::new(to_parry(*center), *angle),
        }
    }

    /// Signed distance from a point to the obstacle's surface (negative inside) \[m\].
    pub fn point_distance(&self, p: Vec2) -> f64 {
        match self {
            Obstacle::Circle { center, radius } => (p - center).norm() - radius,
            Obstacle::Box { half_extents, .. } => {
                let local = self.pose().inverse_transform_point(to_parry(p));
                let cuboid = Cuboid::new(to_parry(*half_extents));
                let proj = cuboid.project_local_point(local, false);
                let d = (from_parry(proj.point) - from_parry(local)).norm();
                if proj.is_inside { -d } else { d }
            }
        }
    }

    /// Signed clearance between a capsule (segment `a b`, radius `r`) and the obstacle,
    /// with the closest point on the segment and the unit direction from the obstacle
    /// towards it (the direction in which moving the point increases the clearance).
    pub fn capsule(&self, a: Vec2, b: Vec2, r: f64) -> (f64, Vec2, Vec2) {
        let seg = Segment::new(to_parry(a), to_parry(b));
        match self {
            Obstacle::Circle { center, radius } => {
                let proj = seg.project_local_point(to_parry(*center), true);
                let on_seg = from_parry(proj.point);
                let diff = on_seg - center;
                let dist = diff.norm();
                let normal = if dist > 0.0 {
                    diff / dist
                } else {
                    perpendicular(b - a)
                };
                (dist - radius - r, on_seg, normal)
            }
            Obstacle::Box { half_extents, .. } => {
                let cuboid = Cuboid::new(to_parry(*half_extents));
                let pose = self.pose();
                let id = Pose::IDENTITY;
                match query::closest_points(&id, &seg, &pose, &cuboid, f64::MAX) {
                    Ok(query::ClosestPoints::WithinMargin(p1, p2)) => {
                        let (p1, p2) = (from_parry(p1), from_parry(p2));
                        let diff = p1 - p2;
                        let dist = diff.norm();
                        if dist > 0.0 {
                            return (dist - r, p1, diff / dist);
                        }
                        self.penetrating(&seg, &pose, &cuboid, r, a, b)
                    }
                    _ => self.penetrating(&seg, &pose, &cuboid, r, a, b),
                }
            }
        }
    }

    fn penetrating(
        &self,
        seg: &Segment,
        pose: &Pose,
        cuboid: &Cuboid,
        r: f64,
        a: Vec2,
        b: Vec2,
    ) -> (f64, Vec2, Vec2) {
        match query::contact(&Pose::IDENTITY, seg, pose, cuboid, 0.0) {
            Ok(Some(c)) => {
                let n = -from_parry(c.normal1);
                (c.dist - r, from_parry(c.point1), n)
            }
            _ => (-r, 0.5 * (a + b), perpendicular(b - a)),
        }
    }

    /// A lower bound of [`Self::capsule`]'s clearance, from the obstacle's bounding disc:
    /// cheap (no exact query), exact for a disc.
    pub fn capsule_lower_bound(&self, a: Vec2, b: Vec2, r: f64) -> f64 {
        let (centre, radius) = self.bounding_circle();
        crate::point_segment_distance(centre, a, b) - radius - r
    }

    /// Ball-shaped bound `(centre, radius)` of the obstacle, for quick rejection.
    pub fn bounding_circle(&self) -> (Vec2, f64) {
        match self {
            Obstacle::Circle { center, radius } => (*center, *radius),
            Obstacle::Box {
                center,
                half_extents,
                ..
            } => (*center, half_extents.norm()),
        }
    }
}

fn perpendicular(v: Vec2) -> Vec2 {
    let n = Vec2::new(-v.y, v.x);
    let len = n.norm();
    if len > 0.0 {
        n / len
    } else {
        Vec2::new(0.0, 1.0)
    }
}
