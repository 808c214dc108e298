//! Signed clearances against brute-force sampling of the surfaces.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use kairos_geometry::{Obstacle, capsule_capsule};
use kairos_model::Vec2;
use kairos_test_support::rng::Rng;

/// Random points of the square [-2, 2]² from the shared fixed-seed generator.
trait Points {
    fn point(&mut self) -> Vec2;
}

impl Points for Rng {
    fn point(&mut self) -> Vec2 {
        Vec2::new(4.0 * self.uniform() - 2.0, 4.0 * self.uniform() - 2.0)
    }
}

/// Distance between segments by dense sampling of both (upper bound on the true one,
/// within `len / n` of it).
fn sampled_segments(a0: Vec2, a1: Vec2, b0: Vec2, b1: Vec2, n: usize) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..=n {
        let p = a0 + (a1 - a0) * (i as f64 / n as f64);
        // exact point–segment distance for the other one
        let d = b1 - b0;
        let t = ((p - b0).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
        best = best.min((p - (b0 + d * t)).norm());
    }
    best
}

#[test]
fn capsule_capsule_matches_sampling() {
    let mut rng = Rng(1);
    for _ in 0..500 {
        let (a0, a1, b0, b1) = (rng.point(), rng.point(), rng.point(), rng.point());
        let (ra, rb) = (0.05, 0.08);
        let d = capsule_capsule(a0, a1, ra, b0, b1, rb);
        let sampled = sampled_segments(a0, a1, b0, b1, 4000)
            .min(sampled_segments(b0, b1, a0, a1, 4000))
            - ra
            - rb;
        // sampling overestimates by at most the sample spacing (≤ 5.7 m / 4000)
        assert!(
            d <= sampled + 1e-12 && d >= sampled - 2e-3,
            "{d} vs {sampled}"
        );
    }
}

#[test]
fn circle_and_box_clearances_match_sampling() {
    let mut rng = Rng(2);
    for _ in 0..300 {
        let (a, b) = (rng.point(), rng.point());
        let r = 0.05;
        let center = rng.point();
        let circle = Obstacle::Circle {
            center,
            radius: 0.3,
        };
        let (d, p, n) = circle.capsule(a, b, r);
        let seg = sampled_segments(a, b, center, center + Vec2::new(1e-12, 0.0), 20000);
        assert!(
            (d - (seg - 0.3 - r)).abs() < 1e-3,
            "circle: {d} vs {}",
            seg - 0.3 - r
        );
        if d > 0.0 {
            // the reported point is on the segment and the normal points away from the obstacle
            assert!((circle.point_distance(p) - (d + r)).abs() < 1e-9);
            assert!((n.norm() - 1.0).abs() < 1e-12);
        }
        let bx = Obstacle::Box {
            center,
            half_extents: Vec2::new(0.4, 0.2),
            angle: 0.7,
        };
        let (d, _, _) = bx.capsule(a, b, r);
        // the cheap bound the clearance subtask skips far obstacles with
        assert!(bx.capsule_lower_bound(a, b, r) <= d + 1e-12);
        let mut sampled = f64::INFINITY;
        for i in 0..=4000 {
            let q = a + (b - a) * (i as f64 / 4000.0);
            sampled = sampled.min(bx.point_distance(q));
        }
        if sampled > 0.0 {
            assert!(
                d <= sampled - r + 1e-9 && d >= sampled - r - 2e-3,
                "box: {d} vs {}",
                sampled - r
            );
        } else {
            assert!(d < 0.0, "overlapping box reported {d}");
        }
    }
}

#[test]
fn overlapping_bodies_have_negative_clearance() {
    let d = capsule_capsule(
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        0.05,
        Vec2::new(0.5, 0.06),
        Vec2::new(0.5, 1.0),
        0.05,
    );
    assert!((d - (0.06 - 0.1)).abs() < 1e-12);
    let circle = Obstacle::Circle {
        center: Vec2::new(0.5, 0.0),
        radius: 0.2,
    };
    assert!(
        circle
            .capsule(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), 0.05)
            .0
            < 0.0
    );
    assert!(circle.point_distance(Vec2::new(0.5, 0.1)) < 0.0);
}

/// `Proximity` names the links of the closest approach, from 0.
#[test]
fn proximity_names_the_closest_links() {
    use kairos_geometry::{ArmShape, Proximity, arm_arm, arm_obstacle};
    use kairos_model::{Arm, Link};
    let link = |length| Link {
        length,
        mass: 1.0,
        com: 0.5 * length,
        inertia: 0.01,
        radius: 0.05,
    };
    let links = [link(1.0), link(1.0)];
    let g = Vec2::new(0.0, -9.81);
    // Two arms pointing up, bases 0.5 m apart.
    let a = Arm::new(Vec2::zeros(), &links, g).expect("arm");
    let b = Arm::new(Vec2::new(0.5, 0.0), &links, g).expect("arm");
    let up = kairos_model::jvec(&[std::f64::consts::FRAC_PI_2, 0.0]);
    // Tilt arm b's second link towards arm a: its tip comes closest to a's second link.
    let folded = kairos_model::jvec(&[std::f64::consts::FRAC_PI_2, 0.3]);
    let p: Proximity = arm_arm(&ArmShape::new(&a, &up), &ArmShape::new(&b, &folded));
    assert_eq!((p.link, p.other), (1, 1));
    assert!(p.distance < 0.4);
    let circle = Obstacle::Circle {
        center: Vec2::new(0.0, 2.3),
        radius: 0.1,
    };
    let p = arm_obstacle(&ArmShape::new(&a, &up), &circle);
    assert_eq!((p.link, p.other), (1, 0));
    assert!((p.distance - 0.15).abs() < 1e-12);
}

#[test]
fn a_points_clearance_less_the_bounding_disc_never_exceeds_the_obstacles() {
    use kairos_geometry::{ArmShape, arm_obstacle};
    use kairos_model::{Arm, Link};
    let link = |length| Link {
        length,
        mass: 1.0,
        com: 0.5 * length,
        inertia: 0.01,
        radius: 0.04,
    };
    let arm = Arm::new(
        Vec2::zeros(),
        &[link(0.8), link(0.6), link(0.4)],
        Vec2::new(0.0, -9.81),
    )
    .expect("arm");
    let mut rng = Rng(7);
    for _ in 0..2000 {
        let q = kairos_model::jvec(&[
            6.3 * rng.uniform(),
            6.3 * rng.uniform() - 3.15,
            6.3 * rng.uniform() - 3.15,
        ]);
        let shape = ArmShape::new(&arm, &q);
        let obstacle = Obstacle::Box {
            center: rng.point(),
            half_extents: Vec2::new(0.05 + 0.3 * rng.uniform(), 0.05 + 0.3 * rng.uniform()),
            angle: 3.0 * rng.uniform(),
        };
        let (centre, radius) = obstacle.bounding_circle();
        let bound = shape.point_clearance(centre) - radius;
        let exact = arm_obstacle(&shape, &obstacle).distance;
        assert!(bound <= exact + 1e-12, "bound {bound} > clearance {exact}");
        // against a disc, the bound is the clearance itself
        let disc = Obstacle::Circle {
            center: centre,
            radius,
        };
        let exact = arm_obstacle(&shape, &disc).distance;
        assert!((bound - exact).abs() < 1e-12, "{bound} vs {exact}");
    }
}

/// A 3-link arm of the shipped cells (0.8, 0.6, 0.4 m, radius 4 cm) with self-collision.
fn wrist_arm() -> kairos_model::Arm {
    let link = |length: f64| kairos_model::Link {
        length,
        mass: 1.0,
        com: length / 2.0,
        inertia: 0.01,
        radius: 0.04,
    };
    kairos_model::Arm::new(
        Vec2::zeros(),
        &[link(0.8), link(0.6), link(0.4)],
        Vec2::new(0.0, -9.81),
    )
    .unwrap()
    .with_self_collision(true)
}

#[test]
fn an_adjacent_joint_folds_until_the_shorter_link_s_end_meets_the_other_capsule() {
    // Folded by φ from straight back, the 0.4 m link's far end lies 0.4 sin φ from link 2's
    // axis: the links touch at sin φ = 0.08 / 0.4, |q3| = π − asin(0.2) = 168.46°.
    let arm = wrist_arm();
    let limit = std::f64::consts::PI - (0.08_f64 / 0.4).asin();
    for (q3, sign) in [
        (limit - 1e-3, 1.0),
        (limit + 1e-3, -1.0),
        (-limit - 1e-3, -1.0),
    ] {
        let shape = kairos_geometry::ArmShape::new(&arm, &kairos_model::jvec(&[1.0, 0.4, q3]));
        let p = kairos_geometry::arm_self(&shape).unwrap();
        assert_eq!((p.link, p.other), (1, 2), "{q3}");
        assert!(p.distance * sign > 0.0, "q3 = {q3}: {}", p.distance);
        // the closed form of the doc comment
        let phi = std::f64::consts::PI - q3.abs();
        assert!(
            (p.distance - (0.4 * phi.sin() - 0.08)).abs() < 1e-12,
            "{}",
            p.distance
        );
    }
    // fully folded: the whole 8 cm
    let shape = kairos_geometry::ArmShape::new(
        &arm,
        &kairos_model::jvec(&[1.0, 0.4, std::f64::consts::PI]),
    );
    let p = kairos_geometry::arm_self(&shape).unwrap();
    assert!((p.distance + 0.08).abs() < 1e-12, "{}", p.distance);
}

#[test]
fn links_two_apart_collide_as_capsules_and_an_arm_of_parallel_planes_never() {
    // Link 2 folded back 150° brings link 3 back across link 1.
    let arm = wrist_arm();
    let q = kairos_model::jvec(&[0.0, 2.6, 2.6]);
    let shape = kairos_geometry::ArmShape::new(&arm, &q);
    let p = kairos_geometry::arm_self(&shape).unwrap();
    let (a0, a1, ra) = shape.link(0);
    let (b0, b1, rb) = shape.link(2);
    let far = capsule_capsule(a0, a1, ra, b0, b1, rb);
    assert!(far < 0.0, "links 1 and 3 cross: {far}");
    assert!(p.distance <= far + 1e-15);
    let straight = kairos_geometry::ArmShape::new(&arm, &kairos_model::jvec(&[0.5, 0.2, 0.2]));
    assert!(kairos_geometry::arm_self(&straight).unwrap().distance > 0.3);
    let planes = kairos_geometry::ArmShape::new(&arm.clone().with_self_collision(false), &q);
    assert!(kairos_geometry::arm_self(&planes).is_none());
}
