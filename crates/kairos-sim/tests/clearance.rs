//! The clearance subtask on the paper arm beside an obstacle: it pushes the links away
//! without moving the end effector's path, and its gradient is the finite differences'.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::parse;
use kairos_scenario::{Coupling, Scenario};
use std::path::Path;

fn clearance_case(subtask: &str) -> (kairos_sim::trace::Trace, Scenario) {
    let text = std::fs::read_to_string(kairos_test_support::scenario_path("paper/case1.toml"))
        .unwrap()
        .replace("subtask = { kind = \"none\" }", subtask)
        .replace(
            "[[arms]]",
            "[[obstacles]]\nshape = \"circle\"\ncenter = [-1.0, -0.55]\nradius = 0.1\n\n[[arms]]",
        );
    let mut s = parse(Path::new("clearance.toml"), &text).unwrap();
    s.coupling = Coupling::Continuous;
    let (_, trace) = common::run_as_written(&s);
    (trace, s)
}

#[test]
fn clearance_subtask_pushes_links_away_without_moving_the_end_effector_path() {
    let (plain, s) = clearance_case("subtask = { kind = \"none\" }");
    let (pushed, _) =
        clearance_case("subtask = { kind = \"clearance\", gain = 0.05, influence = 0.5 }");
    let obstacle = s.obstacles[0];
    let arm = &s.arms[0].arm;
    let min_clear = |t: &kairos_sim::trace::Trace| {
        t.arms[0]
            .samples
            .iter()
            .map(|x| {
                kairos_geometry::arm_obstacle(
                    &kairos_geometry::ArmShape::new(arm, &x.state.q),
                    &obstacle,
                )
                .distance
            })
            .fold(f64::INFINITY, f64::min)
    };
    let (c0, c1) = (min_clear(&plain), min_clear(&pushed));
    eprintln!("link clearance to the obstacle: none {c0:.4} m, clearance subtask {c1:.4} m");
    assert!(
        c1 > c0 + 0.01,
        "the subtask did not push the links away: {c0} → {c1}"
    );
    let worst = plain.arms[0]
        .samples
        .iter()
        .zip(&pushed.arms[0].samples)
        .map(|(a, b)| (a.x - b.x).norm())
        .fold(0.0_f64, f64::max);
    assert!(worst < 1e-8, "end-effector paths differ by {worst} m");
}

#[test]
fn clearance_gradient_equals_finite_differences() {
    let (_, s) = clearance_case("subtask = { kind = \"clearance\", gain = 0.05, influence = 0.5 }");
    let spec = &s.arms[0];
    let mut q = spec.q0;
    for step in 0..20 {
        q[0] += 0.01 * step as f64;
        q[1] -= 0.005 * step as f64;
        let v = spec.subtask.eval(&q, &spec.arm.kinematics(&q));
        let h = 1e-6;
        for j in 0..3 {
            let (mut qp, mut qm) = (q, q);
            qp[j] += h;
            qm[j] -= h;
            let fd = (spec.subtask.eval(&qp, &spec.arm.kinematics(&qp)).value
                - spec.subtask.eval(&qm, &spec.arm.kinematics(&qm)).value)
                / (2.0 * h);
            assert!(
                (fd - v.gradient[j]).abs() < 1e-5 * (1.0 + fd.abs()),
                "joint {j}: {fd} vs {}",
                v.gradient[j]
            );
        }
    }
}
