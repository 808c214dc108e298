//! The paper's simulation reproduced (EQUATIONS.md §5–6), in both couplings.
//!
//! Tolerances: RK4 at dt = 1 ms on this smooth closed loop has a local error of order
//! dt⁵·|q⁽⁵⁾| ≈ 1e-15 rad per step once past the start (where the ȧ/a ~ 1/t singularity
//! makes it second order), so paths that are equal in exact arithmetic agree to ≈ 1e-10;
//! errors that the method drives to zero at t_f are bounded by round-off amplified by the
//! capped rate a_max = 200 /s (≈ a·1e-16 for velocities).

#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{run, scenario};
use kairos_control::Subtask;
use kairos_model::{Vec2, jvec};
use kairos_scenario::Coupling;
use kairos_sim::trace::Trace;

fn cases(coupling: Coupling) -> Vec<(kairos_sim::metrics::Summary, Trace)> {
    (1..=3)
        .map(|k| run(scenario(&format!("paper/case{k}.toml")), coupling))
        .collect()
}

fn sample_at(trace: &Trace, t: f64) -> &kairos_sim::trace::Sample {
    let s = &trace.arms[0].samples;
    let k = (t / trace.dt).round() as usize;
    &s[k]
}

#[test]
fn continuous_coupling_arrives_exactly_and_stops() {
    for (summary, _) in cases(Coupling::Continuous) {
        let task = &summary.arms[0].tasks[0];
        assert!(
            task.arrival_error <= 1e-9,
            "{}: arrival error {}",
            summary.scenario,
            task.arrival_error
        );
        assert!(
            task.max_joint_speed_after <= 1e-8,
            "{}: |q̇| after t_f = {}",
            summary.scenario,
            task.max_joint_speed_after
        );
    }
}

#[test]
fn continuous_end_effector_paths_of_the_three_cases_coincide() {
    let runs = cases(Coupling::Continuous);
    let reference = &runs[0].1.arms[0].samples;
    for (_, trace) in &runs[1..] {
        let worst = trace.arms[0]
            .samples
            .iter()
            .zip(reference)
            .map(|(a, b)| (a.x - b.x).norm())
            .fold(0.0_f64, f64::max);
        assert!(
            worst <= 1e-8,
            "{}: end-effector paths differ by {worst} m",
            trace.scenario
        );
    }
}

#[test]
fn continuous_end_effector_path_is_a_straight_line() {
    // Isotropic K1, K2 and a start at rest: x'' = −K2⁻¹(K1 e + x') keeps e on one ray.
    for (_, trace) in cases(Coupling::Continuous) {
        let samples = &trace.arms[0].samples;
        let x0 = samples[0].x;
        let goal = Vec2::new(0.0, 1.5);
        let dir = (goal - x0).normalize();
        let off = samples
            .iter()
            .map(|s| {
                let r = s.x - x0;
                (r - dir * r.dot(&dir)).norm()
            })
            .fold(0.0_f64, f64::max);
        assert!(
            off <= 1e-9,
            "{}: path leaves the line by {off} m",
            trace.scenario
        );
        // …and never overshoots the goal (critically damped in virtual time).
        let along = samples
            .iter()
            .map(|s| (s.x - x0).dot(&dir))
            .fold(0.0_f64, f64::max);
        assert!(along <= (goal - x0).norm() + 1e-9);
    }
}

#[test]
fn subtasks_move_their_objective_the_right_way() {
    let runs = cases(Coupling::Continuous);
    let spec = scenario("paper/case1.toml").arms.remove(0);
    let t_f = 5.0;
    let q_case = |k: usize| sample_at(&runs[k].1, t_f).state.q;
    let q2 = |q: &kairos_model::JVec| {
        let target = jvec(&[5.0 * std::f64::consts::PI / 6.0]);
        let sub = Subtask::JointTarget {
            target,
            weight: jvec(&[1.0]),
        };
        sub.eval(q, &spec.arm.kinematics(q)).value
    };
    let q3 = |q: &kairos_model::JVec| spec.arm.kinematics(q).manipulability().value;
    let (q1_final, q2_final, q3_final) = (q_case(0), q_case(1), q_case(2));
    assert!(
        q2(&q2_final) < q2(&q1_final),
        "case 2 did not lower Q2: {} vs {}",
        q2(&q2_final),
        q2(&q1_final)
    );
    assert!(
        q3(&q3_final) > q3(&q1_final),
        "case 3 did not raise Q3: {} vs {}",
        q3(&q3_final),
        q3(&q1_final)
    );
    // The summary reports the same objective at the start and at t_f.
    let task = &runs[1].0.arms[0].tasks[0];
    assert!((task.subtask_end - q2(&q2_final)).abs() < 1e-12);
    assert!(task.subtask_end < task.subtask_start);
}

#[test]
fn sampled_coupling_arrives_exactly_and_stops() {
    for (summary, _) in cases(Coupling::Sampled) {
        let task = &summary.arms[0].tasks[0];
        assert!(
            task.arrival_error <= 1e-9,
            "{}: arrival error {}",
            summary.scenario,
            task.arrival_error
        );
        assert!(
            task.max_joint_speed_after <= 1e-8,
            "{}: |q̇| after t_f = {}",
            summary.scenario,
            task.max_joint_speed_after
        );
        let within = task.time_within_1mm.expect("arrives");
        assert!(within > 3.0 && within <= 5.0, "within 1 mm from {within} s");
    }
}

fn max_q_deviation(a: &Trace, b: &Trace) -> f64 {
    // Compare at common times (b may be finer).
    let ratio = (a.dt / b.dt).round() as usize;
    a.arms[0]
        .samples
        .iter()
        .enumerate()
        .map(|(k, s)| (s.state.q - b.arms[0].samples[k * ratio].state.q).amax())
        .fold(0.0_f64, f64::max)
}

fn max_x_deviation(a: &Trace, b: &Trace) -> f64 {
    a.arms[0]
        .samples
        .iter()
        .zip(&b.arms[0].samples)
        .map(|(p, q)| (p.x - q.x).norm())
        .fold(0.0_f64, f64::max)
}

#[test]
fn sampled_deviation_from_continuous_is_first_order_in_dt() {
    // The zero-order hold delays the command by dt/2 on average: the joint path moves by
    // O(dt) in the null space (its end-effector path stays on the line). Halving dt must
    // halve the deviation.
    let mut dev = Vec::new();
    let mut ee = Vec::new();
    let mut reference = None;
    for dt in [1e-3, 5e-4] {
        let mut c2 = scenario("paper/case2.toml");
        c2.dt = dt;
        let mut c1 = scenario("paper/case1.toml");
        c1.dt = dt;
        let (_, sampled) = run(c2.clone(), Coupling::Sampled);
        let (_, sampled1) = run(c1, Coupling::Sampled);
        let continuous = reference.get_or_insert_with(|| {
            let mut fine = scenario("paper/case2.toml");
            fine.dt = 2.5e-4;
            run(fine, Coupling::Continuous).1
        });
        dev.push(max_q_deviation(&sampled, continuous));
        ee.push(max_x_deviation(&sampled, &sampled1));
    }
    eprintln!(
        "sampled vs continuous, dt = 1 ms / 0.5 ms: q {dev:?} rad, case 2 vs case 1 end effector {ee:?} m"
    );
    // Independent reference at dt = 1 ms: ≈ 2.6e-3 rad in q, ≈ 1 mm between the paths.
    assert!(
        dev[0] > 1e-3 && dev[0] < 5e-3,
        "q deviation at 1 ms: {}",
        dev[0]
    );
    assert!(
        ee[0] > 3e-4 && ee[0] < 3e-3,
        "case 2 vs case 1 at 1 ms: {}",
        ee[0]
    );
    let ratio = dev[0] / dev[1];
    assert!(
        (1.7..2.3).contains(&ratio),
        "q deviation ratio for dt/2: {ratio} ({dev:?})"
    );
    let ratio = ee[0] / ee[1];
    assert!(
        (1.7..2.3).contains(&ratio),
        "path deviation ratio for dt/2: {ratio} ({ee:?})"
    );
}

#[test]
fn a_new_t_f_retimes_the_same_path() {
    // q(t) = Q(t/t_f): the 5 s run at t equals the 2.5 s run at t/2.
    let mut slow = scenario("paper/case3.toml");
    let mut fast = slow.clone();
    fast.arms[0].tasks[0].t_f = Some(2.5);
    fast.duration = 3.0;
    slow.duration = 5.0;
    let (_, slow) = run(slow, Coupling::Continuous);
    let (_, fast) = run(fast, Coupling::Continuous);
    let mut worst = 0.0_f64;
    for (k, s) in fast.arms[0].samples.iter().enumerate().take(2501) {
        let t = s.t;
        let other = sample_at(&slow, 2.0 * t);
        worst = worst.max((s.state.q - other.state.q).amax());
        // velocities scale as 1/t_f
        let v_err = (s.state.qd - 2.0 * other.state.qd).amax();
        assert!(
            v_err < 1e-6,
            "tick {k}: q̇ does not scale as 1/t_f ({v_err})"
        );
    }
    assert!(worst < 1e-8, "paths differ by {worst} rad");
}

#[test]
fn classic_apf_does_not_arrive_at_t_f() {
    // ẍ + K2⁻¹ ẋ + K2⁻¹ K1 e = 0 with k1 = 0.25, k2 = 1 from rest: e(t) = e0 (1 + t/2) e^(−t/2).
    let mut s = scenario("paper/case1.toml");
    let arm = &mut s.arms[0];
    let gains = *arm.controller.gains();
    arm.controller = kairos_control::Controller::Apf(kairos_control::ApfController { gains });
    let (summary, trace) = run(s, Coupling::Continuous);
    let e0 = (trace.arms[0].samples[0].x - Vec2::new(0.0, 1.5)).norm();
    let expected = e0 * 3.5 * (-2.5_f64).exp();
    let err = summary.arms[0].tasks[0].arrival_error;
    assert!(
        (err - expected).abs() < 1e-6,
        "APF error at 5 s: {err}, linear closed loop predicts {expected}"
    );
    assert!(
        err > 0.5 && err < 0.54,
        "reference: about 0.52 m, got {err}"
    );
}

#[test]
fn p_just_above_the_bound_converges_at_t_f() {
    // Paper gains need p > 4 k2 (1 − β) = 2. At p = 2.2 the error decays like
    // (t_f − t)^2.2 up to logs: slow, but zero at t_f. With the rate capped the residual is
    // set by the cap, and raising the cap tenfold must shrink it by far more than tenfold.
    let text = std::fs::read_to_string(common::root().join("scenarios/paper/case1.toml"))
        .expect("case 1")
        .replace("p = 8.0", "p = 2.2");
    let s = common::parse(std::path::Path::new("p22.toml"), &text).expect("p = 2.2 is accepted");
    let arrival = |a_max: f64, dt: f64| {
        let mut s = s.clone();
        s.dt = dt;
        if let kairos_control::Controller::Tbg(c) = &mut s.arms[0].controller {
            c.a_max = a_max;
        }
        let (summary, trace) = run(s, Coupling::Continuous);
        let before = (sample_at(&trace, 4.9).x - Vec2::new(0.0, 1.5)).norm();
        (summary.arms[0].tasks[0].arrival_error, before)
    };
    let (coarse, before) = arrival(200.0, 1e-3);
    let (fine, _) = arrival(2000.0, 1e-4);
    assert!(
        coarse < 1e-4 && coarse < 0.01 * before,
        "error at t_f {coarse}, at 4.9 s {before}"
    );
    assert!(
        fine < coarse / 50.0,
        "cap ×10 took the error from {coarse} only to {fine}"
    );
    let below = text.replace("p = 2.2", "p = 1.9");
    let err = common::parse(std::path::Path::new("p19.toml"), &below).expect_err("p = 1.9 refused");
    assert_eq!(err.field, "arms[0].controller.p");
    assert!(
        err.reason.contains("p > 4 k2 (1 - beta) = 2"),
        "{}",
        err.reason
    );
}
