//! Fixtures shared by the plant's tests and benchmark: the paper arm of
//! `kairos-test-support`, placed and under a chosen gravity.

#![allow(dead_code, clippy::expect_used)]

use kairos_model::{Arm, Vec2};
use kairos_test_support::paper;

/// The paper's arm at the origin under gravity `(0, −9.81)`.
pub fn paper_arm() -> Arm {
    paper::arm(Vec2::zeros())
}

/// The paper's links with their base at `base` under `gravity`.
pub fn arm_at(base: Vec2, gravity: Vec2) -> Arm {
    Arm::new(base, &paper::LINKS, gravity).expect("valid arm")
}
