//! Shared fixtures: the crossing cell of `scenarios/cell/crossing.toml`, built by hand so
//! the scheduler is tested without the scenario parser.
#![allow(dead_code, clippy::expect_used, clippy::unwrap_used)]

use kairos_control::{Gains, Subtask, TbgController};
use kairos_model::{Arm, JVec, Link, Vec2, jvec};
use kairos_schedule::{ArmProblem, Path, Problem, TaskProblem};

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

/// A cell of the given arms at the cells' `dt = 1 ms` and margin 5 cm, without obstacles.
pub fn cell(continuous: bool, arms: Vec<ArmProblem>) -> Problem {
    Problem {
        dt: 0.001,
        continuous,
        margin: 0.05,
        obstacles: Vec::new(),
        arms,
        max_ticks: 1_000_000,
    }
}

/// The path of an arm's first task from its start posture.
pub fn first_path(arm: &ArmProblem) -> Path {
    Path::compute(
        &arm.arm,
        &arm.controller,
        &arm.subtask,
        &arm.q0,
        arm.tasks[0].goal,
    )
    .expect("path")
}

/// A path's fingerprint line: every sample's bits, its speed bound and manipulability.
pub fn describe_path(path: &Path) -> String {
    let samples = path
        .samples()
        .flat_map(|(u, q, dq, inertial, g)| {
            let mut v = vec![u];
            v.extend(q.iter().chain(dq).chain(inertial).chain(g));
            v
        })
        .collect::<Vec<_>>();
    format!(
        "{} intervals, samples {:016x}, point speed {:016x}, manipulability {:016x}",
        path.intervals(),
        fingerprint(samples),
        path.point_speed().to_bits(),
        path.min_manipulability().to_bits()
    )
}

/// `scenarios/cell/crossing.toml`: the left arm moves into the spot the right arm leaves.
pub fn crossing(continuous: bool) -> Problem {
    cell(
        continuous,
        vec![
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
    )
}

/// One arm alone in a cell, with the given goals.
pub fn single(goals: &[Vec2]) -> Problem {
    cell(
        false,
        vec![arm(
            "solo",
            Vec2::zeros(),
            jvec(&[1.2, 0.6, 0.3]),
            Some(jvec(&[25.0, 8.0, 1.5])),
            goals,
        )],
    )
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
    cell(
        continuous,
        vec![
            side("left", -1.0, jvec(&[2.0, -0.8, -0.6]), -0.12, -1.3),
            side(
                "right",
                1.0,
                jvec(&[1.141_592_653_589_793_1, 0.8, 0.6]),
                0.12,
                1.3,
            ),
        ],
    )
}
