//! Every refusal of the scheduler, with its field and its words: these messages reach the
//! user located in the scenario file, so they are part of the interface.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{crossing, single};
use kairos_geometry::Obstacle;
use kairos_model::{Vec2, jvec};
use kairos_schedule::{Problem, TaskRef, schedule};

fn assert_refused(p: &Problem, field: &str, reason: &str) {
    match schedule(p) {
        Ok(_) => panic!("the problem was scheduled"),
        Err(e) => {
            assert_eq!(e.field, field);
            assert_eq!(e.reason, reason);
            assert_eq!(e.to_string(), format!("{field}: {reason}"));
        }
    }
}

#[test]
fn two_tasks_of_one_arm_cannot_share_a_sync_group() {
    let mut p = single(&[Vec2::new(0.5, 1.0), Vec2::new(0.8, 0.8)]);
    p.arms[0].tasks[0].sync = Some("x".into());
    p.arms[0].tasks[1].sync = Some("x".into());
    assert_refused(
        &p,
        "arms[0].tasks[1].sync",
        "sync group \"x\" already holds task 1 of arm solo: two tasks of one arm cannot arrive at the same time",
    );
}

#[test]
fn an_after_cycle_is_refused() {
    let mut p = crossing(false);
    p.arms[0].tasks[0].after = vec![TaskRef { arm: 1, task: 0 }];
    p.arms[1].tasks[0].after = vec![TaskRef { arm: 0, task: 0 }];
    assert_refused(
        &p,
        "arms[0].tasks[0].after",
        "the after/sync constraints form a cycle: none of left/1, right/1 can go first",
    );
}

#[test]
fn a_goal_inside_an_obstacle_is_refused() {
    let mut p = single(&[Vec2::new(0.5, 1.0)]);
    p.obstacles.push(Obstacle::Circle {
        center: Vec2::new(0.5, 1.0),
        radius: 0.1,
    });
    assert_refused(
        &p,
        "arms[0].tasks[0].goal",
        "the goal lies inside obstacle 0",
    );
}

#[test]
fn a_start_posture_within_the_margin_of_an_obstacle_is_refused() {
    let mut p = single(&[Vec2::new(0.5, 1.0)]);
    let tip = p.arms[0].arm.end_effector(&p.arms[0].q0);
    p.obstacles.push(Obstacle::Circle {
        center: tip + Vec2::new(0.1, 0.0),
        radius: 0.05,
    });
    assert_refused(
        &p,
        "arms[0].q0",
        "the start posture of arm solo is -0.0037 m from obstacle 0 (link 3), closer than the margin 0.05 m",
    );
}

#[test]
fn overlapping_start_postures_are_refused() {
    let mut p = crossing(false);
    p.arms[1].q0 = p.arms[0].q0;
    p.arms[1].arm = p.arms[0].arm.clone();
    assert_refused(
        &p,
        "arms[1].q0",
        "the start postures of arms left and right overlap: clearance -0.0800 m between link 1 and link 1 (margin 0.05 m)",
    );
}

#[test]
fn a_deadline_before_the_earliest_arrival_is_refused() {
    let mut p = single(&[Vec2::new(0.5, 1.0)]);
    p.arms[0].tasks[0].deadline = Some(0.1);
    assert_refused(
        &p,
        "arms[0].tasks[0].deadline",
        "deadline 0.1 s is before the earliest possible arrival 0.959 s (torque-limited minimal durations, holds, sync and after, ignoring collisions)",
    );
}

#[test]
fn a_fixed_duration_below_the_torque_limited_minimum_is_refused() {
    let mut p = single(&[Vec2::new(0.5, 1.0)]);
    p.arms[0].tasks[0].t_f = Some(0.1);
    assert_refused(
        &p,
        "arms[0].tasks[0].t_f",
        "t_f = 0.1 s is below the torque-limited minimum, 0.9590 s",
    );
}

#[test]
fn final_postures_closer_than_the_margin_are_refused() {
    let mut p = crossing(false);
    p.arms[1].tasks[0].goal = p.arms[0].tasks[0].goal;
    assert_refused(
        &p,
        "arms[1].tasks[0].goal",
        "infeasible: the final postures of arms left and right are -0.0800 m apart (link 3 and link 3), closer than the margin 0.05 m; both hold them for ever, so no timing separates them",
    );
}

#[test]
fn a_limit_below_gravity_is_refused() {
    let mut p = single(&[Vec2::new(0.5, 1.0)]);
    p.arms[0].tau_max = Some(jvec(&[1.0, 1.0, 1.0]));
    assert_refused(
        &p,
        "arms[0].tasks[0].goal",
        "infeasible: gravity alone needs 3.151 N m at joint 1 (u = 0.000 along the path), above 90 % of its limit tau_max = 1 N m",
    );
}

#[test]
fn a_deadline_that_only_a_collision_meets_is_refused() {
    // Both at once collide (the crossing cell's story); the left arm must wait.
    let mut p = crossing(false);
    p.arms[0].tasks[0].deadline = Some(0.5 + 1.407);
    assert_refused(
        &p,
        "arms[0].tasks[0]",
        "no collision-free timing arrives by the deadline 1.907 s; the last candidate collides: arm left task 1 with arm right at t = 0.854 s",
    );
}

#[test]
fn no_task_may_arrive_after_the_longest_run_allowed() {
    // A motion that needs more ticks than the run may have.
    let mut p = single(&[Vec2::new(0.5, 1.0)]);
    p.max_ticks = 10;
    let Err(e) = schedule(&p) else {
        panic!("scheduled beyond the tick bound")
    };
    assert_eq!(e.field, "arms[0].tasks[0].goal");
    assert!(
        e.reason.starts_with("this motion needs t_f >= ")
            && e.reason
                .ends_with("longer than the longest run allowed (10 ticks)"),
        "{e}"
    );
    // A task that could move in time but cannot start before the bound.
    let mut p = single(&[Vec2::new(0.5, 1.0), Vec2::new(0.8, 0.8)]);
    p.arms[0].tasks[0].hold = 20.0;
    p.max_ticks = 20_000;
    let Err(e) = schedule(&p) else {
        panic!("scheduled beyond the tick bound")
    };
    assert_eq!(e.field, "arms[0].tasks[1]");
    assert!(
        e.reason.starts_with("cannot arrive before ")
            && e.reason.ends_with(
                "after the end of the longest run allowed (20000 ticks of dt = 0.001 s)"
            ),
        "{e}"
    );
}
