//! Physical truth (`docs/physical-limits.md`): arms never pass through themselves, never
//! leave their joint limits and never break a torque limit silently — refused when planned,
//! watched when executed (exit 5), recomputed by `inspect` from the log.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{kairos_texts, root, run_timed, scenario, scheduled, scratch};
use kairos_sim::violations::ViolationKind;

/// Every `-self` pair of a summary keeps its links apart, and nothing was violated.
fn assert_physical(summary: &kairos_sim::Summary) {
    assert!(summary.violations.is_empty(), "{:?}", summary.violations);
    for c in summary.clearance.iter().filter(|c| c.own) {
        assert!(c.min >= 0.0 && c.contacts == 0, "{}: {}", c.pair, c.min);
    }
}

#[test]
fn the_shipped_cells_never_fold_an_arm_through_itself() {
    for name in [
        "handover",
        "handover-late",
        "crossing",
        "four-arms",
        "four-arms-pause",
        "four-arms-pause-hold",
    ] {
        let s = scenario(&format!("cell/{name}.toml"));
        assert!(s.arms.iter().all(|a| a.arm.self_collision()), "{name}");
        let (timing, _) = scheduled(&s);
        let (summary, _) = run_timed(&s, &timing);
        assert_physical(&summary);
        // every arm of one plane has its own pair in the collision monitor
        let own = summary.clearance.iter().filter(|c| c.own).count();
        assert_eq!(own, s.arms.len(), "{name}");
    }
}

#[test]
fn the_default_run_exits_0_with_its_links_apart() {
    let dir = scratch("physical-default");
    let summary = dir.join("s.json");
    let (code, out, err) = kairos_texts(&[
        "run",
        "--in-process",
        "--no-log",
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let json = read_json(&summary);
    assert_eq!(json["violations"], serde_json::json!([]));
    for pair in json["clearance"].as_array().unwrap() {
        if pair["pair"].as_str().unwrap().ends_with("-self") {
            assert!(pair["min"].as_f64().unwrap() > 0.0, "{pair}");
        }
    }
}

/// `kairos run tests/physical/singular-as-written.toml --as-written --summary SUMMARY`
/// with `extra` flags.
fn run_singular(summary: &std::path::Path, extra: &[&str]) -> (i32, String, String) {
    let file = root().join("tests/physical/singular-as-written.toml");
    let mut args = vec![
        "run",
        file.to_str().unwrap(),
        "--as-written",
        "--summary",
        summary.to_str().unwrap(),
    ];
    args.extend(extra);
    kairos_texts(&args)
}

fn read_json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn a_run_over_its_torque_limits_exits_5_naming_arm_joint_and_ratio() {
    let dir = scratch("physical-singular");
    let log = dir.join("run.mcap");
    let summary = dir.join("s.json");
    let (code, out, err) =
        run_singular(&summary, &["--in-process", "--log", log.to_str().unwrap()]);
    assert_eq!(code, 5, "{out}{err}");
    // every output written before the exit
    assert!(log.is_file() && summary.is_file());
    assert!(err.contains("limit violation(s) during the run"), "{err}");
    let torque = out
        .lines()
        .find(|l| l.starts_with("limit violated: arm a0 joint 2: torque"))
        .unwrap_or_else(|| panic!("no torque line: {out}"));
    // the ratio: tens of times the 8 N m limit (measured 62.9x)
    let ratio: f64 = torque
        .split(", ")
        .nth(1)
        .and_then(|r| r.split('x').next())
        .and_then(|r| r.parse().ok())
        .unwrap_or_else(|| panic!("no ratio in {torque}"));
    assert!(ratio > 10.0, "{torque}");
    assert!(
        out.contains("limit violated: arm a0 links 2 and 3: overlap"),
        "{out}"
    );
    let json = read_json(&summary);
    let kinds: Vec<&str> = json["violations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["kind"].as_str().unwrap())
        .collect();
    assert!(
        kinds.contains(&"torque") && kinds.contains(&"self_collision"),
        "{kinds:?}"
    );
    // the same from the log alone
    let (code, out, err) = kairos_texts(&["inspect", log.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("limit violated: arm a0 joint 2: torque"),
        "{out}"
    );
    assert!(out.contains("matches the run's own summary: yes"), "{out}");
}

#[test]
fn the_singular_task_of_cell_280_is_refused_as_a_fold() {
    let file = root().join("tests/physical/singular-as-written.toml");
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("t_f = 15.0\n", "")
        .replace("t_f = 4.0\n", "");
    let dir = scratch("physical-280");
    let p = dir.join("a0.toml");
    std::fs::write(&p, text).unwrap();
    let (code, _, err) = kairos_texts(&["schedule", p.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("arms[0].tasks[1].goal"), "{err}");
    assert!(
        err.contains("folds arm a0 through itself: links 2 and 3"),
        "{err}"
    );
}

#[test]
fn executed_violations_are_counted_per_arm_and_joint() {
    let s = common::parse(
        &root().join("tests/physical/singular-as-written.toml"),
        &std::fs::read_to_string(root().join("tests/physical/singular-as-written.toml")).unwrap(),
    )
    .unwrap();
    let timing = kairos_sim::Timing::as_written(&s).unwrap();
    let (summary, _) = run_timed(&s, &timing);
    let torque: Vec<_> = summary
        .violations
        .iter()
        .filter(|v| v.kind == ViolationKind::Torque)
        .collect();
    assert!(!torque.is_empty());
    for v in &torque {
        assert_eq!(v.arm, "a0");
        assert!(v.worst > 1.0 && v.ticks > 0 && v.value > v.limit);
    }
    // the three joints, each over its own limit (measured 76x, 63x, 36x)
    let joints: std::collections::BTreeSet<usize> = torque.iter().map(|v| v.joint).collect();
    assert_eq!(joints, [1, 2, 3].into_iter().collect());
    // the overlap: links 2 and 3 folded onto each other, the whole 8 cm at worst
    let own: Vec<_> = summary
        .violations
        .iter()
        .filter(|v| v.kind == ViolationKind::SelfCollision)
        .collect();
    assert!(
        own.iter()
            .any(|v| (v.joint, v.other) == (2, 3) && v.worst > 0.07),
        "{own:?}"
    );
}

/// `kairos check` on the handover with `from` replaced by `to` is refused: exit 2, one line
/// naming the file, the `field` and a reason containing `reason`.
fn refused(name: &str, from: &str, to: &str, field: &str, reason: &str) {
    let text = std::fs::read_to_string(common::shipped("cell/handover.toml"))
        .unwrap()
        // the left arm's wrist unlimited, so that a folded start is a fold, not a limit
        .replacen(
            "tau_max = [25.0, 8.0, 1.5]\njoint_limits = [[0.0, 3.1416], [-2.6, 2.6], [-2.8, 2.8]]",
            "tau_max = [25.0, 8.0, 1.5]\njoint_limits = [[0.0, 3.1416], [-2.6, 2.6], []]",
            1,
        );
    assert!(text.contains(from), "{from}");
    let dir = scratch("physical-bad");
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    let (code, _, err) = kairos_texts(&["check", p.to_str().unwrap()]);
    assert_eq!(code, 2, "{name}: {err}");
    // `check` ends with a count of the files in error
    let line = err.lines().next().unwrap_or_default();
    assert!(
        line.contains(&format!("{}:", p.display())),
        "{name}: {line}"
    );
    assert!(line.contains(&format!(": {field}: ")), "{name}: {line}");
    assert!(line.contains(reason), "{name}: {line}");
}

#[test]
fn bad_joint_limits_and_self_collision_are_refused_located() {
    let limits = "joint_limits = [[0.0, 3.1416], [-2.6, 2.6], []]";
    refused(
        "lo-above-hi",
        limits,
        "joint_limits = [[0.0, 3.1416], [2.6, -2.6], [-2.6, 2.6]]",
        "arms[0].joint_limits[1]",
        "the lower limit must be below the upper one",
    );
    refused(
        "lo-equals-hi",
        limits,
        "joint_limits = [[0.0, 3.1416], [-2.6, 2.6], [1.0, 1.0]]",
        "arms[0].joint_limits[2]",
        "the lower limit must be below the upper one",
    );
    refused(
        "wrong-length",
        limits,
        "joint_limits = [[0.0, 3.1416], [-2.6, 2.6]]",
        "arms[0].joint_limits",
        "needs one entry per joint",
    );
    refused(
        "one-value",
        limits,
        "joint_limits = [[0.0, 3.1416], [-2.6], [-2.6, 2.6]]",
        "arms[0].joint_limits[1]",
        "needs [lo, hi]",
    );
    refused(
        "non-finite",
        limits,
        "joint_limits = [[0.0, inf], [-2.6, 2.6], [-2.6, 2.6]]",
        "arms[0].joint_limits[0][1]",
        "must be a finite number",
    );
    refused(
        "nan",
        limits,
        "joint_limits = [[nan, 3.0], [-2.6, 2.6], [-2.6, 2.6]]",
        "arms[0].joint_limits[0][0]",
        "must be a finite number",
    );
    refused(
        "start-outside",
        limits,
        "joint_limits = [[0.0, 1.5], [-2.6, 2.6], [-2.6, 2.6]]",
        "arms[0].q0[0]",
        "joint 1 starts at 2 rad, outside its joint_limits [0, 1.5]",
    );
    refused(
        "start-folded",
        "q0 = [2.0, -0.8, -0.6]",
        "q0 = [2.0, -0.8, -3.1]",
        "arms[0].q0",
        "the start posture folds the arm through itself: links 2 and 3 overlap",
    );
    refused(
        "self-collision-yes",
        "tau_max = [25.0, 8.0, 1.5]\n",
        "tau_max = [25.0, 8.0, 1.5]\nself_collision = \"yes\"\n",
        "arms[0].self_collision",
        "boolean",
    );
}

#[test]
fn an_unlimited_joint_and_parallel_planes_are_accepted() {
    let text = std::fs::read_to_string(common::shipped("cell/handover.toml"))
        .unwrap()
        .replacen(
            "joint_limits = [[0.0, 3.1416], [-2.6, 2.6], [-2.8, 2.8]]",
            "joint_limits = [[], [-2.6, 2.6], []]\nself_collision = false",
            1,
        )
        .replacen("q0 = [2.0, -0.8, -0.6]", "q0 = [2.0, -0.8, -3.1]", 1);
    let s = common::parse(std::path::Path::new("x.toml"), &text).unwrap();
    let arm = &s.arms[0].arm;
    assert!(!arm.self_collision());
    assert_eq!(arm.limits().get(0), (f64::NEG_INFINITY, f64::INFINITY));
    assert_eq!(arm.limits().get(1), (-2.6, 2.6));
}

#[test]
fn every_scheduled_path_keeps_its_shape_at_twice_its_duration() {
    // The retiming property q(t) = Q(t / t_f), checked where it is relied on: each task of
    // the feasible random cells, simulated in continuous coupling at the cell's dt for its
    // scheduled t_f and for 2 t_f (the rate cap at its stability limit, as in the
    // scheduler's paths), follows one path within SHAPE_TOLERANCE.
    let mut checked = 0;
    for seed in 0..20 {
        let path = root().join(format!("tests/golden/inputs/random-{seed}.toml"));
        let s = kairos_scenario::Scenario::load(&path).unwrap();
        let Ok(Some(schedule)) = kairos_sim::timing::schedule(&s) else {
            continue;
        };
        let problem = kairos_sim::timing::problem(&s).unwrap();
        for (a, arm) in problem.arms.iter().enumerate() {
            let mut q = arm.q0;
            for (k, task) in arm.tasks.iter().enumerate() {
                let t_f = schedule.tasks[a][k].timing.t_f;
                let at = |d: f64| {
                    let steps = (d / s.dt).round() as usize;
                    kairos_schedule::Path::compute_over(
                        &arm.arm,
                        &arm.controller,
                        &arm.subtask,
                        &q,
                        task.goal,
                        d,
                        steps,
                    )
                    .unwrap()
                };
                let (once, twice) = (at(t_f), at(2.0 * t_f));
                let (diff, u, j) = once.shape_difference(&twice);
                assert!(
                    diff <= kairos_schedule::SHAPE_TOLERANCE,
                    "random-{seed} {}/{}: joint {} differs by {diff} rad at u = {u}",
                    arm.name,
                    k + 1,
                    j + 1
                );
                q = once.end();
                checked += 1;
            }
        }
    }
    assert!(checked >= 20, "{checked} tasks");
}

#[test]
fn arm_processes_report_the_same_violations_and_exit_5() {
    let dir = scratch("physical-multi");
    let mut summaries = Vec::new();
    for mode in [&["--no-log", "--in-process"][..], &["--no-log"][..]] {
        let summary = dir.join(format!("s{}.json", mode.len()));
        let (code, out, err) = run_singular(&summary, mode);
        assert_eq!(code, 5, "{out}{err}");
        let json = read_json(&summary);
        summaries.push(json["violations"].clone());
    }
    assert_eq!(summaries[0], summaries[1]);
}

#[test]
fn links_that_overlap_in_every_posture_are_refused_naming_them() {
    let short = "  { length = 0.4, mass = 0.4, com = 0.2, inertia = 0.0053, radius = 0.04 },\n]";
    refused(
        "short-wrist",
        short,
        "  { length = 0.07, mass = 0.4, com = 0.03, inertia = 0.0053, radius = 0.04 },\n]",
        "arms[0].links[2]",
        "links 2 and 3 are 0.6 m and 0.07 m long with radii 0.04 m and 0.04 m",
    );
}
