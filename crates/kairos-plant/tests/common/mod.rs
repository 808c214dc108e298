//! Fixtures shared by the plant's tests and benchmark.

#![allow(dead_code, clippy::expect_used)]

use kairos_model::{Arm, Link, Vec2};

/// The paper's three links: lengths (1.0, 1.5, 0.5) m, masses (0.8, 1.2, 0.4) kg.
pub const PAPER_LINKS: [Link; 3] = [
    Link {
        length: 1.0,
        mass: 0.8,
        com: 0.4,
        inertia: 0.06666,
        radius: 0.05,
    },
    Link {
        length: 1.5,
        mass: 1.2,
        com: 0.6,
        inertia: 0.225,
        radius: 0.05,
    },
    Link {
        length: 0.5,
        mass: 0.4,
        com: 0.25,
        inertia: 0.00833,
        radius: 0.05,
    },
];

/// The paper's arm at the origin under gravity `(0, −9.81)`.
pub fn paper_arm() -> Arm {
    arm_at(Vec2::zeros(), Vec2::new(0.0, -9.81))
}

/// The paper's links with their base at `base` under `gravity`.
pub fn arm_at(base: Vec2, gravity: Vec2) -> Arm {
    Arm::new(base, &PAPER_LINKS, gravity).expect("valid arm")
}
