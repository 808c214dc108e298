//! Proximity queries: the closest approach between two arms and between an arm and an
//! obstacle, as a signed clearance and the links where it occurs.

use crate::border::{from_parry, to_parry};
use crate::{ArmShape, Obstacle};
use kairos_model::Vec2;
use parry2d_f64::math::Pose;
use parry2d_f64::query::details::closest_points_segment_segment_with_locations;
use parry2d_f64::shape::Segment;

/// The closest approach of two bodies: their signed clearance and where it occurs (a query
/// result; not to be confused with `kairos_control::Clearance`, the null-space subtask).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proximity {
    /// Signed clearance between the surfaces \[m\]: negative when overlapping.
    pub distance: f64,
    /// Link of the first body (from 0) where the clearance is smallest.
    pub link: usize,
    /// Link of the second arm (from 0); 0 against an obstacle, whose index is the caller's.
    pub other: usize,
}

/// Before any pair of links is compared: infinitely far.
const FAR: Proximity = Proximity {
    distance: f64::INFINITY,
    link: 0,
    other: 0,
};

/// Closest points of segments `a0 a1` and `b0 b1` (parry's closed form).
#[inline]
pub fn segment_segment_closest(a0: Vec2, a1: Vec2, b0: Vec2, b1: Vec2) -> (Vec2, Vec2) {
    let s1 = Segment::new(to_parry(a0), to_parry(a1));
    let s2 = Segment::new(to_parry(b0), to_parry(b1));
    let (l1, l2) = closest_points_segment_segment_with_locations(&Pose::IDENTITY, &s1, &s2);
    (from_parry(s1.point_at(&l1)), from_parry(s2.point_at(&l2)))
}

/// Signed clearance of two capsules: segment–segment distance minus both radii.
#[inline]
pub fn capsule_capsule(a0: Vec2, a1: Vec2, ra: f64, b0: Vec2, b1: Vec2, rb: f64) -> f64 {
    let (p, q) = segment_segment_closest(a0, a1, b0, b1);
    (p - q).norm() - ra - rb
}

/// Smallest clearance between any link of `a` and any link of `b`.
pub fn arm_arm(a: &ArmShape, b: &ArmShape) -> Proximity {
    let mut best = FAR;
    for i in 0..a.links() {
        let (a0, a1, ra) = a.link(i);
        for j in 0..b.links() {
            let (b0, b1, rb) = b.link(j);
            let d = capsule_capsule(a0, a1, ra, b0, b1, rb);
            if d < best.distance {
                best = Proximity {
                    distance: d,
                    link: i,
                    other: j,
                };
            }
        }
    }
    best
}

/// The closest approach of an arm's links to each other (`link < other`), `None` for an
/// arm without self-collision ([`ArmShape::self_collision`]).
///
/// Links `i` and `j ≥ i + 2` are two capsules. Adjacent links share their joint, where
/// their capsules always overlap (that is the hinge); they collide when the joint folds so
/// far that the far end of one link enters the other's capsule: their clearance is
/// `min(dist(B, PA), dist(A, PB)) − r_i − r_{i+1}` for link `i` from `A` to the joint `P`
/// and link `i + 1` from `P` to `B`. Folded by `φ` from straight back (`|q_{i+1}| = π − φ`),
/// that is `l sin φ − r_i − r_{i+1}` with `l` the shorter link: a joint of two 0.5 m links of
/// radius 0.04 m folds to 170.8° before they touch.
pub fn arm_self(a: &ArmShape) -> Option<Proximity> {
    if !a.self_collision() {
        return None;
    }
    let mut best = FAR;
    for p in self_pairs(a) {
        if p.distance < best.distance {
            best = p;
        }
    }
    Some(best)
}

/// Every pair of links of one arm with its clearance (as [`arm_self`] measures it, `link <
/// other`), whether or not the arm has self-collision.
pub fn self_pairs(a: &ArmShape) -> impl Iterator<Item = Proximity> + '_ {
    (0..a.links()).flat_map(move |i| {
        let (a0, a1, ra) = a.link(i);
        (i + 1..a.links()).map(move |j| {
            let (b0, b1, rb) = a.link(j);
            let distance = if j == i + 1 {
                // the far ends, against the other link's segment (the hinge is a1 = b0)
                crate::point_segment_distance(b1, a1, a0)
                    .min(crate::point_segment_distance(a0, a1, b1))
                    - ra
                    - rb
            } else {
                capsule_capsule(a0, a1, ra, b0, b1, rb)
            };
            Proximity {
                distance,
                link: i,
                other: j,
            }
        })
    })
}

/// Smallest clearance between any link of `a` and the obstacle.
pub fn arm_obstacle(a: &ArmShape, obstacle: &Obstacle) -> Proximity {
    let mut best = FAR;
    for i in 0..a.links() {
        let (a0, a1, r) = a.link(i);
        let (d, _, _) = obstacle.capsule(a0, a1, r);
        if d < best.distance {
            best = Proximity {
                distance: d,
                link: i,
                other: 0,
            };
        }
    }
    best
}
