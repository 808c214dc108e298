//! What a schedule promises: its timing rules (sync, hold, after, start), its references
//! (lower bound ≤ makespan ≤ sequential) and its predicted clearances.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{crossing, handover, single};
use kairos_model::Vec2;
use kairos_schedule::{
    CAP_FROM, SINGULARITY_FRACTION, Schedule, TORQUE_RESERVE, TaskRef, cap_limited, schedule,
};

fn check_references(s: &Schedule, dt: f64) {
    assert!(s.figures.lower_bound <= s.figures.makespan + 1e-9);
    assert!(s.figures.makespan <= s.figures.sequential_makespan + 1e-9);
    for t in s.tasks.iter().flatten() {
        assert!((t.timing.start + t.timing.t_f - t.timing.arrival).abs() < 1e-9);
        assert!(t.min_t_f <= t.timing.t_f + 1e-9);
        assert!(t.timing.arrival <= s.figures.makespan + 1e-9);
        // Whole ticks.
        for x in [t.timing.start, t.timing.t_f] {
            assert!((x / dt - (x / dt).round()).abs() < 1e-6, "{x}");
        }
    }
    let last = s
        .tasks
        .iter()
        .flatten()
        .fold(0.0_f64, |m, t| m.max(t.timing.arrival));
    assert!((last - s.figures.makespan).abs() < 1e-9);
}

#[test]
fn crossing_delays_the_left_arm_and_keeps_the_margin() {
    let p = crossing(false);
    let s = schedule(&p).expect("feasible");
    check_references(&s, p.dt);
    assert_eq!(s.tasks.len(), 2);
    assert_eq!(s.timelines.len(), 2);
    assert!(s.tasks[0][0].timing.start > 0.0, "the left arm waits");
    assert_eq!(
        s.tasks[1][0].timing.start, 0.0,
        "the right arm leaves at once"
    );
    assert!(s.figures.predicted_min_clearance >= p.margin);
    for t in s.tasks.iter().flatten() {
        assert!(t.predicted_clearance >= s.figures.predicted_min_clearance);
    }
}

#[test]
fn a_sync_group_arrives_together_and_holds_before_the_next_task() {
    let p = handover(false);
    let s = schedule(&p).expect("feasible");
    check_references(&s, p.dt);
    assert_eq!(s.tasks[0][0].timing.arrival, s.tasks[1][0].timing.arrival);
    for arm in &s.tasks {
        assert!(arm[1].timing.start >= arm[0].timing.arrival + 0.5 - 1e-9);
    }
}

#[test]
fn after_and_start_constraints_are_kept() {
    let mut p = handover(false);
    p.arms[1].tasks[1].after = vec![TaskRef { arm: 0, task: 1 }];
    p.arms[0].tasks[0].start = Some(0.3);
    let s = schedule(&p).expect("feasible");
    check_references(&s, p.dt);
    assert!(s.tasks[0][0].timing.start >= 0.3 - 1e-9);
    assert!(s.tasks[1][1].timing.start >= s.tasks[0][1].timing.arrival - 1e-9);
}

#[test]
fn one_arm_runs_its_tasks_back_to_back_at_their_minimal_durations() {
    let p = single(&[Vec2::new(0.5, 1.0), Vec2::new(0.9, 0.7)]);
    let s = schedule(&p).expect("feasible");
    check_references(&s, p.dt);
    let t = &s.tasks[0];
    assert_eq!(t[0].timing.start, 0.0);
    assert!((t[1].timing.start - t[0].timing.arrival).abs() < 1e-9);
    assert!((s.figures.makespan - s.figures.lower_bound).abs() < 1e-9);
    assert!((s.figures.makespan - s.figures.sequential_makespan).abs() < 1e-9);
    assert_eq!(s.figures.predicted_min_clearance, f64::INFINITY);
}

#[test]
fn a_fixed_duration_is_kept() {
    let mut p = single(&[Vec2::new(0.5, 1.0)]);
    p.arms[0].tasks[0].t_f = Some(1.5);
    let s = schedule(&p).expect("feasible");
    assert!((s.tasks[0][0].timing.t_f - 1.5).abs() < 1e-9);
}

#[test]
fn a_deadline_that_can_be_met_is_met() {
    let mut p = crossing(false);
    p.arms[0].tasks[0].deadline = Some(3.0);
    let s = schedule(&p).expect("feasible");
    assert!(s.tasks[0][0].timing.arrival <= 3.0 + 1e-9);
}

#[test]
fn the_rate_cap_bounds_the_shortest_motion() {
    let c = common::controller();
    let t = cap_limited(&c);
    assert!(t > 0.0 && t.is_finite());
    let fast = kairos_control::TbgController {
        a_max: 2.0 * c.a_max,
        ..c
    };
    assert!((cap_limited(&fast) - t / 2.0).abs() < 1e-12);
    const {
        assert!(CAP_FROM > 0.0 && CAP_FROM < 1.0);
        assert!(TORQUE_RESERVE > 0.0 && TORQUE_RESERVE < 1.0);
        assert!(SINGULARITY_FRACTION > 0.0);
    }
}
