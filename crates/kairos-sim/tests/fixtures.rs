//! The shared paper-arm fixture is the arm `scenarios/paper/case1.toml` describes.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use kairos_model::Vec2;
use kairos_test_support::paper;

#[test]
fn the_paper_fixture_is_case1s_arm() {
    let s = common::scenario("paper/case1.toml");
    let arm = &s.arms[0].arm;
    assert_eq!(arm.links(), &paper::LINKS[..]);
    assert_eq!(
        arm.gravity(),
        Vec2::new(paper::GRAVITY[0], paper::GRAVITY[1])
    );
    assert_eq!(arm, &paper::arm(arm.base()));
}
