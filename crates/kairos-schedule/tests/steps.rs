//! The scheduler's steps one by one: the normalised path (step 1), the torque-limited
//! minimal duration (step 2), timelines and the certified pair check (step 3).
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{crossing, first_path};
use kairos_model::{JVec, JointState, jvec};
use kairos_schedule::{
    Motion, PATH_SAMPLES, Path, SPEED_SAFETY, Timeline, check, lever_arms, min_duration,
    torque_ratio,
};
use std::sync::Arc;

fn left_path() -> (kairos_schedule::ArmProblem, Path) {
    let arm = crossing(false).arms.remove(0);
    let path = first_path(&arm);
    (arm, path)
}

#[test]
fn the_path_starts_at_rest_and_arrives_at_the_goal() {
    let (arm, path) = left_path();
    assert_eq!(path.intervals(), PATH_SAMPLES);
    assert_eq!(path.dof(), 3);
    assert_eq!(path.start(), arm.q0);
    let (_, _, dq0, ..) = path.samples().next().unwrap();
    assert_eq!(*dq0, JVec::zeros());
    let reached = arm.arm.end_effector(&path.end());
    assert!(
        (reached - arm.tasks[0].goal).norm() < 1e-3,
        "arrived at {reached:?}"
    );
    assert!(path.min_manipulability() > 0.0);
}

#[test]
fn the_path_interpolates_through_its_samples() {
    let (_, path) = left_path();
    for (u, q, ..) in path.samples().step_by(97) {
        let d = (path.posture(u) - q).norm();
        assert!(d < 1e-12, "u = {u}: {d}");
    }
    assert_eq!(path.posture(-1.0), path.start());
    assert_eq!(path.posture(2.0), path.end());
}

#[test]
fn torque_splits_into_inertial_over_t_f_squared_plus_gravity() {
    let (_, path) = left_path();
    for (k, (_, _, _, a, g)) in path.samples().enumerate().step_by(250) {
        for t_f in [0.5, 2.0] {
            assert_eq!(path.torque(k, t_f), a / (t_f * t_f) + g);
        }
    }
}

#[test]
fn point_speed_bounds_every_sampled_link_point_speed() {
    let (arm, path) = left_path();
    let levers = lever_arms(&arm.arm);
    assert_eq!(levers[2], 0.4);
    assert!((levers[0] - 1.8).abs() < 1e-12);
    for (_, _, dq, ..) in path.samples() {
        let v: f64 = (0..3).map(|j| dq[j].abs() * levers[j]).sum();
        assert!(v * SPEED_SAFETY <= path.point_speed() + 1e-12);
    }
}

#[test]
fn an_executed_path_of_a_still_arm_does_not_move() {
    let (arm, _) = left_path();
    let still = JointState::at_rest(arm.q0);
    let gravity = arm.arm.dynamics(&arm.q0, &JVec::zeros()).gravity;
    let path = Path::from_execution(&arm.arm, &[still; 11], &[gravity; 11], 1.0);
    assert_eq!(path.intervals(), 10);
    assert_eq!(path.point_speed(), 0.0);
    assert_eq!(path.end(), arm.q0);
    assert_eq!(path.torque(5, 3.0), gravity);
}

#[test]
fn the_minimal_duration_puts_a_torque_exactly_at_its_limit() {
    let (arm, path) = left_path();
    let lim = arm.tau_max.unwrap();
    let t = min_duration(&path, &lim).expect("feasible");
    assert!(t > 0.0);
    assert!((torque_ratio(&path, &lim, t) - 1.0).abs() < 1e-9);
    assert!(torque_ratio(&path, &lim, 1.1 * t) < 1.0);
    assert!(torque_ratio(&path, &lim, 0.9 * t) > 1.0);
}

#[test]
fn a_limit_below_gravity_has_no_duration() {
    let (_, path) = left_path();
    let e = min_duration(&path, &jvec(&[0.5, 8.0, 1.5])).unwrap_err();
    assert_eq!(e.joint, 1);
    assert_eq!(e.u, 0.0);
    assert_eq!(e.limit, 0.5);
    assert!(e.gravity.abs() >= 0.5);
}

#[test]
fn a_timeline_waits_moves_and_holds() {
    let (arm, path) = left_path();
    let path = Arc::new(path);
    let mut tl = Timeline::new(arm.q0);
    assert_eq!(tl.settled(), 0.0);
    tl.push(Motion {
        start: 1.0,
        t_f: 2.0,
        path: path.clone(),
        warp: None,
    });
    assert_eq!(tl.motions().len(), 1);
    assert_eq!(tl.motions()[0].arrival(), 3.0);
    assert_eq!(tl.settled(), 3.0);
    assert_eq!(tl.posture(0.5), arm.q0);
    assert_eq!(tl.posture(2.0), path.posture(0.5));
    assert_eq!(tl.posture(10.0), path.end());
    assert_eq!(tl.speed(0.0, 0.9), 0.0);
    assert_eq!(tl.speed(0.0, 1.5), path.point_speed() / 2.0);
    assert_eq!(tl.next_event(0.0), 1.0);
    assert_eq!(tl.next_event(1.0), 3.0);
    assert_eq!(tl.next_event(3.0), f64::INFINITY);
}

#[test]
fn the_pair_check_certifies_far_arms_and_refuses_overlapping_ones() {
    let p = crossing(false);
    let (a, b) = (&p.arms[0], &p.arms[1]);
    let (la, lb) = (Timeline::new(a.q0), Timeline::new(b.q0));
    let res = check::pair(&a.arm, &la, &b.arm, &lb, p.margin, 0.0, true);
    assert_eq!(res.conflict, None);
    assert!(res.min_clearance > p.margin);
    // The same arm twice, in the same posture: overlapping from the start.
    let res = check::pair(&a.arm, &la, &a.arm, &la, p.margin, 0.0, true);
    assert_eq!(res.conflict, Some(0.0));
    assert!(res.min_clearance < 0.0);
}

#[test]
fn the_pair_check_reports_every_sample() {
    let p = crossing(false);
    let (a, b) = (&p.arms[0], &p.arms[1]);
    let (_, path) = left_path();
    let mut la = Timeline::new(a.q0);
    la.push(Motion {
        start: 0.0,
        t_f: 2.0,
        path: Arc::new(path),
        warp: None,
    });
    let lb = Timeline::new(b.q0);
    let mut samples = Vec::new();
    let res = check::pair_with(
        &a.arm,
        &la,
        &b.arm,
        &lb,
        p.margin,
        0.0,
        false,
        &mut |t, d| samples.push((t, d)),
    );
    assert!(samples.len() > 1);
    assert!(samples.windows(2).all(|w| w[0].0 < w[1].0));
    let min = samples.iter().fold(f64::INFINITY, |m, s| m.min(s.1));
    assert_eq!(res.min_clearance, min);
    assert!(samples.iter().any(|s| s.0 == res.at && s.1 == min));
    assert!(samples.last().unwrap().0 >= la.settled());
}
