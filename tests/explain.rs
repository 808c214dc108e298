//! `kairos schedule --explain`: for every task, what binds its start and its duration and
//! what delays it — one test per kind of binding constraint, on the shipped cells, each
//! checked against what the schedule does.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{kairos_texts, scratch, shipped};
use serde_json::Value;

/// The schedule JSON of `cell` with `--explain`, and the printed text.
fn explained(cell: &str) -> (Value, String) {
    let dir = scratch(&format!("explain-{}", cell.replace(['/', '.'], "-")));
    let json = dir.join("schedule.json");
    let (code, out, err) = kairos_texts(&[
        "schedule",
        cell,
        "--explain",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    (v, out)
}

/// The explanation of `arm` task `task` (from 1), and the schedule's entry for it.
fn why<'a>(v: &'a Value, arm: &str, task: u64) -> (&'a Value, &'a Value) {
    let find = |key: &str| {
        v[key]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["arm"] == arm && e["task"] == task)
            .unwrap_or_else(|| panic!("no {arm} task {task} in {key}"))
    };
    (find("explain"), find("tasks"))
}

/// Every explanation agrees with the schedule: its start and duration, its earliest start
/// no later than its start, and a delay exactly where it arrives after
/// `earliest + shortest`.
fn consistent(v: &Value) {
    for e in v["explain"].as_array().unwrap() {
        let (w, t) = why(v, e["arm"].as_str().unwrap(), e["task"].as_u64().unwrap());
        assert_eq!(w["start"], t["start"]);
        assert_eq!(w["t_f"], t["t_f"]);
        let f = |k: &str| w[k].as_f64().unwrap();
        assert!(f("earliest") <= f("start") + 1e-9, "{w}");
        assert!(f("shortest") <= f("t_f") + 1e-9, "{w}");
        let late = f("start") + f("t_f") - f("earliest") - f("shortest");
        assert!((late.max(0.0) - f("delay")).abs() < 1e-9, "{w}");
        assert_eq!(w["delayed_by"].is_null(), late < 0.0005, "{w}");
        // a stretch beyond 1.5x is always named in the line
        if f("stretch") > 1.5 {
            assert!(
                w["line"]
                    .as_str()
                    .unwrap()
                    .contains("its torque-limited minimum"),
                "{w}"
            );
        }
    }
}

#[test]
fn a_collision_delays_the_left_arm_of_the_crossing() {
    let (v, out) = explained(&shipped("cell/crossing.toml"));
    consistent(&v);
    let (left, _) = why(&v, "left", 1);
    assert_eq!(left["delayed_by"]["kind"], "collision", "{left}");
    assert_eq!(left["delayed_by"]["arm"], "right");
    assert_eq!(left["delayed_by"]["task"], 1);
    let at = left["delayed_by"]["at"].as_f64().unwrap();
    // the right arm is moving then, and the left would be too
    assert!(at > 0.0 && at < 1.41 + 0.85, "{left}");
    assert_eq!(left["limited_by"]["kind"], "fixed");
    assert!(
        out.contains("left task 1: starts 0.850 s, waiting 0.850 s past time 0"),
        "{out}"
    );
    assert!(
        out.contains("arriving earlier collides with right task 1"),
        "{out}"
    );
    // the right arm's fixed t_f is 2.15x its torque-limited minimum: named
    let (right, _) = why(&v, "right", 1);
    assert_eq!(right["limited_by"]["kind"], "fixed");
    assert!(right["stretch"].as_f64().unwrap() > 2.0);
    assert!(out.contains("2.15x its torque-limited minimum"), "{out}");
}

#[test]
fn sync_after_holds_torque_and_rate_cap_in_the_four_arm_cell() {
    let (v, _) = explained(&shipped("cell/four-arms.toml"));
    consistent(&v);
    // a2 task 2 waits for its sync partner a1 task 2, which sets the pace
    let (a2, t) = why(&v, "a2", 2);
    assert_eq!(a2["delayed_by"]["kind"], "sync", "{a2}");
    assert_eq!(a2["delayed_by"]["group"], "pass");
    assert_eq!(
        a2["delayed_by"]["pace"],
        serde_json::json!({"arm": "a1", "task": 2})
    );
    let (_, pacer) = why(&v, "a1", 2);
    assert_eq!(t["arrival"], pacer["arrival"]);
    // a4 task 2 starts when a3 task 2 arrives (after = ...)
    let (a4, t) = why(&v, "a4", 2);
    assert_eq!(a4["ready"]["kind"], "after", "{a4}");
    assert_eq!(
        a4["ready"]["task"],
        serde_json::json!({"arm": "a3", "task": 2})
    );
    let (_, a3) = why(&v, "a3", 2);
    assert_eq!(t["start"], a3["arrival"]);
    // a1 task 3 starts at its predecessor's arrival plus its 0.3 s hold
    let (a1, t) = why(&v, "a1", 3);
    assert_eq!(a1["ready"]["kind"], "previous", "{a1}");
    assert_eq!(a1["ready"]["hold"], 0.3);
    let (_, prev) = why(&v, "a1", 2);
    let start = t["start"].as_f64().unwrap();
    assert!((start - prev["arrival"].as_f64().unwrap() - 0.3).abs() < 1e-9);
    // durations: the torque limit (a joint, somewhere on the path) or the rate cap
    assert_eq!(a1["limited_by"]["kind"], "torque", "{a1}");
    let j = a1["limited_by"]["joint"].as_u64().unwrap();
    assert!((1..=3).contains(&j));
    let (a1_1, _) = why(&v, "a1", 1);
    assert_eq!(a1_1["limited_by"]["kind"], "rate_cap", "{a1_1}");
    let (first, _) = why(&v, "a3", 1);
    assert_eq!(first["ready"]["kind"], "time0");
}

#[test]
fn a_start_time_binds_where_the_file_gives_one() {
    let dir = scratch("explain-start");
    let text = std::fs::read_to_string(shipped("cell/handover.toml")).unwrap();
    // the left arm's first task may start only at 0.4 s: its sync partner waits for it
    let text = text.replacen(
        "sync = \"handover\"\nhold = 0.5",
        "sync = \"handover\"\nhold = 0.5\nstart = 0.4",
        1,
    );
    let cell = dir.join("handover-start.toml");
    std::fs::write(&cell, text).unwrap();
    let (v, out) = explained(cell.to_str().unwrap());
    consistent(&v);
    let (left, _) = why(&v, "left", 1);
    assert_eq!(left["ready"]["kind"], "start", "{left}");
    assert_eq!(left["ready"]["at"], 0.4);
    assert_eq!(left["start"], 0.4);
    let (right, _) = why(&v, "right", 1);
    assert_eq!(right["delayed_by"]["kind"], "sync", "{right}");
    assert_eq!(
        right["delayed_by"]["pace"],
        serde_json::json!({"arm": "left", "task": 1})
    );
    assert!(
        out.contains("right task 1: starts 0.400 s, waiting 0.400 s past time 0"),
        "{out}"
    );
    assert!(
        out.contains("sync group \"handover\", paced by left task 1"),
        "{out}"
    );
}

#[test]
fn the_gantt_notes_name_what_binds_each_waiting_or_stretched_bar() {
    let s = common::scenario("cell/crossing.toml");
    let (_, schedule) = common::scheduled(&s);
    let p = kairos_sim::timing::problem(&s).unwrap();
    let whys = kairos_schedule::explain::explain(&p, &schedule);
    assert_eq!(whys[0][0].short(&p).as_deref(), Some("yields to right/1"));
    assert_eq!(whys[1][0].short(&p).as_deref(), Some("fixed t_f 2.1x"));
    let s = common::scenario("cell/four-arms.toml");
    let (_, schedule) = common::scheduled(&s);
    let p = kairos_sim::timing::problem(&s).unwrap();
    let whys = kairos_schedule::explain::explain(&p, &schedule);
    assert_eq!(
        whys[1][1].short(&p).as_deref(),
        Some("sync pass, paced by a1/2")
    );
    // a task that neither waits nor stretches past 1.5x has no note
    assert_eq!(whys[0][1].short(&p), None);
}
