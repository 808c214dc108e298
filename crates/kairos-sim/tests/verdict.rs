//! A run judged (`kairos_sim::Verdict`): the order in which a run's troubles decide its
//! verdict and the exit code each gives — what `kairos run` exits with and scripts rely on.

#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use kairos_contract::{Fault, FaultKind};
use kairos_sim::violations::{Violation, ViolationKind};
use kairos_sim::{Stop, Summary, Verdict};

/// A finished paper run: every task arrived, nothing broken.
fn clean() -> Summary {
    let (summary, _) = common::run_as_written(&common::scenario("paper/case1.toml"));
    assert_eq!(Verdict::of(&summary, None), Verdict::Done);
    summary
}

fn violation() -> Violation {
    Violation {
        arm: "arm".into(),
        kind: ViolationKind::Torque,
        joint: 1,
        other: 1,
        ticks: 3,
        first: 0.5,
        worst_at: 0.6,
        worst: 1.2,
        value: 12.0,
        limit: 10.0,
    }
}

fn fault() -> Fault {
    Fault {
        arm: "arm".into(),
        index: 0,
        tick: 7,
        t: 0.007,
        kind: FaultKind::Hung { silent_ms: 500.0 },
        detected_after_ms: 500.0,
    }
}

fn missed(mut s: Summary) -> Summary {
    let t = &mut s.arms[0].tasks[0];
    t.arrival_tolerance = Some(1e-6);
    t.arrival_error = 1e-3;
    t.arrived = Some(false);
    s
}

#[test]
fn a_clean_run_is_done_and_exits_0() {
    let s = clean();
    assert_eq!(Verdict::of(&s, None).code(), 0);
    assert_eq!(Verdict::of(&s, None).to_string(), "done");
}

#[test]
fn a_broken_limit_outranks_a_missed_arrival() {
    let mut s = missed(clean());
    assert!(matches!(Verdict::of(&s, None), Verdict::Misses(ref m) if m.len() == 1));
    assert_eq!(Verdict::of(&s, None).code(), 4);
    s.violations.push(violation());
    let v = Verdict::of(&s, None);
    assert_eq!(v.code(), 5, "{v}");
    assert!(
        v.to_string()
            .starts_with("1 limit violation(s) during the run: "),
        "{v}"
    );
}

#[test]
fn a_fault_outranks_limits_and_misses_and_a_stop_outranks_everything() {
    let mut s = missed(clean());
    s.violations.push(violation());
    s.faults.push(fault());
    let v = Verdict::of(&s, None);
    assert_eq!(v.code(), 3, "{v}");
    assert!(
        v.to_string()
            .starts_with("1 arm fault(s), held to the end: "),
        "{v}"
    );
    let behind = Verdict::of(&s, Some(&Stop::Behind("too slow".into())));
    assert_eq!(behind.code(), 1);
    assert!(
        behind
            .to_string()
            .starts_with("real time cannot keep up: too slow; stopped at tick "),
        "{behind}"
    );
    assert_eq!(Verdict::of(&s, Some(&Stop::Fault(fault()))).code(), 3);
    assert!(
        Verdict::of(&s, Some(&Stop::Fault(fault())))
            .to_string()
            .starts_with("run stopped: arm arm")
    );
}

#[test]
fn a_signal_exits_128_plus_its_number_within_a_byte() {
    let s = clean();
    assert_eq!(Verdict::of(&s, Some(&Stop::Signal(2))).code(), 130);
    assert_eq!(Verdict::of(&s, Some(&Stop::Signal(15))).code(), 143);
    assert_eq!(Verdict::of(&s, Some(&Stop::Signal(200))).code(), 255);
    let v = Verdict::of(&s, Some(&Stop::Signal(15)));
    assert_eq!(
        v.to_string(),
        format!(
            "interrupted by signal 15 at tick {}; summary and outputs written",
            s.ticks
        )
    );
}
