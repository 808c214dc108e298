//! The `scenarios/cell/` files and the scheduler's refusals of bad input.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{kairos, root, scenario, scratch};
use kairos_scenario::Scenario;

fn run(s: &Scenario, timing: &kairos_sim::Timing) -> kairos_sim::metrics::Summary {
    common::run_timed(s, timing).0
}

fn min_clearance(summary: &kairos_sim::metrics::Summary) -> f64 {
    summary
        .clearance
        .iter()
        .filter(|c| !c.own) // an arm with itself keeps apart, not the margin
        .map(|c| c.min)
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn crossing_all_at_once_collides_but_the_schedule_does_not() {
    let s = scenario("cell/crossing.toml");
    let (timing, schedule) = common::scheduled(&s);
    // Everyone at once, with the file's own durations.
    let at_once = s.clone();
    let _ = &schedule;
    let mut naive_timing = kairos_sim::Timing::as_written(&at_once).expect("timed");
    naive_timing.duration = timing.duration;
    let naive = run(&at_once, &naive_timing);
    eprintln!("crossing: all at once keeps {:.4} m", min_clearance(&naive));
    assert!(
        min_clearance(&naive) < 0.5 * s.margin,
        "all at once keeps {} m",
        min_clearance(&naive)
    );
    let planned = run(&s, &timing);
    assert!(
        min_clearance(&planned) >= s.margin,
        "scheduled run: {} m",
        min_clearance(&planned)
    );
    assert!(planned.clearance.iter().all(|c| c.contacts == 0));
    // The schedule delays the left arm instead of slowing everything.
    assert!(schedule.tasks[0][0].timing.start > 0.0);
    assert!(schedule.figures.makespan >= schedule.figures.lower_bound);
    assert!((schedule.figures.predicted_min_clearance - min_clearance(&planned)).abs() < 1e-3);
}

#[test]
fn handover_arrives_together_then_retreats() {
    let s = scenario("cell/handover.toml");
    let (timing, schedule) = common::scheduled(&s);
    let (summary, trace) = common::run_timed(&s, &timing);
    let (l, r) = (&summary.arms[0].tasks[0], &summary.arms[1].tasks[0]);
    assert_eq!(l.timing.arrival, r.timing.arrival, "sync arrivals differ");
    assert!(l.arrival_error < 1e-6 && r.arrival_error < 1e-6);
    // At the handover the grippers are 24 cm apart; both hold for 0.5 s, then retreat.
    let k = (l.timing.arrival / s.dt).round() as usize;
    let gap = (trace.arms[0].samples[k].x - trace.arms[1].samples[k].x).norm();
    assert!((gap - 0.24).abs() < 1e-5, "gap {gap}");
    let retreat = &summary.arms[0].tasks[1];
    assert!(retreat.timing.start >= l.timing.arrival + 0.5 - 1e-9);
    assert!(retreat.arrival_error < 1e-6);
    assert!(min_clearance(&summary) >= s.margin);
    assert!(schedule.figures.sequential_makespan > schedule.figures.makespan);
}

#[test]
fn four_arm_cell_meets_every_constraint() {
    let s = scenario("cell/four-arms.toml");
    let (timing, schedule) = common::scheduled(&s);
    let summary = run(&s, &timing);
    assert!(summary.clearance.iter().all(|c| c.contacts == 0));
    assert!(min_clearance(&summary) >= s.margin);
    let t = |a: usize, k: usize| schedule.tasks[a][k];
    // sync "pass": a1/2 and a2/2
    assert_eq!(t(0, 1).timing.arrival, t(1, 1).timing.arrival);
    // a2/3 after a3/1, a4/2 after a3/2
    assert!(t(1, 2).timing.start >= t(2, 0).timing.arrival);
    assert!(t(3, 1).timing.start >= t(2, 1).timing.arrival);
    // a3/3 deadline 12 s, holds
    assert!(t(2, 2).timing.arrival <= 12.0);
    assert!(t(0, 2).timing.start >= t(0, 1).timing.arrival + 0.3 - 1e-9);
    for arm in &summary.arms {
        for task in &arm.tasks {
            assert!(
                task.arrival_error < 1e-6,
                "{}: {}",
                arm.name,
                task.arrival_error
            );
        }
    }
    for (spec, arm) in s.arms.iter().zip(&summary.arms) {
        let lim = spec.tau_max.expect("limits");
        for (i, m) in arm.max_torque.iter().enumerate() {
            assert!(
                *m <= lim[i],
                "{} joint {}: {m} > {}",
                arm.name,
                i + 1,
                lim[i]
            );
        }
    }
}

#[test]
fn continuous_coupling_is_scheduled_for_its_own_execution() {
    let mut s = scenario("cell/handover.toml");
    s.coupling = kairos_scenario::Coupling::Continuous;
    let (timing, _) = common::scheduled(&s);
    let summary = run(&s, &timing);
    assert_eq!(summary.coupling, kairos_scenario::Coupling::Continuous);
    assert!(min_clearance(&summary) >= s.margin);
    for (spec, arm) in s.arms.iter().zip(&summary.arms) {
        let lim = spec.tau_max.expect("limits");
        for (i, m) in arm.max_torque.iter().enumerate() {
            assert!(
                *m <= lim[i],
                "{} joint {}: {m} > {}",
                arm.name,
                i + 1,
                lim[i]
            );
        }
    }
}

#[test]
fn infeasible_cell_fails_with_its_reason() {
    let path = root().join("scenarios/cell/infeasible.toml");
    let out = kairos(&["schedule", &path.display().to_string()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("infeasible") && err.contains("left") && err.contains("right"),
        "{err}"
    );
    assert!(err.contains("arms[1].tasks[0].goal"), "{err}");
}

#[test]
fn run_without_a_file_runs_the_default_cell() {
    let dir = scratch("default-cell");
    let summary = dir.join("s.json");
    let out = kairos(&["run", "--summary", &summary.display().to_string()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("schedule of handover"), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(summary).unwrap()).unwrap();
    for key in [
        "makespan",
        "lower_bound",
        "sequential_makespan",
        "predicted_min_clearance",
    ] {
        assert!(json["schedule"][key].is_number(), "schedule.{key}");
    }
    let pair = &json["clearance"][0];
    assert_eq!(pair["pair"], "left-right");
    assert!(pair["min"].as_f64().unwrap() >= 0.05 && pair["contacts"] == 0);
    let task = &json["arms"][0]["tasks"][0];
    for key in ["start", "t_f", "arrival"] {
        assert!(task[key].is_number(), "{key}");
    }
}

#[test]
fn scheduling_bad_input_exits_2_naming_the_field() {
    let dir = scratch("schedule-bad");
    let base = std::fs::read_to_string(root().join("scenarios/cell/handover.toml")).unwrap();
    let sub = |from: &str, to: &str| {
        assert!(base.contains(from), "{from}");
        base.replacen(from, to, 1)
    };
    let obstacle =
        "margin = 0.05\n\n[[obstacles]]\nshape = \"circle\"\ncenter = [-0.12, 1.1]\nradius = 0.1\n";
    let cases = [
        (
            "unknown_after",
            sub(
                "sync = \"handover\"\nhold = 0.5",
                "after = \"middle/1\"\nhold = 0.5",
            ),
            "arms[0].tasks[0].after",
            "unknown arm",
        ),
        (
            "after_task_range",
            sub(
                "sync = \"handover\"\nhold = 0.5",
                "after = \"right/3\"\nhold = 0.5",
            ),
            "arms[0].tasks[0].after",
            "tasks 1 to 2",
        ),
        (
            "after_cycle",
            sub(
                "goal = [-1.6, 1.1]         # retreat (to a point the arm reaches without folding)",
                "goal = [-1.6, 1.1]\nafter = \"right/2\"",
            )
            .replacen(
                "goal = [1.6, 1.1]",
                "goal = [1.6, 1.1]\nafter = \"left/2\"",
                1,
            ),
            "",
            "cycle",
        ),
        (
            "sync_same_arm",
            sub(
                "goal = [-1.6, 1.1]         # retreat (to a point the arm reaches without folding)",
                "goal = [-1.6, 1.1]\nsync = \"handover\"",
            ),
            "arms[0].tasks[1].sync",
            "two tasks of one arm",
        ),
        (
            "goal_in_obstacle",
            sub("margin = 0.05\n", obstacle),
            "arms[0].tasks[0].goal",
            "inside obstacle",
        ),
        (
            "start_overlap",
            sub("base = [-1.0, 0.0]", "base = [-0.2, 0.0]").replacen(
                "base = [1.0, 0.0]",
                "base = [0.2, 0.0]",
                1,
            ),
            "arms[1].q0",
            "overlap",
        ),
        (
            "deadline_too_early",
            sub(
                "sync = \"handover\"\nhold = 0.5",
                "sync = \"handover\"\nhold = 0.5\ndeadline = 0.3",
            ),
            "arms[0].tasks[0].deadline",
            "torque-limited",
        ),
        (
            "gravity_exceeds_limit",
            sub("tau_max = [25.0, 8.0, 1.5]", "tau_max = [4.0, 8.0, 1.5]"),
            "arms[0].tasks[0].goal",
            "gravity alone",
        ),
        (
            "no_tau_max_no_t_f",
            sub("tau_max = [25.0, 8.0, 1.5]\n", ""),
            "arms[0].tasks[0].goal",
            "tau_max",
        ),
    ];
    for (name, text, field, reason) in cases {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, &text).unwrap();
        let out = kairos(&["schedule", &path.display().to_string()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
        assert!(
            err.contains(&format!("{}:", path.display())),
            "{name}: {err}"
        );
        assert!(err.contains(field), "{name}: no field {field} in {err}");
        assert!(err.contains(reason), "{name}: no {reason:?} in {err}");
    }
}

#[test]
fn schedule_json_lists_every_task_with_its_timing() {
    let dir = scratch("schedule-json");
    let json = dir.join("schedule.json");
    let path = root().join("scenarios/cell/four-arms.toml");
    let out = kairos(&[
        "schedule",
        &path.display().to_string(),
        "--json",
        &json.display().to_string(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("lower bound") && stdout.contains("sequential"),
        "{stdout}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    let tasks = v["tasks"].as_array().expect("tasks");
    assert_eq!(tasks.len(), 12);
    for t in tasks {
        let (s, tf, a) = (
            t["start"].as_f64().unwrap(),
            t["t_f"].as_f64().unwrap(),
            t["arrival"].as_f64().unwrap(),
        );
        assert!((s + tf - a).abs() < 1e-9);
        assert!(tf >= t["min_t_f"].as_f64().unwrap() - 1e-9);
        assert!(t["predicted_clearance"].as_f64().unwrap() >= v["margin"].as_f64().unwrap());
    }
    let makespan = v["makespan"].as_f64().unwrap();
    assert!(makespan >= v["lower_bound"].as_f64().unwrap() - 1e-9);
    assert!(makespan <= v["sequential_makespan"].as_f64().unwrap());
}
