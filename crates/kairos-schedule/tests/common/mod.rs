//! Shared fixtures: the crossing cell of `scenarios/cell/crossing.toml`, built by hand so
//! the scheduler is tested without the scenario parser.
#![allow(dead_code, clippy::expect_used, clippy::unwrap_used)]

use kairos_control::{Gains, Subtask, TbgController};
use kairos_model::{Arm, JVec, Link, Vec2, jvec};
use kairos_schedule::{ArmProblem, Problem, TaskProblem};

/// The three-link arm of the cell scenarios, based at `base`.
pub fn cell_arm(base: Vec2) -> Arm {
    let link = |length, mass, com, inertia| Link {
        length,
        mass,
        com,
        inertia,
        radius: 0.04,
    };
    let links = [
        link(0.8, 1.0, 0.4, 0.0533),
        link(0.6, 0.7, 0.3, 0.0210),
        link(0.4, 0.4, 0.2, 0.0053),
    ];
    Arm::new(base, &links, Vec2::new(0.0, -9.81)).expect("valid arm")
}

/// The cells' TBG controller (`p = 8`, `k1 = 0.25`, `k2 = 1`, `k3 = 1`, defaults otherwise).
pub fn controller() -> TbgController {
    TbgController {
        gains: Gains {
            k1: Vec2::new(0.25, 0.25),
            k2: Vec2::new(1.0, 1.0),
            k3: jvec(&[1.0, 1.0, 1.0]),
            alpha: 1.0,
            zeta_rate: 1.0,
        },
        p: 8.0,
        beta: 0.5,
        a_max: kairos_control::DEFAULT_A_MAX,
    }
}

/// A task to `goal` with nothing else asked.
pub fn task(goal: Vec2) -> TaskProblem {
    TaskProblem {
        goal,
        t_f: None,
        start: None,
        hold: 0.0,
        sync: None,
        after: Vec::new(),
        deadline: None,
    }
}

/// One arm of a problem.
pub fn arm(name: &str, base: Vec2, q0: JVec, tau_max: Option<JVec>, goals: &[Vec2]) -> ArmProblem {
    ArmProblem {
        name: name.into(),
        arm: cell_arm(base),
        controller: controller(),
        subtask: Subtask::None,
        q0,
        tau_max,
        tasks: goals.iter().map(|g| task(*g)).collect(),
    }
}

/// `scenarios/cell/crossing.toml`: the left arm moves into the spot the right arm leaves.
pub fn crossing(continuous: bool) -> Problem {
    Problem {
        dt: 0.001,
        continuous,
        margin: 0.05,
        obstacles: Vec::new(),
        arms: vec![
            arm(
                "left",
                Vec2::new(-0.9, 0.0),
                jvec(&[2.4, -1.2, -0.8]),
                Some(jvec(&[25.0, 8.0, 1.5])),
                &[Vec2::new(0.2, 0.9)],
            ),
            arm(
                "right",
                Vec2::new(0.9, 0.0),
                jvec(&[2.0, 0.9, 0.3]),
                Some(jvec(&[21.0, 6.2, 0.95])),
                &[Vec2::new(1.5, 0.6)],
            ),
        ],
    }
}

/// One arm alone in a cell, with the given goals.
pub fn single(goals: &[Vec2]) -> Problem {
    Problem {
        dt: 0.001,
        continuous: false,
        margin: 0.05,
        obstacles: Vec::new(),
        arms: vec![arm(
            "solo",
            Vec2::zeros(),
            jvec(&[1.2, 0.6, 0.3]),
            Some(jvec(&[25.0, 8.0, 1.5])),
            goals,
        )],
    }
}

/// FNV-1a over the bits of floats: a fingerprint that changes with any last-bit change.
pub fn fingerprint(values: impl IntoIterator<Item = f64>) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325_u64;
    for v in values {
        for b in v.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// `scenarios/cell/handover.toml`: both arms meet in the middle (one sync group), hold
/// half a second and retreat; the manipulability subtask on both.
pub fn handover(continuous: bool) -> Problem {
    let side = |name: &str, x: f64, q0: JVec, meet: f64, retreat: f64| {
        let mut a = arm(
            name,
            Vec2::new(x, 0.0),
            q0,
            Some(jvec(&[25.0, 8.0, 1.5])),
            &[Vec2::new(meet, 1.1), Vec2::new(retreat, 0.8)],
        );
        a.subtask = Subtask::Manipulability;
        a.tasks[0].sync = Some("handover".into());
        a.tasks[0].hold = 0.5;
        a
    };
    Problem {
        dt: 0.001,
        continuous,
        margin: 0.05,
        obstacles: Vec::new(),
        arms: vec![
            side("left", -1.0, jvec(&[2.0, -0.8, -0.6]), -0.12, -1.3),
            side(
                "right",
                1.0,
                jvec(&[1.141_592_653_589_793_1, 0.8, 0.6]),
                0.12,
                1.3,
            ),
        ],
    }
}
