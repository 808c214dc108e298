//! The `kairos` command: outputs of `run`, and bad input refused with exit code 2 and one
//! `file:line:column: field: reason` line, never a panic.

#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{kairos, scratch};
use std::path::Path;

/// The paper arm with a joint-target subtask, one task.
const BASE: &str = concat!(
    r#"name = "cli-test"
dt = 0.002
duration = 1.0
gravity = [0.0, -9.81]
coupling = "sampled"

[[arms]]
name = "arm"
base = [0.0, 0.0]
"#,
    kairos_test_support::paper_arm_toml!(),
    r#"subtask = { kind = "joint_target", joint = 1, target = 2.618 }

[[arms.tasks]]
goal = [0.0, 1.5]
t_f = 0.8
"#
);

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write scenario");
    p.display().to_string()
}

/// Runs `kairos run` on `text` and checks the refusal: exit 2, one line naming the file,
/// a line and column, the field, and a reason containing `reason`.
fn refused(dir: &Path, name: &str, text: &str, field: &str, reason: &str) -> (usize, usize) {
    let path = write(dir, name, text);
    let out = kairos(&["run", &path]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{name}: exit {:?}, stderr: {stderr}",
        out.status
    );
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "{name}: not one line: {stderr}"
    );
    let line = stderr.trim_end();
    let rest = line
        .strip_prefix(&format!("kairos: {path}:"))
        .unwrap_or_else(|| panic!("{name}: does not name the file: {line}"));
    let mut parts = rest.splitn(4, ':');
    let l: usize = parts
        .next()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{name}: no line in {line}"));
    let c: usize = parts
        .next()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{name}: no column in {line}"));
    let f = parts.next().map(str::trim).unwrap_or_default();
    let r = parts.next().unwrap_or_default();
    assert_eq!(f, field, "{name}: wrong field in {line}");
    assert!(r.contains(reason), "{name}: reason {r:?} lacks {reason:?}");
    assert!(l >= 1 && c >= 1);
    (l, c)
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle")
        + 1
}

#[test]
fn bad_input_is_refused_with_file_line_column_field_and_reason() {
    let dir = scratch("bad-input");
    let sub = |from: &str, to: &str| {
        assert!(BASE.contains(from), "{from}");
        BASE.replacen(from, to, 1)
    };
    let mut cases: Vec<(&str, String, &str, &str)> = vec![
        (
            "unknown_key",
            sub("duration = 1.0", "duration = 1.0\ndurashun = 2.0"),
            "durashun",
            "unknown key",
        ),
        (
            "unknown_inline_key",
            sub("k3 = [1.0, 1.0, 1.0]", "k3 = [1.0, 1.0, 1.0], gain = 3.0"),
            "arms[0].controller.gain",
            "unknown key",
        ),
        (
            "wrong_type",
            sub("dt = 0.002", "dt = \"fast\""),
            "dt",
            "expected a float",
        ),
        (
            "beta_high",
            sub("beta = 0.5", "beta = 1.2"),
            "arms[0].controller.beta",
            "(0, 1)",
        ),
        (
            "beta_zero",
            sub("beta = 0.5", "beta = 0.0"),
            "arms[0].controller.beta",
            "(0, 1)",
        ),
        (
            "t_f_zero",
            sub("t_f = 0.8", "t_f = 0.0"),
            "arms[0].tasks[0].t_f",
            "positive",
        ),
        (
            "t_f_negative",
            sub("t_f = 0.8", "t_f = -2.0"),
            "arms[0].tasks[0].t_f",
            "positive",
        ),
        ("dt_zero", sub("dt = 0.002", "dt = 0.0"), "dt", "positive"),
        (
            "dt_negative",
            sub("dt = 0.002", "dt = -0.001"),
            "dt",
            "positive",
        ),
        (
            "dt_over_t_f",
            sub("t_f = 0.8", "t_f = 0.001"),
            "arms[0].tasks[0].t_f",
            "dt",
        ),
        (
            "nan_mass",
            sub("mass = 1.2", "mass = nan"),
            "arms[0].links[1].mass",
            "finite",
        ),
        (
            "inf_goal",
            sub("goal = [0.0, 1.5]", "goal = [inf, 1.5]"),
            "arms[0].tasks[0].goal[0]",
            "finite",
        ),
        (
            "nan_q0",
            sub("-1.0471975511965976]", "nan]"),
            "arms[0].q0[2]",
            "finite",
        ),
        (
            "one_link",
            sub(
                "  { length = 1.5, mass = 1.2, com = 0.6,  inertia = 0.225,   radius = 0.05 },\n  { length = 0.5, mass = 0.4, com = 0.25, inertia = 0.00833, radius = 0.05 },\n",
                "",
            ),
            "arms[0].links",
            "2 to 8 links",
        ),
        (
            "nine_links",
            sub(
                "  { length = 0.5, mass = 0.4, com = 0.25, inertia = 0.00833, radius = 0.05 },\n",
                &"  { length = 0.5, mass = 0.4, com = 0.25, inertia = 0.00833, radius = 0.05 },\n"
                    .repeat(7),
            ),
            "arms[0].links",
            "2 to 8 links",
        ),
        (
            "q0_length",
            sub("-1.0471975511965976]", "-1.0, 0.0]"),
            "arms[0].q0",
            "one value per joint",
        ),
        (
            "k3_length",
            sub("k3 = [1.0, 1.0, 1.0]", "k3 = [1.0, 1.0]"),
            "arms[0].controller.k3",
            "one value per joint",
        ),
        (
            "goal_length",
            sub("goal = [0.0, 1.5]", "goal = [0.0, 1.5, 2.0]"),
            "arms[0].tasks[0].goal",
            "2 values",
        ),
        (
            "out_of_reach",
            sub("goal = [0.0, 1.5]", "goal = [3.5, 0.0]"),
            "arms[0].tasks[0].goal",
            "out of reach",
        ),
        (
            "length_zero",
            sub("length = 1.5", "length = 0.0"),
            "arms[0].links[1].length",
            "positive",
        ),
        (
            "mass_negative",
            sub("mass = 0.8", "mass = -0.8"),
            "arms[0].links[0].mass",
            "positive",
        ),
        (
            "inertia_zero",
            sub("inertia = 0.00833", "inertia = 0.0"),
            "arms[0].links[2].inertia",
            "positive",
        ),
        (
            "joint_index",
            sub("joint = 1", "joint = 4"),
            "arms[0].subtask.joint",
            "joints count from 1 to 3",
        ),
        (
            "joint_index_zero",
            sub("joint = 1", "joint = 0"),
            "arms[0].subtask.joint",
            "joints count from 1 to 3",
        ),
        (
            "p_below_bound",
            sub("p = 8.0", "p = 1.9"),
            "arms[0].controller.p",
            "= 2",
        ),
        (
            "unknown_subtask",
            sub("kind = \"joint_target\"", "kind = \"posture\""),
            "arms[0].subtask.kind",
            "unknown variant",
        ),
        (
            "syntax",
            sub("dt = 0.002", "dt = = 0.002"),
            "(syntax)",
            "syntax",
        ),
        ("missing_key", sub("dt = 0.002\n", ""), "dt", "missing"),
        (
            "a_max_unstable",
            sub(
                "k3 = [1.0, 1.0, 1.0]",
                "k3 = [1.0, 1.0, 1.0], a_max = 1000.0",
            ),
            "arms[0].controller.a_max",
            "exceeds",
        ),
        (
            "apf_with_p",
            sub("kind = \"tbg\"", "kind = \"apf\""),
            "arms[0].controller.p",
            "not used",
        ),
        (
            "duplicate_arm",
            format!(
                "{BASE}\n[[arms]]\nname = \"arm\"\nq0 = [0.0, 0.0]\nlinks = []\ncontroller = {{ kind = \"apf\", k1 = [1.0, 1.0], k2 = [1.0, 1.0], k3 = [1.0, 1.0] }}\n"
            ),
            "arms[1].name",
            "used twice",
        ),
        (
            "arrives_after_end",
            sub("duration = 1.0", "duration = 0.5"),
            "duration",
            "after the run ends",
        ),
    ];
    let disturbed = |entry: &str| format!("{BASE}\n[[disturbances]]\n{entry}\n");
    cases.extend([
        (
            "disturbance_unknown_arm",
            disturbed("kind = \"pause\"\narm = \"nobody\"\nat = 0.2\nduration = 0.1"),
            "disturbances[0].arm",
            "unknown arm",
        ),
        (
            "disturbance_unknown_task",
            disturbed("kind = \"late_start\"\ntask = \"arm/2\"\ndelay = 0.1"),
            "disturbances[0].task",
            "has tasks 1 to 1",
        ),
        (
            "disturbance_negative_delay",
            disturbed("kind = \"late_start\"\ntask = \"arm/1\"\ndelay = -0.1"),
            "disturbances[0].delay",
            "must not be negative",
        ),
        (
            "disturbance_pause_beyond_the_run",
            disturbed("kind = \"pause\"\narm = \"arm\"\nat = 0.9\nduration = 0.5"),
            "disturbances[0].duration",
            "after the run",
        ),
    ]);
    for (name, text, field, reason) in &cases {
        refused(&dir, &format!("{name}.toml"), text, field, reason);
    }
    // Positions point at the offending value.
    let text = sub("beta = 0.5", "beta = 1.2");
    let (l, c) = refused(
        &dir,
        "beta_pos.toml",
        &text,
        "arms[0].controller.beta",
        "(0, 1)",
    );
    assert_eq!(l, line_of(&text, "beta = 1.2"));
    let line = text.lines().nth(l - 1).expect("line");
    assert_eq!(&line[c - 1..c + 2], "1.2", "column {c} of {line:?}");
    let text = sub("t_f = 0.8", "t_f = 0.0");
    let (l, _) = refused(
        &dir,
        "tf_pos.toml",
        &text,
        "arms[0].tasks[0].t_f",
        "positive",
    );
    assert_eq!(l, line_of(&text, "t_f = 0.0"));
}

#[test]
fn unreadable_files_are_refused_with_exit_2() {
    let dir = scratch("unreadable");
    for target in [dir.join("missing.toml"), dir.to_path_buf()] {
        let out = kairos(&["run", &target.display().to_string()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(&target.display().to_string()), "{stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1);
    }
    let out = kairos(&["run", "--no-such-flag"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn run_writes_summary_and_csv() {
    let dir = scratch("outputs");
    let path = write(&dir, "ok.toml", BASE);
    let summary = dir.join("new-dir").join("summary.json");
    let csv = dir.join("csv");
    let out = kairos(&[
        "run",
        &path,
        "--summary",
        &summary.display().to_string(),
        "--csv",
        &csv.display().to_string(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("cli-test") && stdout.contains("arm"),
        "{stdout}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).expect("summary")).expect("JSON");
    assert_eq!(json["scenario"], "cli-test");
    assert_eq!(json["dt"], 0.002);
    assert_eq!(json["ticks"], 500);
    let task = &json["arms"][0]["tasks"][0];
    for key in [
        "goal",
        "start",
        "t_f",
        "arrival_error",
        "time_within_1mm",
        "peak_speed",
        "peak_speed_time",
        "max_joint_speed_after",
        "subtask_start",
        "subtask_end",
    ] {
        assert!(!task[key].is_null(), "summary lacks {key}: {task}");
    }
    assert_eq!(json["arms"][0]["final_q"].as_array().map(Vec::len), Some(3));
    assert!(task["arrival_error"].as_f64().expect("number") < 1e-6);
    let text = std::fs::read_to_string(csv.join("arm.csv")).expect("csv");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,x,y,vx,vy,q1,q2,q3,qd1,qd2,qd3,tau1,tau2,tau3,xi,s")
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 501, "one row per tick, from t = 0 to the end");
    assert!(rows.iter().all(|r| r.split(',').count() == 16));
    let last: Vec<f64> = rows[500]
        .split(',')
        .map(|v| v.parse().expect("number"))
        .collect();
    assert!((last[0] - 1.0).abs() < 1e-12);
    assert!((last[1] - 0.0).abs() < 1e-6 && (last[2] - 1.5).abs() < 1e-6);
}

#[test]
fn version_names_the_commit_it_was_built_from() {
    let out = kairos(&["--version"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout).trim().to_owned();
    let prefix = format!("kairos {} (", env!("CARGO_PKG_VERSION"));
    assert!(text.starts_with(&prefix), "{text}");
    let head = std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned());
    match head {
        // The build script re-runs when HEAD moves, so the binary names the checkout's commit.
        Some(commit) => assert_eq!(text, format!("{prefix}git {commit})")),
        None => assert_eq!(text, format!("{prefix}an unknown commit)")),
    }
}
